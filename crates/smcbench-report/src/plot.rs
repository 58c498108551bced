//! Figures, each rendered as SVG (text) and PNG (bytes) from one drawing routine.
//!
//! The PNG path rasterizes text with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera licence), so no system font or library is needed;
//! its glyphs are placed by [`GlyphText`] (plotters' own bitmap text drops their bearings).

use std::sync::Once;

use smcbench_analysis::Error;

use crate::escape::VisibleText;
use crate::layout::{
    along, corner_rect, count_inside, emptiest_corner, fit_text, inside_polygon, legend_columns,
    legend_flow, map_axis, nice_ticks, text_width, Corner, LegendBox, Mapping, Rect, TextBlock,
    TextLine, LEGEND_FONT, MIN_TEXT_SIZE, SWATCH, SWATCH_GAP,
};
use crate::text::GlyphText;

use plotters::coord::Shift;
use plotters::element::PointCollection;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};
use plotters_backend::DrawingErrorKind;

pub(crate) const FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font as "sans-serif" (idempotent).
pub fn register_font() {
    REGISTER.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            // The font ships in the binary; failing to parse it is a build defect.
            panic!("the embedded font could not be loaded");
        }
    });
}

/// A point marker, drawn filled in the series' colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// ●
    Circle,
    /// ▲
    Triangle,
    /// ■
    Square,
    /// ◆
    Diamond,
    /// ✚
    Plus,
    /// ✖
    Cross,
}

impl Marker {
    /// Every marker, in the order controllers get them.
    pub const ALL: [Marker; 6] = [
        Marker::Circle,
        Marker::Triangle,
        Marker::Square,
        Marker::Diamond,
        Marker::Plus,
        Marker::Cross,
    ];

    /// The outline in pixels around the marked point.
    pub fn outline(self) -> Vec<(i32, i32)> {
        let ring = |n: usize, r: f64, turn: f64| -> Vec<(i32, i32)> {
            (0..n)
                .map(|k| {
                    let a = turn + std::f64::consts::TAU * k as f64 / n as f64;
                    ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
                })
                .collect()
        };
        // a plus of arm half-width 2 and reach 6, turned by 45° for the cross
        let plus: [(f64, f64); 12] = [
            (2.0, 6.0),
            (2.0, 2.0),
            (6.0, 2.0),
            (6.0, -2.0),
            (2.0, -2.0),
            (2.0, -6.0),
            (-2.0, -6.0),
            (-2.0, -2.0),
            (-6.0, -2.0),
            (-6.0, 2.0),
            (-2.0, 2.0),
            (-2.0, 6.0),
        ];
        let turned = |a: f64| -> Vec<(i32, i32)> {
            plus.iter()
                .map(|&(x, y)| {
                    let (c, s) = (a.cos(), a.sin());
                    (
                        (c * x - s * y).round() as i32,
                        (s * x + c * y).round() as i32,
                    )
                })
                .collect()
        };
        match self {
            Marker::Circle => ring(16, 5.0, 0.0),
            Marker::Triangle => ring(3, 6.0, -std::f64::consts::FRAC_PI_2),
            Marker::Square => ring(4, 6.0, std::f64::consts::FRAC_PI_4),
            Marker::Diamond => ring(4, 6.5, 0.0),
            Marker::Plus => turned(0.0),
            Marker::Cross => turned(std::f64::consts::FRAC_PI_4),
        }
    }
}

/// How many markers a marked line carries (spread along it).
pub const MARKERS_PER_LINE: usize = 12;

/// A line series: a name, a colour and its points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Line colour.
    pub color: RGBColor,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw dashed.
    pub dashed: bool,
    /// The dash and the gap of a dashed line, in pixels.
    pub dash: (u32, u32),
    /// Draw as a step function (hold each value until the next x).
    pub step: bool,
    /// Draw as a filled polygon (translucent) instead of a line.
    pub fill: bool,
    /// A marker: at every point when `markers_only`, else [`MARKERS_PER_LINE`] of them spread
    /// along the line (staggered by the marker's kind, so that lines on top of each other
    /// still show each marker).
    pub marker: Option<Marker>,
    /// Only the markers, no line.
    pub markers_only: bool,
    /// Line width in pixels (1 for a noisy signal: plotters joins thick zigzags with
    /// spikes).
    pub width: u32,
}

