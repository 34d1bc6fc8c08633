//! Wendland C2 kernel (docs/theory.md (2.4)–(2.5)) with support radius h, S = r/h:
//! W = C (1 − S)⁴ (1 + 4S), C = 7/(πh²) (2D), 21/(2πh³) (3D) (Dehnen & Aly 2012, Table 1). The
//! same function is used in 1D (tests only) with C = 3/(2h), its exact normalisation there.

use std::f64::consts::PI;

pub fn normalisation(dim: usize, h: f64) -> f64 {
    match dim {
        1 => 3.0 / (2.0 * h),
        2 => 7.0 / (PI * h * h),
        3 => 21.0 / (2.0 * PI * h * h * h),
        _ => panic!("Wendland C2: dimension {dim} not supported"),
    }
}

/// W/C for S = r/h.
#[inline]
pub fn shape(s: f64) -> f64 {
    let t = (1.0 - s).max(0.0);
    let t2 = t * t;
    t2 * t2 * (1.0 + 4.0 * s)
}

/// d(W/C)/dS = −20 S (1 − S)³.
#[inline]
pub fn shape_derivative(s: f64) -> f64 {
    let t = (1.0 - s).max(0.0);
    -20.0 * s * t * t * t
}
