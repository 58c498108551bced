//! `smcbench chatter`: harmonic balance of ES-SOSMC with an actuator lag (theory.md §4),
//! optionally checked against a simulation of the loop.

use serde::Serialize;
use smcbench_analysis::validate::{simulate_chatter, SimulatedChatter};
use smcbench_analysis::{harmonic_balance, HarmonicBalance};

use crate::cli::ChatterArgs;
use crate::error::{CliError, Result};
use crate::table::num;

/// The simulated values beside the prediction.
#[derive(Serialize)]
struct Simulated {
    #[serde(flatten)]
    sim: SimulatedChatter,
    /// |ω_hb − ω_sim|/ω_sim.
    omega_rel_error: f64,
    /// |A_hb − A_sim|/A_sim.
    amplitude_rel_error: f64,
    /// |on_hb − on_sim|/on_sim.
    on_fraction_rel_error: f64,
}

#[derive(Serialize)]
struct Output {
    beta1: f64,
    beta2: f64,
    lag: f64,
    gain: f64,
    #[serde(rename = "u")]
    amplitude_u: f64,
    #[serde(flatten)]
    hb: HarmonicBalance,
    /// What the numbers are.
    note: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    simulated: Option<Simulated>,
}

/// Runs the command.
pub fn run(a: ChatterArgs) -> Result<()> {
    let hb = harmonic_balance(a.beta1, a.beta2, a.lag, a.gain, a.amplitude)
        .map_err(|e| CliError::bad(format!("--{e}")))?;
    let simulated = if a.simulate {
        let sim = simulate_chatter(a.beta1, a.beta2, a.lag, a.gain, a.amplitude, 1e6)
            .map_err(|e| CliError::bad(format!("--{e}")))?;
        let rel = |p: f64, s: f64| (p - s).abs() / s;
        Some(Simulated {
            omega_rel_error: rel(hb.omega, sim.omega),
            amplitude_rel_error: rel(hb.amplitude, sim.amplitude),
            on_fraction_rel_error: rel(hb.on_fraction, sim.on_fraction),
            sim,
        })
    } else {
        None
    };
    let out = Output {
        beta1: a.beta1,
        beta2: a.beta2,
        lag: a.lag,
        gain: a.gain,
        amplitude_u: a.amplitude,
        hb,
        note: "harmonic balance: omega is eq:2:3:5; amplitude_paper is the paper's eq:2:3:6 value; amplitude and on_fraction are derived bounds (theory.md §4)",
        simulated,
    };
    if a.json {
        return super::print_json(&out);
    }
    println!(
        "smcbench chatter: beta1 = {}, beta2 = {}, lag mu = {} s, gain g = {} (m/s^2)/V, U = {} V",
        a.beta1,
        a.beta2,
        a.lag,
        num(a.gain),
        a.amplitude
    );
    println!(
        "  frequency        omega = {} rad/s ({} Hz)            eq:2:3:5",
        num(hb.omega),
        num(hb.freq_hz)
    );
    println!("  paper's value    A_sigma = {}                         eq:2:3:6, |W(j omega)|/g per unit describing-function gain", num(hb.amplitude_paper));
    println!(
        "  amplitude        A = {} m                            derived bound, with g and U",
        num(hb.amplitude)
    );
    println!(
        "  on-fraction      {}                                   derived bound",
        num(hb.on_fraction)
    );
    if let Some(s) = &out.simulated {
        println!(
            "simulated (sigma'' = g v, mu v' = u - v, 1 MHz, {} periods):",
            s.sim.periods
        );
        println!(
            "  omega = {} rad/s (prediction off by {:.1} %)",
            num(s.sim.omega),
            100.0 * s.omega_rel_error
        );
        println!(
            "  amplitude = {} m (prediction off by {:.1} %)",
            num(s.sim.amplitude),
            100.0 * s.amplitude_rel_error
        );
        println!(
            "  on-fraction = {} (prediction off by {:.1} %)",
            num(s.sim.on_fraction),
            100.0 * s.on_fraction_rel_error
        );
    }
    Ok(())
}