impl Series {
    /// A solid line.
    pub fn line(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            color,
            points,
            dashed: false,
            dash: (8, 5),
            step: false,
            fill: false,
            marker: None,
            markers_only: false,
            width: 2,
        }
    }

    /// The same, `width` pixels wide.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// A filled, translucent polygon.
    pub fn polygon(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            fill: true,
            ..Self::line(name, color, points)
        }
    }

    /// Markers at `points`, no line.
    pub fn points(name: &str, color: RGBColor, points: Vec<(f64, f64)>, m: Marker) -> Self {
        Self {
            marker: Some(m),
            markers_only: true,
            ..Self::line(name, color, points)
        }
    }

    /// The same, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same, dashed with this dash and gap (pixels).
    pub fn dash_pattern(mut self, dash: u32, gap: u32) -> Self {
        self.dashed = true;
        self.dash = (dash, gap);
        self
    }

    /// The same, with markers along the line.
    pub fn marked(mut self, m: Marker) -> Self {
        self.marker = Some(m);
        self
    }

    /// The same, as a zero-order-hold staircase.
    pub fn steps(mut self) -> Self {
        self.step = true;
        self
    }

    /// The points that carry a marker.
    pub fn marker_points(&self) -> Vec<(f64, f64)> {
        let Some(m) = self.marker else {
            return Vec::new();
        };
        if self.markers_only || self.points.len() <= MARKERS_PER_LINE {
            return self.points.clone();
        }
        let kind = Marker::ALL.iter().position(|&k| k == m).unwrap_or(0);
        let phase = (kind as f64 + 0.5) / Marker::ALL.len() as f64;
        let n = self.points.len();
        (0..MARKERS_PER_LINE)
            .map(|k| {
                let i = ((k as f64 + phase) / MARKERS_PER_LINE as f64 * n as f64) as usize;
                self.points[i.min(n - 1)]
            })
            .collect()
    }
}

/// The legend glyph of a series: its line as drawn (solid, or dashed with its pattern) and its
/// marker, or only the marker; 24 px wide from its anchor.
#[derive(Clone, Debug)]
pub struct LegendGlyph {
    at: (i32, i32),
    color: RGBColor,
    width: u32,
    segments: Vec<(i32, i32)>,
    marker: Option<Marker>,
}

/// The width of a legend glyph.
pub const LEGEND_GLYPH_WIDTH: i32 = 24;

impl LegendGlyph {
    /// The glyph of `s` at `at`, its lines `width` px thick.
    pub fn of(s: &Series, at: (i32, i32), width: u32) -> Self {
        let len = LEGEND_GLYPH_WIDTH;
        let mut segments = Vec::new();
        if !s.markers_only {
            let (d, g) = if s.dashed {
                (s.dash.0.max(1) as i32, s.dash.1 as i32)
            } else {
                (len, 0)
            };
            let mut a = 0;
            while a < len {
                segments.push((a, (a + d).min(len)));
                a += d + g;
            }
        }
        Self {
            at,
            color: s.color,
            width,
            segments,
            marker: s.marker,
        }
    }

    /// The dashes drawn, as (from, to) offsets along the glyph.
    pub fn segments(&self) -> &[(i32, i32)] {
        &self.segments
    }
}

impl<'a> PointCollection<'a, (i32, i32)> for &'a LegendGlyph {
    type Point = &'a (i32, i32);
    type IntoIter = std::iter::Once<&'a (i32, i32)>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> plotters::element::Drawable<DB> for LegendGlyph {
    fn draw<I: Iterator<Item = (i32, i32)>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let style = self.color.stroke_width(self.width);
        for &(a, b) in &self.segments {
            backend.draw_line((x + a, y), (x + b, y), &style)?;
        }
        if let Some(m) = self.marker {
            let c = LEGEND_GLYPH_WIDTH / 2;
            let pts = m.outline().into_iter().map(|(u, v)| (x + c + u, y + v));
            backend.fill_polygon(pts, &self.color.filled())?;
        }
        Ok(())
    }
}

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

