//! Stage 1 of a step: the velocity gradient (DESIGN eq. 8 in difference form, eq. 11), with the
//! optional Bonet–Lok kernel gradient correction, and the density rate by continuity.
//! A gather loop: each particle sums over its own neighbour list, so the result does not
//! depend on the number of threads.

use crate::kernel::Kernel;
use crate::math::{inverse_with_relative_det, Matrix, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use rayon::prelude::*;

/// Computes L_I = [Σ_J V_J (v_J − v_I) ⊗ ∇_I W_IJ] · B_I and dρ_I/dt = Σ_J m_J (v_I − v_J)·∇_I W_IJ
/// for the first `n_real` particles, with V_J = m_J/ρ_J and B_I the correction
/// [Σ_J V_J (x_J − x_I) ⊗ ∇_I W_IJ]⁻¹ (identity without correction). B_I makes L exact for any
/// affine velocity field, also at free surfaces where the plain sum loses neighbours.
pub fn velocity_gradient<const D: usize>(
    particles: &mut Particles<D>,
    n_real: usize,
    neighbours: &NeighbourList,
    kernel: &Kernel<D>,
    gradient_correction: bool,
) {
    let Particles { position, velocity, mass, density, velocity_gradient, density_rate, correction, .. } = particles;
    let (position, velocity, mass, density) = (&position[..], &velocity[..], &mass[..], &density[..]);
    velocity_gradient[..n_real]
        .par_iter_mut()
        .zip(density_rate[..n_real].par_iter_mut())
        .zip(correction[..n_real].par_iter_mut())
        .enumerate()
        .for_each(|(i, ((l_out, rho_rate), b_out))| {
            let xi = position[i];
            let vi = velocity[i];
            let mut l = Matrix::<D>::zeros();
            let mut m = Matrix::<D>::zeros();
            let mut drho = 0.0;
            for &j in neighbours.of(i) {
                let j = j as usize;
                let x_ij: Vector<D> = xi - position[j];
                let r = x_ij.norm();
                let grad = kernel.gradient(&x_ij, r);
                let v_ji = velocity[j] - vi;
                let vol = mass[j] / density[j];
                l += (v_ji * vol) * grad.transpose();
                m -= (x_ij * vol) * grad.transpose();
                drho -= mass[j] * v_ji.dot(&grad);
            }
            if gradient_correction {
                *b_out = invert_well_conditioned(&m).unwrap_or_else(Matrix::<D>::identity);
                l *= *b_out;
            }
            *l_out = l;
            *rho_rate = drho;
        });
}

/// Inverse of the correction matrix, or `None` when it is (nearly) singular — a particle with
/// too few neighbours keeps the uncorrected gradient rather than an amplified one.
#[inline]
fn invert_well_conditioned<const D: usize>(m: &Matrix<D>) -> Option<Matrix<D>> {
    match inverse_with_relative_det(m) {
        Some((inv, det)) if det.abs() >= 1e-3 => Some(inv),
        _ => None,
    }
}
