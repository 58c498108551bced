//! Panels and figures: their layout (title, axes, legend placed where the data are not)
//! and their drawing.

use super::*;

/// One panel: axes with labels and a set of series.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Series.
    pub series: Vec<Series>,
    /// Fixed y range, or automatic when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Fixed x range, or automatic when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

/// A figure: panels stacked vertically.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title across the top.
    pub title: String,
    /// Pixel size.
    pub size: (u32, u32),
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// The margin around a panel and a heat map.
pub const MARGIN: i32 = 12;
/// Font size of a figure's title.
pub const FIGURE_TITLE: f64 = 22.0;
/// Font size of a panel's (and a heat map's) title.
pub const PANEL_TITLE: f64 = 20.0;
/// Height of the x-axis label area (tick labels and the axis title).
pub const X_LABELS: i32 = 44;
/// Width of a panel's y-axis label area.
pub const Y_LABELS: i32 = 86;
/// Gap between a plotting area and a legend outside it.
pub const LEGEND_GAP: i32 = 14;

/// The most of a panel's width a legend beside the plotting area may take (in per cent);
/// a wider legend stays inside, where it covers the fewest data points.
pub const MAX_RESERVE_PERCENT: i32 = 40;

/// A legend as placed: its box, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedLegend {
    /// The box and its entries.
    pub boxed: LegendBox,
    /// The place inside the plotting area, or `None` outside it (right of the area).
    pub corner: Option<Corner>,
    /// The data pixels the box covers.
    pub covered: usize,
}

/// Where a panel's parts go.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelLayout {
    /// The panel's share of the figure.
    pub area: Rect,
    /// Its title.
    pub title: TextBlock,
    /// The chart: the plotting area with the axes' label areas.
    pub chart: Rect,
    /// The plotting area.
    pub plot: Rect,
    /// The axes' ranges.
    pub x: (f64, f64),
    /// The y range.
    pub y: (f64, f64),
    /// The legend, when a series is named.
    pub legend: Option<PlacedLegend>,
}

impl PanelLayout {
    /// The pixel mapping of the plotting area.
    pub fn mapping(&self) -> Mapping {
        Mapping {
            plot: self.plot,
            x: self.x,
            y: self.y,
        }
    }
}

/// Where a figure's parts go.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureLayout {
    /// The canvas.
    pub canvas: Rect,
    /// The title across the top.
    pub title: TextBlock,
    /// The panels, top to bottom.
    pub panels: Vec<PanelLayout>,
}

/// The axis ranges of a panel: its fixed ones, or its data's padded.
pub fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let x = p.x_range.map_or_else(
        || range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0))),
        |(a, b)| axis_range(a, b),
    );
    let y = p.y_range.map_or_else(
        || range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1))),
        |(a, b)| axis_range(a, b),
    );
    (x, y)
}

/// The points of `s` as its line runs (a staircase expanded).
pub(super) fn line_points(s: &Series) -> Vec<(f64, f64)> {
    if !s.step {
        return s.points.clone();
    }
    let mut v = Vec::with_capacity(2 * s.points.len());
    for (i, &(x, y)) in s.points.iter().enumerate() {
        if i > 0 {
            v.push((x, s.points[i - 1].1));
        }
        v.push((x, y));
    }
    v
}

/// The pixels of the plotting area that the panel's data cover: along every line (every
/// 3 px), every marker (centre and extremes) and a 6 px grid inside every filled polygon.
pub fn data_pixels(p: &Panel, m: &Mapping) -> Vec<(i32, i32)> {
    let mut out = Vec::new();
    for s in &p.series {
        let px = |pts: &[(f64, f64)]| -> Vec<(i32, i32)> {
            pts.iter().filter_map(|&q| m.pixel(q)).collect()
        };
        if s.fill {
            out.extend(inside_polygon(&px(&s.points), 6, &m.plot));
            continue;
        }
        if !s.markers_only {
            out.extend(along(&px(&line_points(s)), 3.0, &m.plot));
        }
        if s.marker.is_some() {
            for (x, y) in px(&s.marker_points()) {
                for q in [(x, y), (x - 6, y), (x + 6, y), (x, y - 6), (x, y + 6)] {
                    if m.plot.contains(q) {
                        out.push(q);
                    }
                }
            }
        }
    }
    out
}

pub(super) fn corner_of(p: &SeriesLabelPosition) -> Corner {
    match p {
        SeriesLabelPosition::UpperLeft | SeriesLabelPosition::MiddleLeft => Corner::UpperLeft,
        SeriesLabelPosition::UpperMiddle | SeriesLabelPosition::MiddleMiddle => Corner::UpperMiddle,
        SeriesLabelPosition::LowerLeft => Corner::LowerLeft,
        SeriesLabelPosition::LowerMiddle => Corner::LowerMiddle,
        SeriesLabelPosition::LowerRight => Corner::LowerRight,
        _ => Corner::UpperRight,
    }
}

pub(super) fn legend_labels(p: &Panel) -> Vec<String> {
    p.series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| s.name.clone())
        .collect()
}