/// Series colours: TSM red, ES-SOSMC blue, then a palette for peers.
pub fn controller_color(name: &str, index: usize) -> RGBColor {
    match name {
        "tsm" => RGBColor(214, 39, 40),
        "es-sosmc" => RGBColor(31, 119, 180),
        "sosmc" => RGBColor(44, 160, 44),
        "twisting" => RGBColor(255, 127, 14),
        "super-twisting" => RGBColor(148, 103, 189),
        "smc1" => RGBColor(140, 86, 75),
        "pd" => RGBColor(23, 190, 207),
        _ => [
            RGBColor(227, 119, 194),
            RGBColor(188, 189, 34),
            RGBColor(127, 127, 127),
        ][index % 3],
    }
}

/// Reduces `points` to at most about `max` points, keeping each bucket's min and max (the
/// envelope survives, so chattering and noise stay visible).
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max + 2);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &p in chunk {
            if p.1 < lo.1 {
                lo = p;
            }
            if p.1 > hi.1 {
                hi = p;
            }
        }
        if lo.0 <= hi.0 {
            out.push(lo);
            out.push(hi);
        } else {
            out.push(hi);
            out.push(lo);
        }
    }
    out
}

/// The largest |value| an axis spans: wider ranges are cut to it, so that every width and
/// padding stays finite.
pub const AXIS_MAX: f64 = 1e300;

/// The smallest width of an axis relative to its largest |end|: narrower ranges are widened,
/// as the tick computation needs a few significant digits between the ends (plotters'
/// key-point search loops forever on an infinite or rounding-degenerate range).
pub const AXIS_MIN_REL_WIDTH: f64 = 1e-9;

/// The most labelled ticks per axis (plotters' default, stated so that it stays bounded).
const MAX_TICKS: usize = 10;

/// An axis range that plotters can draw: both ends finite, at most `AXIS_MAX` in
/// magnitude, lo < hi, and a width of at least `AXIS_MIN_REL_WIDTH` of the larger |end|.
/// NaN ends fall back to the other end (or (0, 1)); a degenerate range is padded by 10 % of
/// its magnitude (by 1 around 0).
pub fn axis_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = match (lo.is_nan(), hi.is_nan()) {
        (true, true) => return (0.0, 1.0),
        (true, false) => (hi, hi),
        (false, true) => (lo, lo),
        (false, false) => (lo, hi),
    };
    let (lo, hi) = (lo.clamp(-AXIS_MAX, AXIS_MAX), hi.clamp(-AXIS_MAX, AXIS_MAX));
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mag = lo.abs().max(hi.abs());
    if hi - lo > AXIS_MIN_REL_WIDTH * mag && hi - lo >= 1e-290 {
        return (lo, hi);
    }
    let mid = 0.5 * lo + 0.5 * hi;
    let pad = if mag < 1e-290 { 1.0 } else { mag * 0.1 };
    (mid - pad, mid + pad)
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = (lo.clamp(-AXIS_MAX, AXIS_MAX), hi.clamp(-AXIS_MAX, AXIS_MAX));
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        return axis_range(lo, hi);
    }
    let pad = 0.05 * (hi - lo);
    axis_range(lo - pad, hi + pad)
}

