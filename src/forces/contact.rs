//! Penalty contact between particles of different bodies (docs/theory.md (13.1)–(13.2)): a pair
//! closer than d = ½(dx_I + dx_J) is pushed apart by F = k (d − r) x_IJ/r with
//! k = κ·min(M_I, M_J)·d^(D−2), M = λ + 2G of each particle's material, from the potential
//! ½ k (d − r)². It only pushes, so bodies neither glue nor transmit tension. With κ ~ 1 the
//! contact spring is as stiff as a particle's own lattice bond, which keeps it inside the stable
//! step.

use crate::math::Vector;

#[derive(Clone, Copy, Debug)]
pub struct PenaltyContact<'a> {
    /// κ·M of each particle (Pa), ghosts included.
    pub modulus: &'a [f64],
}

impl PenaltyContact<'_> {
    /// Force on I from J (N; N/m in 2D) and the pair's potential energy (J).
    #[inline]
    pub fn pair<const D: usize>(&self, i: usize, j: usize, x_ij: &Vector<D>, dx_i: f64, dx_j: f64) -> (Vector<D>, f64) {
        let d = 0.5 * (dx_i + dx_j);
        let r = x_ij.norm();
        if r >= d || r <= 0.0 {
            return (Vector::<D>::zeros(), 0.0);
        }
        let k = self.modulus[i].min(self.modulus[j]) * d.powi(D as i32 - 2);
        let overlap = d - r;
        (x_ij * (k * overlap / r), 0.5 * k * overlap * overlap)
    }
}
