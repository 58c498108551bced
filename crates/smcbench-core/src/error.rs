//! The core's error type: a parameter that failed validation, typed.
//!
//! [`ParamError`] carries *which* parameter ([`Param`], an enum of every parameter the core
//! validates), *why* ([`Reason`]: not finite, out of a fixed range, or out of a range relative
//! to another parameter, whose value it carries) and the value. Layers above match on these
//! enums (the compiler checks that every parameter is mapped); the text is only for display.

use core::fmt;

use crate::real::Real;

/// Every parameter the core validates.
///
/// The discriminants are stable (the C ABI derives nothing from them, but they never change
/// meaning): a new parameter gets a new variant at the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    /// Switching amplitude U \[V\].
    Amplitude,
    /// SOSMC anticipation factor β.
    Beta,
    /// ES-SOSMC β₁.
    Beta1,
    /// ES-SOSMC β₂.
    Beta2,
    /// SOSMC modulation factor γ*.
    Gamma,
    /// Terminal surface α.
    Alpha,
    /// Plant mass m (terminal surface).
    Mass,
    /// Plant gain K (terminal surface).
    Gain,
    /// Terminal surface δ (given, or derived as α·m/(K·U)).
    Delta,
    /// Slope of a linear surface (the surface's, or a peer's own).
    Slope,
    /// Sampling rate f_s \[Hz\].
    Rate,
    /// Estimator cutoff \[Hz\].
    Cutoff,
    /// The stall window (from the stall time), in samples.
    StallTime,
    /// Hysteresis ε of the hysteresis detector.
    Hysteresis,
    /// Band of the stall rule.
    StallBand,
    /// Gain of the adaptive detector.
    NoiseGain,
    /// Twisting r₁.
    R1,
    /// Twisting r₂.
    R2,
    /// Super-twisting k₁.
    K1,
    /// Super-twisting k₂.
    K2,
    /// PD/PID k_p.
    Kp,
    /// PD/PID k_d.
    Kd,
    /// PD/PID k_i.
    Ki,
}

impl Param {
    /// Every parameter, in declaration order.
    pub const ALL: [Param; 23] = [
        Self::Amplitude,
        Self::Beta,
        Self::Beta1,
        Self::Beta2,
        Self::Gamma,
        Self::Alpha,
        Self::Mass,
        Self::Gain,
        Self::Delta,
        Self::Slope,
        Self::Rate,
        Self::Cutoff,
        Self::StallTime,
        Self::Hysteresis,
        Self::StallBand,
        Self::NoiseGain,
        Self::R1,
        Self::R2,
        Self::K1,
        Self::K2,
        Self::Kp,
        Self::Kd,
        Self::Ki,
    ];

    /// The parameter's name, as in scenario files (`beta1`, `cutoff`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Amplitude => "amplitude",
            Self::Beta => "beta",
            Self::Beta1 => "beta1",
            Self::Beta2 => "beta2",
            Self::Gamma => "gamma",
            Self::Alpha => "alpha",
            Self::Mass => "mass",
            Self::Gain => "gain",
            Self::Delta => "delta",
            Self::Slope => "slope",
            Self::Rate => "rate",
            Self::Cutoff => "cutoff",
            Self::StallTime => "stall_time",
            Self::Hysteresis => "hysteresis",
            Self::StallBand => "stall_band",
            Self::NoiseGain => "noise_gain",
            Self::R1 => "r1",
            Self::R2 => "r2",
            Self::K1 => "k1",
            Self::K2 => "k2",
            Self::Kp => "kp",
            Self::Kd => "kd",
            Self::Ki => "ki",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl PartialEq<&str> for Param {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

/// Why a parameter was rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reason {
    /// NaN or infinite.
    NotFinite,
    /// Outside a fixed range, e.g. `"[0, 1)"`.
    OutOfRange {
        /// The allowed range.
        allowed: &'static str,
    },
    /// Outside a range bounded by another parameter (`beta2` in `(-1, beta1]`, `r1` in
    /// `(r2, inf)`, `cutoff` in `(0, rate/2)`): the other parameter and its value are part of
    /// the error, so that a message can name both.
    Relative {
        /// The allowed range, naming `peer`.
        allowed: &'static str,
        /// The parameter that bounds the range.
        peer: Param,
        /// Its value.
        peer_value: f64,
    },
}

/// A parameter rejected where a runtime object is built.
///
/// Carries the parameter, the offending value and the reason, so that every layer above can
/// report "field, value, allowed" without re-deriving it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The parameter.
    pub param: Param,
    /// The rejected value.
    pub value: f64,
    /// Why it was rejected.
    pub reason: Reason,
}