/// The layout of panel `p` in `area`, `reserve` px kept free right of the chart for
/// legends outside. The legend goes to the place inside the plotting area where it covers
/// no data (the panel's `legend` when that is free), else outside (when `reserve` > 0).
pub fn panel_layout(p: &Panel, area: Rect, reserve: i32) -> PanelLayout {
    let title = fit_text(
        &p.title,
        (area.x0 + area.x1) / 2,
        area.y0 + MARGIN,
        area.width() - 2 * MARGIN,
        PANEL_TITLE,
    );
    let top = if title.lines.is_empty() {
        area.y0 + MARGIN
    } else {
        title.bottom + 10
    };
    let chart = Rect::new(
        area.x0 + MARGIN,
        top,
        area.x1 - MARGIN - reserve,
        area.y1 - MARGIN,
    );
    let plot = Rect::new(chart.x0 + Y_LABELS, chart.y0, chart.x1, chart.y1 - X_LABELS);
    let (x, y) = panel_ranges(p);
    let mut out = PanelLayout {
        area,
        title,
        chart,
        plot,
        x,
        y,
        legend: None,
    };
    let labels = legend_labels(p);
    if labels.is_empty() {
        return out;
    }
    let one = legend_columns(&labels, 1);
    let size = (one.rect.width(), one.rect.height());
    let pixels = data_pixels(p, &out.mapping());
    let best = emptiest_corner(plot, size, &pixels, corner_of(&p.legend));
    out.legend = Some(match best {
        Some((c, r, 0)) => PlacedLegend {
            boxed: one.moved_to(r.x0, r.y0),
            corner: Some(c),
            covered: 0,
        },
        _ => {
            // outside, right of the plotting area: as many columns as its height needs
            let room = area.y1 - MARGIN - plot.y0;
            let boxed = (1..=labels.len())
                .map(|c| legend_columns(&labels, c))
                .find(|b| b.rect.height() <= room)
                .unwrap_or_else(|| legend_columns(&labels, labels.len()));
            if boxed.rect.width() + LEGEND_GAP > area.width() * MAX_RESERVE_PERCENT / 100 {
                // too wide to stand beside the data: inside, where it covers the least
                let r = best.map_or_else(|| corner_rect(plot, size, corner_of(&p.legend)), |b| b.1);
                out.legend = Some(PlacedLegend {
                    boxed: one.moved_to(r.x0, r.y0),
                    corner: Some(best.map_or(corner_of(&p.legend), |b| b.0)),
                    covered: count_inside(&r, &pixels),
                });
                return out;
            }
            let boxed = boxed.moved_to(plot.x1 + LEGEND_GAP, plot.y0);
            let covered = if reserve > 0 {
                count_inside(&boxed.rect, &pixels)
            } else {
                best.map_or(pixels.len(), |b| b.2)
            };
            PlacedLegend {
                boxed,
                corner: None,
                covered,
            }
        }
    });
    out
}

/// The layout of figure `f`: its title fitted to the canvas, the panels stacked, each
/// legend inside its plotting area where it covers no data, else right of it (then every
/// panel keeps the same room there, so that the time axes stay aligned).
pub fn figure_layout(f: &Figure) -> FigureLayout {
    let (w, h) = (f.size.0 as i32, f.size.1 as i32);
    let canvas = Rect::new(0, 0, w, h);
    let title = fit_text(&f.title, w / 2, 8, w - 2 * MARGIN, FIGURE_TITLE);
    let top = title.bottom + 4;
    let n = f.panels.len().max(1) as i32;
    let areas: Vec<Rect> = (0..n)
        .map(|i| Rect::new(0, top + (h - top) * i / n, w, top + (h - top) * (i + 1) / n))
        .collect();
    let lay = |reserve: i32| -> Vec<PanelLayout> {
        f.panels
            .iter()
            .zip(&areas)
            .map(|(p, a)| panel_layout(p, *a, reserve))
            .collect()
    };
    let mut reserve = 0;
    let mut panels = lay(0);
    for _ in 0..4 {
        let need = panels
            .iter()
            .filter_map(|p| p.legend.as_ref())
            .filter(|l| l.corner.is_none())
            .map(|l| l.boxed.rect.width() + LEGEND_GAP)
            .max()
            .unwrap_or(0);
        if need <= reserve {
            break;
        }
        reserve = need;
        panels = lay(reserve);
    }
    FigureLayout {
        canvas,
        title,
        panels,
    }
}

/// A legend entry's swatch.
#[derive(Clone, Debug)]
pub(super) enum Swatch {
    /// A series' line and marker, `width` px thick.
    Line(Series, u32),
    /// A filled patch of a colour and opacity.
    Patch(RGBColor, f64),
    /// The cross of a marked cell.
    Cross,
    /// The ring of a partial cell.
    Ring,
}

/// `s` without its points: its look, for a swatch.
pub(super) fn look(s: &Series) -> Series {
    Series {
        name: s.name.clone(),
        color: s.color,
        points: Vec::new(),
        dashed: s.dashed,
        dash: s.dash,
        step: s.step,
        fill: s.fill,
        marker: s.marker,
        markers_only: s.markers_only,
        width: s.width,
    }
}

