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
    /// n when it is a whole number from 1 to 16 (the shipped 4): fⁿ by multiplications
    /// (`powi`), several times cheaper per pair than `powf` and equal to it within a few ulp.
    pub whole_exponent: Option<i32>,
}

impl ArtificialStressTerm {
    pub fn new<const D: usize>(epsilon: f64, exponent: f64, kernel: &Kernel<D>, spacing: f64) -> Self {
        let whole_exponent = (exponent.fract() == 0.0 && (1.0..=16.0).contains(&exponent)).then_some(exponent as i32);
        ArtificialStressTerm { epsilon, exponent, inv_w_spacing: 1.0 / kernel.w(spacing), whole_exponent }
    }

    /// fⁿ of a ratio f ≥ 0.
    #[inline]
    fn power(&self, f: f64) -> f64 {
        match self.whole_exponent {
            Some(n) => f.powi(n),
            None => f.powf(self.exponent),
        }
    }

    /// fⁿ = (W(r)/W(Δp))ⁿ.
    #[inline]
    pub fn weight<const D: usize>(&self, kernel: &Kernel<D>, r: f64) -> f64 {
        self.power(kernel.w(r) * self.inv_w_spacing)
    }

    /// fⁿ of the pair (I, J): under variable resolution (W(r, h_IJ)/W(Δp_IJ, h_IJ))ⁿ with
    /// Δp_IJ = ½(dx_I + dx_J) (27.1), otherwise [`Self::weight`].
    #[inline]
    pub fn pair_weight<const D: usize>(&self, pairs: &crate::kernel::PairKernel<'_, D>, i: usize, j: usize, r: f64) -> f64 {
        if !pairs.is_variable() {
            return self.weight(pairs.kernel, r);
        }
        let k = pairs.of(i, j);
        self.power(k.w(r) / k.w(pairs.spacing(i, j, 0.0)))
    }

    /// R of a particle from its in-plane stress block σ (Pa) and density ρ.
    /// (The D×D block is padded to 3×3 for the eigen-solve; the padding's zero eigenvalue adds nothing.)
    pub fn tensor<const D: usize>(&self, sigma: &Matrix<D>, rho: f64) -> Matrix<D> {
        let m = embed_matrix(sigma);
        if no_tensile_principal_stress(&m) {
            // Most of a pressed body: R = 0 without the eigen-solve.
            return Matrix::<D>::zeros();
        }
        let eig = SymmetricEigen::new(m);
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

/// Whether the symmetric σ has no positive eigenvalue, i.e. −σ is positive semi-definite: every
/// principal minor of −σ (the diagonal entries, the three 2×2 minors, the determinant) ≥ 0
/// (Sylvester's criterion for semi-definite matrices). Where round-off decides a minor's sign
/// the largest eigenvalue is of round-off size, and so the R that (7.1) would give.
fn no_tensile_principal_stress(s: &nalgebra::Matrix3<f64>) -> bool {
    let n = -s;
    let (a, b, c) = (n[(0, 0)], n[(1, 1)], n[(2, 2)]);
    let (d, e, f) = (n[(0, 1)], n[(1, 2)], n[(0, 2)]);
    a >= 0.0 && b >= 0.0 && c >= 0.0 && a * b - d * d >= 0.0 && b * c - e * e >= 0.0 && a * c - f * f >= 0.0 && n.determinant() >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;

    fn term() -> ArtificialStressTerm {
        ArtificialStressTerm::new::<3>(0.3, 4.0, &Kernel::<3>::new(crate::kernel::KernelKind::CubicSpline, 2.4e-3), 1e-3)
    }

    /// The skip agrees with the eigen-solve on compressive, mixed and tensile states, in and
    /// out of the principal frame.
    #[test]
    fn compressive_states_skip_the_eigen_solve_with_the_same_tensor() {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let cases = [
            (nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(-3e8, -1e8, -2e7)), Some(true)),
            // A zero principal stress: rotated, round-off decides its sign, and R is of that size.
            (nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(-3e8, 0.0, -2e7)), None),
            (nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(-3e8, 1e6, -2e7)), Some(false)),
            (nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(2e8, 1e8, 3e7)), Some(false)),
            // Negative diagonal, but a shear large enough for one tensile principal stress.
            (nalgebra::Matrix3::new(-1e8, 2e8, 0.0, 2e8, -1e8, 0.0, 0.0, 0.0, -1e8), Some(false)),
        ];
        let t = term();
        for (principal, compressive) in cases {
            let s = rot * principal * rot.transpose();
            let s = (s + s.transpose()) * 0.5;
            if let Some(c) = compressive {
                assert_eq!(no_tensile_principal_stress(&s), c, "{principal}");
            }
            let r: Matrix<3> = t.tensor(&s, 2700.0);
            // The eigen-solve's own R for the same σ (the reference).
            let eig = SymmetricEigen::new(s);
            let mut reference = nalgebra::Matrix3::<f64>::zeros();
            for a in 0..3 {
                if eig.eigenvalues[a] > 0.0 {
                    let q = eig.eigenvectors.column(a);
                    reference += (q * q.transpose()) * (-0.3 * eig.eigenvalues[a] / (2700.0f64 * 2700.0));
                }
            }
            let scale = 0.3 * 3e8 / (2700.0f64 * 2700.0);
            assert!((r - reference).abs().max() <= 1e-12 * scale, "{principal}: {r} against {reference}");
            if compressive == Some(true) {
                assert_eq!(r, Matrix::<3>::zeros());
            }
        }
    }

    /// fⁿ by multiplications equals `powf` within a few ulp; a fractional n keeps `powf`.
    #[test]
    fn whole_exponent_weight_matches_powf() {
        let k = Kernel::<3>::new(crate::kernel::KernelKind::CubicSpline, 2.4e-3);
        let t = term();
        assert_eq!(t.whole_exponent, Some(4));
        for r in [0.0, 0.3e-3, 1e-3, 1.7e-3, 2.3e-3] {
            let exact = (k.w(r) * t.inv_w_spacing).powf(4.0);
            assert!((t.weight(&k, r) - exact).abs() <= 4.0 * f64::EPSILON * exact, "r = {r}");
        }
        let frac = ArtificialStressTerm::new::<3>(0.3, 2.5, &k, 1e-3);
        assert_eq!(frac.whole_exponent, None);
        assert_eq!(frac.weight(&k, 1e-3), (k.w(1e-3) * frac.inv_w_spacing).powf(2.5));
    }
}
