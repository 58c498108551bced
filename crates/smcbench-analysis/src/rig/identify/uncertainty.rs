//! How well the data determine the fit: standard errors and correlations from the
//! Jacobian at the optimum, whether the logs hold a transient, and the one determinedness
//! rule ([`judge`]).

use super::parameter::Parameter::Lag;
use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::rig::log::Log;

use super::*;

/// The standard errors and correlations of the fitted physical parameters.
pub(super) struct Uncertainty {
    /// Standard errors in fit units.
    pub(super) se_fit: Vec<f64>,
    /// Standard errors in SI; for the lag by the delta method (dμ/dθ = μ).
    pub(super) se: Vec<f64>,
    /// Correlation matrix.
    pub(super) corr: Vec<Vec<f64>>,
}

/// The uncertainty of the fit from its Jacobian `j` at the optimum and the residual variance
/// `sigma2`: the covariance σ² (JᵀJ)⁺ (a pseudo-inverse: a singular direction has no finite
/// error, which `judge` then says), its first `free.len()` rows and columns the physical
/// parameters `free` of values `p`.
pub(super) fn uncertainty(
    j: &DMatrix<f64>,
    sigma2: f64,
    free: &[usize],
    p: &[f64; 6],
) -> Result<Uncertainty> {
    let jtj = j.transpose() * j;
    let cov = jtj
        .clone()
        .svd(true, true)
        .pseudo_inverse(1e-12 * jtj.norm())
        .map_err(|e| Error::Failed(format!("identify: covariance: {e}")))?
        * sigma2;
    let np = free.len();
    let se_fit: Vec<f64> = (0..np).map(|c| cov[(c, c)].max(0.0).sqrt()).collect();
    let se: Vec<f64> = (0..np)
        .map(|c| {
            let j = free[c];
            if j == Lag.index() {
                p[j] * se_fit[c]
            } else {
                se_fit[c] * Parameter::ALL[j].scale()
            }
        })
        .collect();
    let mut corr = vec![vec![0.0; np]; np];
    for a in 0..np {
        for b in 0..np {
            let d = (cov[(a, a)] * cov[(b, b)]).sqrt();
            corr[a][b] = if d > 0.0 { cov[(a, b)] / d } else { 0.0 };
        }
    }
    Ok(Uncertainty { se_fit, se, corr })
}

/// Whether any log holds a transient (its position's excursion, 99.5th − 0.5th percentile,
/// above [`TRANSIENT_RATIO`] times its noise floor), and the largest finite ratio.
pub(super) fn transient_of(logs: &[Log]) -> (bool, Option<f64>) {
    let mut transient = false;
    let mut best: Option<f64> = None;
    for l in logs {
        let n = l.x.len();
        if n < 3 {
            continue;
        }
        let mut v = l.x.clone();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((q * (n - 1) as f64).round() as usize).min(n - 1)];
        let excursion = at(0.995) - at(0.005);
        let sq: f64 =
            l.x.windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).powi(2))
                .sum();
        let noise = (sq / (n - 2) as f64 / 6.0).sqrt();
        transient |= excursion > TRANSIENT_RATIO * noise;
        let r = excursion / noise;
        if r.is_finite() {
            best = Some(best.map_or(r, |b: f64| b.max(r)));
        }
    }
    (transient, best)
}

/// What the determinedness rule judges, per fitted parameter (in the order of the fit).
pub(super) struct Evidence<'a> {
    /// The Jacobian at the optimum: the fitted parameters' columns, then two per window.
    pub(super) jacobian: &'a DMatrix<f64>,
    pub(super) windows: &'a [Window],
    pub(super) values: &'a [f64],
    pub(super) initial: &'a [f64],
    /// Standard errors (SI).
    pub(super) std_errors: &'a [f64],
    pub(super) correlation: &'a [Vec<f64>],
    pub(super) names: Vec<&'static str>,
    /// The logs hold a transient.
    pub(super) transient: bool,
}

