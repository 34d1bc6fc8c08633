//! The kernel of a pair under variable resolution (docs/theory.md §27): each particle's support
//! radius h_I = support_ratio · dx_I from its own lattice spacing, and every pair term taken with
//! the symmetric h_IJ = ½(h_I + h_J) (27.1). Symmetric h_IJ makes ∇_I W_IJ = −∇_J W_JI, so the
//! pair forces cancel and momentum is conserved exactly, as with one h. A uniform scene (one
//! spacing) keeps the one [`Kernel`] of the scene: the same arithmetic, bit for bit.

use super::Kernel;
use crate::math::Vector;

/// W and ∇W of a pair (I, J): the scene's kernel, or the kernel of h_IJ (27.1).
#[derive(Clone, Copy, Debug)]
pub struct PairKernel<'a, const D: usize> {
    /// The kernel of the largest support (uniform scenes: the only one).
    pub kernel: &'a Kernel<D>,
    /// Per-particle lattice spacing dx (m, ghosts included) and h/dx, under variable resolution.
    variable: Option<(&'a [f64], f64)>,
}

impl<'a, const D: usize> PairKernel<'a, D> {
    /// One support radius for every pair.
    pub fn uniform(kernel: &'a Kernel<D>) -> Self {
        PairKernel { kernel, variable: None }
    }

    /// h_IJ = `support_ratio` · ½(dx_I + dx_J) from each particle's `spacing` (27.1).
    pub fn variable(kernel: &'a Kernel<D>, spacing: &'a [f64], support_ratio: f64) -> Self {
        PairKernel { kernel, variable: Some((spacing, support_ratio)) }
    }

    /// [`Self::variable`] with `support_ratio` = Some(h/dx), else [`Self::uniform`].
    pub fn new(kernel: &'a Kernel<D>, spacing: &'a [f64], support_ratio: Option<f64>) -> Self {
        match support_ratio {
            Some(q) => Self::variable(kernel, spacing, q),
            None => Self::uniform(kernel),
        }
    }

    /// Whether the pairs have their own support radii.
    pub fn is_variable(&self) -> bool {
        self.variable.is_some()
    }

    /// Per-particle spacings dx (m, ghosts included) and h/dx under variable resolution.
    pub fn variable_spacing(&self) -> Option<(&'a [f64], f64)> {
        self.variable
    }

    /// Mean lattice spacing ½(dx_I + dx_J) of the pair (m); `uniform` for a uniform scene.
    #[inline]
    pub fn spacing(&self, i: usize, j: usize, uniform: f64) -> f64 {
        match self.variable {
            None => uniform,
            Some((dx, _)) => 0.5 * (dx[i] + dx[j]),
        }
    }

    /// h_IJ (m), (27.1).
    #[inline]
    pub fn support(&self, i: usize, j: usize) -> f64 {
        match self.variable {
            None => self.kernel.support_radius,
            Some((dx, q)) => q * (0.5 * (dx[i] + dx[j])),
        }
    }

    /// The kernel of the pair: the scene's, or a copy with support h_IJ.
    #[inline]
    pub fn of(&self, i: usize, j: usize) -> Kernel<D> {
        match self.variable {
            None => *self.kernel,
            Some(_) => Kernel::new(self.kernel.kind, self.support(i, j)),
        }
    }

    /// W(r, h_IJ) (1/m^D).
    #[inline]
    pub fn w(&self, i: usize, j: usize, r: f64) -> f64 {
        match self.variable {
            None => self.kernel.w(r),
            Some(_) => self.of(i, j).w(r),
        }
    }

    /// ∇_I W(x_IJ, h_IJ), r = |x_IJ| (1/m^(D+1)).
    #[inline]
    pub fn gradient(&self, i: usize, j: usize, x_ij: &Vector<D>, r: f64) -> Vector<D> {
        match self.variable {
            None => self.kernel.gradient(x_ij, r),
            Some(_) => self.of(i, j).gradient(x_ij, r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    #[test]
    fn pair_gradients_are_antisymmetric_and_uniform_pairs_match_the_scene_kernel() {
        let k = Kernel::<2>::new(KernelKind::CubicSpline, 2.4e-3);
        let dx = [1.0e-3, 0.5e-3, 1.0e-3];
        let p = PairKernel::variable(&k, &dx, 2.4);
        let x = Vector::<2>::new(0.7e-3, -0.4e-3);
        let r = x.norm();
        // ∇_I W_IJ = −∇_J W_JI exactly (the same h_IJ, the same r, the negated x): (27.1).
        assert_eq!(p.gradient(0, 1, &x, r), -p.gradient(1, 0, &(-x), r));
        // Equal spacings: h_IJ = 2.4 · ½(dx + dx) = 2.4 dx exactly, the scene's kernel.
        assert_eq!(p.gradient(0, 2, &x, r), k.gradient(&x, r));
        assert_eq!(p.support(0, 1), 2.4 * 0.75e-3);
    }
}
