//! Figures, each rendered as SVG (text) and PNG (bytes) from one drawing routine: the
//! series (`series.rs`) a panel (`panel.rs`) draws on its axes (`axis.rs`), figures of
//! panels, and heat maps (`heatmap.rs`).
//!
//! The PNG path rasterizes text with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, Bitstream Vera licence), so no system font or library is needed;
//! its glyphs are placed by [`GlyphText`] (plotters' own bitmap text drops their bearings).

mod axis;
mod heatmap;
mod panel;
mod series;

pub use axis::*;
pub use heatmap::*;
pub use panel::*;
pub use series::*;

use std::sync::Once;

use smcbench_analysis::Error;

use crate::escape::VisibleText;
use crate::glyph::{GlyphText, FONT};
use crate::layout::{
    along, corner_rect, count_inside, emptiest_corner, fit_text, inside_polygon, legend_columns,
    legend_flow, map_axis, nice_ticks, text_width, Corner, LegendBox, Mapping, Rect, TextBlock,
    TextLine, LEGEND_FONT, MIN_TEXT_SIZE, SWATCH, SWATCH_GAP,
};

use plotters::coord::Shift;
use plotters::element::PointCollection;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};
use plotters_backend::DrawingErrorKind;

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
        let (_, width) = crate::glyph::pen_positions(label, 15.0);
        assert!(width < 600.0, "{width}");
    }
}
