//! The benchmark's figures, built from kept traces: the paper's Fig. 5 (the noisy signals),
//! Fig. 6 (the position and energy responses), and two more.

use smcbench_core::Surface;
use smcbench_sim::{ControllerKind, Metrics, Sample, Scenario};

use plotters::chart::SeriesLabelPosition;

use crate::plot::{controller_color, decimate, Figure, Marker, Panel, Series};

/// One controller's run, as the figures need it.
pub struct RunView<'a> {
    /// Controller name.
    pub name: &'a str,
    /// Every sample.
    pub trace: &'a [Sample],
    /// Its metrics.
    pub metrics: &'a Metrics,
}

impl<'a> RunView<'a> {
    /// Every controller's run of a comparison (its first seed, with traces).
    pub fn all(c: &'a smcbench_analysis::Comparison) -> Vec<Self> {
        c.summary
            .controllers
            .iter()
            .zip(&c.traces)
            .zip(&c.metrics)
            .map(|((name, trace), metrics)| RunView {
                name,
                trace,
                metrics,
            })
            .collect()
    }
}

const MAX_POINTS: usize = 3000;

/// The name a controller has in the paper and in figure text: "TSM", "ES-SOSMC",
/// "twisting", … for a built-in kind (its id `tsm`, `es-sosmc`, …), the id itself for a
/// custom controller.
pub fn display_name(id: &str) -> String {
    match ControllerKind::parse(id) {
        Some(ControllerKind::Tsm) => "TSM".into(),
        Some(ControllerKind::Sosmc) => "SOSMC".into(),
        Some(ControllerKind::EsSosmc) => "ES-SOSMC".into(),
        Some(ControllerKind::Twisting) => "twisting".into(),
        Some(ControllerKind::SuperTwisting) => "super-twisting".into(),
        Some(ControllerKind::Smc1) => "first-order SMC".into(),
        Some(ControllerKind::Pd) => "PD".into(),
        None => id.into(),
    }
}

/// A figure title: `what`, with the scenario's name when it is not the default scenario
/// (the caption names it), and the seed.
pub fn figure_title(what: &str, s: &Scenario, seed: u64) -> String {
    if s.name == Scenario::paper_default().name {
        format!("{what}, seed {seed}")
    } else {
        format!("{what}, scenario \"{}\", seed {seed}", s.name)
    }
}

/// The most controllers told apart by colour alone; with more, each line also gets a dash
/// pattern and a marker ([`styled`]).
pub const COLOUR_ONLY_UP_TO: usize = 2;

/// Controller `i` of `n`'s line: its colour, and with more than [`COLOUR_ONLY_UP_TO`]
/// controllers a dash pattern and a marker of its own, so that lines on top of each other
/// (TSM, SOSMC and SMC1 all have E(t) = U·t) stay apart in print and for colour-blind readers.
pub fn styled(s: Series, i: usize, n: usize) -> Series {
    if n <= COLOUR_ONLY_UP_TO {
        return s;
    }
    let s = s.marked(Marker::ALL[i % Marker::ALL.len()]);
    match i % 3 {
        0 => s,
        1 => s.dash_pattern(10, 4),
        _ => s.dash_pattern(3, 3),
    }
}

fn series(i: usize, n: usize, r: &RunView, f: impl Fn(&Sample) -> (f64, f64)) -> Series {
    let pts: Vec<(f64, f64)> = r.trace.iter().map(f).collect();
    styled(
        Series::line(
            &display_name(r.name),
            controller_color(r.name, i),
            decimate(&pts, MAX_POINTS),
        ),
        i,
        n,
    )
}

