//! # smcbench-report
//!
//! Figures and the HTML report, in one home with their captions: the compare figures
//! (position, energy, control, phase), the design figures (the paper's Figs. 1–3 as derived
//! bounds), the sweep's heat maps, and `report.html`. Everything renders to SVG and PNG with
//! an embedded font, so no system library or font is needed. Each `write_*` call renders every
//! file before it writes the first, so a drawing failure leaves the directory untouched.
//!
//! ```
//! use smcbench_analysis::compare::{compare, CompareOptions};
//! use smcbench_sim::{ControllerKind, ValidScenario};
//!
//! let mut s = ValidScenario::paper_default().into_inner();
//! s.duration = 0.2;
//! s.metrics.steady_from = 0.1;
//! let c = compare(&s.validate()?, &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
//!                 &CompareOptions { robustness: false, ..Default::default() })?;
//! let dir = tempfile::tempdir().unwrap();
//! smcbench_report::write_compare(dir.path(), &c)?;
//! assert!(dir.path().join("report.html").exists());
//! # Ok::<(), smcbench_analysis::Error>(())
//! ```

/// The methods of a `DrawingBackend` wrapper `Self(B)` that pass straight through to the
/// wrapped backend: every method but the two about text (`draw_text`,
/// `estimate_text_size`), which [`glyph::GlyphText`] and [`escape::VisibleText`] change.
macro_rules! delegate_backend {
    () => {
        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }
        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.ensure_prepared()
        }
        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.present()
        }
        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_pixel(point, color)
        }
        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_line(from, to, style)
        }
        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }
        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_path(path, style)
        }
        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_circle(center, radius, style, fill)
        }
        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.fill_polygon(vert, style)
        }
        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.blit_bitmap(pos, size, src)
        }
    };
}

pub mod escape;
pub mod figures;
pub mod glyph;
pub mod html;
pub mod layout;
pub mod plot;
pub mod rig;

use std::path::Path;

use plotters::chart::SeriesLabelPosition;
use plotters::style::RGBColor;
use rayon::prelude::*;
use smcbench_analysis::design::{j, j_hat, optimal_beta2};
use smcbench_analysis::evaluate::DesignOutput;
use smcbench_analysis::fmt::num;
use smcbench_analysis::output::{write_atomic, Staged};
use smcbench_analysis::sweep::{CellAgg, SweepDef};
use smcbench_analysis::trace::write_trace;
use smcbench_analysis::{Comparison, Error, Result};
use smcbench_core::admissible;
use smcbench_sim::METRICS;

use crate::figures::RunView;
use crate::plot::{Figure, Heatmap, Panel, Series};

/// A rendered figure: its file stem, SVG text and PNG bytes.
pub struct Rendered {
    /// File stem (`position`, `map-energy`, …).
    pub name: String,
    /// SVG text.
    pub svg: String,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// A figure of either kind.
enum Fig {
    Line(Figure),
    Map(Box<Heatmap>),
}

impl plot::Drawable for Fig {
    fn size(&self) -> (u32, u32) {
        match self {
            Self::Line(f) => f.size(),
            Self::Map(h) => h.size(),
        }
    }
    fn title(&self) -> &str {
        match self {
            Self::Line(f) => f.title(),
            Self::Map(h) => h.title(),
        }
    }
    fn draw_on<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), String> {
        match self {
            Self::Line(f) => f.draw_on(root),
            Self::Map(h) => h.draw_on(root),
        }
    }
}

fn render_all(figs: Vec<(String, Fig)>) -> Result<Vec<Rendered>> {
    figs.par_iter()
        .map(|(name, f)| {
            Ok(Rendered {
                name: name.clone(),
                svg: plot::svg(f)?,
                png: plot::png(f)?,
            })
        })
        .collect()
}

fn write_rendered(dir: &Path, figs: &[Rendered]) -> Result<()> {
    for r in figs {
        write_atomic(&dir.join(format!("{}.svg", r.name)), r.svg.as_bytes())?;
        write_atomic(&dir.join(format!("{}.png", r.name)), &r.png)?;
    }
    Ok(())
}

