//! `smcbench design`: the design numbers of ES-SOSMC for a disturbance ratio (theory.md §2,
//! §3, §5). Every number here is a **derived bound** (this project's derivation), never a
//! number published in the paper.

use std::path::Path;

use plotters::chart::SeriesLabelPosition;
use plotters::style::RGBColor;
use serde::Serialize;
use smcbench_analysis::design::{
    alpha_window, beta1_for_j_hat_max, beta1_min_j_hat, es_cycle, j, j_hat, optimal_beta2,
    sosmc_cycle,
};
use smcbench_analysis::AnalysisError;
use smcbench_core::admissible;
use smcbench_sim::Scenario;

use crate::cli::DesignArgs;
use crate::error::{CliError, Result};
use crate::output::{ensure_dir, write_atomic};
use crate::plot::{self, Figure, Heatmap, Panel, Series};
use crate::table::{num, opt};

/// β₁ when neither a flag, Ĵ_max nor a scenario gives one: the paper's 0.85 (Sec. IV).
pub const PAPER_BETA1: f64 = 0.85;

/// Everything `design --json` prints.
#[derive(Debug, Serialize)]
pub struct DesignOutput {
    /// R = D/U (for a scenario D/(K·U)).
    pub ratio: f64,
    /// Where R came from: "ratio" or the scenario's name.
    pub source: String,
    /// The control bound U in σ̈ units used for J and Ĵ (1 for --ratio; K·U/m for a scenario).
    pub u: f64,
    /// The disturbance bound D in the same units.
    pub d: f64,
    /// The evaluated β₁ and where it came from.
    pub beta1: f64,
    /// "flag", "jhat-max", "scenario" or "paper" (0.85).
    pub beta1_source: String,
    /// The evaluated β₂.
    pub beta2: f64,
    /// "flag", "scenario" or "optimum".
    pub beta2_source: String,
    /// Whether (β₁, β₂) satisfies eq:2:1:8–10.
    pub admissible: bool,
    /// Why not, when not.
    pub reason: Option<String>,
    /// Cycle-ratio bounds of ES-SOSMC (null when the pair is outside β₂ ≤ β₁ < 1).
    pub r_min: Option<f64>,
    /// See `r_min`.
    pub r_max: Option<f64>,
    /// Contraction ρ.
    pub rho: Option<f64>,
    /// The worst case stalls the coasting phase.
    pub stall: Option<bool>,
    /// SOSMC contraction ρ̂(β₁).
    pub rho_hat: Option<f64>,
    /// On-time bounds per √|σ_M| [s/√m]: braking t₁, reversing t₃, SOSMC cycle t̂.
    pub t1: Option<f64>,
    /// See `t1`.
    pub t3: Option<f64>,
    /// See `t1`.
    pub t_hat: Option<f64>,
    /// J(β₁, β₂) [s/√m] (null when ρ ≥ 1).
    pub j: Option<f64>,
    /// Ĵ(β₁) [s/√m].
    pub j_hat: Option<f64>,
    /// J − Ĵ.
    pub j_minus_j_hat: Option<f64>,
    /// The admissible β₂ minimizing J − Ĵ for this β₁, subject to J − Ĵ < 0.
    pub beta2_opt: Option<f64>,
    /// J at the optimum.
    pub j_opt: Option<f64>,
    /// J − Ĵ at the optimum.
    pub j_minus_j_hat_opt: Option<f64>,
    /// The bound Ĵ_max, when given.
    pub jhat_max: Option<f64>,
    /// The β₁ minimizing Ĵ, and Ĵ there.
    pub beta1_min_j_hat: f64,
    /// See `beta1_min_j_hat`.
    pub j_hat_min: f64,
    /// The terminal-surface window α ∈ (lo, hi) (theory.md §5).
    pub alpha_window: (f64, f64),
    /// The scenario's α and whether it lies in the window (scenario only).
    pub alpha: Option<f64>,
    /// See `alpha`.
    pub alpha_in_window: Option<bool>,
    /// What the numbers are.
    pub note: String,
}

fn bad(e: AnalysisError) -> CliError {
    CliError::bad(format!("--{e}"))
}

fn check_beta(name: &str, v: f64) -> Result<f64> {
    if !v.is_finite() || v <= -1.0 || v >= 1.0 {
        return Err(CliError::bad(format!(
            "--{name} = {v} is out of range: allowed (-1, 1)"
        )));
    }
    Ok(v)
}