/// The finite points of `pts`, with coordinates held within one range width beyond the axes
/// (x0..x1, y0..y1): a point far outside would make the backend trace a line across
/// billions of pixels. Points inside are unchanged.
fn drawable(pts: Vec<(f64, f64)>, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Vec<(f64, f64)> {
    let (wx, wy) = (x1 - x0, y1 - y0);
    pts.into_iter()
        .filter(|q| q.0.is_finite() && q.1.is_finite())
        .map(|(x, y)| (x.clamp(x0 - wx, x1 + wx), y.clamp(y0 - wy, y1 + wy)))
        .collect()
}

/// An axis tick label: at most four significant digits, trailing zeros trimmed.
pub fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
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
fn line_points(s: &Series) -> Vec<(f64, f64)> {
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

fn corner_of(p: &SeriesLabelPosition) -> Corner {
    match p {
        SeriesLabelPosition::UpperLeft | SeriesLabelPosition::MiddleLeft => Corner::UpperLeft,
        SeriesLabelPosition::UpperMiddle | SeriesLabelPosition::MiddleMiddle => Corner::UpperMiddle,
        SeriesLabelPosition::LowerLeft => Corner::LowerLeft,
        SeriesLabelPosition::LowerMiddle => Corner::LowerMiddle,
        SeriesLabelPosition::LowerRight => Corner::LowerRight,
        _ => Corner::UpperRight,
    }
}

fn legend_labels(p: &Panel) -> Vec<String> {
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
enum Swatch {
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
fn look(s: &Series) -> Series {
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

fn panel_swatches(p: &Panel) -> Vec<(String, Swatch)> {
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

fn draw_block<DB: DrawingBackend>(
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

fn draw_legend<DB: DrawingBackend>(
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
fn check_plot(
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

fn draw_panel<DB: DrawingBackend>(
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
fn sequential(t: f64) -> RGBColor {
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
fn diverging(t: f64) -> RGBColor {
    let stops = [
        (33.0, 102.0, 172.0),
        (146.0, 197.0, 222.0),
        (247.0, 247.0, 247.0),
        (244.0, 165.0, 130.0),
        (178.0, 24.0, 43.0),
    ];
    lerp_stops(&stops, t)
}

fn lerp_stops(stops: &[(f64, f64, f64)], t: f64) -> RGBColor {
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

fn any(m: &[Vec<bool>]) -> bool {
    m.iter().flatten().any(|&b| b)
}

fn heatmap_swatches(h: &Heatmap) -> Vec<(String, Swatch)> {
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
const MASKED_GREY: RGBColor = RGBColor(200, 200, 200);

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

fn draw_heatmap<DB: DrawingBackend>(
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

/// Something that can be drawn as SVG and PNG.
pub trait Drawable {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Title, for error messages.
    fn title(&self) -> &str;
    /// Draws onto a backend's root area.
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>;
}

impl Drawable for Figure {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn title(&self) -> &str {
        &self.title
    }
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self)
    }
}

impl Drawable for Heatmap {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn title(&self) -> &str {
        &self.title
    }
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_heatmap(root, self)
    }
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<(), String> {
    let lay = figure_layout(f);
    root.fill(&WHITE).map_err(err)?;
    draw_block(&root, &lay.title)?;
    for (p, pl) in f.panels.iter().zip(&lay.panels) {
        draw_panel(&root, p, pl)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Renders `f` to SVG text.
pub fn svg(f: &impl Drawable) -> Result<String, Error> {
    register_font();
    let mut s = String::new();
    f.draw_on(VisibleText(SVGBackend::with_string(&mut s, f.size())).into_drawing_area())
        .map_err(|e| Error::Failed(format!("cannot draw {}: {e}", f.title())))?;
    Ok(s)
}

/// Renders `f` to PNG bytes.
pub fn png(f: &impl Drawable) -> Result<Vec<u8>, Error> {
    register_font();
    let (w, h) = f.size();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    f.draw_on(
        VisibleText(GlyphText(BitMapBackend::with_buffer(&mut buf, (w, h)))).into_drawing_area(),
    )
    .map_err(|e| Error::Failed(format!("cannot draw {}: {e}", f.title())))?;
    let mut out = Vec::new();
    {
        let mut enc = ::png::Encoder::new(&mut out, w, h);
        enc.set_color(::png::ColorType::Rgb);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_compression(::png::Compression::Best);
        enc.set_adaptive_filter(::png::AdaptiveFilterType::Adaptive);
        let fail =
            |e: ::png::EncodingError| Error::Failed(format!("cannot encode {}: {e}", f.title()));
        let mut wr = enc.write_header().map_err(fail)?;
        wr.write_image_data(&buf).map_err(fail)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_envelope() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|k| (k as f64, if k % 2 == 0 { 1.0 } else { -1.0 } * (k as f64)))
            .collect();
        let d = decimate(&pts, 1000);
        assert!(d.len() <= 1002);
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((max, min), (9998.0, -9999.0));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn colour_maps_hit_their_ends() {
        assert_eq!(sequential(0.0), RGBColor(68, 1, 84));
        assert_eq!(sequential(1.0), RGBColor(253, 231, 37));
        assert_eq!(diverging(0.5), RGBColor(247, 247, 247));
        assert_eq!(diverging(f64::NAN), diverging(0.0));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(0.1), "0.1");
        assert_eq!(tick(16.0), "16");
        assert_eq!(tick(-0.8), "-0.8");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5e-6), "2.50e-6");
    }

    /// Renders `panel` to SVG and PNG on a worker thread; fails if it takes over 60 s.
    fn renders_within_a_minute(panel: Panel) {
        let fig = Figure {
            title: "extreme".into(),
            size: (400, 300),
            panels: vec![panel],
        };
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let r = svg(&fig).and_then(|_| png(&fig));
            let _ = tx.send(r.map(|_| ()).map_err(|e| e.to_string()));
        });
        match rx.recv_timeout(std::time::Duration::from_secs(60)) {
            Ok(r) => r.unwrap(),
            Err(_) => panic!("rendering did not finish within 60 s"),
        }
    }

    fn panel(points: Vec<(f64, f64)>, x: Option<(f64, f64)>, y: Option<(f64, f64)>) -> Panel {
        Panel {
            title: "p".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::line("a", RGBColor(0, 0, 0), points.clone()),
                Series::line("b", RGBColor(0, 0, 0), points.clone()).dashed(),
                Series::line("c", RGBColor(0, 0, 0), points).steps(),
            ],
            y_range: y,
            x_range: x,
            legend: SeriesLabelPosition::UpperRight,
        }
    }

    #[test]
    fn plots_of_non_finite_and_extreme_values_finish() {
        let nasty = vec![
            (0.0, 0.0),
            (0.1, f64::NAN),
            (0.2, f64::INFINITY),
            (0.3, -1.7e308),
            (0.4, 1.7e308),
            (f64::NEG_INFINITY, 1.0),
            (0.5, 1e-310),
        ];
        renders_within_a_minute(panel(nasty.clone(), None, None));
        renders_within_a_minute(panel(
            nasty,
            Some((f64::NEG_INFINITY, f64::INFINITY)),
            Some((f64::NAN, f64::NAN)),
        ));
        // one value, and a range narrower than the rounding of its ends
        renders_within_a_minute(panel(vec![(1e10, 1e10), (1e10, 1e10 + 1e-5)], None, None));
        renders_within_a_minute(panel(
            vec![(0.0, 1.0)],
            Some((1e10, 1e10 + 1e-5)),
            Some((1e-310, 2e-310)),
        ));
        renders_within_a_minute(panel(Vec::new(), Some((1.0, 0.0)), Some((5.0, 5.0))));
    }

    #[test]
    fn a_legend_too_wide_to_stand_beside_the_data_stays_inside() {
        // data over the whole area: no free place inside
        let pts: Vec<(f64, f64)> = (0..400)
            .map(|k| (k as f64, if k % 2 == 0 { 0.0 } else { 1.0 }))
            .collect();
        let mut p = panel(pts, None, None);
        p.series[0].name = "a very long legend entry ".repeat(4);
        let fig = Figure {
            title: "wide legend".into(),
            size: (900, 400),
            panels: vec![p],
        };
        let lay = figure_layout(&fig);
        let pl = &lay.panels[0];
        let l = pl.legend.as_ref().unwrap();
        assert!(l.corner.is_some() && l.covered > 0, "{l:?}");
        // the plotting area keeps its width, and the figure draws
        assert_eq!(pl.plot.x1, 900 - MARGIN);
        svg(&fig).unwrap();
        // a narrow legend on the same data goes beside it
        let mut q = fig.clone();
        q.panels[0].series[0].name = "a".into();
        let lay = figure_layout(&q);
        assert!(lay.panels[0].legend.as_ref().unwrap().corner.is_none());
        assert!(lay.panels[0].plot.x1 < 900 - MARGIN);
        svg(&q).unwrap();
    }

    #[test]
    fn axis_ranges_are_finite_ordered_and_wide_enough() {
        let cases = [
            (f64::NAN, f64::NAN),
            (f64::NEG_INFINITY, f64::INFINITY),
            (-f64::MAX, f64::MAX),
            (f64::NAN, 3.0),
            (2.0, f64::NAN),
            (1.0, 0.0),
            (5.0, 5.0),
            (0.0, 0.0),
            (1e-310, 2e-310),
            (1e10, 1e10 + 1e-5),
            (1e300, 1e300),
            (-1e308, -1e308),
        ];
        for (a, b) in cases {
            let (lo, hi) = axis_range(a, b);
            assert!(
                lo.is_finite() && hi.is_finite() && lo < hi,
                "{a} {b}: {lo} {hi}"
            );
            assert!((hi - lo).is_finite());
            assert!(
                hi - lo > AXIS_MIN_REL_WIDTH * lo.abs().max(hi.abs()),
                "{a} {b}"
            );
        }
        // an ordinary range is kept as it is
        assert_eq!(axis_range(0.0, 0.5), (0.0, 0.5));
        assert_eq!(axis_range(-2e-6, 3e-6), (-2e-6, 3e-6));
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(range([1.0, 1.0].into_iter()), (0.9, 1.1));
        assert_eq!(range(std::iter::empty()), (0.0, 1.0));
        let (a, b) = range([0.0, 10.0, f64::NAN].into_iter());
        assert_eq!((a, b), (-0.5, 10.5));
    }

    #[test]
    fn legend_glyphs_draw_the_series_as_drawn() {
        let pts = vec![(0.0, 0.0), (1.0, 1.0)];
        let solid = Series::line("s", BLACK, pts.clone());
        assert_eq!(LegendGlyph::of(&solid, (0, 0), 2).segments(), [(0, 24)]);
        // a dashed line's glyph is dashed with its own pattern: 8 on, 5 off
        let dashed = Series::line("d", BLACK, pts.clone()).dashed();
        assert_eq!(
            LegendGlyph::of(&dashed, (0, 0), 2).segments(),
            [(0, 8), (13, 21)]
        );
        let dotted = Series::line("d", BLACK, pts.clone()).dash_pattern(3, 3);
        assert_eq!(LegendGlyph::of(&dotted, (0, 0), 2).segments().len(), 4);
        // a marked point is its marker alone, no line
        let point = Series::points("p", BLACK, pts, Marker::Plus);
        let g = LegendGlyph::of(&point, (0, 0), 2);
        assert!(g.segments().is_empty() && g.marker == Some(Marker::Plus));
    }

    #[test]
    fn lines_on_top_of_each_other_show_each_marker() {
        let pts: Vec<(f64, f64)> = (0..1000).map(|k| (k as f64, 2.0 * k as f64)).collect();
        let marks: Vec<Vec<(f64, f64)>> = Marker::ALL
            .iter()
            .map(|&m| {
                Series::line("", BLACK, pts.clone())
                    .marked(m)
                    .marker_points()
            })
            .collect();
        for (i, a) in marks.iter().enumerate() {
            assert_eq!(a.len(), MARKERS_PER_LINE);
            for b in &marks[i + 1..] {
                assert!(a.iter().all(|p| !b.contains(p)), "markers coincide");
            }
        }
    }

    #[test]
    fn the_colour_bar_title_runs_along_the_bar() {
        let label = "mean steady-state RMS error [m]";
        let h = Heatmap {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            z_label: label.into(),
            xs: vec![0.0, 1.0],
            ys: vec![0.0, 1.0],
            z: vec![vec![1e-5, 2e-5], vec![3e-5, 4e-5]],
            masked_label: "masked".into(),
            marked: Vec::new(),
            marked_label: String::new(),
            partial: Vec::new(),
            partial_label: String::new(),
            diverging: false,
            z_range: None,
            overlay: Vec::new(),
            size: (1000, 760),
        };
        let svg = svg(&h).unwrap();
        let lines: Vec<&str> = svg.lines().collect();
        let at = lines.iter().position(|l| l.trim() == label).unwrap();
        assert!(lines[at - 1].contains("rotate(270"), "{}", lines[at - 1]);
        // rotated, it has the bar's height: 760 px less the margins
        let (_, width) = crate::text::pen_positions(label, 15.0);
        assert!(width < 600.0, "{width}");
    }
}
