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
    let Particles { position, velocity, mass, density, velocity_gradient, density_rate, correction, pass_records, .. } = particles;
    let (position, velocity, mass, density) = (&position[..], &velocity[..], &mass[..], &density[..]);
    let fast = crate::simd::enabled() && D <= 3;
    let consts = crate::simd::KernelConsts::new(kernel);
    if fast {
        pass_records.resize(position.len(), crate::simd::Record::default());
        pass_records.par_iter_mut().enumerate().for_each(|(j, r)| {
            for a in 0..D {
                r.0[a] = position[j][a];
                r.0[D + a] = velocity[j][a];
            }
            r.0[2 * D] = mass[j];
            r.0[2 * D + 1] = density[j];
        });
    }
    let records = &pass_records[..];
    velocity_gradient[..n_real]
        .par_iter_mut()
        .zip(density_rate[..n_real].par_iter_mut())
        .zip(correction[..n_real].par_iter_mut())
        .enumerate()
        .for_each(|(i, ((l_out, rho_rate), b_out))| {
            let (mut l, m, drho) = if fast {
                fast_sums(i, neighbours.of(i), position, velocity, mass, density, records, kernel, &consts)
            } else {
                plain_sums(i, neighbours.of(i), position, velocity, mass, density, kernel)
            };
            if gradient_correction {
                *b_out = invert_well_conditioned(&m).unwrap_or_else(Matrix::<D>::identity);
                l *= *b_out;
            }
            *l_out = l;
            *rho_rate = drho;
        });
}

/// The neighbour sums of particle i, one pair at a time: the reference implementation
/// (and the path on CPUs without AVX-512).
#[inline]
fn plain_sums<const D: usize>(
    i: usize,
    list: &[u32],
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    mass: &[f64],
    density: &[f64],
    kernel: &Kernel<D>,
) -> (Matrix<D>, Matrix<D>, f64) {
    let xi = position[i];
    let vi = velocity[i];
    let mut l = Matrix::<D>::zeros();
    let mut m = Matrix::<D>::zeros();
    let mut drho = 0.0;
    for &j in list {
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
    (l, m, drho)
}

/// The same sums in blocks of 8 neighbours (`crate::simd`).
#[inline]
#[allow(clippy::too_many_arguments)]
fn fast_sums<const D: usize>(
    i: usize,
    list: &[u32],
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    mass: &[f64],
    density: &[f64],
    records: &[crate::simd::Record],
    kernel: &Kernel<D>,
    consts: &crate::simd::KernelConsts,
) -> (Matrix<D>, Matrix<D>, f64) {
    #[cfg(target_arch = "x86_64")]
    {
        use crate::kernel::KernelKind;
        use crate::simd::avx512::{self, Cubic, Wendland};
        let _ = (position, velocity, mass, density);
        let rec = records.as_ptr();
        // SAFETY: `fast` is only set when the CPU has AVX-512F/AVX2/FMA (`simd::enabled`) and
        // D ≤ 3; `records` holds every particle's record; every index in `list` is a particle.
        let (l, m, drho) = unsafe {
            match kernel.kind {
                KernelKind::CubicSpline => avx512::velocity_gradient_sums_packed::<D, Cubic>(i, list, rec, consts),
                KernelKind::WendlandC2 => avx512::velocity_gradient_sums_packed::<D, Wendland>(i, list, rec, consts),
            }
        };
        (Matrix::<D>::from_fn(|a, b| l[a][b]), Matrix::<D>::from_fn(|a, b| m[a][b]), drho)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (consts, records);
        plain_sums(i, list, position, velocity, mass, density, kernel)
    }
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