/// The paper's Fig. 6a: x(t) of every run with x_r and its settling time, and a zoom on the
/// steady-state error with the ±1 % settling band (shaded: on the full axis it is thinner
/// than the x_r line) and ±σ_n; with `measured` the measured position x_meas of every run
/// too, thin and pale behind the true one (what the controller saw: the true position plus
/// the sensor noise).
pub fn position(s: &Scenario, runs: &[RunView], seed: u64, measured: bool) -> Figure {
    // x_meas of every run, thin and pale, drawn first (behind the true position)
    let measured_series = |from: f64, f: &dyn Fn(&Sample) -> f64, what: &str| -> Vec<Series> {
        if !measured {
            return Vec::new();
        }
        runs.iter()
            .enumerate()
            .map(|(i, r)| {
                let plotters::style::RGBColor(red, green, blue) = controller_color(r.name, i);
                let pale = |c: u8| ((u16::from(c) + 2 * 255) / 3) as u8;
                let pts: Vec<(f64, f64)> = r
                    .trace
                    .iter()
                    .filter(|q| q.t >= from)
                    .map(|q| (q.t, f(q)))
                    .collect();
                Series::line(
                    &format!("{} {what} (measured)", display_name(r.name)),
                    plotters::style::RGBColor(pale(red), pale(green), pale(blue)),
                    decimate(&pts, MAX_POINTS),
                )
                .width(1)
            })
            .collect()
    };
    let mut top = measured_series(0.0, &|q| q.x_meas * 1e3, "x_meas");
    // each controller's line names its settling time (the dotted line at it is unnamed)
    top.extend(runs.iter().enumerate().map(|(i, r)| {
        let mut l = series(i, runs.len(), r, |q| (q.t, q.x * 1e3));
        if let Some(ts) = r.metrics.settling_time {
            l.name = format!("{}, settles at {} s", l.name, crate::num_s(ts));
        }
        l
    }));
    top.push(
        Series::line(
            "x_r",
            plotters::style::RGBColor(0, 0, 0),
            vec![(0.0, s.reference * 1e3), (s.duration, s.reference * 1e3)],
        )
        .dashed(),
    );
    let grey = plotters::style::RGBColor(120, 120, 120);
    let r_mm = s.reference * 1e3;
    for (i, r) in runs.iter().enumerate() {
        if let Some(ts) = r.metrics.settling_time {
            top.push(
                Series::line("", controller_color(r.name, i), vec![(ts, 0.0), (ts, r_mm)])
                    .dash_pattern(2, 4),
            );
        }
    }
    let t0 = s.metrics.steady_from;
    // the settling band x_r ± band·|x_r − x0|, in µm about x_r, shaded behind everything
    let band = s.metrics.band * (s.reference - s.plant.x0).abs() * 1e6;
    let mut zoom = vec![Series::polygon(
        &s.plant.kind.label(&format!(
            "±{} % settling band (x_r ± {} µm)",
            crate::num_s(s.metrics.band * 100.0),
            crate::num_s(band)
        )),
        plotters::style::RGBColor(160, 160, 160),
        vec![
            (t0, -band),
            (s.duration, -band),
            (s.duration, band),
            (t0, band),
        ],
    )];
    zoom.extend(measured_series(
        t0,
        &|q| (q.x_meas - s.reference) * 1e6,
        "x_meas − x_r",
    ));
    zoom.extend(runs.iter().enumerate().map(|(i, r)| {
        let pts: Vec<(f64, f64)> = r
            .trace
            .iter()
            .filter(|q| q.t >= t0)
            .map(|q| (q.t, (q.x - s.reference) * 1e6))
            .collect();
        styled(
            Series::line(
                &display_name(r.name),
                controller_color(r.name, i),
                decimate(&pts, MAX_POINTS),
            ),
            i,
            runs.len(),
        )
    }));
    let sn = s.sensor.noise_std * 1e6;
    if sn > 0.0 {
        zoom.push(
            Series::line(
                "±σ_n (sensor noise)",
                grey,
                vec![(t0, sn), (s.duration, sn)],
            )
            .dashed(),
        );
        zoom.push(Series::line("", grey, vec![(t0, -sn), (s.duration, -sn)]).dashed());
    }
    Figure {
        title: figure_title("Position response", s, seed),
        size: (1100, 820),
        panels: vec![
            Panel {
                title: if measured {
                    "x(t), true and measured position".into()
                } else {
                    "x(t), true position".into()
                },
                x_label: "time t [s]".into(),
                y_label: s.plant.kind.label("position x [mm]"),
                series: top,
                y_range: None,
                x_range: Some((0.0, s.duration)),
                legend: SeriesLabelPosition::LowerRight,
            },
            Panel {
                title: if measured {
                    format!("steady state from t = {t0} s: true and measured error")
                } else {
                    format!("steady state from t = {t0} s: true error")
                },
                x_label: "time t [s]".into(),
                y_label: s.plant.kind.label("x − x_r [µm]"),
                series: zoom,
                y_range: None,
                x_range: Some((t0, s.duration)),
                legend: SeriesLabelPosition::UpperRight,
            },
        ],
    }
}

