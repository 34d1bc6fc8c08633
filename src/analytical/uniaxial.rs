//! Closed forms of a von Mises material point with isotropic hardening (small strain, SI
//! units) under monotonic uniaxial stress and uniaxial strain, loading from the virgin state
//! in tension (ε > 0) or compression (ε < 0), and elastic unloading.
//!
//! Notation: E, ν, G = E/(2(1+ν)), K = E/(3(1−2ν)), λ; σy initial yield stress, σ_Y(ε̄p) the flow
//! stress (docs/theory.md (10.4)), H'(ε̄p) = dσ_Y/dε̄p (10.5); σ̄ the von Mises stress (10.2).
//! Plastic flow is deviatoric and along n = (3/2) s/σ̄ (associated), so under a stress state
//! with s ∝ ±(2, −1, −1)/3 the axial plastic strain is ε^p_xx = ±ε̄p and the lateral ones
//! ∓ε̄p/2.
//!
//! ## Uniaxial stress (σ_xx = σ, all other σ_ij = 0)
//!
//! σ̄ = |σ|, and ε_xx = σ/E + sign(σ) ε̄p. Elastic for |ε| ≤ σy/E, σ = Eε. Beyond, with
//! |σ| = σ_Y(ε̄p):
//!
//! ```text
//!     σ_Y(ε̄p) + E ε̄p = E |ε|          → ε̄p, then σ = sign(ε) σ_Y(ε̄p)
//! ```
//!
//! linear: ε̄p = (E|ε| − σy)/(E + H'), tangent dσ/dε = E H'/(E + H'); perfect: |σ| = σy;
//! power law σ_Y = σy(1 + ε̄p/C)^(1/n): solved by Newton (see [`solve_plastic_strain`]).
//! Lateral strain ε_yy = ε_zz = −ν σ/E − sign(σ) ε̄p/2.
//!
//! Unloading from ε_max (on the monotonic curve, stress σ_max, ε̄p_max) is elastic with slope E
//! while |σ| ≤ σ_Y(ε̄p_max) (isotropic hardening: reverse yield at −sign(σ_max) σ_Y(ε̄p_max)):
//! σ = σ_max − E(ε_max − ε), and zero stress is reached at the residual strain
//! ε_res = ε_max − σ_max/E = sign(σ_max) ε̄p_max.
//!
//! ## Uniaxial strain (ε_xx = e, all other ε_ij = 0)
//!
//! Volumetric strain e, so the mean stress is p = K e throughout (plastic flow is
//! isochoric). Deviatoric strain e_xx = (2/3)e, e_yy = e_zz = −e/3; by symmetry
//! s = (s_xx, −s_xx/2, −s_xx/2), σ̄ = (3/2)|s_xx| = |σ_xx − σ_lat|. Elastic:
//! σ_xx = (λ + 2G) e, σ_lat = λ e, σ̄ = 2G|e|, first yield at |e| = σy/(2G). Plastic:
//!
//! ```text
//!     s_xx = 2G((2/3) e − sign(e) ε̄p)   ⇒   σ̄ = 2G|e| − 3G ε̄p = σ_Y(ε̄p)
//!     σ_Y(ε̄p) + 3G ε̄p = 2G |e|           → ε̄p
//!     σ_xx = K e + (2/3) sign(e) σ̄,   σ_lat = K e − (1/3) sign(e) σ̄
//! ```
//!
//! Tangent: differentiating σ_Y + 3Gε̄p = 2G|e| gives dε̄p/d|e| = 2G/(H' + 3G) and
//! dσ̄/d|e| = H' dε̄p/d|e| = 2G H'/(H' + 3G), so
//!
//! ```text
//!     dσ_xx/de = K + (2/3)·2G H'/(H' + 3G) = K + (4/3) G · H'/(H' + 3G)
//!              = K + (4/9) · 3G H'/(3G + H')
//! ```
//!
//! which is λ + 2G = K + 4G/3 for H' → ∞ (elastic) and K for perfect plasticity.

use crate::material::{Hardening, VonMises};

/// Stress state of uniaxial stress at axial strain ε.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniaxialStress {
    /// Axial stress σ_xx (Pa).
    pub stress: f64,
    /// Lateral strains ε_yy = ε_zz.
    pub lateral_strain: f64,
    /// Equivalent plastic strain ε̄p.
    pub plastic_strain_eq: f64,
    /// Tangent dσ_xx/dε_xx (Pa).
    pub tangent: f64,
}

/// Stress state of uniaxial strain at axial strain e.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniaxialStrain {
    /// Axial stress σ_xx (Pa).
    pub axial_stress: f64,
    /// Lateral stresses σ_yy = σ_zz (Pa).
    pub lateral_stress: f64,
    /// Equivalent plastic strain ε̄p.
    pub plastic_strain_eq: f64,
    /// Tangent dσ_xx/de (Pa).
    pub tangent: f64,
}

/// The ε̄p ≥ 0 with σ_Y(ε̄p) + a·ε̄p = target (a > 0, target > σy), the plastic equation of both
/// uniaxial states (a = E, target = E|ε| for uniaxial stress; a = 3G, target = 2G|e| for
/// uniaxial strain). Closed form for linear and perfect hardening. For the power law,
/// g(ε̄p) = σ_Y(ε̄p) + a ε̄p − target is increasing and concave with g(0) < 0, so Newton from
/// ε̄p = 0 converges monotonically from below; it stops when the update is below 1e-15 of ε̄p
/// (round-off) or after 100 iterations.
pub fn solve_plastic_strain(hardening: &Hardening, yield_stress: f64, a: f64, target: f64) -> f64 {
    if target <= yield_stress {
        return 0.0;
    }
    match *hardening {
        Hardening::Linear { modulus } => (target - yield_stress) / (a + modulus),
        Hardening::Perfect => (target - yield_stress) / a,
        Hardening::Power { .. } => {
            let mut p = 0.0f64;
            for _ in 0..100 {
                let (sy, h) = hardening.flow_stress_and_modulus(yield_stress, p);
                let dp = -(sy + a * p - target) / (a + h);
                let next = (p + dp).max(0.0);
                if (next - p).abs() <= 1e-15 * next {
                    return next;
                }
                p = next;
            }
            p
        }
    }
}

