//! Heat maps: a grid of cells coloured by a sequential or diverging scale, masked cells
//! grey, with a colour bar.

use super::*;

/// A heat map of values on a regular grid, with masked (NaN) cells drawn grey, a colour bar
/// and optional overlay lines.
#[derive(Clone, Debug)]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Colour-bar label with unit.
    pub z_label: String,
    /// Cell centres along x (ascending, uniform).
    pub xs: Vec<f64>,
    /// Cell centres along y (ascending, uniform).
    pub ys: Vec<f64>,
    /// Values z\[iy\]\[ix\]; NaN marks a masked cell (e.g. inadmissible).
    pub z: Vec<Vec<f64>>,
    /// Legend text for masked cells.
    pub masked_label: String,
    /// Cells to mark with a cross (drawn over their colour), `marked[iy][ix]`; may be empty.
    pub marked: Vec<Vec<bool>>,
    /// Legend text for marked cells.
    pub marked_label: String,
    /// Cells to mark with an open circle, `partial[iy][ix]`: their value summarizes only part
    /// of the cell's runs (e.g. a mean settling time over the seeds that settled); may be empty.
    pub partial: Vec<Vec<bool>>,
    /// Legend text for partial cells (says what the value leaves out).
    pub partial_label: String,
    /// Diverging colour map centred on 0 (blue negative, red positive) instead of sequential.
    pub diverging: bool,
    /// Fixed colour range (e.g. (0, 1) for a share), or the values' range when `None`.
    pub z_range: Option<(f64, f64)>,
    /// Lines drawn on top.
    pub overlay: Vec<Series>,
    /// Pixel size.
    pub size: (u32, u32),
}

/// Sequential colour map (dark blue → yellow, perceptually ordered) at t ∈ [0, 1].
pub(super) fn sequential(t: f64) -> RGBColor {
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    lerp_stops(&stops, t)
}

/// Diverging colour map (blue → white → red) at t ∈ [0, 1], white at 0.5.
pub(super) fn diverging(t: f64) -> RGBColor {
    let stops = [
        (33.0, 102.0, 172.0),
        (146.0, 197.0, 222.0),
        (247.0, 247.0, 247.0),
        (244.0, 165.0, 130.0),
        (178.0, 24.0, 43.0),
    ];
    lerp_stops(&stops, t)
}

