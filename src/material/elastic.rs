//! Isotropic linear elasticity: Hooke's law, the De matrix of the paper's eq. 12/16
//! (docs/theory.md (9.1)–(9.5)).

use crate::math::SymTensor;

/// Isotropic elastic constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    /// Reference density ρ0 (kg/m³).
    pub density: f64,
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (−1 < ν < 0.5).
    pub poisson_ratio: f64,
}

impl Elastic {
    /// Shear modulus G = E / (2(1 + ν)) (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
    /// Lamé's first parameter λ = Eν / ((1 + ν)(1 − 2ν)) (Pa).
    pub fn lame_lambda(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.youngs_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }
    /// Bulk modulus K = E / (3(1 − 2ν)) (Pa).
    pub fn bulk_modulus(&self) -> f64 {
        self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }
    /// P-wave (constrained) modulus λ + 2G (Pa).
    pub fn p_wave_modulus(&self) -> f64 {
        self.lame_lambda() + 2.0 * self.shear_modulus()
    }
    /// Longitudinal wave speed c = sqrt((λ + 2G)/ρ) (m/s), the speed in the stable step.
    pub fn sound_speed(&self) -> f64 {
        (self.p_wave_modulus() / self.density).sqrt()
    }

    /// Hooke's law Δσ = λ tr(Δε) I + 2G Δε.
    #[inline]
    pub fn stress_increment(&self, de: &SymTensor) -> SymTensor {
        let (l, g) = (self.lame_lambda(), self.shear_modulus());
        let ltr = l * de.trace();
        let d = de.0;
        SymTensor([ltr + 2.0 * g * d[0], ltr + 2.0 * g * d[1], ltr + 2.0 * g * d[2], 2.0 * g * d[3], 2.0 * g * d[4], 2.0 * g * d[5]])
    }

    /// Inverse of Hooke's law: the elastic strain of a stress.
    #[inline]
    pub fn strain_of_stress(&self, s: &SymTensor) -> SymTensor {
        let k = self.bulk_modulus();
        let g = self.shear_modulus();
        let dev = s.deviator();
        dev * (1.0 / (2.0 * g)) + SymTensor::IDENTITY * (s.mean() / (3.0 * k))
    }

    /// Elastic strain energy density ½ σ:C⁻¹:σ = p²/(2K) + s:s/(4G) (J/m³).
    #[inline]
    pub fn strain_energy_density(&self, s: &SymTensor) -> f64 {
        let p = s.mean();
        let dev = s.deviator();
        p * p / (2.0 * self.bulk_modulus()) + dev.ddot(&dev) / (4.0 * self.shear_modulus())
    }
}
