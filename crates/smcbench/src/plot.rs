//! Figures, each rendered as SVG (text) and PNG (bytes) from one drawing routine.
//!
//! The PNG path rasterizes text with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera licence), so no system font or library is needed.

use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

const FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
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
    /// Draw as a step function (hold each value until the next x).
    pub step: bool,
}

impl Series {
    /// A solid line.
    pub fn line(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            color,
            points,
            dashed: false,
            step: false,
        }
    }

    /// The same, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same, as a zero-order-hold staircase.
    pub fn steps(mut self) -> Self {
        self.step = true;
        self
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
        _ => [
            RGBColor(255, 127, 14),
            RGBColor(148, 103, 189),
            RGBColor(140, 86, 75),
            RGBColor(227, 119, 194),
            RGBColor(127, 127, 127),
        ][index % 5],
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

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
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

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let (x0, x1) = p
        .x_range
        .unwrap_or_else(|| range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0))));
    let (y0, y1) = p
        .y_range
        .unwrap_or_else(|| range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1))));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(86)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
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
        let style = ShapeStyle::from(&s.color).stroke_width(2);
        let pts: Vec<(f64, f64)> = if s.step {
            let mut v = Vec::with_capacity(2 * s.points.len());
            for (i, &(x, y)) in s.points.iter().enumerate() {
                if i > 0 {
                    v.push((x, s.points[i - 1].1));
                }
                v.push((x, y));
            }
            v
        } else {
            s.points.clone()
        };
        let inside = |q: &(f64, f64)| {
            q.0.is_finite() && q.1.is_finite() && q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1
        };
        let clipped: Vec<(f64, f64)> = if s.dashed {
            pts.into_iter().filter(inside).collect()
        } else {
            pts.into_iter()
                .filter(|q| q.0.is_finite() && q.1.is_finite())
                .collect()
        };
        let color = s.color;
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(clipped, 8, 5, style))
                .map_err(err)?
        } else {
            chart
                .draw_series(LineSeries::new(clipped, style))
                .map_err(err)?
        };
        if !s.name.is_empty() {
            anno.label(&s.name).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 15))
        .position(p.legend.clone())
        .draw()
        .map_err(err)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&f.title, ("sans-serif", 22)).map_err(err)?;
    let n = f.panels.len().max(1);
    let areas = root.split_evenly((n, 1));
    for (a, p) in areas.iter().zip(&f.panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Renders `f` to SVG text.
pub fn svg(f: &Figure) -> anyhow::Result<String> {
    register_font();
    let mut s = String::new();
    draw(
        SVGBackend::with_string(&mut s, f.size).into_drawing_area(),
        f,
    )
    .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", f.title))?;
    Ok(s)
}

/// Renders `f` to PNG bytes.
pub fn png(f: &Figure) -> anyhow::Result<Vec<u8>> {
    register_font();
    let (w, h) = f.size;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut buf, f.size).into_drawing_area(),
        f,
    )
    .map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", f.title))?;
    let mut out = Vec::new();
    {
        let mut enc = ::png::Encoder::new(&mut out, w, h);
        enc.set_color(::png::ColorType::Rgb);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_compression(::png::Compression::Best);
        enc.set_adaptive_filter(::png::AdaptiveFilterType::Adaptive);
        let mut wr = enc.write_header()?;
        wr.write_image_data(&buf)?;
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
    fn tick_labels_are_short() {
        assert_eq!(tick(0.1), "0.1");
        assert_eq!(tick(16.0), "16");
        assert_eq!(tick(-0.8), "-0.8");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5e-6), "2.50e-6");
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(range([1.0, 1.0].into_iter()), (0.9, 1.1));
        assert_eq!(range(std::iter::empty()), (0.0, 1.0));
        let (a, b) = range([0.0, 10.0, f64::NAN].into_iter());
        assert_eq!((a, b), (-0.5, 10.5));
    }
}