/// The one determinedness rule (see the module docs): per fitted parameter, the reasons it
/// is not determined, with numbers; empty when it is determined.
pub(super) fn judge(ev: &Evidence<'_>) -> Vec<Vec<String>> {
    let np = ev.values.len();
    let j = ev.jacobian;
    let mut why: Vec<Vec<String>> = vec![Vec::new(); np];
    let finite_col = |c: usize| j.column(c).iter().all(|v| v.is_finite());
    let nuisance_finite = (np..j.ncols()).all(finite_col);
    let all_finite = nuisance_finite && (0..np).all(finite_col);
    for (c, w) in why.iter_mut().enumerate() {
        if !finite_col(c) {
            w.push("its Jacobian column is not finite (the model blows up near the fit)".into());
        } else if !nuisance_finite {
            w.push("the Jacobian of the windows' initial states is not finite".into());
        }
    }
    if all_finite && np > 0 {
        // the information matrix with the window states eliminated: A − Σ_w B_w C_w⁺ B_wᵀ
        let jp = j.columns(0, np);
        let a = jp.tr_mul(&jp);
        let mut red = a.clone();
        if j.ncols() >= np + 2 * ev.windows.len() {
            for (w, win) in ev.windows.iter().enumerate() {
                let len = win.k1 - win.k0;
                let jpw = j.view((win.offset, 0), (len, np));
                let jnw = j.view((win.offset, np + 2 * w), (len, 2));
                let b = jpw.tr_mul(&jnw);
                let cm = jnw.tr_mul(&jnw);
                let eps = 1e-12 * cm.norm();
                if let Ok(ci) = cm.svd(true, true).pseudo_inverse(eps) {
                    red -= &b * ci * b.transpose();
                }
            }
        }
        let mut ok = Vec::new();
        for c in 0..np {
            let (acc, rcc) = (a[(c, c)], red[(c, c)]);
            if acc <= 0.0 {
                why[c]
                    .push("the residuals do not depend on it (its Jacobian column is zero)".into());
            } else if rcc.is_nan() || rcc <= 1e-12 * acc {
                why[c].push(format!(
                    "the windows' initial positions and velocities absorb its effect ({:.1e} of its Jacobian column is left)",
                    (rcc / acc).max(0.0)
                ));
            } else {
                ok.push(c);
            }
        }
        if !ok.is_empty() {
            let k = ok.len();
            let s = DMatrix::from_fn(k, k, |r, q| {
                red[(ok[r], ok[q])] / (red[(ok[r], ok[r])] * red[(ok[q], ok[q])]).sqrt()
            });
            let eig = s.symmetric_eigen();
            let lmax = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
            for (i, &l) in eig.eigenvalues.iter().enumerate() {
                if lmax > 0.0 && l <= SINGULAR_TOL * SINGULAR_TOL * lmax {
                    let sv = (l.max(0.0) / lmax).sqrt();
                    let v = eig.eigenvectors.column(i);
                    let members: Vec<usize> = (0..k).filter(|&r| v[r].abs() >= 0.1).collect();
                    for &r in &members {
                        let others: Vec<&str> = members
                            .iter()
                            .filter(|&&q| q != r)
                            .map(|&q| ev.names[ok[q]])
                            .collect();
                        why[ok[r]].push(format!(
                            "it lies in the numerical null space of the Jacobian (relative singular value {sv:.1e} < {SINGULAR_TOL:.0e}{}{})",
                            if others.is_empty() { "" } else { ", with " },
                            others.join(", ")
                        ));
                    }
                }
            }
        }
    }
    for (c, w) in why.iter_mut().enumerate() {
        let (v, e) = (ev.values[c], ev.std_errors[c]);
        if !e.is_finite() {
            w.push("its standard error is not finite".into());
        } else if e <= 0.0 {
            w.push(if v == ev.initial[c] {
                "it stayed at its initial value with standard error 0 (a standard error of 0 is never certainty: the data do not move it)".into()
            } else {
                "standard error 0 (a standard error of 0 is never certainty)".into()
            });
        } else {
            let rse = e / v.abs();
            if rse.is_nan() || rse > UNDETERMINED_RSE {
                w.push(format!(
                    "relative standard error {:.0} % (> {:.0} %)",
                    100.0 * rse,
                    100.0 * UNDETERMINED_RSE
                ));
            }
        }
        let worst = (0..np)
            .filter(|&b| b != c)
            .map(|b| (ev.correlation[c][b], ev.names[b]))
            .max_by(|x, y| x.0.abs().total_cmp(&y.0.abs()));
        if let Some((r, other)) = worst {
            if r.abs() > UNDETERMINED_CORRELATION {
                w.push(format!("correlation {r:.4} with {other}"));
            }
        }
        if !ev.transient {
            w.push("no transient in the logs".into());
        }
    }
    why
}