/// The paper's Fig. 6b: E(t) = ∫|u_sm| dt of every run.
pub fn energy(s: &Scenario, runs: &[RunView], seed: u64) -> Figure {
    let mut series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| series(i, runs.len(), r, |q| (q.t, q.energy)))
        .collect();
    series.extend(energy_gaps(runs));
    Figure {
        title: figure_title("Control energy E(t)", s, seed),
        size: (1100, 520),
        panels: vec![Panel {
            title: "E(t) = ∫|u_sm| dt".into(),
            x_label: "time t [s]".into(),
            y_label: "E [V·s]".into(),
            series,
            y_range: None,
            x_range: Some((0.0, s.duration)),
            legend: SeriesLabelPosition::UpperLeft,
        }],
    }
}

/// E of `r` at time `t` (the last sample at or before it).
fn energy_at(r: &RunView, t: f64) -> Option<f64> {
    r.trace
        .iter()
        .take_while(|q| q.t <= t + 1e-12)
        .last()
        .map(|q| q.energy)
}

/// Finding 4 on the energy figure: the TSM − ES-SOSMC gap at the later settling time and at
/// T, each a vertical bar between the two curves (none without both controllers).
pub fn energy_gaps(runs: &[RunView]) -> Vec<Series> {
    let find = |n: &str| runs.iter().find(|r| r.name == n);
    let (Some(tsm), Some(es)) = (find("tsm"), find("es-sosmc")) else {
        return Vec::new();
    };
    let end = tsm.trace.last().map_or(0.0, |q| q.t);
    let later = match (tsm.metrics.settling_time, es.metrics.settling_time) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let black = plotters::style::RGBColor(0, 0, 0);
    let mut out = Vec::new();
    for (t, at) in [(later, "the later settling time"), (Some(end), "T")] {
        let Some(t) = t else { continue };
        let (Some(a), Some(b)) = (energy_at(tsm, t), energy_at(es, t)) else {
            continue;
        };
        out.push(Series::points(
            &if at == "T" {
                format!("gap {} V·s at T", crate::num_s(a - b))
            } else {
                format!(
                    "gap {} V·s at {at} ({} s)",
                    crate::num_s(a - b),
                    crate::num_s(t)
                )
            },
            black,
            vec![(t, a), (t, b)],
            if at == "T" {
                Marker::Square
            } else {
                Marker::Diamond
            },
        ));
        out.push(Series::line("", black, vec![(t, a), (t, b)]));
    }
    out
}

