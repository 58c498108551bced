//! Figures and pages of measured experiments: a replay ("experiment vs simulation", with the
//! residual) and an identification fit (measured vs fitted, residual spectrum and histogram).

use std::fmt::Write as _;
use std::path::Path;

use plotters::chart::SeriesLabelPosition;
use plotters::style::RGBColor;
use smcbench_analysis::output::ensure_dir;
use smcbench_analysis::rig::{Identification, Replay};
use smcbench_analysis::Result;

use crate::html::esc;
use crate::plot::{controller_color, decimate, Figure, Panel, Series};

const MAX_POINTS: usize = 4000;
const PALE: RGBColor = RGBColor(150, 150, 150);
const BLACK: RGBColor = RGBColor(0, 0, 0);
/// The measured data: near-black, drawn last (in front of the model).
const DATA: RGBColor = RGBColor(30, 30, 30);

fn pale(c: RGBColor) -> RGBColor {
    let p = |v: u8| ((u16::from(v) + 255) / 2) as u8;
    RGBColor(p(c.0), p(c.1), p(c.2))
}

fn panel(title: &str, y: &str, series: Vec<Series>, x: (f64, f64)) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time t [s]".into(),
        y_label: y.into(),
        series,
        y_range: None,
        x_range: Some(x),
        legend: SeriesLabelPosition::LowerRight,
    }
}

/// The replay's figures, per log i (1-based): `log{i}-position` (measured x over the
/// simulated true x, with x_r, and the residual), `log{i}-energy` (E(t) of the log and of
/// the simulation) and `log{i}-control` (u_sm over the first 20 ms, both).
pub fn replay_figures(r: &Replay) -> Vec<(String, Figure, String)> {
    let mut out = Vec::new();
    for (i, l) in r.logs.iter().enumerate() {
        let s = &l.scenario;
        let id = l.controller.name();
        let name = crate::figures::display_name(id);
        let color = controller_color(id, 0);
        let ts = 1.0 / l.log.rate;
        let dur = l.log.duration();
        let t = |k: usize| k as f64 * ts;
        let meas: Vec<(f64, f64)> = l
            .log
            .x
            .iter()
            .enumerate()
            .map(|(k, x)| (t(k), x * 1e3))
            .collect();
        let sim: Vec<(f64, f64)> = l.simulation.iter().map(|q| (q.t, q.x * 1e3)).collect();
        let resid: Vec<(f64, f64)> = l
            .log
            .x
            .iter()
            .zip(&l.simulation)
            .enumerate()
            .map(|(k, (x, q))| (t(k), (x - q.x) * 1e6))
            .collect();
        // the model behind, the data in front
        let top = vec![
            Series::line(
                "simulation: x of the scenario",
                pale(color),
                decimate(&sim, MAX_POINTS),
            )
            .width(3),
            Series::line("experiment: logged x", DATA, decimate(&meas, MAX_POINTS)).width(1),
            Series::line(
                "x_r",
                BLACK,
                vec![(0.0, s.reference * 1e3), (dur, s.reference * 1e3)],
            )
            .dashed(),
        ];
        let bottom =
            vec![
                Series::line("logged x − simulated x", PALE, decimate(&resid, MAX_POINTS)).width(1),
            ];
        out.push((
            format!("log{}-position", i + 1),
            Figure {
                title: format!("Experiment vs simulation: {} ({name})", l.log.origin),
                size: (1100, 820),
                panels: vec![
                    panel("position x(t)", "position x [mm]", top, (0.0, dur)),
                    panel("residual", "residual [µm]", bottom, (0.0, dur)),
                ],
            },
            format!(
                "Log {} ({name}): the logged position (dark, in front) over the simulated run (pale, behind) of scenario \"{}\" with the same controller (seed {}); below, the residual logged − simulated (RMS {} µm).",
                i + 1,
                s.name,
                l.summary.simulation_seed,
                crate::num_s(l.summary.residual_rms * 1e6)
            ),
        ));
        let u_sm = l.log.u_sm(s.plant.gravity_compensation);
        let mut e = 0.0;
        let mut e_log = vec![(0.0, 0.0)];
        for (k, u) in u_sm.iter().enumerate() {
            e += u.abs() * ts;
            e_log.push((t(k + 1), e));
        }
        let e_sim: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
            .chain(l.simulation.iter().map(|q| (q.t + ts, q.energy)))
            .collect();
        out.push((
            format!("log{}-energy", i + 1),
            Figure {
                title: format!("Control energy E(t): {} ({name})", l.log.origin),
                size: (1100, 520),
                panels: vec![panel(
                    "E(t) = ∫|u_sm| dt",
                    "E [V s]",
                    vec![
                        Series::line("simulation", pale(color), decimate(&e_sim, MAX_POINTS)).width(3),
                        Series::line("experiment", DATA, decimate(&e_log, MAX_POINTS)),
                    ],
                    (0.0, dur),
                )],
            },
            format!(
                "Log {} ({name}): the control energy of the log ({} V s at the end) and of the simulation ({} V s).",
                i + 1,
                crate::num_s(l.summary.energy),
                crate::num_s(l.summary.simulation_energy)
            ),
        ));
        let kmax = ((0.02 * l.log.rate) as usize).min(u_sm.len());
        let c_log: Vec<(f64, f64)> = (0..kmax).map(|k| (t(k), u_sm[k])).collect();
        let c_sim: Vec<(f64, f64)> = l
            .simulation
            .iter()
            .take(kmax)
            .map(|q| (q.t, q.u_sm))
            .collect();
        out.push((
            format!("log{}-control", i + 1),
            Figure {
                title: format!("Control u_sm, first 20 ms: {} ({name})", l.log.origin),
                size: (1100, 520),
                panels: vec![panel(
                    "u_sm(t)",
                    "u_sm [V]",
                    vec![
                        Series::line("simulation", pale(color), c_sim)
                            .steps()
                            .width(3),
                        Series::line("experiment", DATA, c_log).steps(),
                    ],
                    (0.0, kmax as f64 * ts),
                )],
            },
            format!(
                "Log {} ({name}): the logged control and the simulated one over the first 20 ms.",
                i + 1
            ),
        ));
    }
    out
}