impl ParamError {
    /// An out-of-range error for `param` with `value`, allowed `allowed`.
    pub const fn new(param: Param, value: f64, allowed: &'static str) -> Self {
        Self {
            param,
            value,
            reason: Reason::OutOfRange { allowed },
        }
    }

    /// A not-finite error for `param` with `value`.
    pub const fn not_finite(param: Param, value: f64) -> Self {
        Self {
            param,
            value,
            reason: Reason::NotFinite,
        }
    }

    /// An error for `param` with `value` out of `allowed`, a range bounded by `peer` (whose
    /// value is `peer_value`).
    pub const fn relative(
        param: Param,
        value: f64,
        allowed: &'static str,
        peer: Param,
        peer_value: f64,
    ) -> Self {
        Self {
            param,
            value,
            reason: Reason::Relative {
                allowed,
                peer,
                peer_value,
            },
        }
    }

    /// The allowed range as text (`"a finite number"` for a non-finite value).
    pub const fn allowed(&self) -> &'static str {
        match self.reason {
            Reason::NotFinite => "a finite number",
            Reason::OutOfRange { allowed } | Reason::Relative { allowed, .. } => allowed,
        }
    }

    /// Whether the value was rejected for being NaN or infinite.
    pub const fn is_not_finite(&self) -> bool {
        matches!(self.reason, Reason::NotFinite)
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is out of range: allowed {}",
            self.param.name(),
            Compact(self.value),
            self.allowed()
        )
    }
}

/// A number for a message, written compactly: the shortest text that reads back to the same
/// `f64` when it is short (`0.85`, `1e300`, `5e-324`: subnormals as they are), else rounded
/// to four significant digits, as a decimal when that is short (`0.0124` for
/// 0.012400000000000001) and in exponent form otherwise (`3.142e15`), never 300 digits.
/// The one number formatter of every message (the core's, the scenario's, the CLI's, the
/// tuner's); allocation-free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compact(pub f64);

/// A fixed buffer for one formatted number: writing more than it holds is an error.
struct NumBuf {
    bytes: [u8; 40],
    len: usize,
}

impl NumBuf {
    fn of(args: fmt::Arguments<'_>) -> Option<Self> {
        let mut b = Self {
            bytes: [0; 40],
            len: 0,
        };
        fmt::write(&mut b, args).ok()?;
        Some(b)
    }

    fn as_str(&self) -> &str {
        // only `write_str` fills the buffer, with whole `&str`s
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or("")
    }
}

