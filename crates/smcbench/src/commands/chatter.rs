//! `smcbench chatter`: harmonic balance of ES-SOSMC with an actuator lag (docs/theory.md §4),
//! optionally checked against a simulation of the loop.

use smcbench_analysis::evaluate::chatter;
use smcbench_analysis::fmt::num;

use crate::cli::ChatterArgs;
use crate::error::Result;

/// Runs the command.
pub fn run(a: ChatterArgs) -> Result<()> {
    let out = chatter(a.beta1, a.beta2, a.lag, a.gain, a.amplitude, a.simulate)?;
    let hb = &out.hb;
    if a.json {
        return super::print_json(&out);
    }
    let mut text = String::new();
    text += &format!(
        "smcbench chatter: beta1 = {}, beta2 = {}, lag mu = {} s, gain g = {} (m/s^2)/V, U = {} V\n",
        a.beta1,
        a.beta2,
        a.lag,
        num(a.gain),
        a.amplitude
    );
    text += &format!(
        "  frequency        omega = {} rad/s ({} Hz)            eq. (26)\n",
        num(hb.omega),
        num(hb.freq_hz)
    );
    text += &format!("  paper's value    A_sigma = {}                         eq. (27), |W(j omega)|/g per unit describing-function gain\n", num(hb.amplitude_paper));
    text += &format!(
        "  amplitude        A = {} m                            derived bound, with g and U\n",
        num(hb.amplitude)
    );
    text += &format!(
        "  on-fraction      {}                                   derived bound\n",
        num(hb.on_fraction)
    );
    if let Some(s) = &out.simulated {
        text += &format!(
            "simulated (sigma'' = g v, mu v' = u - v, 1 MHz, {} periods):\n",
            s.sim.periods
        );
        text += &format!(
            "  omega = {} rad/s (prediction off by {:.1} %)\n",
            num(s.sim.omega),
            100.0 * s.omega_rel_error
        );
        text += &format!(
            "  amplitude = {} m (prediction off by {:.1} %)\n",
            num(s.sim.amplitude),
            100.0 * s.amplitude_rel_error
        );
        text += &format!(
            "  on-fraction = {} (prediction off by {:.1} %)\n",
            num(s.sim.on_fraction),
            100.0 * s.on_fraction_rel_error
        );
    }
    super::print_out(&text)
}
