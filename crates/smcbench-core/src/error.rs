//! The core's error type: a parameter that failed validation.

use core::fmt;

use crate::real::Real;

/// A parameter rejected where a runtime object is built.
///
/// Carries the parameter's name, the offending value and a human-readable allowed range,
/// so that every layer above can report "field, value, allowed" without re-deriving it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// Name of the parameter, as in scenario files (`beta1`, `cutoff`, …).
    pub param: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range, e.g. `"[0, 1)"` or `"finite"`.
    pub allowed: &'static str,
}

impl ParamError {
    /// A new error for `param` with `value`, allowed `allowed`.
    pub const fn new(param: &'static str, value: f64, allowed: &'static str) -> Self {
        Self {
            param,
            value,
            allowed,
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is out of range: allowed {}",
            self.param, self.value, self.allowed
        )
    }
}

impl core::error::Error for ParamError {}

/// Checks that `value` is finite, then that `ok(value)` holds (in `F`, f64 or f32).
pub(crate) fn check<F: Real>(
    param: &'static str,
    value: F,
    allowed: &'static str,
    ok: impl FnOnce(F) -> bool,
) -> Result<F, ParamError> {
    if !value.is_finite() {
        return Err(ParamError::new(param, value.to_f64(), "a finite number"));
    }
    if !ok(value) {
        return Err(ParamError::new(param, value.to_f64(), allowed));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_rejects_non_finite_before_range() {
        let e = check("beta1", f64::NAN, "[0, 1)", |_| true).unwrap_err();
        assert_eq!(e.allowed, "a finite number");
        assert_eq!(e.param, "beta1");
        let e = check("beta1", 1.5, "[0, 1)", |v| (0.0..1.0).contains(&v)).unwrap_err();
        assert_eq!(e.allowed, "[0, 1)");
        assert_eq!(e.value, 1.5);
        assert_eq!(check("beta1", 0.5, "[0, 1)", |v| v < 1.0), Ok(0.5));
    }

    #[test]
    fn display_names_param_value_and_range() {
        let s = std::format!("{}", ParamError::new("cutoff", 6000.0, "(0, rate/2)"));
        assert_eq!(s, "cutoff = 6000 is out of range: allowed (0, rate/2)");
    }
}