/// Uniaxial stress at axial strain `strain`, monotonic loading from zero.
pub fn uniaxial_stress(m: &VonMises, strain: f64) -> UniaxialStress {
    let e = m.elastic.youngs_modulus;
    let nu = m.elastic.poisson_ratio;
    let sign = strain.signum();
    let p = solve_plastic_strain(&m.hardening, m.yield_stress, e, e * strain.abs());
    let (stress, tangent) = if p == 0.0 {
        (e * strain, e)
    } else {
        let (sy, h) = m.hardening.flow_stress_and_modulus(m.yield_stress, p);
        (sign * sy, e * h / (e + h))
    };
    UniaxialStress { stress, lateral_strain: -nu * stress / e - sign * 0.5 * p, plastic_strain_eq: p, tangent }
}

/// Axial stress after monotonic uniaxial-stress loading to `strain_max` and elastic unloading
/// to `strain` (valid while |σ| ≤ σ_Y(ε̄p_max), i.e. before reverse yield).
pub fn uniaxial_stress_unloading(m: &VonMises, strain_max: f64, strain: f64) -> f64 {
    uniaxial_stress(m, strain_max).stress - m.elastic.youngs_modulus * (strain_max - strain)
}

/// Residual axial strain at zero stress after loading to `strain_max` and unloading:
/// ε_max − σ_max/E (= sign(ε_max) ε̄p_max).
pub fn uniaxial_stress_residual_strain(m: &VonMises, strain_max: f64) -> f64 {
    strain_max - uniaxial_stress(m, strain_max).stress / m.elastic.youngs_modulus
}

/// Uniaxial strain at axial strain `strain`, monotonic loading from zero.
pub fn uniaxial_strain(m: &VonMises, strain: f64) -> UniaxialStrain {
    let g = m.elastic.shear_modulus();
    let k = m.elastic.bulk_modulus();
    let sign = strain.signum();
    let p = solve_plastic_strain(&m.hardening, m.yield_stress, 3.0 * g, 2.0 * g * strain.abs());
    let (sbar, tangent) = if p == 0.0 {
        (2.0 * g * strain.abs(), m.elastic.p_wave_modulus())
    } else {
        let (sy, h) = m.hardening.flow_stress_and_modulus(m.yield_stress, p);
        (sy, k + 4.0 / 3.0 * g * h / (h + 3.0 * g))
    };
    UniaxialStrain {
        axial_stress: k * strain + 2.0 / 3.0 * sign * sbar,
        lateral_stress: k * strain - 1.0 / 3.0 * sign * sbar,
        plastic_strain_eq: p,
        tangent,
    }
}

/// Yield strain of uniaxial stress, σy/E.
pub fn uniaxial_stress_yield_strain(m: &VonMises) -> f64 {
    m.yield_stress / m.elastic.youngs_modulus
}

/// Yield strain of uniaxial strain, σy/(2G).
pub fn uniaxial_strain_yield_strain(m: &VonMises) -> f64 {
    m.yield_stress / (2.0 * m.elastic.shear_modulus())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Elastic, PlasticIntegrator};

    fn al(hardening: Hardening) -> VonMises {
        VonMises {
            elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
            yield_stress: 100e6,
            hardening,
            integrator: PlasticIntegrator::RadialReturn,
            failure_strain: f64::INFINITY,
        }
    }

    /// The tangents stated in the doc equal central differences of the closed forms
    /// (relative 1e-6, the difference's truncation error), and the curves are continuous
    /// and odd in ε.
    #[test]
    fn tangents_match_differences() {
        for law in [Hardening::Power { c: 0.002, n: 10.0 }, Hardening::Linear { modulus: 6.86e9 }, Hardening::Perfect] {
            let m = al(law);
            for f in [0.5, 1.5, 3.0, 20.0] {
                let e = f * uniaxial_stress_yield_strain(&m);
                let d = 1e-5 * e;
                let fd = (uniaxial_stress(&m, e + d).stress - uniaxial_stress(&m, e - d).stress) / (2.0 * d);
                let t = uniaxial_stress(&m, e).tangent;
                assert!((fd - t).abs() <= 1e-6 * m.elastic.youngs_modulus, "{law:?} {f}: {fd} {t}");
                assert_eq!(uniaxial_stress(&m, -e).stress, -uniaxial_stress(&m, e).stress);
                let e = f * uniaxial_strain_yield_strain(&m);
                let d = 1e-5 * e;
                let fd = (uniaxial_strain(&m, e + d).axial_stress - uniaxial_strain(&m, e - d).axial_stress) / (2.0 * d);
                let t = uniaxial_strain(&m, e).tangent;
                assert!((fd - t).abs() <= 1e-6 * m.elastic.youngs_modulus, "{law:?} {f}: {fd} {t}");
                let u = uniaxial_strain(&m, e);
                let sbar = (u.axial_stress - u.lateral_stress).abs();
                assert!((sbar - m.flow_stress(u.plastic_strain_eq)).abs() < 1e-6 || u.plastic_strain_eq == 0.0);
            }
        }
    }
}