/// The paper's Fig. 5: the measured-position noise as a histogram against the fitted normal
/// N(μ̂, σ̂²) (μ̂ and σ̂ in µm, the axis's unit, in the legend), and the estimated velocity w
/// against the true ẋ during the transient, from the first run (every run of a comparison
/// has the same noise).
pub fn noise(s: &Scenario, runs: &[RunView], seed: u64) -> Figure {
    let first = runs.first();
    let e: Vec<f64> = first
        .map(|r| r.trace.iter().map(|q| (q.x_meas - q.x) * 1e6).collect())
        .unwrap_or_default();
    let (mean, sigma) = mean_std(&e);
    let lo = -4.0 * sigma.max(1e-9);
    let hi = -lo;
    let hist = histogram(&e, lo, hi, 40);
    let mut bars = vec![(lo, 0.0)];
    for &(a, b, d) in &hist {
        bars.push((a, d));
        bars.push((b, d));
    }
    bars.push((hi, 0.0));
    let pdf: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let x = lo + (hi - lo) * k as f64 / 200.0;
            let z = (x - mean) / sigma.max(1e-12);
            (
                x,
                (-0.5 * z * z).exp() / (sigma.max(1e-12) * (2.0 * std::f64::consts::PI).sqrt()),
            )
        })
        .collect();
    // the density axis reaches 1.4 × the highest bar or the pdf's peak: room at the top
    // for the legend, clear of the histogram
    let headroom = density_headroom(&hist, &pdf);
    let grey = plotters::style::RGBColor(120, 120, 120);
    let red = plotters::style::RGBColor(214, 39, 40);
    let top = vec![
        Series::polygon(&format!("x_meas − x, {} samples", e.len()), grey, bars),
        Series::line(
            &s.plant.kind.label(&format!(
                "fitted N(μ̂, σ̂²): {} (σ_n = {} µm)",
                normal_fit_text(mean, sigma, "µm"),
                crate::num_s(s.sensor.noise_std * 1e6)
            )),
            red,
            pdf,
        ),
    ];
    // the transient: up to twice the later settling time (or T/3)
    let t_end = runs
        .iter()
        .filter_map(|r| r.metrics.settling_time)
        .fold(0.0, f64::max);
    let t_end = if t_end > 0.0 {
        (2.0 * t_end).min(s.duration)
    } else {
        s.duration / 3.0
    };
    let mut bottom = Vec::new();
    if let Some(r) = first {
        let part: Vec<&smcbench_sim::Sample> = r.trace.iter().filter(|q| q.t <= t_end).collect();
        let color = controller_color(r.name, 0);
        bottom.push(
            Series::line(
                &format!("estimated w ({})", display_name(r.name)),
                color,
                decimate(
                    &part.iter().map(|q| (q.t, q.w * 1e3)).collect::<Vec<_>>(),
                    MAX_POINTS,
                ),
            )
            .width(1),
        );
        bottom.push(
            Series::line(
                "true ẋ",
                plotters::style::RGBColor(0, 0, 0),
                decimate(
                    &part.iter().map(|q| (q.t, q.xdot * 1e3)).collect::<Vec<_>>(),
                    MAX_POINTS,
                ),
            )
            .dashed(),
        );
    }
    Figure {
        title: figure_title("Sensor noise and velocity estimate", s, seed),
        size: (1100, 820),
        panels: vec![
            Panel {
                title: "measured-position noise x_meas − x: histogram and fitted normal".into(),
                x_label: s.plant.kind.label("x_meas − x [µm]"),
                y_label: s.plant.kind.label("density [1/µm]"),
                series: top,
                y_range: Some((0.0, headroom)),
                x_range: Some((lo, hi)),
                legend: SeriesLabelPosition::UpperRight,
            },
            Panel {
                title: format!(
                    "velocity during the transient, t ≤ {} s",
                    crate::num_s(t_end)
                ),
                x_label: "time t [s]".into(),
                y_label: s.plant.kind.label("velocity [mm/s]"),
                series: bottom,
                y_range: None,
                x_range: Some((0.0, t_end)),
                legend: SeriesLabelPosition::UpperRight,
            },
        ],
    }
}

/// The top of a density axis: 1.4 × the highest bar of `hist` or point of `pdf` (room for
/// the legend above the histogram), 1 when both are empty or zero.
pub fn density_headroom(hist: &[(f64, f64, f64)], pdf: &[(f64, f64)]) -> f64 {
    let peak = hist
        .iter()
        .map(|h| h.2)
        .chain(pdf.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if peak > 0.0 {
        1.4 * peak
    } else {
        1.0
    }
}

/// The fitted normal's parameters with their unit: "μ̂ = −0.3156 µm, σ̂ = 45.68 µm".
pub fn normal_fit_text(mean: f64, sigma: f64, unit: &str) -> String {
    format!(
        "μ̂ = {} {unit}, σ̂ = {} {unit}",
        crate::num_s(mean).replace('-', "−"),
        crate::num_s(sigma)
    )
}

/// Mean and sample standard deviation of `v` ((0, 0) when empty).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// The density histogram of `v` over [lo, hi] in `bins` equal bins: (from, to, density),
/// density = count / (N · width) with N all the values (so it integrates to the share
/// inside [lo, hi]).
pub fn histogram(v: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<(f64, f64, f64)> {
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    for &x in v {
        if x >= lo && x < hi {
            counts[(((x - lo) / w) as usize).min(bins - 1)] += 1;
        }
    }
    let n = v.len().max(1) as f64;
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            (
                lo + w * k as f64,
                lo + w * (k + 1) as f64,
                c as f64 / (n * w),
            )
        })
        .collect()
}

