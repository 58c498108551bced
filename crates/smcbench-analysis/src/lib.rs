//! Design formulas (work in progress).