fn stage_rendered(st: &mut Staged, figs: &[Rendered]) -> Result<()> {
    for r in figs {
        st.write(&format!("{}.svg", r.name), r.svg.as_bytes())?;
        st.write(&format!("{}.png", r.name), &r.png)?;
    }
    Ok(())
}

/// A number for figure text: four significant digits, trailing zeros trimmed.
pub(crate) fn num_s(v: f64) -> String {
    plot::tick(v)
}

/// Choices for the compare figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FigureOptions {
    /// Draw the measured position x_meas beside the true one in the position figure.
    pub measured: bool,
}

/// The five compare figures of a comparison (first seed), rendered: position and energy
/// (the paper's Fig. 6a and 6b), control, phase, and noise (the paper's Fig. 5).
pub fn compare_figures(c: &Comparison) -> Result<Vec<Rendered>> {
    compare_figures_with(c, &FigureOptions::default())
}

/// [`compare_figures`] with `opts`.
pub fn compare_figures_with(c: &Comparison, opts: &FigureOptions) -> Result<Vec<Rendered>> {
    let s = &c.summary.scenario;
    let seed = c.summary.seed;
    let views = RunView::all(c);
    let surface = s
        .parts()
        .surface()
        .map_err(|e| Error::input(e.to_string()))?;
    let position = figures::position(s, &views, seed, opts.measured);
    let energy = figures::energy(s, &views, seed);
    let control = figures::control(s, &views, seed);
    let phase = figures::phase(s, &views, seed, surface);
    let noise = figures::noise(s, &views, seed);
    render_all(vec![
        ("position".into(), Fig::Line(position)),
        ("energy".into(), Fig::Line(energy)),
        ("control".into(), Fig::Line(control)),
        ("phase".into(), Fig::Line(phase)),
        ("noise".into(), Fig::Line(noise)),
    ])
}

/// Writes everything `smcbench compare` writes into `dir`: `summary.json`, one
/// `trace-<controller>.csv` per controller, the figures (SVG, PNG) and `report.html`.
pub fn write_compare(dir: &Path, c: &Comparison) -> Result<()> {
    write_compare_with(dir, c, &FigureOptions::default())
}

/// [`write_compare`] with the figures drawn with `opts`.
pub fn write_compare_with(dir: &Path, c: &Comparison, opts: &FigureOptions) -> Result<()> {
    let json = serde_json::to_vec_pretty(&c.summary).map_err(|e| Error::Failed(e.to_string()))?;
    let figs = if c.traces.is_empty() {
        Vec::new()
    } else {
        compare_figures_with(c, opts)?
    };
    let svgs: Vec<(&str, &str)> = figs
        .iter()
        .map(|r| (r.name.as_str(), r.svg.as_str()))
        .collect();
    let page = html::html(&c.summary, &svgs);
    // every file into DIR/.staging-<pid> first, then renamed into place (report.html last):
    // a failed write replaces none of the old files
    let mut st = Staged::new(dir)?;
    st.write("summary.json", &json)?;
    for (name, t) in c.summary.controllers.iter().zip(&c.traces) {
        let p = st.path(&format!("trace-{name}.csv"));
        write_trace(&p, c.summary.seed, t)?;
    }
    stage_rendered(&mut st, &figs)?;
    st.write("report.html", page.as_bytes())?;
    st.commit()
}