/// The window of the control figure: 20 ms around the last settling time (or T/3).
pub fn control_window(s: &Scenario, runs: &[RunView]) -> (f64, f64) {
    let center = runs
        .iter()
        .filter_map(|r| r.metrics.settling_time)
        .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.max(t))))
        .unwrap_or(s.duration / 3.0);
    let half = 0.01f64.min(s.duration / 2.0);
    let lo = (center - half).clamp(0.0, (s.duration - 2.0 * half).max(0.0));
    (lo, lo + 2.0 * half)
}

/// u_sm of every run over a short window, one panel each, where the {−U, 0, U} pattern shows.
pub fn control(s: &Scenario, runs: &[RunView], seed: u64) -> Figure {
    let (lo, hi) = control_window(s, runs);
    let u = s.controller.amplitude;
    let panels = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let pts: Vec<(f64, f64)> = r
                .trace
                .iter()
                .filter(|q| q.t >= lo && q.t <= hi)
                .map(|q| (q.t, q.u_sm))
                .collect();
            Panel {
                title: format!("{}: u_sm over [{lo:.3}, {hi:.3}] s", display_name(r.name)),
                x_label: "time t [s]".into(),
                y_label: "u_sm [V]".into(),
                // no legend: the panel's title names the controller, and a legend box
                // would cover the ±U pattern (the signal spans the whole panel)
                series: vec![Series::line("", controller_color(r.name, i), pts).steps()],
                y_range: Some((-1.25 * u, 1.25 * u)),
                x_range: Some((lo, hi)),
                legend: SeriesLabelPosition::UpperRight,
            }
        })
        .collect();
    Figure {
        title: figure_title("Sliding-mode control u_sm", s, seed),
        size: (1100, 300 + 260 * runs.len() as u32),
        panels,
    }
}

/// The (e, ẋ) phase plane with the switching surface σ = 0 and every trajectory.
pub fn phase(s: &Scenario, runs: &[RunView], seed: u64, surface: Surface) -> Figure {
    let mut series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            series(i, runs.len(), r, |q| {
                ((q.x - s.reference) * 1e3, q.xdot * 1e3)
            })
        })
        .collect();
    let vmax = runs
        .iter()
        .flat_map(|r| r.trace.iter().map(|q| q.xdot.abs()))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    let curve: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let w = -vmax + 2.0 * vmax * i as f64 / 400.0;
            // σ(e, w) = 0 solved for e: e = −(σ(0, w))
            (-surface.eval(0.0, w) * 1e3, w * 1e3)
        })
        .collect();
    series.push(
        Series::line(
            "switching surface σ = 0",
            plotters::style::RGBColor(0, 0, 0),
            curve,
        )
        .dashed(),
    );
    let e_lo = runs
        .iter()
        .flat_map(|r| r.trace.iter().map(|q| q.x - s.reference))
        .fold(0.0, f64::min)
        * 1e3;
    let e_hi = runs
        .iter()
        .flat_map(|r| r.trace.iter().map(|q| q.x - s.reference))
        .fold(0.0, f64::max)
        * 1e3;
    let pad = 0.05 * (e_hi - e_lo).max(1e-6);
    Figure {
        title: figure_title("Phase plane", s, seed),
        size: (1100, 720),
        panels: vec![Panel {
            title: "true state (x − x_r, ẋ) and the switching surface".into(),
            x_label: s.plant.kind.label("error x − x_r [mm]"),
            y_label: s.plant.kind.label("velocity ẋ [mm/s]"),
            series,
            y_range: Some((-vmax * 1e3, vmax * 1e3)),
            x_range: Some((e_lo - pad, e_hi + pad)),
            legend: SeriesLabelPosition::LowerLeft,
        }],
    }
}

/// The caption of a compare figure (for the report and the docs); the paper's figure
/// numbers: Fig. 5 the noisy signals, Fig. 6a/6b the responses.
pub fn caption(name: &str) -> &'static str {
    match name {
        "position" => "Position response x(t) of every controller with the reference x_r and each settling time, and the steady-state error with the ±1 % settling band (shaded) and ±σ_n (cf. the paper's Fig. 6a).",
        "energy" => "Control energy E(t) = ∫|u_sm| dt of the sliding-mode part u_sm only (eq. (32); cf. the paper's Fig. 6b), with the TSM − ES-SOSMC gap at the later settling time and at T (finding 4); energy_total, with the feed-forward u_gr, is explained under the metrics.",
        "control" => "The sliding-mode control u_sm over a short window: TSM switches between ±U, ES-SOSMC between −U, 0 and U.",
        "phase" => "The true state (x − x_r, ẋ) of every run and the switching surface σ = 0.",
        "noise" => "The measured-position noise x_meas − x as a histogram against the fitted normal N(μ̂, σ̂²), μ̂ and σ̂ in µm as the legend gives them, and the estimated velocity w against the true ẋ during the transient (cf. the paper's Fig. 5).",
        _ => "",
    }
}

