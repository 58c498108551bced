//! `smcbench design`: the design numbers of ES-SOSMC for a disturbance ratio
//! (docs/theory.md §2, §3, §5) through the library's [`design`]. Every number is a
//! **derived bound** (this project's derivation), never a number published in the paper.

use smcbench_analysis::evaluate::{design, DesignOutput, DesignRequest};
use smcbench_analysis::fmt::{num, opt};
use smcbench_sim::{Scenario, Undefined};

use crate::cli::DesignArgs;
use crate::error::Result;

fn render(o: &DesignOutput) -> String {
    // an undefined number of an inadmissible pair says so, not "never"
    let opt = |v: Option<f64>| match (v, &o.reason) {
        (None, Some(_)) => Undefined::Inadmissible.text().to_string(),
        _ => opt(v),
    };
    let mut s = format!(
        "smcbench design: D/U = {} ({}), U = {}, D = {} in sigma'' units\nall numbers are derived bounds (docs/theory.md), not the paper's published values\n\n",
        num(o.ratio),
        o.source,
        num(o.u),
        num(o.d)
    );
    s.push_str(&format!(
        "pair beta1 = {} ({}), beta2 = {} ({})\n",
        num(o.beta1),
        o.beta1_source,
        num(o.beta2),
        o.beta2_source
    ));
    match &o.reason {
        None => s.push_str("  admissible (eq. (14)–(16))\n"),
        Some(r) => s.push_str(&format!("  NOT admissible: {r}\n")),
    }
    s.push_str(&format!(
        "  cycle ratio sigma_M(i+1)/sigma_M(i) in [{}, {}], contraction rho = {}{}\n",
        opt(o.r_min),
        opt(o.r_max),
        opt(o.rho),
        if o.stall == Some(true) {
            " (worst case stalls the coasting)"
        } else {
            ""
        }
    ));
    s.push_str(&format!(
        "  SOSMC with beta = beta1: rho_hat = {}\n",
        opt(o.rho_hat)
    ));
    s.push_str(&format!(
        "  on-time bounds per sqrt|sigma_M|: t1 = {}, t3 = {}, SOSMC cycle t_hat = {}\n",
        opt(o.t1),
        opt(o.t3),
        opt(o.t_hat)
    ));
    s.push_str(&format!(
        "  costs: J = {}, J_hat = {}, J - J_hat = {}\n",
        opt(o.j),
        opt(o.j_hat),
        opt(o.j_minus_j_hat)
    ));
    match o.beta2_opt {
        Some(b) => s.push_str(&format!(
            "optimum for beta1 = {}: beta2 = {}, J = {}, J - J_hat = {} (eq. (17)–(19))\n",
            num(o.beta1),
            num(b),
            opt(o.j_opt),
            opt(o.j_minus_j_hat_opt)
        )),
        None => s.push_str(&format!(
            "no admissible beta2 with J - J_hat < 0 for beta1 = {}\n",
            num(o.beta1)
        )),
    }
    s.push_str(&format!(
        "fastest SOSMC: beta1 = {} with J_hat = {}\n",
        num(o.beta1_min_j_hat),
        num(o.j_hat_min)
    ));
    s.push_str(&format!(
        "terminal surface: alpha in ({}, {})",
        num(o.alpha_window.0),
        num(o.alpha_window.1)
    ));
    if let (Some(a), Some(ok)) = (o.alpha, o.alpha_in_window) {
        s.push_str(&format!(
            "; the scenario's alpha = {a} {}",
            if ok { "lies in it" } else { "lies OUTSIDE it" }
        ));
    }
    s.push('\n');
    s
}

/// The files `design --out` writes.
pub const FILES: &[&str] = &[
    "admissible.svg",
    "admissible.png",
    "j_hat.svg",
    "j_hat.png",
    "j_map.svg",
    "j_map.png",
];

/// Runs the command.
pub fn run(a: DesignArgs) -> Result<()> {
    let out_dir = match &a.out {
        Some(dir) => Some(super::output_dir(dir, FILES, &a.scenario)?),
        None => None,
    };
    let scenario = match (a.ratio, &a.scenario) {
        (Some(_), _) => None,
        (None, Some(path)) => Some(Scenario::load(path, &a.overrides)?),
        (None, None) => Some(Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &a.overrides,
        )?),
    };
    let out = design(&DesignRequest {
        ratio: a.ratio,
        scenario,
        beta1: a.beta1,
        beta2: a.beta2,
        jhat_max: a.jhat_max,
    })?;
    if let Some(dir) = out_dir {
        smcbench_report::write_design_figures(&out, dir.path())?;
        super::finish_output(dir)?;
    }
    if a.json {
        return super::print_json(&out);
    }
    let mut text = render(&out);
    if let Some(dir) = &a.out {
        text += &format!(
            "wrote {0}/admissible, {0}/j_hat and {0}/j_map (.svg, .png)\n",
            dir.display()
        );
    }
    super::print_out(&text)
}
