//! Artificial stress against the tensile instability (Monaghan 2000; Gray, Monaghan & Swift 2001),
//! docs/theory.md (7.1)–(7.3): in the principal frame of σ, R'_a = −ε σ'_a/ρ² for tensile σ'_a > 0
//! (else 0), rotated back; the momentum sum gains m_J (R_I + R_J) f_IJⁿ · ∇_I W_IJ with
//! f_IJ = W(r_IJ)/W(Δp), Δp the initial particle spacing.

use crate::kernel::Kernel;
use crate::math::{embed_matrix, Matrix};
use nalgebra::SymmetricEigen;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArtificialStressTerm {
    pub epsilon: f64,
    pub exponent: f64,
    /// 1 / W(Δp) (m^D).
    pub inv_w_spacing: f64,
}

impl ArtificialStressTerm {
    pub fn new<const D: usize>(epsilon: f64, exponent: f64, kernel: &Kernel<D>, spacing: f64) -> Self {
        ArtificialStressTerm { epsilon, exponent, inv_w_spacing: 1.0 / kernel.w(spacing) }
    }

    /// fⁿ = (W(r)/W(Δp))ⁿ.
    #[inline]
    pub fn weight<const D: usize>(&self, kernel: &Kernel<D>, r: f64) -> f64 {
        (kernel.w(r) * self.inv_w_spacing).powf(self.exponent)
    }

    /// fⁿ of the pair (I, J): under variable resolution (W(r, h_IJ)/W(Δp_IJ, h_IJ))ⁿ with
    /// Δp_IJ = ½(dx_I + dx_J) (27.1), otherwise [`Self::weight`].
    #[inline]
    pub fn pair_weight<const D: usize>(&self, pairs: &crate::kernel::PairKernel<'_, D>, i: usize, j: usize, r: f64) -> f64 {
        if !pairs.is_variable() {
            return self.weight(pairs.kernel, r);
        }
        let k = pairs.of(i, j);
        (k.w(r) / k.w(pairs.spacing(i, j, 0.0))).powf(self.exponent)
    }

    /// R of a particle from its in-plane stress block σ (Pa) and density ρ.
    /// (The D×D block is padded to 3×3 for the eigen-solve; the padding's zero eigenvalue adds nothing.)
    pub fn tensor<const D: usize>(&self, sigma: &Matrix<D>, rho: f64) -> Matrix<D> {
        let eig = SymmetricEigen::new(embed_matrix(sigma));
        let mut r3 = nalgebra::Matrix3::<f64>::zeros();
        for a in 0..3 {
            let s = eig.eigenvalues[a];
            if s > 0.0 {
                let q = eig.eigenvectors.column(a);
                r3 += (q * q.transpose()) * (-self.epsilon * s / (rho * rho));
            }
        }
        Matrix::<D>::from_fn(|a, b| r3[(a, b)])
    }
}