/// [`caption`] with the run it shows: the scenario (which the figure's title names only
/// when it is not the default) and the seed.
pub fn figure_caption(name: &str, s: &Scenario, seed: u64) -> String {
    format!("{} Scenario \"{}\", seed {seed}.", caption(name), s.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::style::RGBColor;

    #[test]
    fn six_controllers_differ_by_more_than_colour() {
        let line = || Series::line("c", RGBColor(0, 0, 0), vec![(0.0, 0.0)]);
        let looks: Vec<(bool, (u32, u32), Option<Marker>)> = (0..6)
            .map(|i| styled(line(), i, 6))
            .map(|s| (s.dashed, s.dash, s.marker))
            .collect();
        for (i, a) in looks.iter().enumerate() {
            assert!(a.2.is_some());
            assert!(looks[i + 1..].iter().all(|b| b != a), "{looks:?}");
        }
        // two controllers stay plain lines, told apart by colour
        let two = styled(line(), 1, 2);
        assert!(!two.dashed && two.marker.is_none());
    }

    #[test]
    fn a_histogram_integrates_to_the_share_inside_its_range() {
        let v: Vec<f64> = (0..1000).map(|k| k as f64 / 100.0).collect(); // 0 … 9.99, 50 per 0.5
        let h = histogram(&v, 0.0, 5.0, 10);
        let area: f64 = h.iter().map(|&(a, b, d)| (b - a) * d).sum();
        assert!((area - 0.5).abs() < 1e-12, "{area}");
        assert!(h.iter().all(|&(_, _, d)| (d - 0.1).abs() < 1e-12), "{h:?}");
        assert_eq!(mean_std(&[1.0, 3.0]), (2.0, 2f64.sqrt()));
    }

    #[test]
    fn the_figures_show_finding_4s_gaps_and_the_sensor_noise() {
        use smcbench_analysis::compare::{compare, CompareOptions};
        use smcbench_sim::{ControllerKind, ValidScenario};
        let s = ValidScenario::paper_default();
        let c = compare(
            &s,
            &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
            &CompareOptions {
                robustness: false,
                ..Default::default()
            },
        )
        .unwrap();
        let views = RunView::all(&c);
        // the energy figure marks the gaps finding 4 compares
        let f4 = c.summary.findings.iter().find(|f| f.id == 4).unwrap();
        let value = |k: &str| f4.values.iter().find(|(n, _)| *n == k).unwrap().1.unwrap();
        let names: Vec<String> = energy_gaps(&views).into_iter().map(|s| s.name).collect();
        for (key, at) in [("gap_at_settling", "settling"), ("gap_at_end", "at T")] {
            let label = format!("gap {} V·s", crate::num_s(value(key)));
            assert!(
                names
                    .iter()
                    .any(|n| n.starts_with(&label) && n.contains(at)),
                "{label} not in {names:?}"
            );
        }
        // Fig. 5: the fitted σ̂ of x_meas − x is the scenario's σ_n (10,000 samples)
        let e: Vec<f64> = c.traces[0].iter().map(|q| q.x_meas - q.x).collect();
        let (_, sigma) = mean_std(&e);
        let sn = s.sensor.noise_std;
        assert!((sigma - sn).abs() < 0.05 * sn, "{sigma} vs {sn}");
        let fig = noise(&s, &views, 1);
        assert!(fig.panels[0].series[1]
            .name
            .contains(&format!("σ̂ = {} µm", crate::num_s(sigma * 1e6))));
        // and the position figure the settling times
        let pos = position(&s, &views, 1, false);
        let ts = views[0].metrics.settling_time.unwrap();
        assert!(pos.panels[0]
            .series
            .iter()
            .any(|l| l.name == format!("TSM, settles at {} s", crate::num_s(ts))));
    }
}