fn page(title: &str, intro: &str, table: &str, figs: &[(String, String, String)]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{}</style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n{}",
        esc(title),
        crate::html::STYLE,
        esc(title),
        esc(intro),
        table
    );
    for (name, svg, caption) in figs {
        let _ = writeln!(
            h,
            "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>",
            esc(name),
            svg,
            esc(caption)
        );
    }
    h.push_str("</body></html>\n");
    h
}

fn render_write(
    dir: &Path,
    figs: Vec<(String, Figure, String)>,
) -> Result<Vec<(String, String, String)>> {
    let captions: Vec<String> = figs.iter().map(|f| f.2.clone()).collect();
    let rendered = crate::render_all(
        figs.into_iter()
            .map(|(n, f, _)| (n, crate::Fig::Line(f)))
            .collect(),
    )?;
    crate::write_rendered(dir, &rendered)?;
    Ok(rendered
        .into_iter()
        .zip(captions)
        .map(|(r, c)| (r.name, r.svg, c))
        .collect())
}

fn cell(v: Option<f64>) -> String {
    smcbench_analysis::fmt::opt(v)
}

/// Writes the replay's figures (SVG and PNG) and `report.html` to `dir`.
pub fn write_replay(dir: &Path, r: &Replay) -> Result<()> {
    ensure_dir(dir)?;
    let figs = render_write(dir, replay_figures(r))?;
    let mut t = String::from("<table id=\"metrics\"><tr><th>metric</th>");
    for (i, l) in r.logs.iter().enumerate() {
        let _ = write!(
            t,
            "<th>{}: {} ({})</th>",
            i + 1,
            esc(&l.summary.log),
            esc(&l.summary.controller)
        );
    }
    t.push_str("</tr>");
    type G = fn(&smcbench_analysis::rig::ReplaySummary) -> Option<f64>;
    let rows: [(&str, G); 11] = [
        ("energy [V s]", |s| Some(s.energy)),
        ("simulated energy [V s]", |s| Some(s.simulation_energy)),
        ("on_fraction", |s| Some(s.on_fraction)),
        ("commutations", |s| Some(s.commutations as f64)),
        ("settling_time [s]", |s| s.settling_time),
        ("simulated settling_time [s]", |s| {
            s.simulation_settling_time
        }),
        ("ss_rms [m]", |s| s.ss_rms),
        ("ss_max [m]", |s| s.ss_max),
        ("chatter_freq [rad/s]", |s| s.chatter_freq),
        ("chatter_amp [m]", |s| s.chatter_amp),
        ("residual_rms [m]", |s| Some(s.residual_rms)),
    ];
    for (name, get) in rows {
        let _ = write!(t, "<tr><td>{}</td>", esc(name));
        for l in &r.logs {
            let _ = write!(t, "<td class=\"num\">{}</td>", esc(&cell(get(&l.summary))));
        }
        t.push_str("</tr>");
    }
    t.push_str("</table>\n");
    let warnings: Vec<_> = r.warnings().collect();
    if !warnings.is_empty() {
        t.push_str("<h2>Where the logs do not fit the scenario</h2><ul id=\"warnings\">");
        for w in warnings {
            let _ = write!(t, "<li>{}</li>", esc(&w.to_string()));
        }
        t.push_str("</ul>\n");
    }
    if let Some(fs) = &r.findings {
        t.push_str("<h2>Findings from the logs</h2><ul>");
        for f in fs {
            let _ = write!(
                t,
                "<li><span class=\"{}\">{}</span> {}. {}</li>",
                crate::html::verdict(f).0,
                f.status.text(),
                f.id,
                esc(&f.title)
            );
        }
        t.push_str("</ul>\n");
    }
    t.push_str("<h2>Experiment vs simulation</h2>\n");
    let html = page(
        "smcbench replay",
        "Metrics of the logged experiments, computed by the simulator's code on the logged position and control, beside the simulated run of the scenario with the same controller.",
        &t,
        &figs,
    );
    smcbench_analysis::output::write_atomic(&dir.join("report.html"), html.as_bytes())
}