/// Computes the design for the arguments.
pub fn design(a: &DesignArgs) -> Result<(DesignOutput, Option<Scenario>)> {
    let scenario = match (a.ratio, &a.scenario) {
        (Some(_), _) => None,
        (None, Some(path)) => Some(Scenario::load(path, &a.overrides)?),
        (None, None) => Some(Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &a.overrides,
        )?),
    };
    let (ratio, source, u, d) = match (&scenario, a.ratio) {
        (Some(s), _) => (
            s.ratio(),
            s.name.clone(),
            s.plant.gain * s.controller.amplitude / s.plant.mass,
            s.disturbance.bound / s.plant.mass,
        ),
        (None, Some(r)) => {
            if !r.is_finite() || r <= 0.0 || r >= 1.0 {
                return Err(CliError::bad(format!(
                    "--ratio = {r} is out of range: allowed (0, 1)"
                )));
            }
            (r, "ratio".into(), 1.0, r)
        }
        (None, None) => unreachable!("a scenario is loaded when no ratio is given"),
    };
    if !(ratio > 0.0 && ratio < 1.0) {
        return Err(CliError::bad(format!(
            "the scenario's D/(K*U) = {ratio} is out of range: allowed (0, 1) (U > D)"
        )));
    }
    let scale = u.sqrt(); // J(·, U, D) = J(·, 1, D/U)/√U
    let (b_min, j_min) = beta1_min_j_hat(ratio).map_err(bad)?;
    let (beta1, beta1_source) = if let Some(b) = a.beta1 {
        (check_beta("beta1", b)?, "flag")
    } else if let Some(jm) = a.jhat_max {
        match beta1_for_j_hat_max(jm * scale, ratio).map_err(bad)? {
            Some(b) => (b, "jhat-max"),
            None => {
                return Err(CliError::bad(format!("--jhat-max = {jm} is out of range: allowed at least the smallest Ĵ = {} (at beta1 = {})", num(j_min / scale), num(b_min))))
            }
        }
    } else if let Some(s) = &scenario {
        (s.controller.beta1, "scenario")
    } else {
        (PAPER_BETA1, "paper")
    };
    let opt_b2 = if (0.0..1.0).contains(&beta1) {
        optimal_beta2(beta1, ratio).map_err(bad)?
    } else {
        None
    };
    let (beta2, beta2_source) = if let Some(b) = a.beta2 {
        (check_beta("beta2", b)?, "flag".to_string())
    } else if let Some(s) = &scenario {
        (s.controller.beta2, "scenario".to_string())
    } else if let Some(o) = opt_b2 {
        (o.beta2, "optimum".to_string())
    } else {
        (
            beta1,
            "none (no admissible optimum; beta2 = beta1)".to_string(),
        )
    };
    let adm = admissible(beta1, beta2, ratio);
    let cycle = es_cycle(beta1, beta2, u, d).ok();
    let sosmc = sosmc_cycle(beta1, u, d).ok();
    let jv = j(beta1, beta2, u, d).ok().filter(|v| v.is_finite());
    let jh = j_hat(beta1, u, d).ok().filter(|v| v.is_finite());
    let (alpha, alpha_in_window) = match &scenario {
        Some(s) => {
            let (lo, hi) = alpha_window(ratio).map_err(bad)?;
            (
                Some(s.surface.alpha),
                Some(s.surface.alpha > lo && s.surface.alpha < hi),
            )
        }
        None => (None, None),
    };
    let out = DesignOutput {
        ratio,
        source,
        u,
        d,
        beta1,
        beta1_source: beta1_source.into(),
        beta2,
        beta2_source,
        admissible: adm.is_ok(),
        reason: adm.err().map(|e| e.to_string()),
        r_min: cycle.map(|c| c.r_min),
        r_max: cycle.map(|c| c.r_max),
        rho: cycle.map(|c| c.rho),
        stall: cycle.map(|c| c.stall),
        rho_hat: sosmc.map(|s| s.rho_hat),
        t1: cycle.map(|c| c.t1),
        t3: cycle.map(|c| c.t3),
        t_hat: sosmc.map(|s| s.t_hat),
        j: jv,
        j_hat: jh,
        j_minus_j_hat: jv.zip(jh).map(|(a, b)| a - b),
        beta2_opt: opt_b2.map(|o| o.beta2),
        j_opt: opt_b2.map(|o| o.j / scale),
        j_minus_j_hat_opt: opt_b2.map(|o| o.j_minus_j_hat / scale),
        jhat_max: a.jhat_max,
        beta1_min_j_hat: b_min,
        j_hat_min: j_min / scale,
        alpha_window: alpha_window(ratio).map_err(bad)?,
        alpha,
        alpha_in_window,
        note: "derived bounds (theory.md §2-§5), not the paper's published numbers; J and J_hat in s/sqrt(unit of sigma) for the u and d given".into(),
    };
    Ok((out, scenario))
}

