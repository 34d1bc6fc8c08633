//! Monaghan artificial viscosity (Monaghan & Gingold 1983; Monaghan 1992), docs/theory.md
//! (6.1)–(6.3): Π_IJ = (−α c̄ μ + β μ²)/ρ̄ when v_IJ·x_IJ < 0, else 0, with
//! μ = ℓ v_IJ·x_IJ/(r² + 0.01ℓ²), ℓ the smoothing length (h/2 in the paper's kernel convention),
//! c̄ and ρ̄ pair means. Not in the paper; needed for impact.

use crate::math::Vector;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonaghanViscosity {
    pub alpha: f64,
    pub beta: f64,
    /// Smoothing length ℓ = h/2 (m).
    pub smoothing_length: f64,
}

impl MonaghanViscosity {
    /// The viscosity of the pair (I, J): ℓ = ½ h_IJ under variable resolution (27.1), itself
    /// otherwise. Symmetric in I and J like h_IJ.
    #[inline]
    pub fn of_pair<const D: usize>(&self, pairs: &crate::kernel::PairKernel<'_, D>, i: usize, j: usize) -> Self {
        if pairs.is_variable() {
            MonaghanViscosity { smoothing_length: 0.5 * pairs.support(i, j), ..*self }
        } else {
            *self
        }
    }

    /// Π_IJ (m⁵/(kg·s²), a stress over density squared like σ/ρ²). Symmetric in I and J, so
    /// the pair forces cancel and momentum is conserved.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn pi<const D: usize>(&self, x_ij: &Vector<D>, r: f64, v_ij: &Vector<D>, rho_i: f64, rho_j: f64, c_i: f64, c_j: f64) -> f64 {
        let vx = v_ij.dot(x_ij);
        if vx >= 0.0 {
            return 0.0;
        }
        let l = self.smoothing_length;
        let mu = l * vx / (r * r + 0.01 * l * l);
        let rho_bar = 0.5 * (rho_i + rho_j);
        let c_bar = 0.5 * (c_i + c_j);
        (-self.alpha * c_bar * mu + self.beta * mu * mu) / rho_bar
    }
}

/// The vectorised loops' constants of a viscosity, or zeros without one.
impl From<Option<MonaghanViscosity>> for crate::simd::ViscConsts {
    fn from(viscosity: Option<MonaghanViscosity>) -> Self {
        match viscosity {
            Some(av) => crate::simd::ViscConsts {
                alpha: av.alpha,
                beta: av.beta,
                l: av.smoothing_length,
                eps_l2: 0.01 * av.smoothing_length * av.smoothing_length,
            },
            None => crate::simd::ViscConsts::default(),
        }
    }
}
