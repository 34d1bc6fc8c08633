//! Smoothing kernels W(r, h) with compact support radius h (W = 0 for r ≥ h, the paper's
//! convention) and their gradients (docs/theory.md §2). One file per kernel; [`Kernel`] dispatches
//! on the kind once per call site, and every evaluation is branch-light so neighbour loops
//! vectorise.

pub mod cubic_spline;
pub mod pair;
pub mod wendland_c2;

use crate::math::Vector;
pub use pair::PairKernel;

/// Which kernel a scene uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// The paper's cubic spline (its eq. 13–15; docs/theory.md (2.1)–(2.3)), M4 with smoothing
    /// length h/2.
    CubicSpline,
    /// Wendland C2 (Wendland 1995; Dehnen & Aly 2012 normalisation; docs/theory.md (2.4)–(2.5)).
    WendlandC2,
}

/// A kernel of a given kind and support radius h in D dimensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel<const D: usize> {
    pub kind: KernelKind,
    /// Support radius h (m): W = 0 for r ≥ h.
    pub support_radius: f64,
    inv_h: f64,
    /// Normalisation constant (the paper's C), including 1/h^D.
    norm: f64,
}

impl<const D: usize> Kernel<D> {
    pub fn new(kind: KernelKind, support_radius: f64) -> Self {
        let h = support_radius;
        let norm = match kind {
            KernelKind::CubicSpline => cubic_spline::normalisation(D, h),
            KernelKind::WendlandC2 => wendland_c2::normalisation(D, h),
        };
        Kernel { kind, support_radius: h, inv_h: 1.0 / h, norm }
    }

    /// The normalisation constant C (including 1/h^D): W = C·shape(r/h).
    #[inline]
    pub fn normalisation(&self) -> f64 {
        self.norm
    }

    /// W(r) (1/m^D).
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let s = r * self.inv_h;
        self.norm
            * match self.kind {
                KernelKind::CubicSpline => cubic_spline::shape(s),
                KernelKind::WendlandC2 => wendland_c2::shape(s),
            }
    }

    /// dW/dr (1/m^(D+1)).
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        let s = r * self.inv_h;
        self.norm
            * self.inv_h
            * match self.kind {
                KernelKind::CubicSpline => cubic_spline::shape_derivative(s),
                KernelKind::WendlandC2 => wendland_c2::shape_derivative(s),
            }
    }

    /// ∇_I W_IJ for x_IJ = x_I − x_J at distance r = |x_IJ| (zero at r = 0).
    #[inline]
    pub fn gradient(&self, x_ij: &Vector<D>, r: f64) -> Vector<D> {
        if r <= 0.0 {
            return Vector::<D>::zeros();
        }
        x_ij * (self.dw_dr(r) / r)
    }
}