pub(super) fn panel_swatches(p: &Panel) -> Vec<(String, Swatch)> {
    p.series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| {
            let sw = if s.fill {
                Swatch::Patch(s.color, 0.3)
            } else {
                Swatch::Line(look(s), 2)
            };
            (s.name.clone(), sw)
        })
        .collect()
}

pub(super) fn draw_block<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    b: &TextBlock,
) -> Result<(), String> {
    let style = ("sans-serif", b.size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for l in &b.lines {
        let cx = l.rect.x0 + l.rect.width() / 2;
        root.draw_text(&l.text, &style, (cx, l.rect.y0))
            .map_err(err)?;
    }
    Ok(())
}

pub(super) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    b: &LegendBox,
    entries: &[(String, Swatch)],
    opacity: f64,
) -> Result<(), String> {
    let r = b.rect;
    let corners = [(r.x0, r.y0), (r.x1 - 1, r.y1 - 1)];
    root.draw(&Rectangle::new(corners, WHITE.mix(opacity).filled()))
        .map_err(err)?;
    root.draw(&Rectangle::new(corners, RGBColor(160, 160, 160)))
        .map_err(err)?;
    let font = ("sans-serif", LEGEND_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for ((label, sw), &(x, y)) in entries.iter().zip(&b.anchors) {
        match sw {
            Swatch::Line(s, w) => root.draw(&LegendGlyph::of(s, (x, y), *w)),
            Swatch::Patch(c, a) => root.draw(&Rectangle::new(
                [(x + 2, y - 5), (x + SWATCH - 2, y + 5)],
                c.mix(*a).filled(),
            )),
            Swatch::Cross => root
                .draw(&PathElement::new(
                    vec![(x + 6, y - 5), (x + 18, y + 5)],
                    BLACK.stroke_width(1),
                ))
                .and_then(|_| {
                    root.draw(&PathElement::new(
                        vec![(x + 6, y + 5), (x + 18, y - 5)],
                        BLACK.stroke_width(1),
                    ))
                }),
            Swatch::Ring => root
                .draw(&Circle::new((x + SWATCH / 2, y), 5, BLACK.filled()))
                .and_then(|_| root.draw(&Circle::new((x + SWATCH / 2, y), 3, WHITE.filled()))),
        }
        .map_err(err)?;
        root.draw_text(label, &font, (x + SWATCH + SWATCH_GAP, y))
            .map_err(err)?;
    }
    Ok(())
}

/// `Ok` when plotters' plotting area is the computed rectangle.
pub(super) fn check_plot(
    real: (std::ops::Range<i32>, std::ops::Range<i32>),
    want: Rect,
) -> Result<(), String> {
    let got = Rect::new(real.0.start, real.1.start, real.0.end, real.1.end);
    if got == want {
        Ok(())
    } else {
        Err(format!(
            "the plotting area {got:?} is not the laid-out {want:?}"
        ))
    }
}

pub(super) fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &Panel,
    lay: &PanelLayout,
) -> Result<(), String> {
    draw_block(root, &lay.title)?;
    let ((x0, x1), (y0, y1)) = (lay.x, lay.y);
    let c = lay.chart;
    let area = root.clone().shrink(
        (c.x0, c.y0),
        (c.width().max(1) as u32, c.height().max(1) as u32),
    );
    let mut chart = ChartBuilder::on(&area)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    check_plot(chart.plotting_area().get_pixel_range(), lay.plot)?;
    chart
        .configure_mesh()
        .x_labels(MAX_TICKS)
        .y_labels(MAX_TICKS)
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .y_label_formatter(&|v| tick(*v))
        .x_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(err)?;
    for s in &p.series {
        let style = ShapeStyle::from(&s.color).stroke_width(s.width);
        let pts = line_points(s);
        let inside = |q: &(f64, f64)| {
            q.0.is_finite() && q.1.is_finite() && q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1
        };
        let clipped: Vec<(f64, f64)> = if s.dashed {
            pts.into_iter().filter(inside).collect()
        } else {
            drawable(pts, (x0, x1), (y0, y1))
        };
        let color = s.color;
        if s.fill {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    clipped,
                    color.mix(0.3).filled(),
                )))
                .map_err(err)?;
            continue;
        }
        if !s.markers_only {
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(clipped, s.dash.0, s.dash.1, style))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(clipped, style))
                    .map_err(err)?;
            }
        }
        if let Some(m) = s.marker {
            let outline = m.outline();
            let marks: Vec<(f64, f64)> = s
                .marker_points()
                .into_iter()
                .filter(|q| inside(q))
                .collect();
            chart
                .draw_series(
                    marks.into_iter().map(|q| {
                        EmptyElement::at(q) + Polygon::new(outline.clone(), color.filled())
                    }),
                )
                .map_err(err)?;
        }
    }
    if let Some(l) = &lay.legend {
        draw_legend(root, &l.boxed, &panel_swatches(p), 0.85)?;
    }
    Ok(())
}
