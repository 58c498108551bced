//! Issue 24, point 6: figures fit to put in a paper as they are. The layout of every figure
//! is computed by pure functions (`plot::figure_layout`, `plot::heatmap_layout`) that the
//! drawing follows (it refuses to draw when plotters' plotting area is not the computed
//! one); these tests check that layout: titles inside the canvas, the colour bar beside its
//! map, legends over no data, and the captions' figure numbers.

use std::sync::OnceLock;

use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::Comparison;
use smcbench_report::figures::{self, caption, figure_caption, RunView};
use smcbench_report::layout::{
    corner_rect, count_inside, text_width, Corner, Rect, TextBlock, LEGEND_FONT,
};
use smcbench_report::plot::{
    self, data_pixels, figure_layout, heatmap_layout, Figure, Heatmap, BAR_TICK_FONT, MARGIN,
};
use smcbench_sim::{ControllerKind, ValidScenario};

/// The six controllers of the README's comparison, on the default scenario, seed 1.
fn six() -> &'static Comparison {
    static C: OnceLock<Comparison> = OnceLock::new();
    C.get_or_init(|| {
        let kinds = [
            ControllerKind::Tsm,
            ControllerKind::EsSosmc,
            ControllerKind::Twisting,
            ControllerKind::SuperTwisting,
            ControllerKind::Smc1,
            ControllerKind::Pd,
        ];
        let specs: Vec<_> = kinds.iter().map(|&k| k.into()).collect();
        compare(
            &ValidScenario::paper_default(),
            &specs,
            &CompareOptions {
                robustness: false,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

/// TSM and ES-SOSMC (the default comparison), seed 1.
fn two() -> &'static Comparison {
    static C: OnceLock<Comparison> = OnceLock::new();
    C.get_or_init(|| {
        compare(
            &ValidScenario::paper_default(),
            &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
            &CompareOptions {
                robustness: false,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

/// The compare figures of `c` (position with and without x_meas).
fn compare_figures(c: &Comparison) -> Vec<(&'static str, Figure)> {
    let s = &c.summary.scenario;
    let seed = c.summary.seed;
    let views = RunView::all(c);
    let surface = s.parts().surface().unwrap();
    vec![
        ("position", figures::position(s, &views, seed, false)),
        (
            "position --measured",
            figures::position(s, &views, seed, true),
        ),
        ("energy", figures::energy(s, &views, seed)),
        ("control", figures::control(s, &views, seed)),
        ("phase", figures::phase(s, &views, seed, surface)),
        ("noise", figures::noise(s, &views, seed)),
    ]
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or_default().trim().to_string())
        .collect()
}

fn assert_inside(what: &str, b: &TextBlock, canvas: Rect) {
    assert!(!b.lines.is_empty(), "{what}: no title");
    let inner = Rect::new(canvas.x0 + MARGIN, canvas.y0, canvas.x1 - MARGIN, canvas.y1);
    for l in &b.lines {
        assert!(l.rect.within(&inner), "{what}: {:?} outside {inner:?}", l);
        // the box is the text's real extent at the drawn size
        assert_eq!(l.rect.width(), text_width(&l.text, b.size), "{what}");
    }
}

/// A heat map like the sweep's settling-time map, with its former title (cut off at the
/// left in the old layout).
fn settling_map() -> Heatmap {
    let n = 20;
    let xs: Vec<f64> = (0..n).map(|i| 0.4 + 0.55 * i as f64 / 19.0).collect();
    let ys: Vec<f64> = (0..n).map(|i| -0.2 + 1.1 * i as f64 / 19.0).collect();
    let z: Vec<Vec<f64>> = ys
        .iter()
        .map(|y| xs.iter().map(|x| 0.2 + 0.7 * x * (y + 0.2)).collect())
        .collect();
    Heatmap {
        title: "mean settling time [s], of the seeds that settled, over 10 seeds, scenario \"paper-default\", seeds from 1".into(),
        x_label: "controller.beta1 (β₁)".into(),
        y_label: "controller.beta2 (β₂)".into(),
        z_label: "mean settling time [s]".into(),
        xs,
        ys,
        z,
        masked_label: "no value".into(),
        marked: vec![vec![true; n]; 3],
        marked_label: "inadmissible (eq. (14)–(16))".into(),
        partial: vec![vec![false, true]],
        partial_label: "not every seed settled: mean of the settled ones".into(),
        diverging: false,
        z_range: None,
        overlay: Vec::new(),
        size: (1000, 760),
    }
}

#[test]
fn every_title_lies_inside_its_canvas() {
    let h = settling_map();
    // the old title did not fit on one line at its size (it was cut off at the left)
    assert!(text_width(&h.title, 20.0) > 1000 - 150);
    let lay = heatmap_layout(&h);
    assert_inside("heat map", &lay.title, lay.canvas);
    let svg = plot::svg(&h).unwrap();
    let texts = svg_texts(&svg);
    for l in &lay.title.lines {
        assert!(texts.contains(&l.text), "{} not drawn", l.text);
    }
    for (name, f) in compare_figures(six()) {
        let lay = figure_layout(&f);
        assert_inside(name, &lay.title, lay.canvas);
        for p in &lay.panels {
            assert_inside(name, &p.title, lay.canvas);
            assert!(p.plot.within(&lay.canvas), "{name}");
        }
        // drawn as laid out (the drawing checks plotters' plotting area against it)
        plot::svg(&f).unwrap();
    }
    // a title far too long for one line is wrapped, still inside
    let mut long = figures::noise(
        &two().summary.scenario,
        &RunView::all(two()),
        two().summary.seed,
    );
    long.title = "a very long title ".repeat(12);
    let lay = figure_layout(&long);
    assert!(lay.title.lines.len() > 1);
    assert_inside("long", &lay.title, lay.canvas);
    plot::svg(&long).unwrap();
}

#[test]
fn the_colour_bar_stands_beside_its_map_with_readable_ticks_and_title() {
    let h = settling_map();
    let lay = heatmap_layout(&h);
    let w = lay.canvas.width();
    let gap = lay.bar.x0 - lay.plot.x1;
    assert!(
        gap >= 0 && f64::from(gap) < 0.02 * f64::from(w),
        "gap {gap} px of {w}"
    );
    assert_eq!((lay.bar.y0, lay.bar.y1), (lay.plot.y0, lay.plot.y1));
    assert!(lay.bar.within(&lay.canvas));
    // ticks: at least three, inside the bar's range, apart by at least twice their height,
    // their labels right of the bar, inside the canvas, not overlapping
    assert!(lay.ticks.len() >= 3, "{:?}", lay.ticks);
    for t in &lay.ticks {
        assert!(t.y >= lay.bar.y0 && t.y < lay.bar.y1);
        assert!(t.label.rect.x0 > lay.bar.x1 && t.label.rect.within(&lay.canvas));
        assert!(t.value >= lay.z.0 && t.value <= lay.z.1);
    }
    for p in lay.ticks.windows(2) {
        assert!(f64::from((p[0].y - p[1].y).abs()) >= 2.0 * BAR_TICK_FONT);
        assert!(!p[0].label.rect.overlaps(&p[1].label.rect));
    }
    // the bar's title beside the tick labels, along the bar, inside the canvas
    let t = &lay.bar_title.rect;
    assert!(t.within(&lay.canvas), "{t:?}");
    assert!(lay.ticks.iter().all(|k| k.label.rect.x1 < t.x0));
    assert!(t.height() <= lay.bar.height());
    assert!(t.x0 - lay.bar.x1 < 100, "the title stands off the bar");
    // the legend below the map, not on it
    assert!(lay.legend.rect.y0 >= lay.plot.y1 && lay.legend.rect.within(&lay.canvas));
    // the SVG draws the bar's title rotated
    let svg = plot::svg(&h).unwrap();
    let lines: Vec<&str> = svg.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == "mean settling time [s]")
        .unwrap();
    assert!(lines[at - 1].contains("rotate(270"));
}

#[test]
fn legends_cover_no_data_with_two_or_six_controllers() {
    for (n, c) in [(2, two()), (6, six())] {
        for (name, f) in compare_figures(c) {
            let lay = figure_layout(&f);
            for (k, (p, pl)) in f.panels.iter().zip(&lay.panels).enumerate() {
                let Some(l) = &pl.legend else { continue };
                let pts = data_pixels(p, &pl.mapping());
                assert!(!pts.is_empty());
                assert_eq!(
                    count_inside(&l.boxed.rect, &pts),
                    0,
                    "{n} controllers, {name} panel {k}: the legend {:?} covers data",
                    l.boxed.rect
                );
                assert!(l.boxed.rect.within(&lay.canvas), "{name} panel {k}");
                for other in &lay.panels {
                    assert!(
                        l.corner.is_some() || !l.boxed.rect.overlaps(&other.plot),
                        "{name}: an outside legend on a plotting area"
                    );
                }
            }
            // panels stacked share their plotting area's width (the time axes align)
            let right: Vec<i32> = lay.panels.iter().map(|p| p.plot.x1).collect();
            assert!(right.windows(2).all(|w| w[0] == w[1]), "{name}: {right:?}");
        }
    }
    // the fixed places of before would cover data: with six controllers the legend box at
    // the upper right of the steady-state panel lies on the curves
    let f = figures::position(&six().summary.scenario, &RunView::all(six()), 1, false);
    let lay = figure_layout(&f);
    let zoom = &lay.panels[1];
    let b = zoom.legend.as_ref().unwrap().boxed.rect;
    let at = corner_rect(zoom.plot, (b.width(), b.height()), Corner::UpperRight);
    assert!(count_inside(&at, &data_pixels(&f.panels[1], &zoom.mapping())) > 0);
}

#[test]
fn legend_text_is_what_the_figure_draws() {
    let f = figures::position(&six().summary.scenario, &RunView::all(six()), 1, false);
    let texts = svg_texts(&plot::svg(&f).unwrap());
    for s in f.panels.iter().flat_map(|p| &p.series) {
        if !s.name.is_empty() {
            assert!(texts.contains(&s.name), "{}", s.name);
            assert!(text_width(&s.name, LEGEND_FONT) > 0);
        }
    }
}

#[test]
fn captions_carry_the_papers_figure_numbers() {
    assert!(caption("noise").contains("Fig. 5)"), "{}", caption("noise"));
    assert!(caption("position").contains("Fig. 6a"));
    assert!(caption("energy").contains("Fig. 6b"));
    for name in ["position", "energy", "control", "phase", "noise"] {
        let c = caption(name);
        assert!(!c.contains("Fig. 4") && !c.contains("Fig. 5a") && !c.contains("Fig. 5b"));
    }
}

#[test]
fn the_noise_legend_gives_mean_and_sigma_in_the_axis_unit_as_the_caption_says() {
    let c = two();
    let f = figures::noise(&c.summary.scenario, &RunView::all(c), 1);
    let p = &f.panels[0];
    assert!(p.x_label.ends_with("[µm]"));
    let fit = &p.series[1].name;
    assert!(fit.starts_with("fitted N(μ̂, σ̂²): μ̂ = "), "{fit}");
    // μ̂ and σ̂ each followed by the axis's unit
    let after = |key: &str| fit.split(key).nth(1).unwrap().split(',').next().unwrap();
    assert!(after("μ̂ = ").trim_end().ends_with(" µm"), "{fit}");
    assert!(after("σ̂ = ").contains(" µm"), "{fit}");
    assert!(caption("noise").contains("N(μ̂, σ̂²)"));
    assert!(!caption("noise").contains("N(0, σ̂²)"));
}

#[test]
fn figures_name_controllers_as_the_paper_does_and_only_another_scenario() {
    let c = two();
    let views = RunView::all(c);
    let s = &c.summary.scenario;
    let f = figures::position(s, &views, 1, false);
    let names: Vec<&str> = f.panels[1].series.iter().map(|l| l.name.as_str()).collect();
    assert!(
        names.contains(&"TSM") && names.contains(&"ES-SOSMC"),
        "{names:?}"
    );
    assert!(!names.contains(&"tsm"));
    assert!(!f.title.contains("scenario"), "{}", f.title);
    assert!(figure_caption("position", s, 1).contains("paper-default"));
    let mut other = s.clone();
    other.name = "stiff-spring".into();
    let g = figures::position(&other, &views, 1, false);
    assert!(g.title.contains("scenario \"stiff-spring\""), "{}", g.title);
    let ctl = figures::control(s, &views, 1);
    assert!(ctl.panels[0].title.starts_with("TSM: "));
    assert_eq!(figures::display_name("super-twisting"), "super-twisting");
    assert_eq!(figures::display_name("my-own"), "my-own");
}

#[test]
fn the_settling_band_is_drawn_where_it_can_be_seen() {
    let c = two();
    let s = &c.summary.scenario;
    let f = figures::position(s, &RunView::all(c), 1, false);
    let lay = figure_layout(&f);
    let zoom = &lay.panels[1];
    let band = f.panels[1]
        .series
        .iter()
        .find(|l| l.name.contains("settling band"))
        .expect("the band is in the steady-state panel");
    assert!(band.fill, "shaded");
    // it spans many pixels there (on the 0–17 mm axis it was about 5)
    let m = zoom.mapping();
    let half = s.metrics.band * (s.reference - s.plant.x0).abs() * 1e6;
    let (_, top) = m.pixel((s.metrics.steady_from, half)).unwrap();
    let (_, bottom) = m.pixel((s.metrics.steady_from, -half)).unwrap();
    assert!(bottom - top > 100, "{top} {bottom}");
    // and the full-range panel no longer draws band lines on top of x_r
    assert!(f.panels[0].series.iter().all(|l| !l.name.contains("band")));
}