/// The three design figures: the admissible region (the paper's Fig. 1), Ĵ over β₁
/// (Fig. 2) and the map of J − Ĵ (Fig. 3), as derived bounds, written to `dir`.
pub fn write_design_figures(o: &DesignOutput, dir: &Path) -> Result<()> {
    let r = o.ratio;
    let scale = o.u.sqrt();
    let blue = RGBColor(31, 119, 180);
    let black = RGBColor(0, 0, 0);
    let red = RGBColor(214, 39, 40);
    let b1s: Vec<f64> = (1..400).map(|i| r + (1.0 - r) * i as f64 / 400.0).collect();
    let optimum: Vec<(f64, f64)> = b1s
        .iter()
        .filter_map(|&b1| optimal_beta2(b1, r).ok().flatten().map(|o| (b1, o.beta2)))
        .collect();
    let mut tri = vec![
        Series::polygon(
            "admissible (eq. (14)–(16))",
            blue,
            vec![(r, r), (1.0, 1.0), (1.0, 2.0 * r - 1.0)],
        ),
        Series::line("β₁ + β₂ = 2D/U", black, vec![(r, r), (1.0, 2.0 * r - 1.0)]).dashed(),
        Series::line(
            "β₂ = β₁ (SOSMC)",
            RGBColor(44, 160, 44),
            vec![(0.0, 0.0), (1.0, 1.0)],
        ),
        Series::line("optimal β₂ (min J − Ĵ)", red, optimum.clone()),
    ];
    let (b1, b2) = (o.beta1, o.beta2);
    tri.push(Series::points(
        &format!("evaluated pair ({}, {})", num(b1), num(b2)),
        black,
        vec![(b1, b2)],
        plot::Marker::Plus,
    ));
    let fig1 = Figure {
        title: format!("Admissible (β₁, β₂) for D/U = {} (derived bound)", num(r)),
        size: (900, 760),
        panels: vec![Panel {
            title: "eq. (14)–(16) and the optimum of eq. (17)–(19)".into(),
            x_label: "β₁ [-]".into(),
            y_label: "β₂ [-]".into(),
            series: tri,
            y_range: Some((-1.0, 1.0)),
            x_range: Some((0.0, 1.0)),
            legend: SeriesLabelPosition::UpperLeft,
        }],
    };
    let jh: Vec<(f64, f64)> = b1s
        .iter()
        .filter_map(|&b| {
            j_hat(b, o.u, o.d)
                .ok()
                .filter(|v| v.is_finite())
                .map(|v| (b, v))
        })
        .collect();
    let cap = 8.0 * o.j_hat_min;
    let lowest = jh.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
    let mut s2 = vec![Series::line(
        "Ĵ(β₁)",
        blue,
        jh.into_iter().filter(|p| p.1 <= cap).collect(),
    )];
    if let Some((b, v)) = lowest {
        s2.push(Series::points(
            &format!("its minimum {} at β₁ = {}", num(v), num(b)),
            blue,
            vec![(b, v)],
            plot::Marker::Circle,
        ));
    }
    if o.beta1 > r && o.beta1 < 1.0 {
        s2.push(
            Series::line(
                &format!("evaluated β₁ = {}", num(o.beta1)),
                black,
                vec![(o.beta1, 0.0), (o.beta1, cap)],
            )
            .dash_pattern(3, 3),
        );
    }
    if let Some(jm) = o.jhat_max {
        s2.push(
            Series::line(
                &format!("Ĵ_max = {}", num(jm)),
                red,
                vec![(r, jm), (1.0, jm)],
            )
            .dashed(),
        );
    }
    let fig2 = Figure {
        title: format!(
            "SOSMC convergence-time factor Ĵ for D/U = {} (derived bound)",
            num(r)
        ),
        size: (900, 560),
        panels: vec![Panel {
            title: "Ĵ(β₁) = t̂/(1 − √ρ̂)".into(),
            x_label: "β₁ [-]".into(),
            y_label: "Ĵ [s/√m]".into(),
            series: s2,
            y_range: Some((0.0, cap)),
            x_range: Some((r, 1.0)),
            legend: SeriesLabelPosition::UpperMiddle,
        }],
    };
    let n = 120;
    let xs: Vec<f64> = (0..n)
        .map(|i| r + (1.0 - r) * (i as f64 + 0.5) / n as f64)
        .collect();
    let ys: Vec<f64> = (0..n)
        .map(|i| -1.0 + 2.0 * (i as f64 + 0.5) / n as f64)
        .collect();
    let z: Vec<Vec<f64>> = ys
        .iter()
        .map(|&b2| {
            xs.iter()
                .map(|&b1| {
                    if admissible(b1, b2, r).is_err() {
                        return f64::NAN;
                    }
                    match (j(b1, b2, 1.0, r), j_hat(b1, 1.0, r)) {
                        (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() => (a - b) / scale,
                        _ => f64::NAN,
                    }
                })
                .collect()
        })
        .collect();
    // J − Ĵ → +∞ at the eq. (14) edge (ρ → 1) and → −∞ as β₁ → 1: clip the colour range
    // symmetrically to the 5th percentile, so the savings region (blue) shows its structure
    let mut finite: Vec<f64> = z
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    finite.sort_by(f64::total_cmp);
    let p5 = finite
        .get(finite.len() / 20)
        .copied()
        .unwrap_or(-1.0)
        .min(-f64::MIN_POSITIVE);
    let (lo, hi) = (p5, -p5);
    let z: Vec<Vec<f64>> = z
        .into_iter()
        .map(|row| {
            row.into_iter()
                .map(|v| if v.is_finite() { v.clamp(lo, hi) } else { v })
                .collect()
        })
        .collect();
    let fig3 = Heatmap {
        title: format!("J − Ĵ over (β₁, β₂) for D/U = {} (derived bound)", num(r)),
        x_label: "β₁ [-]".into(),
        y_label: "β₂ [-]".into(),
        z_label: "J − Ĵ [s/√m]".into(),
        xs,
        ys,
        z,
        masked_label: "inadmissible".into(),
        marked: Vec::new(),
        marked_label: String::new(),
        partial: Vec::new(),
        partial_label: String::new(),
        diverging: true,
        z_range: None,
        overlay: vec![Series::line("optimal β₂", black, optimum)],
        size: (1000, 760),
    };
    let figs = render_all(vec![
        ("admissible".into(), Fig::Line(fig1)),
        ("j_hat".into(), Fig::Line(fig2)),
        ("j_map".into(), Fig::Map(Box::new(fig3))),
    ])?;
    let mut st = Staged::new(dir)?;
    stage_rendered(&mut st, &figs)?;
    st.commit()
}

/// A swept key as an axis label, with its symbol when it has one (`controller.beta1 (β₁)`).
pub fn axis_label(key: &str) -> String {
    let symbol = match key {
        "controller.beta1" => "β₁",
        "controller.beta2" => "β₂",
        "sensor.noise_std" => "σ_n [m]",
        "controller.amplitude" => "U [V]",
        _ => return key.to_string(),
    };
    format!("{key} ({symbol})")
}

/// The legend of the settling-time map's ringed cells.
pub const SETTLED_ONLY_LABEL: &str = "not every seed settled: mean of the settled ones";

/// The legend of the ringed cells of the other maps: some runs diverged, and the value is
/// the mean over the runs that completed.
pub const COMPLETED_ONLY_LABEL: &str = "some runs diverged: mean of the completed ones";

/// The legend of grey cells on a metric map: no completed run defines a value there.
pub const NO_VALUE_LABEL: &str = "no value: invalid, or every run diverged";

/// The legend of grey cells on the settling-time map.
pub const NO_SETTLING_LABEL: &str = "no value: invalid, every run diverged, or none settled";

/// The heat maps of a sweep over two ranges (every cell aggregated): one per metric with a
/// map title in the registry (`map-energy`, `map-settling_time`, `map-ss_rms`) and the share
/// of seeds that settled (`map-settled_share`), written to `dir`. Inadmissible (β₁, β₂)
/// cells are crossed; cells without a value (invalid, every run diverged, or none settled)
/// are grey ([`NO_VALUE_LABEL`]). A cell's means are over its completed runs, so the cells
/// where some runs diverged are ringed ([`COMPLETED_ONLY_LABEL`]); the settling time is a
/// mean over the seeds that settled, so on its map the cells where some never did are
/// ringed ([`SETTLED_ONLY_LABEL`]); their share is on `map-settled_share`.
/// Returns `false` (and writes nothing) when the sweep is not such a grid.
pub fn write_sweep_maps(dir: &Path, def: &SweepDef, cells: &[CellAgg]) -> Result<bool> {
    let Some(maps) = sweep_maps(def, cells) else {
        return Ok(false);
    };
    let figs = render_all(maps)?;
    write_rendered(dir, &figs)?;
    Ok(true)
}

/// The heat maps of [`write_sweep_maps`] (name and figure), or `None` when the sweep is not
/// a grid over two ranges.
fn sweep_maps(def: &SweepDef, cells: &[CellAgg]) -> Option<Vec<(String, Fig)>> {
    let wanted = def.params.len() == 2
        && def.params.iter().all(|p| {
            p.spec
                .split_once('=')
                .is_some_and(|(_, r)| r.split(':').count() == 3)
                && p.values.len() >= 2
        });
    if !wanted || cells.len() as u64 != def.cells() {
        return None;
    }
    let (px, py) = (&def.params[0], &def.params[1]);
    let xs: Vec<f64> = (0..px.values.len()).filter_map(|i| px.number(i)).collect();
    let ys: Vec<f64> = (0..py.values.len()).filter_map(|i| py.number(i)).collect();
    if xs.len() != px.values.len() || ys.len() != py.values.len() {
        return None;
    }
    let cell = |ix: usize, iy: usize| cells.get(ix * ys.len() + iy);
    let grid = |f: &dyn Fn(Option<&CellAgg>) -> f64| -> Vec<Vec<f64>> {
        (0..ys.len())
            .map(|iy| (0..xs.len()).map(|ix| f(cell(ix, iy))).collect())
            .collect()
    };
    let marked: Vec<Vec<bool>> = (0..ys.len())
        .map(|iy| {
            (0..xs.len())
                .map(|ix| cell(ix, iy).is_some_and(|c| !c.admissible))
                .collect()
        })
        .collect();
    let settle = METRICS
        .iter()
        .position(|m| m.name == "settling_time")
        .expect("settling_time is a metric");
    // a cell's mean settling time is over the seeds that settled: mark the cells where some
    // seeds never did (censored at T), and give the settled share its own map
    let partial: Vec<Vec<bool>> = (0..ys.len())
        .map(|iy| {
            (0..xs.len())
                .map(|ix| {
                    cell(ix, iy)
                        .is_some_and(|c| c.errors == 0 && c.settled > 0 && c.settled < c.runs)
                })
                .collect()
        })
        .collect();
    // a cell's means are over its completed runs: ring the cells where some runs diverged
    // (and some completed: a cell where all diverged has no value and is grey)
    let some_diverged: Vec<Vec<bool>> = (0..ys.len())
        .map(|iy| {
            (0..xs.len())
                .map(|ix| {
                    cell(ix, iy)
                        .is_some_and(|c| c.errors == 0 && c.diverged > 0 && c.diverged < c.runs)
                })
                .collect()
        })
        .collect();
    // the scenario only when it is not the default one (the caption names it)
    let default = def.scenario.name == smcbench_sim::Scenario::paper_default().name;
    let title = |label: &str| {
        let seeds = format!("over {} seeds from seed {}", def.seeds, def.base_seed);
        if default {
            format!("{label} {seeds}")
        } else {
            format!("{label} {seeds}, scenario \"{}\"", def.scenario.name)
        }
    };
    let map = |title: String, z_label: &str, z: Vec<Vec<f64>>, masked: &str| Heatmap {
        title,
        x_label: axis_label(&px.key),
        y_label: axis_label(&py.key),
        z_label: z_label.into(),
        xs: xs.clone(),
        ys: ys.clone(),
        z,
        masked_label: masked.into(),
        marked: marked.clone(),
        marked_label: "inadmissible (eq. (14)–(16))".into(),
        partial: Vec::new(),
        partial_label: String::new(),
        diverging: false,
        z_range: None,
        overlay: Vec::new(),
        size: (1000, 760),
    };
    let mut maps = Vec::new();
    for (k, m) in METRICS.iter().enumerate() {
        let Some(label) = m.map else { continue };
        let z = grid(&|c| match c {
            Some(c) if c.errors == 0 => c.moments[k].stats().map(|s| s.mean).unwrap_or(f64::NAN),
            _ => f64::NAN,
        });
        let mut h = map(title(label), label, z, NO_VALUE_LABEL);
        h.partial = some_diverged.clone();
        h.partial_label = COMPLETED_ONLY_LABEL.into();
        if k == settle {
            h.masked_label = NO_SETTLING_LABEL.into();
            h.title = title(&format!("{label} of the seeds that settled,"));
            h.partial = partial.clone();
            h.partial_label = SETTLED_ONLY_LABEL.into();
        }
        maps.push((format!("map-{}", m.name), Fig::Map(Box::new(h))));
    }
    let share = grid(&|c| match c {
        Some(c) if c.errors == 0 && c.runs > 0 => c.settled as f64 / c.runs as f64,
        _ => f64::NAN,
    });
    maps.push((
        "map-settled_share".into(),
        Fig::Map(Box::new(Heatmap {
            z_range: Some((0.0, 1.0)),
            ..map(
                title("share of the seeds that settled"),
                "settled share [-]",
                share,
                "invalid (a run failed)",
            )
        })),
    ));
    Some(maps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_analysis::stats::Moments;
    use smcbench_analysis::sweep::Param;
    use smcbench_sim::ValidScenario;

    /// A 2 × 2 (β₁, β₂) sweep of 4 seeds whose cells settled 4, `partial`, 0 and 4 times.
    fn maps_of(partial: u64) -> (String, String) {
        let params = vec![
            Param::parse("controller.beta1=0.6:0.9:2").unwrap(),
            Param::parse("controller.beta2=0:0.5:2").unwrap(),
        ];
        let def = SweepDef::new(&ValidScenario::paper_default(), params, 4).unwrap();
        let settle = METRICS
            .iter()
            .position(|m| m.name == "settling_time")
            .unwrap();
        let cells: Vec<CellAgg> = [4, partial, 0, 4]
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let mut moments = vec![Moments::default(); METRICS.len()];
                for j in 0..4 {
                    moments[0].push(0.6 + 0.01 * j as f64);
                }
                for j in 0..n {
                    moments[settle].push(0.2 + 0.1 * j as f64);
                }
                CellAgg {
                    settled: n,
                    moments,
                    runs: 4,
                    ..CellAgg::new(i as u64, "es-sosmc", true)
                }
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        assert!(write_sweep_maps(dir.path(), &def, &cells).unwrap());
        let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
        assert!(dir.path().join("map-settled_share.png").is_file());
        (read("map-settling_time.svg"), read("map-settled_share.svg"))
    }

    #[test]
    fn settling_map_rings_the_cells_where_some_seeds_never_settled() {
        let (settling, share) = maps_of(2);
        assert!(settling.contains(SETTLED_ONLY_LABEL));
        // the ringed cell (two circles) and the legend's glyph (two more)
        assert_eq!(settling.matches("<circle").count(), 4);
        assert!(share.contains("settled share [-]"));
        // every seed of a cell settled or none did: nothing to ring
        let (settling, _) = maps_of(4);
        assert!(!settling.contains(SETTLED_ONLY_LABEL));
        assert_eq!(settling.matches("<circle").count(), 0);
    }

    /// A 2 × 2 sweep of 4 seeds: cell 0 completed, cell 1 with 2 of 4 runs diverged, cell 2
    /// with every run diverged, cell 3 completed; aggregated from rows as finalize does.
    fn diverged_cells() -> (SweepDef, Vec<CellAgg>) {
        use smcbench_analysis::sweep::Row;
        let params = vec![
            Param::parse("controller.beta1=0.6:0.9:2").unwrap(),
            Param::parse("controller.beta2=0:0.5:2").unwrap(),
        ];
        let def = SweepDef::new(&ValidScenario::paper_default(), params, 4).unwrap();
        let at = |name: &str| METRICS.iter().position(|m| m.name == name).unwrap();
        let cells = [0, 2, 4, 0]
            .iter()
            .enumerate()
            .map(|(cell, &diverged)| {
                let mut c = CellAgg::new(cell as u64, "es-sosmc", true);
                for seed in 0..4u64 {
                    let mut metrics = vec![None; METRICS.len()];
                    if seed < diverged {
                        // the truncated run's energy is small: it must not look like the best
                        metrics[at("energy")] = Some(1e-3);
                        metrics[at("diverged_at")] = Some(0.01);
                    } else {
                        metrics[at("energy")] = Some(0.6 + 0.01 * seed as f64);
                        metrics[at("settling_time")] = Some(0.3);
                    }
                    c.add(&Row {
                        cell: cell as u64,
                        seed,
                        values: vec![],
                        controller: "es-sosmc".into(),
                        admissible: true,
                        error: String::new(),
                        metrics,
                    });
                }
                c
            })
            .collect();
        (def, cells)
    }

    #[test]
    fn a_cell_whose_runs_all_diverged_is_grey_and_partial_cells_are_ringed() {
        let (def, cells) = diverged_cells();
        assert_eq!(
            cells
                .iter()
                .map(|c| (c.diverged, c.settled))
                .collect::<Vec<_>>(),
            vec![(0, 4), (2, 2), (4, 0), (0, 4)]
        );
        let maps = sweep_maps(&def, &cells).unwrap();
        let energy = maps
            .iter()
            .find_map(|(n, f)| match f {
                Fig::Map(h) if n == "map-energy" => Some(h),
                _ => None,
            })
            .unwrap();
        // z[iy][ix]: cell = ix·2 + iy; cell 2 is (ix 1, iy 0), cell 1 is (ix 0, iy 1)
        assert!(energy.z[0][1].is_nan(), "all diverged: no value, grey");
        assert!(
            (energy.z[1][0] - 0.625).abs() < 1e-12,
            "mean of the completed runs"
        );
        assert!((energy.z[0][0] - 0.615).abs() < 1e-12);
        assert_eq!(energy.masked_label, NO_VALUE_LABEL);
        assert_eq!(energy.partial, vec![vec![false, false], vec![true, false]]);
        assert_eq!(energy.partial_label, COMPLETED_ONLY_LABEL);
        let dir = tempfile::tempdir().unwrap();
        assert!(write_sweep_maps(dir.path(), &def, &cells).unwrap());
        let svg = std::fs::read_to_string(dir.path().join("map-energy.svg")).unwrap();
        assert!(svg.contains(NO_VALUE_LABEL) && svg.contains(COMPLETED_ONLY_LABEL));
    }

    #[test]
    fn map_titles_fit_their_canvas_and_name_only_another_scenario() {
        let (mut def, cells) = diverged_cells();
        let titles = |def: &SweepDef| -> Vec<String> {
            sweep_maps(def, &cells)
                .unwrap()
                .into_iter()
                .map(|(_, f)| match f {
                    Fig::Map(h) => {
                        let lay = plot::heatmap_layout(&h);
                        for l in &lay.title.lines {
                            assert!(l.rect.within(&lay.canvas), "{:?}", l);
                        }
                        h.title.clone()
                    }
                    Fig::Line(_) => unreachable!(),
                })
                .collect()
        };
        for t in titles(&def) {
            assert!(!t.contains("scenario"), "{t}");
            assert!(t.contains("over 4 seeds from seed 1"), "{t}");
        }
        def.scenario.name = "stiff-spring".into();
        for t in titles(&def) {
            assert!(t.contains("scenario \"stiff-spring\""), "{t}");
        }
    }

    /// TSM against ES-SOSMC on a 0.2 s run of the paper's scenario, one seed, with traces.
    fn short_comparison() -> Comparison {
        use smcbench_analysis::compare::{compare, CompareOptions};
        use smcbench_sim::ControllerKind;
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.2;
        s.metrics.steady_from = 0.1;
        compare(
            &s.validate().unwrap(),
            &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
            &CompareOptions {
                robustness: false,
                ..Default::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn measured_position_is_drawn_only_when_asked() {
        let c = short_comparison();
        let position = |measured| {
            compare_figures_with(&c, &FigureOptions { measured })
                .unwrap()
                .into_iter()
                .find(|f| f.name == "position")
                .unwrap()
                .svg
        };
        let (plain, with) = (position(false), position(true));
        assert!(!plain.contains("x_meas"));
        for name in ["TSM", "ES-SOSMC"] {
            assert!(
                with.contains(&format!("{name} x_meas (measured)")),
                "{name}"
            );
        }
        assert!(with.len() > plain.len());
    }

    #[test]
    fn control_panels_carry_no_legend_over_the_signal() {
        let c = short_comparison();
        let figs = compare_figures(&c).unwrap();
        let svg = |name: &str| figs.iter().find(|f| f.name == name).unwrap().svg.clone();
        // a legend entry is a text of the controller's (display) name alone
        let legend = |svg: &str| svg.lines().filter(|l| l.trim() == "TSM").count();
        assert_eq!(legend(&svg("energy")), 1);
        assert_eq!(legend(&svg("control")), 0);
    }

    #[test]
    fn figure_text_writes_symbols_the_embedded_font_has() {
        assert_eq!(axis_label("controller.beta1"), "controller.beta1 (β₁)");
        assert_eq!(axis_label("duration"), "duration");
        let dir = tempfile::tempdir().unwrap();
        let o = smcbench_analysis::evaluate::design(&Default::default()).unwrap();
        write_design_figures(&o, dir.path()).unwrap();
        for name in ["admissible", "j_hat", "j_map"] {
            let svg = std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap();
            assert!(svg.contains("β₁"), "{name}");
            assert!(!svg.contains("beta1") && !svg.contains("J_hat"), "{name}");
            for c in svg.chars().filter(|c| !c.is_ascii()) {
                assert!(crate::glyph::has_glyph(c), "{name}: no glyph for {c:?}");
            }
        }
    }

    #[test]
    fn energy_total_is_the_feed_forward_plus_the_signed_integral_of_u_sm() {
        let c = short_comparison();
        let s = &c.summary.scenario;
        let (u_gr, u) = (s.plant.gravity_compensation, s.controller.amplitude);
        // the paper's plant: the feed-forward exceeds U, so u never changes sign
        assert!(u_gr > u);
        let note = html::energy_note(&c.summary);
        assert!(note.contains("energy_total = u_gr·T + ∫u_sm dt"), "{note}");
        for (name, trace) in c.summary.controllers.iter().zip(&c.traces) {
            let ts = trace[1].t - trace[0].t;
            let signed: f64 = trace.iter().map(|q| q.u_sm).sum::<f64>() * ts;
            let r = &c.summary.runs[name];
            assert!(trace.iter().all(|q| q.u > 0.0));
            assert!(
                (r.energy_total - (u_gr * r.duration + signed)).abs() < 1e-9,
                "{name}: {} vs {}",
                r.energy_total,
                u_gr * r.duration + signed
            );
            // the note prints that signed integral for each controller
            assert!(
                note.contains(&format!("{name} {} V·s", num(signed))),
                "{note}"
            );
        }
    }
}

/// The README's Rust blocks, compiled (and, but for `no_run` and `ignore`, run) as doctests:
/// a snippet that stops compiling fails `cargo test`. The firmware block (`ignore`, a
/// `no_std` binary) is the file `examples/firmware/src/bin/minimal.rs`, checked by the CLI's
/// README test and built for the target in CI.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
