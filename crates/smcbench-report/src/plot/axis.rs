//! Axis ranges (clamped, never zero-width) and tick labels.

/// The largest |value| an axis spans: wider ranges are cut to it, so that every width and
/// padding stays finite.
pub const AXIS_MAX: f64 = 1e300;

/// The smallest width of an axis relative to its largest |end|: narrower ranges are widened,
/// as the tick computation needs a few significant digits between the ends (plotters'
/// key-point search loops forever on an infinite or rounding-degenerate range).
pub const AXIS_MIN_REL_WIDTH: f64 = 1e-9;

/// The most labelled ticks per axis (plotters' default, stated so that it stays bounded).
pub(super) const MAX_TICKS: usize = 10;

/// An axis range that plotters can draw: both ends finite, at most `AXIS_MAX` in
/// magnitude, lo < hi, and a width of at least `AXIS_MIN_REL_WIDTH` of the larger |end|.
/// NaN ends fall back to the other end (or (0, 1)); a degenerate range is padded by 10 % of
/// its magnitude (by 1 around 0).
pub fn axis_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = match (lo.is_nan(), hi.is_nan()) {
        (true, true) => return (0.0, 1.0),
        (true, false) => (hi, hi),
        (false, true) => (lo, lo),
        (false, false) => (lo, hi),
    };
    let (lo, hi) = (lo.clamp(-AXIS_MAX, AXIS_MAX), hi.clamp(-AXIS_MAX, AXIS_MAX));
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mag = lo.abs().max(hi.abs());
    if hi - lo > AXIS_MIN_REL_WIDTH * mag && hi - lo >= 1e-290 {
        return (lo, hi);
    }
    let mid = 0.5 * lo + 0.5 * hi;
    let pad = if mag < 1e-290 { 1.0 } else { mag * 0.1 };
    (mid - pad, mid + pad)
}

pub(super) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = (lo.clamp(-AXIS_MAX, AXIS_MAX), hi.clamp(-AXIS_MAX, AXIS_MAX));
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        return axis_range(lo, hi);
    }
    let pad = 0.05 * (hi - lo);
    axis_range(lo - pad, hi + pad)
}

/// The finite points of `pts`, with coordinates held within one range width beyond the axes
/// (x0..x1, y0..y1): a point far outside would make the backend trace a line across
/// billions of pixels. Points inside are unchanged.
pub(super) fn drawable(
    pts: Vec<(f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Vec<(f64, f64)> {
    let (wx, wy) = (x1 - x0, y1 - y0);
    pts.into_iter()
        .filter(|q| q.0.is_finite() && q.1.is_finite())
        .map(|(x, y)| (x.clamp(x0 - wx, x1 + wx), y.clamp(y0 - wy, y1 + wy)))
        .collect()
}

/// An axis tick label: at most four significant digits, trailing zeros trimmed.
pub fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

pub(super) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}
