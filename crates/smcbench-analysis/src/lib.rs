//! # smcbench-analysis
//!
//! Design formulas and evaluation: harmonic balance of the chattering (docs/theory.md §4), the
//! paper's findings check (docs/model.md §13) and statistics over seeds. Everything here returns data;
//! nothing prints. Formulas marked "derived bound" are this project's derivations
//! (`docs/theory.md`), not numbers published in the paper.

pub mod arg;
pub mod bench;
pub mod compare;
pub mod contender;
pub mod design;
mod error;
pub mod evaluate;
pub mod findings;
pub mod fmt;
pub mod harmonic;
pub mod invocation;
pub mod output;
pub mod progress;
pub mod rig;
pub mod stats;
pub mod sweep;
pub mod trace;
pub mod validate;

pub use compare::{compare, CompareOptions, CompareSummary, Comparison};
pub use contender::{Contender, CustomController, CustomPlant};
pub use error::{Error, Result};
pub use findings::{evaluate_findings, Finding};
pub use harmonic::{harmonic_balance, harmonic_balance_of, HarmonicBalance};
pub use progress::Progress;
pub use stats::{Moments, Stats};
pub use sweep::{run_sweep, SweepDef, SweepOptions};

/// An analysis input out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {} is out of range: allowed {allowed}", crate::fmt::compact(*value))]
pub struct AnalysisError {
    /// The input's name as on the command line (`beta1`, `lag`, …).
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range.
    pub allowed: std::borrow::Cow<'static, str>,
}

impl AnalysisError {
    /// `name` = `value` out of `allowed`.
    pub fn new(
        name: &'static str,
        value: f64,
        allowed: impl Into<std::borrow::Cow<'static, str>>,
    ) -> Self {
        Self {
            name,
            value,
            allowed: allowed.into(),
        }
    }
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    allowed: &'static str,
    ok: bool,
) -> std::result::Result<f64, AnalysisError> {
    if !value.is_finite() {
        return Err(AnalysisError {
            name,
            value,
            allowed: "a finite number".into(),
        });
    }
    if !ok {
        return Err(AnalysisError {
            name,
            value,
            allowed: allowed.into(),
        });
    }
    Ok(value)
}
