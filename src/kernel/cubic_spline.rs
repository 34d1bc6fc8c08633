//! The paper's cubic spline (its eq. 13–15; docs/theory.md (2.1)–(2.3)), S = r/h:
//!
//! W = C·(2/3)(1 − 6S² + 6S³) for 0 ≤ S ≤ ½, C·(4/3)(1 − S)³ for ½ < S ≤ 1, 0 beyond;
//! C = 2/h (1D), 60/(7πh²) (2D), 12/(πh³) (3D).

use std::f64::consts::PI;

/// The paper's constant C for dimension `dim` and support radius h.
pub fn normalisation(dim: usize, h: f64) -> f64 {
    match dim {
        1 => 2.0 / h,
        2 => 60.0 / (7.0 * PI * h * h),
        3 => 12.0 / (PI * h * h * h),
        _ => panic!("cubic spline: dimension {dim} not supported"),
    }
}

/// W/C as a function of S = r/h.
#[inline]
pub fn shape(s: f64) -> f64 {
    let t = (1.0 - s).max(0.0);
    let inner = (2.0 / 3.0) * (1.0 - 6.0 * s * s + 6.0 * s * s * s);
    let outer = (4.0 / 3.0) * t * t * t;
    if s <= 0.5 {
        inner
    } else {
        outer
    }
}

/// d(W/C)/dS.
#[inline]
pub fn shape_derivative(s: f64) -> f64 {
    let t = (1.0 - s).max(0.0);
    let inner = -8.0 * s + 12.0 * s * s;
    let outer = -4.0 * t * t;
    if s <= 0.5 {
        inner
    } else {
        outer
    }
}
