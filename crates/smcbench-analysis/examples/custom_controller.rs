//! Your own controller in the benchmark: a boundary-layer saturated sliding-mode law,
//! u_sm = −U·sat(σ/φ) on the paper's terminal surface, written here outside the crates against
//! the core `Controller` trait, and compared with TSM and ES-SOSMC on the paper's scenario
//! through the library. Prints each controller's energy and the paper's findings as JSON.
//!
//! `cargo run --release -p smcbench-analysis --example custom_controller`

use smcbench_analysis::compare::{compare, CompareOptions};
use smcbench_analysis::{Contender, CustomController};
use smcbench_core::{Branch, Controller, Step, Surface};
use smcbench_sim::{ControllerKind, ScenarioError, ValidScenario};

/// u_sm = −U·sat(σ/φ): a relay smoothed inside a boundary layer of width φ around σ = 0.
#[derive(Clone, Debug)]
struct BoundaryLayer {
    amplitude: f64,
    /// Boundary-layer width φ [m].
    width: f64,
    surface: Surface,
}

impl Controller for BoundaryLayer {
    fn update(&mut self, e: f64, w: f64) -> Step {
        let sigma = self.surface.eval(e, w);
        if !sigma.is_finite() {
            return Step::invalid(e, w, 0.0);
        }
        let x = (sigma / self.width).clamp(-1.0, 1.0);
        Step {
            u_sm: -self.amplitude * x,
            e,
            w,
            sigma,
            sigma_m: 0.0,
            branch: if x.abs() < 1.0 {
                Branch::Continuous
            } else {
                Branch::Saturated
            },
            sigma_m_updated: false,
            valid: true,
        }
    }

    fn reset(&mut self) {}

    fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

/// Builds the law for a scenario: its U and terminal surface, a 50 µm boundary layer.
fn boundary_layer(s: &ValidScenario) -> Result<BoundaryLayer, ScenarioError> {
    let surface = s.parts().surface().map_err(ScenarioError::from_param)?;
    Ok(BoundaryLayer {
        amplitude: s.controller.amplitude,
        width: 5e-5,
        surface,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = ValidScenario::paper_default();
    let controllers: Vec<Contender> = vec![
        ControllerKind::Tsm.into(),
        ControllerKind::EsSosmc.into(),
        CustomController::new("boundary-layer", boundary_layer).into(),
    ];
    let opts = CompareOptions {
        seeds: 8,
        robustness: false,
        traces: false,
        ..CompareOptions::default()
    };
    let report = compare(&scenario, &controllers, &opts)?.summary;
    let energies: serde_json::Map<String, serde_json::Value> = report
        .controllers
        .iter()
        .map(|name| {
            let st = report.statistics[name]["energy"].as_ref();
            (
                name.clone(),
                serde_json::json!({
                    "energy_seed1": report.runs[name].energy,
                    "energy_mean": st.map(|s| s.mean),
                    "settling_time_seed1": report.runs[name].settling_time,
                    "settled": report.settled[name],
                }),
            )
        })
        .collect();
    let out = serde_json::json!({
        "seeds": report.seeds,
        "energies": energies,
        "findings": report.findings,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
