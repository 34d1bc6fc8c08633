//! Hardening laws of the von Mises material (DESIGN eq. 18): flow stress σ_Y(ε̄p) and H' = dσ_Y/dε̄p.

/// Isotropic hardening law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hardening {
    /// The paper's power law σ_Y = σy (1 + ε̄p/C)^(1/n) (eq. 18), C > 0, n ≥ 1.
    Power { c: f64, n: f64 },
    /// Constant hardening modulus H' ≥ 0 (Pa): σ_Y = σy + H' ε̄p.
    Linear { modulus: f64 },
    /// H' = 0.
    Perfect,
}

impl Hardening {
    /// Flow stress σ_Y(ε̄p) for initial yield stress σy (Pa).
    #[inline]
    pub fn flow_stress(&self, yield_stress: f64, plastic_strain_eq: f64) -> f64 {
        match *self {
            Hardening::Power { c, n } => yield_stress * (1.0 + plastic_strain_eq / c).powf(1.0 / n),
            Hardening::Linear { modulus } => yield_stress + modulus * plastic_strain_eq,
            Hardening::Perfect => yield_stress,
        }
    }

    /// Plastic modulus H' = dσ_Y/dε̄p (Pa) at ε̄p.
    #[inline]
    pub fn hardening_modulus(&self, yield_stress: f64, plastic_strain_eq: f64) -> f64 {
        match *self {
            Hardening::Power { c, n } => {
                yield_stress / (c * n) * (1.0 + plastic_strain_eq / c).powf(1.0 / n - 1.0)
            }
            Hardening::Linear { modulus } => modulus,
            Hardening::Perfect => 0.0,
        }
    }
}
