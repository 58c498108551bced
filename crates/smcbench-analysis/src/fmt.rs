//! Numbers in messages and tables.

pub use smcbench_sim::scenario::compact;

/// A number for tables: four significant digits, exponent form outside [1e-3, 1e5).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// An optional number, "never" for `None`.
pub fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_else(|| "never".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers_stay_short() {
        assert_eq!(compact(1e300), "1e300");
        assert_eq!(compact(0.85), "0.85");
        assert_eq!(compact(-0.5), "-0.5");
        assert_eq!(compact(5e-324), "5e-324");
        assert_eq!(compact(1.0 / 3.0), "0.3333");
        assert_eq!(compact(f64::NAN), "NaN");
    }
}