/// The fit's figures: per log i `fit{i}-position` (logged vs fitted position, window by
/// window, and the residual), then `fit-residual-spectrum` (amplitude density of each log's
/// residual with the white level σ̂·√(2/f_s)) and `fit-residual-histogram` (all residuals
/// with the fitted normal).
pub fn identify_figures(id: &Identification) -> Vec<(String, Figure, String)> {
    let mut out = Vec::new();
    let blue = RGBColor(31, 119, 180);
    for (i, f) in id.fits.iter().enumerate() {
        let ts = 1.0 / f.rate;
        let dur = f.measured.len() as f64 * ts;
        let pts = |v: &[f64], s: f64| -> Vec<(f64, f64)> {
            v.iter()
                .enumerate()
                .map(|(k, x)| (k as f64 * ts, x * s))
                .collect()
        };
        let resid: Vec<f64> = f
            .measured
            .iter()
            .zip(&f.fitted)
            .map(|(a, b)| a - b)
            .collect();
        out.push((
            format!("fit{}-position", i + 1),
            Figure {
                title: format!("Identification fit: {}", f.log),
                size: (1100, 820),
                panels: vec![
                    panel(
                        "measured and fitted position",
                        "position x [mm]",
                        vec![
                            Series::line("fitted (identified plant, window by window)", pale(blue), decimate(&pts(&f.fitted, 1e3), MAX_POINTS)).width(3),
                            Series::line("measured", DATA, decimate(&pts(&f.measured, 1e3), MAX_POINTS)).width(1),
                        ],
                        (0.0, dur),
                    ),
                    panel(
                        "residual measured − fitted",
                        "residual [µm]",
                        vec![Series::line("residual", PALE, decimate(&pts(&resid, 1e6), MAX_POINTS)).width(1)],
                        (0.0, dur),
                    ),
                ],
            },
            format!(
                "Log {}: the logged position (dark, in front) and the identified plant (pale, behind) driven by the logged input from each window's fitted initial state; residual RMS {} µm.",
                i + 1,
                crate::num_s(f.residual_rms * 1e6)
            ),
        ));
    }
    let mut spec = Vec::new();
    let mut fmax: f64 = 1.0;
    for (i, f) in id.fits.iter().enumerate() {
        let pts: Vec<(f64, f64)> = f
            .spectrum
            .iter()
            .skip(1)
            .map(|(h, a)| (*h, a * 1e6))
            .collect();
        fmax = fmax.max(f.rate / 2.0);
        spec.push(
            Series::line(&format!("log {}", i + 1), controller_color("", i + 2), pts).width(1),
        );
    }
    if let Some(f) = id.fits.first() {
        let white = id.residual_rms * (2.0 / f.rate).sqrt() * 1e6;
        spec.push(
            Series::line(
                "white noise of the residual RMS",
                BLACK,
                vec![(0.0, white), (fmax, white)],
            )
            .dashed(),
        );
    }
    out.push((
        "fit-residual-spectrum".into(),
        Figure {
            title: "Residual spectrum".into(),
            size: (1100, 520),
            panels: vec![Panel {
                title: "amplitude density of the residual (Welch, Hann, 1024 samples)".into(),
                x_label: "frequency [Hz]".into(),
                y_label: "amplitude density [µm/√Hz]".into(),
                series: spec,
                y_range: None,
                x_range: Some((0.0, fmax)),
                legend: SeriesLabelPosition::UpperRight,
            }],
        },
        "A flat spectrum at the white level means the model leaves only sensor noise; lines or a rise at low frequency show unmodelled dynamics.".into(),
    ));
    let all: Vec<f64> = id
        .fits
        .iter()
        .flat_map(|f| f.measured.iter().zip(&f.fitted).map(|(a, b)| (a - b) * 1e6))
        .collect();
    let (mean, sigma) = crate::figures::mean_std(&all);
    let lo = -4.0 * sigma.max(1e-9);
    let hist = crate::figures::histogram(&all, lo, -lo, 40);
    let mut bars = vec![(lo, 0.0)];
    for &(a, b, d) in &hist {
        bars.push((a, d));
        bars.push((b, d));
    }
    bars.push((-lo, 0.0));
    let sg = sigma.max(1e-12);
    let pdf: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let x = lo - 2.0 * lo * k as f64 / 200.0;
            let z = (x - mean) / sg;
            (
                x,
                (-0.5 * z * z).exp() / (sg * (2.0 * std::f64::consts::PI).sqrt()),
            )
        })
        .collect();
    let top = crate::figures::density_headroom(&hist, &pdf);
    out.push((
        "fit-residual-histogram".into(),
        Figure {
            title: "Residual histogram".into(),
            size: (1100, 520),
            panels: vec![Panel {
                title: "residual measured − fitted: histogram and fitted normal".into(),
                x_label: "residual [µm]".into(),
                y_label: "density [1/µm]".into(),
                series: vec![
                    Series::polygon(&format!("residual, {} samples", all.len()), PALE, bars),
                    Series::line(
                        &format!("fitted N(μ̂, σ̂²): {}", crate::figures::normal_fit_text(mean, sigma, "µm")),
                        RGBColor(214, 39, 40),
                        pdf,
                    ),
                ],
                y_range: Some((0.0, top)),
                x_range: Some((lo, -lo)),
                legend: SeriesLabelPosition::UpperRight,
            }],
        },
        "The residuals of every log as a histogram against the fitted normal N(μ̂, σ̂²), μ̂ and σ̂ in µm as the legend gives them: with the right model and white sensor noise the residual is normal with the sensor's standard deviation.".into(),
    ));
    out
}