fn render(o: &DesignOutput) -> String {
    let mut s = format!(
        "smcbench design: D/U = {} ({}), U = {}, D = {} in sigma'' units\nall numbers are derived bounds (theory.md), not the paper's published values\n\n",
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
        None => s.push_str("  admissible (eq:2:1:8-10)\n"),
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
            "optimum for beta1 = {}: beta2 = {}, J = {}, J - J_hat = {} (eq:2:1:11-13)\n",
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

/// The three design figures: admissible region (Fig. 1), Ĵ over β₁ (Fig. 2), J − Ĵ (Fig. 3).
fn figures(o: &DesignOutput, dir: &Path) -> Result<()> {
    ensure_dir(dir)?;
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
            "admissible (eq:2:1:8-10)",
            blue,
            vec![(r, r), (1.0, 1.0), (1.0, 2.0 * r - 1.0)],
        ),
        Series::line(
            "beta1 + beta2 = 2D/U",
            black,
            vec![(r, r), (1.0, 2.0 * r - 1.0)],
        )
        .dashed(),
        Series::line(
            "beta2 = beta1 (SOSMC)",
            RGBColor(44, 160, 44),
            vec![(0.0, 0.0), (1.0, 1.0)],
        ),
        Series::line("optimal beta2 (min J - J_hat)", red, optimum.clone()),
    ];
    let (b1, b2) = (o.beta1, o.beta2);
    tri.push(Series::line(
        &format!("evaluated pair ({}, {})", num(b1), num(b2)),
        black,
        vec![
            (b1 - 0.02, b2),
            (b1 + 0.02, b2),
            (b1, b2),
            (b1, b2 - 0.02),
            (b1, b2 + 0.02),
        ],
    ));
    let fig1 = Figure {
        title: format!(
            "Admissible (beta1, beta2) for D/U = {} (derived bound)",
            num(r)
        ),
        size: (900, 760),
        panels: vec![Panel {
            title: "eq:2:1:8-10 and the optimum of eq:2:1:11-13".into(),
            x_label: "beta1 [-]".into(),
            y_label: "beta2 [-]".into(),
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
    let mut s2 = vec![Series::line(
        "J_hat(beta1)",
        blue,
        jh.into_iter().filter(|p| p.1 <= cap).collect(),
    )];
    if let Some(jm) = o.jhat_max {
        s2.push(
            Series::line(
                &format!("J_hat_max = {}", num(jm)),
                red,
                vec![(r, jm), (1.0, jm)],
            )
            .dashed(),
        );
    }
    let fig2 = Figure {
        title: format!(
            "SOSMC convergence-time factor J_hat for D/U = {} (derived bound)",
            num(r)
        ),
        size: (900, 560),
        panels: vec![Panel {
            title: "J_hat(beta1) = t_hat/(1 - sqrt(rho_hat))".into(),
            x_label: "beta1 [-]".into(),
            y_label: "J_hat [s/sqrt(m)]".into(),
            series: s2,
            y_range: Some((0.0, cap)),
            x_range: Some((r, 1.0)),
            legend: SeriesLabelPosition::UpperRight,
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
    // J − Ĵ → +∞ at the eq:2:1:8 edge (ρ → 1) and → −∞ as β₁ → 1: clip the colour range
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
        title: format!(
            "J - J_hat over (beta1, beta2) for D/U = {} (derived bound)",
            num(r)
        ),
        x_label: "beta1 [-]".into(),
        y_label: "beta2 [-]".into(),
        z_label: "J - J_hat [s/sqrt(m)]".into(),
        xs,
        ys,
        z,
        masked_label: "inadmissible".into(),
        marked: Vec::new(),
        marked_label: String::new(),
        diverging: true,
        overlay: vec![Series::line("optimal beta2", black, optimum)],
        size: (1000, 760),
    };
    write_atomic(&dir.join("admissible.svg"), plot::svg(&fig1)?.as_bytes())?;
    write_atomic(&dir.join("admissible.png"), &plot::png(&fig1)?)?;
    write_atomic(&dir.join("j_hat.svg"), plot::svg(&fig2)?.as_bytes())?;
    write_atomic(&dir.join("j_hat.png"), &plot::png(&fig2)?)?;
    write_atomic(&dir.join("j_map.svg"), plot::svg(&fig3)?.as_bytes())?;
    write_atomic(&dir.join("j_map.png"), &plot::png(&fig3)?)?;
    Ok(())
}

/// Runs the command.
pub fn run(a: DesignArgs) -> Result<()> {
    let (out, _) = design(&a)?;
    if let Some(dir) = &a.out {
        figures(&out, dir)?;
    }
    if a.json {
        return super::print_json(&out);
    }
    print!("{}", render(&out));
    if let Some(dir) = &a.out {
        println!(
            "wrote {0}/admissible, {0}/j_hat and {0}/j_map (.svg, .png)",
            dir.display()
        );
    }
    Ok(())
}
