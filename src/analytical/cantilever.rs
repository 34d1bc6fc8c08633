//! The Gray–Monaghan–Swift (2001) oscillating plate (docs/theory.md §19): initial velocity of the
//! first cantilever mode (19.3) and the thin-plate frequency (19.4).

use crate::material::Elastic;

/// kL of the first cantilever mode.
pub const FIRST_MODE_KL: f64 = 1.875;

/// c0 = sqrt(E/(3(1 − 2ν)ρ)) (m/s), the velocity scale of GMS 2001.
pub fn velocity_scale(e: &Elastic) -> f64 {
    (e.youngs_modulus / (3.0 * (1.0 - 2.0 * e.poisson_ratio) * e.density)).sqrt()
}

/// v_y(x) = V_f c0 [M(cos kx − cosh kx) − N(sin kx − sinh kx)]/Q for x ≥ 0 (0 in the clamp),
/// M = sin kL + sinh kL, N = cos kL + cosh kL, Q = 2(cos kL sinh kL − sin kL cosh kL).
pub fn first_mode_velocity(x: f64, length: f64, amplitude: f64, e: &Elastic) -> f64 {
    if x < 0.0 {
        return 0.0;
    }
    let k = FIRST_MODE_KL / length;
    let kl = FIRST_MODE_KL;
    let m = kl.sin() + kl.sinh();
    let n = kl.cos() + kl.cosh();
    let q = 2.0 * (kl.cos() * kl.sinh() - kl.sin() * kl.cosh());
    let kx = k * x;
    amplitude * velocity_scale(e) * (m * (kx.cos() - kx.cosh()) - n * (kx.sin() - kx.sinh())) / q
}

/// Thin-plate angular frequency ω = sqrt(E H² k⁴ / (12 ρ (1 − ν²))) (rad/s), plane strain.
pub fn thin_plate_omega(length: f64, thickness: f64, e: &Elastic) -> f64 {
    let k = FIRST_MODE_KL / length;
    let nu = e.poisson_ratio;
    (e.youngs_modulus * thickness * thickness * k.powi(4) / (12.0 * e.density * (1.0 - nu * nu))).sqrt()
}

/// Thin-plate period 2π/ω (s).
pub fn thin_plate_period(length: f64, thickness: f64, e: &Elastic) -> f64 {
    2.0 * std::f64::consts::PI / thin_plate_omega(length, thickness, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_values_of_the_plate() {
        let e = Elastic { density: 1000.0, youngs_modulus: 2.0e6, poisson_ratio: 0.3975 };
        let w = thin_plate_omega(0.2, 0.02, &e);
        assert!((w - 24.7).abs() < 0.05, "ω = {w}");
        assert!((thin_plate_period(0.2, 0.02, &e) - 0.254).abs() < 1e-3);
        assert_eq!(first_mode_velocity(0.0, 0.2, 0.01, &e), 0.0);
    }
}
