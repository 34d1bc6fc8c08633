//! The kernel of a pair under variable resolution (docs/theory.md §27): each particle's support
//! radius h_I (`Particles::support`: support_ratio · dx_I from its own lattice spacing, graded
//! near a coarser lattice (27.8)), and every pair term taken with the symmetric
//! h_IJ = ½(h_I + h_J) (27.1). Symmetric h_IJ makes ∇_I W_IJ = −∇_J W_JI, so the
//! pair forces cancel and momentum is conserved exactly, as with one h. A uniform scene (one
//! spacing) keeps the one [`Kernel`] of the scene: the same arithmetic, bit for bit.

use super::Kernel;
use crate::math::Vector;

/// W and ∇W of a pair (I, J): the scene's kernel, or the kernel of h_IJ (27.1).
#[derive(Clone, Copy, Debug)]
pub struct PairKernel<'a, const D: usize> {
    /// The kernel of the largest support (uniform scenes: the only one).
    pub kernel: &'a Kernel<D>,
    /// Per-particle lattice spacing dx and support radius h (m, ghosts included), under
    /// variable resolution.
    variable: Option<(&'a [f64], &'a [f64])>,
}

impl<'a, const D: usize> PairKernel<'a, D> {
    /// One support radius for every pair.
    pub fn uniform(kernel: &'a Kernel<D>) -> Self {
        PairKernel { kernel, variable: None }
    }

    /// h_IJ = ½(h_I + h_J) from each particle's `support` (27.1); `spacing` its dx.
    pub fn variable(kernel: &'a Kernel<D>, spacing: &'a [f64], support: &'a [f64]) -> Self {
        PairKernel { kernel, variable: Some((spacing, support)) }
    }

    /// [`Self::variable`] when `variable`, else [`Self::uniform`].
    pub fn new(kernel: &'a Kernel<D>, spacing: &'a [f64], support: &'a [f64], variable: bool) -> Self {
        if variable {
            Self::variable(kernel, spacing, support)
        } else {
            Self::uniform(kernel)
        }
    }

    /// Whether the pairs have their own support radii.
    pub fn is_variable(&self) -> bool {
        self.variable.is_some()
    }

    /// Per-particle support radii h (m, ghosts included) under variable resolution.
    pub fn variable_support(&self) -> Option<&'a [f64]> {
        self.variable.map(|(_, h)| h)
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
            Some((_, h)) => 0.5 * (h[i] + h[j]),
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
        let h = dx.map(|dx| 2.4 * dx);
        let p = PairKernel::variable(&k, &dx, &h);
        let x = Vector::<2>::new(0.7e-3, -0.4e-3);
        let r = x.norm();
        // ∇_I W_IJ = −∇_J W_JI exactly (the same h_IJ, the same r, the negated x): (27.1).
        assert_eq!(p.gradient(0, 1, &x, r), -p.gradient(1, 0, &(-x), r));
        // Equal supports: h_IJ = ½(h + h) = h exactly, the scene's kernel.
        assert_eq!(p.gradient(0, 2, &x, r), k.gradient(&x, r));
        assert_eq!(p.support(0, 1), 0.5 * (2.4e-3 + 2.4 * 0.5e-3));
        assert_eq!(p.spacing(0, 1, 0.0), 0.75e-3);
    }
}