pub(super) fn lerp_stops(stops: &[(f64, f64, f64)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let c = |p: f64, q: f64| (p + (q - p) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

/// Width of a heat map's y-axis label area.
pub const MAP_Y_LABELS: i32 = 70;
/// The gap between a heat map and its colour bar.
pub const BAR_GAP: i32 = 10;
/// The colour bar's width.
pub const BAR_WIDTH: i32 = 20;
/// The length of a colour-bar tick.
pub const BAR_TICK: i32 = 5;
/// Font size of the colour bar's tick labels.
pub const BAR_TICK_FONT: f64 = 14.0;
/// Font size of the colour bar's title (shrunk when longer than the bar).
pub const BAR_TITLE_FONT: f64 = 15.0;

/// A colour-bar tick: its value, its pixel row and its label's box.
#[derive(Clone, Debug, PartialEq)]
pub struct BarTick {
    /// The value.
    pub value: f64,
    /// The pixel row on the bar.
    pub y: i32,
    /// The label, drawn from its box's left edge, centred on `y`.
    pub label: TextLine,
}

/// Where a heat map's parts go.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatmapLayout {
    /// The canvas.
    pub canvas: Rect,
    /// The title.
    pub title: TextBlock,
    /// The chart: the map with its axes' label areas.
    pub chart: Rect,
    /// The map (plotting area).
    pub plot: Rect,
    /// The colour range.
    pub z: (f64, f64),
    /// The colour bar, beside the map and as tall.
    pub bar: Rect,
    /// The colour bar's ticks.
    pub ticks: Vec<BarTick>,
    /// The colour bar's title, rotated to run up along the bar: its box is its footprint.
    pub bar_title: TextLine,
    /// Its font size.
    pub bar_title_size: f64,
    /// The legend, below the map (every place on the map has cells).
    pub legend: LegendBox,
}

/// The colour range of a heat map: its fixed one, else its finite values' (symmetric about
/// 0 when diverging).
pub fn heatmap_z_range(h: &Heatmap) -> (f64, f64) {
    let finite: Vec<f64> =
        h.z.iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
    let (mut lo, mut hi) = (
        finite.iter().copied().fold(f64::INFINITY, f64::min),
        finite.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if finite.is_empty() {
        (lo, hi) = (0.0, 1.0);
    }
    if h.diverging {
        let m = lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE);
        (lo, hi) = (-m, m);
    }
    if let Some(r) = h.z_range {
        (lo, hi) = r;
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    axis_range(lo, hi)
}

pub(super) fn any(m: &[Vec<bool>]) -> bool {
    m.iter().flatten().any(|&b| b)
}

pub(super) fn heatmap_swatches(h: &Heatmap) -> Vec<(String, Swatch)> {
    let mut out = Vec::new();
    if any(&h.marked) {
        out.push((h.marked_label.clone(), Swatch::Cross));
    }
    if any(&h.partial) {
        out.push((h.partial_label.clone(), Swatch::Ring));
    }
    out.push((h.masked_label.clone(), Swatch::Patch(MASKED_GREY, 1.0)));
    for s in h.overlay.iter().filter(|s| !s.name.is_empty()) {
        out.push((s.name.clone(), Swatch::Line(look(s), 3)));
    }
    out
}

/// The grey of cells without a value.
pub(super) const MASKED_GREY: RGBColor = RGBColor(200, 200, 200);

/// The layout of heat map `h`: the title fitted to the canvas, the legend below the map,
/// the colour bar [`BAR_GAP`] right of the map and as tall, its tick labels right of it and
/// its title, rotated, right of those.
pub fn heatmap_layout(h: &Heatmap) -> HeatmapLayout {
    let (w, ht) = (h.size.0 as i32, h.size.1 as i32);
    let canvas = Rect::new(0, 0, w, ht);
    let title = fit_text(&h.title, w / 2, 8, w - 2 * MARGIN, PANEL_TITLE);
    let plot_x0 = MARGIN + MAP_Y_LABELS;
    let labels: Vec<String> = heatmap_swatches(h).into_iter().map(|e| e.0).collect();
    let legend = legend_flow(&labels, w - MARGIN - plot_x0);
    let chart_y0 = title.bottom + 14;
    let chart_y1 = ht - MARGIN - legend.rect.height() - 4;
    let (plot_y0, plot_y1) = (chart_y0, chart_y1 - X_LABELS);
    let z = heatmap_z_range(h);
    let n = ((plot_y1 - plot_y0) / 45).clamp(2, 11) as usize;
    let values = nice_ticks(z.0, z.1, n);
    let tick_w = values
        .iter()
        .map(|v| text_width(&tick(*v), BAR_TICK_FONT))
        .max()
        .unwrap_or(0);
    let bar_h = plot_y1 - plot_y0;
    let mut ts = BAR_TITLE_FONT;
    while text_width(&h.z_label, ts) > bar_h && ts > MIN_TEXT_SIZE {
        ts -= 1.0;
    }
    let right = BAR_GAP + BAR_WIDTH + BAR_TICK + 4 + tick_w + 10 + ts.ceil() as i32 + 4;
    let chart = Rect::new(MARGIN, chart_y0, w - MARGIN - right, chart_y1);
    let plot = Rect::new(
        chart.x0 + MAP_Y_LABELS,
        chart.y0,
        chart.x1,
        chart.y1 - X_LABELS,
    );
    let bar = Rect::new(
        plot.x1 + BAR_GAP,
        plot.y0,
        plot.x1 + BAR_GAP + BAR_WIDTH,
        plot.y1,
    );
    let lx = bar.x1 + BAR_TICK + 4;
    let half = (BAR_TICK_FONT / 2.0).ceil() as i32;
    let ticks = values
        .iter()
        .map(|&v| {
            let y = map_axis(v, z, (bar.y1 - 1, bar.y0));
            let text = tick(v);
            let tw = text_width(&text, BAR_TICK_FONT);
            BarTick {
                value: v,
                y,
                label: TextLine {
                    rect: Rect::new(lx, y - half, lx + tw, y + half),
                    text,
                },
            }
        })
        .collect();
    let tx = lx + tick_w + 10;
    let tw = text_width(&h.z_label, ts);
    let cy = (bar.y0 + bar.y1) / 2;
    let bar_title = TextLine {
        text: h.z_label.clone(),
        rect: Rect::new(tx, cy - tw / 2, tx + ts.ceil() as i32, cy - tw / 2 + tw),
    };
    HeatmapLayout {
        canvas,
        title,
        chart,
        plot,
        z,
        bar,
        ticks,
        bar_title,
        bar_title_size: ts,
        legend: legend.moved_to(plot.x0, chart.y1 + 4),
    }
}

pub(super) fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    h: &Heatmap,
) -> Result<(), String> {
    let lay = heatmap_layout(h);
    root.fill(&WHITE).map_err(err)?;
    draw_block(&root, &lay.title)?;
    let dx = if h.xs.len() > 1 {
        h.xs[1] - h.xs[0]
    } else {
        1.0
    };
    let dy = if h.ys.len() > 1 {
        h.ys[1] - h.ys[0]
    } else {
        1.0
    };
    let (x0, x1) = axis_range(h.xs[0] - dx / 2.0, h.xs[h.xs.len() - 1] + dx / 2.0);
    let (y0, y1) = axis_range(h.ys[0] - dy / 2.0, h.ys[h.ys.len() - 1] + dy / 2.0);
    let (lo, hi) = lay.z;
    let color = |v: f64| {
        if h.diverging {
            diverging((v - lo) / (hi - lo))
        } else {
            sequential((v - lo) / (hi - lo))
        }
    };
    let c = lay.chart;
    let main = root.clone().shrink(
        (c.x0, c.y0),
        (c.width().max(1) as u32, c.height().max(1) as u32),
    );
    let mut chart = ChartBuilder::on(&main)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(MAP_Y_LABELS)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    check_plot(chart.plotting_area().get_pixel_range(), lay.plot)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(MAX_TICKS)
        .y_labels(MAX_TICKS)
        .x_desc(&h.x_label)
        .y_desc(&h.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(err)?;
    let mut cells = Vec::with_capacity(h.xs.len() * h.ys.len());
    for (iy, &y) in h.ys.iter().enumerate() {
        for (ix, &x) in h.xs.iter().enumerate() {
            let v =
                h.z.get(iy)
                    .and_then(|r| r.get(ix))
                    .copied()
                    .unwrap_or(f64::NAN);
            let c = if v.is_finite() { color(v) } else { MASKED_GREY };
            cells.push(Rectangle::new(
                [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                c.filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(err)?;
    let flag = |m: &[Vec<bool>], iy: usize, ix: usize| {
        m.get(iy).and_then(|r| r.get(ix)).copied().unwrap_or(false)
    };
    let mut crosses = Vec::new();
    let mut rings = Vec::new();
    for (iy, &y) in h.ys.iter().enumerate() {
        for (ix, &x) in h.xs.iter().enumerate() {
            if flag(&h.marked, iy, ix) {
                let (a, b) = (dx * 0.3, dy * 0.3);
                crosses.push(PathElement::new(
                    vec![(x - a, y - b), (x + a, y + b)],
                    BLACK.stroke_width(1),
                ));
                crosses.push(PathElement::new(
                    vec![(x - a, y + b), (x + a, y - b)],
                    BLACK.stroke_width(1),
                ));
            }
            if flag(&h.partial, iy, ix) {
                // a white dot ringed in black: visible on every colour of the map
                rings.push(Circle::new((x, y), 5, BLACK.filled()));
                rings.push(Circle::new((x, y), 3, WHITE.filled()));
            }
        }
    }
    chart.draw_series(crosses).map_err(err)?;
    chart.draw_series(rings).map_err(err)?;
    for s in &h.overlay {
        let pts = drawable(s.points.clone(), (x0, x1), (y0, y1));
        let style = s.color.stroke_width(3);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, s.dash.0, s.dash.1, style))
                .map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(err)?;
        }
    }
    draw_legend(&root, &lay.legend, &heatmap_swatches(h), 1.0)?;
    // the colour bar, beside the map
    let b = lay.bar;
    let bands = 100;
    for k in 0..bands {
        let a = lo + (hi - lo) * k as f64 / bands as f64;
        let z = lo + (hi - lo) * (k + 1) as f64 / bands as f64;
        let ya = map_axis(a, (lo, hi), (b.y1 - 1, b.y0));
        let yz = map_axis(z, (lo, hi), (b.y1 - 1, b.y0));
        root.draw(&Rectangle::new(
            [(b.x0, yz), (b.x1 - 1, ya)],
            color(0.5 * (a + z)).filled(),
        ))
        .map_err(err)?;
    }
    root.draw(&Rectangle::new(
        [(b.x0, b.y0), (b.x1 - 1, b.y1 - 1)],
        RGBColor(90, 90, 90),
    ))
    .map_err(err)?;
    let font = ("sans-serif", BAR_TICK_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for t in &lay.ticks {
        root.draw(&PathElement::new(
            vec![(b.x1, t.y), (b.x1 + BAR_TICK, t.y)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        root.draw_text(&t.label.text, &font, (t.label.rect.x0, t.y))
            .map_err(err)?;
    }
    // the bar's title runs up along it, where a long one has the bar's height
    let r = lay.bar_title.rect;
    let style = ("sans-serif", lay.bar_title_size)
        .into_font()
        .transform(FontTransform::Rotate270)
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    root.draw_text(&lay.bar_title.text, &style, (r.x0, (r.y0 + r.y1) / 2))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
