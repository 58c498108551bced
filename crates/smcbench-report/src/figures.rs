//! The benchmark's figures, built from kept traces (the paper's Fig. 5 and two more).

use smcbench_core::Surface;
use smcbench_sim::{Metrics, Sample, Scenario};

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

const MAX_POINTS: usize = 3000;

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
            r.name,
            controller_color(r.name, i),
            decimate(&pts, MAX_POINTS),
        ),
        i,
        n,
    )
}

/// Fig. 5a: x(t) of every run with x_r, and a zoom on the steady-state error.
pub fn position(s: &Scenario, runs: &[RunView], seed: u64) -> Figure {
    let mut top: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| series(i, runs.len(), r, |q| (q.t, q.x * 1e3)))
        .collect();
    top.push(
        Series::line(
            "x_r",
            plotters::style::RGBColor(0, 0, 0),
            vec![(0.0, s.reference * 1e3), (s.duration, s.reference * 1e3)],
        )
        .dashed(),
    );
    let t0 = s.metrics.steady_from;
    let mut zoom: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let pts: Vec<(f64, f64)> = r
                .trace
                .iter()
                .filter(|q| q.t >= t0)
                .map(|q| (q.t, (q.x - s.reference) * 1e6))
                .collect();
            styled(
                Series::line(
                    r.name,
                    controller_color(r.name, i),
                    decimate(&pts, MAX_POINTS),
                ),
                i,
                runs.len(),
            )
        })
        .collect();
    let sn = s.sensor.noise_std * 1e6;
    if sn > 0.0 {
        let grey = plotters::style::RGBColor(120, 120, 120);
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
        title: format!("Position response, scenario \"{}\", seed {seed}", s.name),
        size: (1100, 820),
        panels: vec![
            Panel {
                title: "x(t), true position".into(),
                x_label: "time t [s]".into(),
                y_label: "position x [mm]".into(),
                series: top,
                y_range: None,
                x_range: Some((0.0, s.duration)),
                legend: SeriesLabelPosition::LowerRight,
            },
            Panel {
                title: format!("steady state from t = {t0} s: true error"),
                x_label: "time t [s]".into(),
                y_label: "x − x_r [µm]".into(),
                series: zoom,
                y_range: None,
                x_range: Some((t0, s.duration)),
                legend: SeriesLabelPosition::UpperRight,
            },
        ],
    }
}

/// Fig. 5b: E(t) = ∫|u_sm| dt of every run.
pub fn energy(s: &Scenario, runs: &[RunView], seed: u64) -> Figure {
    let series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| series(i, runs.len(), r, |q| (q.t, q.energy)))
        .collect();
    Figure {
        title: format!("Control energy E(t), scenario \"{}\", seed {seed}", s.name),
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
                title: format!("{}: u_sm over [{lo:.3}, {hi:.3}] s", r.name),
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
        title: format!(
            "Sliding-mode control u_sm, scenario \"{}\", seed {seed}",
            s.name
        ),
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
        title: format!("Phase plane, scenario \"{}\", seed {seed}", s.name),
        size: (1100, 720),
        panels: vec![Panel {
            title: "true state (x − x_r, ẋ) and the switching surface".into(),
            x_label: "error x − x_r [mm]".into(),
            y_label: "velocity ẋ [mm/s]".into(),
            series,
            y_range: Some((-vmax * 1e3, vmax * 1e3)),
            x_range: Some((e_lo - pad, e_hi + pad)),
            legend: SeriesLabelPosition::LowerLeft,
        }],
    }
}

/// The caption of a compare figure (for the report and the docs).
pub fn caption(name: &str) -> &'static str {
    match name {
        "position" => "Position response x(t) of both controllers with the reference x_r, and the steady-state error with ±σ_n (cf. the paper's Fig. 5a).",
        "energy" => "Control energy E(t) = ∫|u_sm| dt of the sliding-mode part u_sm only (eq. (32); cf. the paper's Fig. 5b); energy_total, with the feed-forward u_gr, is explained under the metrics.",
        "control" => "The sliding-mode control u_sm over a short window: TSM switches between ±U, ES-SOSMC between −U, 0 and U.",
        "phase" => "The true state (x − x_r, ẋ) of both runs and the switching surface σ = 0.",
        _ => "",
    }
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
}