/// Writes the fit's figures and `report.html` (parameter table with 99 % intervals and the
/// warnings) to `dir`.
pub fn write_identify(dir: &Path, id: &Identification) -> Result<()> {
    ensure_dir(dir)?;
    let figs = render_write(dir, identify_figures(id))?;
    let mut t = String::from(
        "<table id=\"parameters\"><tr><th>parameter</th><th>unit</th><th>initial</th><th>estimate</th><th>standard error</th><th>99 % interval</th><th>determined</th></tr>",
    );
    for p in &id.parameters {
        let ci = p
            .ci99
            .map(|[a, b]| format!("[{}, {}]", crate::num_s(a), crate::num_s(b)))
            .unwrap_or_else(|| "—".into());
        let _ = write!(
            t,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            esc(p.name),
            esc(p.unit),
            crate::num_s(p.initial),
            crate::num_s(p.value),
            esc(&cell(p.std_error)),
            esc(&ci),
            esc(&if p.fixed {
                "held".to_string()
            } else if p.determined {
                "yes".to_string()
            } else {
                format!("no: {}", p.note.clone().unwrap_or_default())
            })
        );
    }
    t.push_str("</table>\n");
    if !id.cogging_period_search.is_empty() {
        let _ = write!(
            t,
            "<p>Cogging period searched: {} m has the smallest residual RMS ({}).</p>",
            crate::num_s(id.cogging_period),
            id.cogging_period_search
                .iter()
                .map(|(p, r)| format!("{} m: {} µm", crate::num_s(*p), crate::num_s(r * 1e6)))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !id.undetermined.is_empty() {
        let _ = write!(
            t,
            "<p id=\"undetermined\"><strong>Not determined by the data: {}.</strong> identify writes identified.toml only when every fitted parameter is determined (or when asked to write it anyway, and then it names them in the file).</p>",
            esc(&id.undetermined.join(", "))
        );
    }
    if !id.warnings.is_empty() {
        t.push_str("<h2>What the data do not determine</h2><ul>");
        for w in &id.warnings {
            let _ = write!(t, "<li>{}</li>", esc(w));
        }
        t.push_str("</ul>\n");
    }
    let _ = writeln!(
        t,
        "<p class=\"muted\">mass m = {} kg (given); {} residuals in {} windows, {} fitted values, residual RMS {} µm (the logs' noise floor: {} µm); {} optimizer evaluations ({}).</p><h2>Fit</h2>",
        crate::num_s(id.mass),
        id.samples,
        id.windows,
        id.fitted_values,
        crate::num_s(id.residual_rms * 1e6),
        crate::num_s(id.noise_floor * 1e6),
        id.evaluations,
        esc(&id.termination)
    );
    let html = page(
        "smcbench identify",
        "Output-error least squares: the simulator's plant driven by the logged input over windows (multiple shooting), the identified parameters with standard errors from the Jacobian.",
        &t,
        &figs,
    );
    smcbench_analysis::output::write_atomic(&dir.join("report.html"), html.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replay_draws_the_measured_data_in_front_of_the_simulation() {
        use smcbench_analysis::rig::log::{Log, LogFormat};
        use smcbench_sim::{ControllerKind, Engine, ValidScenario};
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.1;
        s.metrics.steady_from = 0.05;
        let v = s.clone().validate().unwrap();
        let mut trace = Vec::new();
        Engine::new(&v, ControllerKind::Tsm)
            .unwrap()
            .run(v.seed, &mut trace);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        smcbench_analysis::trace::write_trace(&path, v.seed, &trace).unwrap();
        let log = Log::read(&path, &LogFormat::default()).unwrap();
        let r =
            smcbench_analysis::rig::replay(vec![log], &s, &[Some(ControllerKind::Tsm)]).unwrap();
        let figs = replay_figures(&r);
        assert_eq!(figs.len(), 3);
        for (name, f, caption) in &figs {
            let series = &f.panels[0].series;
            let at = |w: &str| series.iter().position(|l| l.name.starts_with(w)).unwrap();
            // drawn in order: the experiment after (in front of) the simulation, in a dark
            // colour, not a pale one
            assert!(at("experiment") > at("simulation"), "{name}");
            assert_eq!(series[at("experiment")].color, DATA, "{name}");
            assert!(f.title.contains("(TSM)"), "{}", f.title);
            assert!(!caption.contains("(pale) over"), "{caption}");
        }
    }
}