impl fmt::Write for NumBuf {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        if end > self.bytes.len() {
            return Err(fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        for short in [
            NumBuf::of(format_args!("{v}")),
            NumBuf::of(format_args!("{v:e}")),
        ]
        .into_iter()
        .flatten()
        {
            if short.len <= 12 {
                return f.write_str(short.as_str());
            }
        }
        let Some(rounded) = NumBuf::of(format_args!("{v:.3e}")) else {
            return write!(f, "{v:.3e}");
        };
        if let Ok(r) = rounded.as_str().parse::<f64>() {
            if let Some(b) = NumBuf::of(format_args!("{r}")) {
                if b.len <= 10 {
                    return f.write_str(b.as_str());
                }
            }
        }
        let text = rounded.as_str();
        let (m, x) = text.split_once('e').unwrap_or((text, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        write!(f, "{m}e{x}")
    }
}

impl core::error::Error for ParamError {}

/// Checks that `value` is finite, then that `ok(value)` holds (in `F`, f64 or f32).
pub(crate) fn check<F: Real>(
    param: Param,
    value: F,
    allowed: &'static str,
    ok: impl FnOnce(F) -> bool,
) -> Result<F, ParamError> {
    if !value.is_finite() {
        return Err(ParamError::not_finite(param, value.to_f64()));
    }
    if !ok(value) {
        return Err(ParamError::new(param, value.to_f64(), allowed));
    }
    Ok(value)
}

/// [`check`] for a range bounded by `peer` (value `peer_value`): the error carries the peer.
pub(crate) fn check_relative<F: Real>(
    param: Param,
    value: F,
    allowed: &'static str,
    peer: Param,
    peer_value: F,
    ok: impl FnOnce(F) -> bool,
) -> Result<F, ParamError> {
    if !value.is_finite() {
        return Err(ParamError::not_finite(param, value.to_f64()));
    }
    if !ok(value) {
        return Err(ParamError::relative(
            param,
            value.to_f64(),
            allowed,
            peer,
            peer_value.to_f64(),
        ));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_rejects_non_finite_before_range() {
        let e = check(Param::Beta1, f64::NAN, "[0, 1)", |_| true).unwrap_err();
        assert_eq!(e.allowed(), "a finite number");
        assert_eq!(e.reason, Reason::NotFinite);
        assert_eq!(e.param, Param::Beta1);
        let e = check(Param::Beta1, 1.5, "[0, 1)", |v| (0.0..1.0).contains(&v)).unwrap_err();
        assert_eq!(e.allowed(), "[0, 1)");
        assert_eq!(e.reason, Reason::OutOfRange { allowed: "[0, 1)" });
        assert_eq!(e.value, 1.5);
        assert_eq!(check(Param::Beta1, 0.5, "[0, 1)", |v| v < 1.0), Ok(0.5));
    }

    #[test]
    fn a_relative_range_carries_its_peer() {
        let e = check_relative(Param::Beta2, 0.9, "(-1, beta1]", Param::Beta1, 0.5, |v| {
            v <= 0.5
        })
        .unwrap_err();
        assert_eq!(
            e.reason,
            Reason::Relative {
                allowed: "(-1, beta1]",
                peer: Param::Beta1,
                peer_value: 0.5
            }
        );
        assert_eq!(e.allowed(), "(-1, beta1]");
    }

    #[test]
    fn display_names_param_value_and_range() {
        let s = std::format!("{}", ParamError::new(Param::Cutoff, 6000.0, "(0, rate/2)"));
        assert_eq!(s, "cutoff = 6000 is out of range: allowed (0, rate/2)");
    }

    #[test]
    fn compact_numbers_are_short_and_exact_when_short() {
        let c = |v: f64| std::format!("{}", Compact(v));
        assert_eq!(c(0.85), "0.85");
        assert_eq!(c(1e300), "1e300");
        assert_eq!(c(-1e-300), "-1e-300");
        assert_eq!(c(5e-324), "5e-324");
        assert_eq!(c(1.0 / 3.0), "0.3333");
        assert_eq!(c(124.0 * 1e-4), "0.0124");
        assert_eq!(c(core::f64::consts::PI * 1e15), "3.142e15");
        assert_eq!(c(-1.0 / 3.0 * 1e-200), "-3.333e-201");
        assert_eq!(c(f64::NAN), "NaN");
        assert_eq!(c(f64::NEG_INFINITY), "-inf");
        assert_eq!(c(1.0 / 2.624 * 1e10), "3811000000");
        for v in [
            f64::MAX,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE / 3.0,
            1.0 / 7.0 * 1e-310,
        ] {
            assert!(c(v).len() <= 12, "{v}: {}", c(v));
        }
    }

    #[test]
    fn names_are_distinct_and_all_is_complete() {
        for (i, a) in Param::ALL.iter().enumerate() {
            assert_eq!(*a as usize, i, "ALL is in declaration order");
            for b in &Param::ALL[i + 1..] {
                assert_ne!(a.name(), b.name());
            }
        }
    }
}
