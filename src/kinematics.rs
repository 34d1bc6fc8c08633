//! Stage 3 of a step under the updated-Lagrangian formulation: the velocity gradient
//! (docs/theory.md (4.2), the paper's eq. 8 in difference form and eq. 11; ε̇ and ω (4.3)), with the optional
//! Bonet–Lok kernel gradient correction (4.1), and the density rate by continuity (4.4).
//! A gather loop: each particle sums over its own neighbour list, so the result does not
//! depend on the number of threads. The plain pair loop ([`plain_sums`]) and the AVX-512 and
//! AVX2 ones (`fast_sums`, `crate::simd::avx512`, `crate::simd::avx2`) sit side by side; the vectorised loop also moves each
//! list's neighbours inside the support to its front (`crate::simd::ActivePairs`), for the
//! momentum pass.

use crate::kernel::{Kernel, PairKernel};
use crate::math::{inverse_with_relative_det, Matrix, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::simd::{self, Backend};
use crate::workspace::StepFields;
use rayon::prelude::*;

/// Which sum gives dρ/dt (docs/theory.md (4.4)–(4.6)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ContinuityForm {
    /// The paper's Σ_J m_J (v_I − v_J)·∇_I W_IJ (4.4): for pairs of one reference density.
    #[default]
    Mass,
    /// ρ_I Σ_J V_J (v_I − v_J)·∇_I W_IJ (4.4b): where bodies of different reference densities
    /// share the sums, so that a neighbour's density does not stand in for the particle's own.
    Volume,
    /// −ρ_I tr L_I with the (corrected) L of the stress update (4.6).
    StrainRate,
}

impl ContinuityForm {
    /// The sum a scene's run takes: `sph.density_rate`; under `contact.model = "sph"` with
    /// bodies of different reference densities, (4.4b) instead of (4.4), whose m_J would weigh
    /// a neighbour of another density as if it had the particle's.
    pub fn for_scene(scene: &crate::scene::Scene) -> Self {
        use crate::scene::{Body, ContactModel, DensityRate};
        if scene.sph.density_rate == DensityRate::StrainRate {
            return ContinuityForm::StrainRate;
        }
        let density = |b: &Body| scene.materials[b.material].elastic().density;
        let shared = scene.contact.model == ContactModel::Sph;
        match scene.bodies.split_first() {
            Some((first, rest)) if shared && rest.iter().any(|b| density(b) != density(first)) => ContinuityForm::Volume,
            _ => ContinuityForm::Mass,
        }
    }

    /// One line for `sphsolid check`: the name and why.
    pub fn describe(self) -> String {
        let why = match self {
            ContinuityForm::Mass => "the paper's sum (4.4)",
            ContinuityForm::Volume => "(4.4b): bodies of different densities share the SPH sums (contact.model = \"sph\")",
            ContinuityForm::StrainRate => "(4.6): sph.density_rate = \"strain_rate\"",
        };
        format!("density rate: {} — {why} (docs/theory.md §4)", self.name())
    }

    /// The name `summary.json` gives it.
    pub fn name(self) -> &'static str {
        match self {
            ContinuityForm::Mass => "continuity",
            ContinuityForm::Volume => "volume_weighted_continuity",
            ContinuityForm::StrainRate => "strain_rate",
        }
    }
}

/// Computes L_I = [Σ_J V_J (v_J − v_I) ⊗ ∇_I W_IJ] · B_I and dρ_I/dt by `continuity`
/// for the first `n_real` particles, with V_J = m_J/ρ_J and B_I the correction
/// [Σ_J V_J (x_J − x_I) ⊗ ∇_I W_IJ]⁻¹ (identity without correction). B_I makes L exact for any
/// affine velocity field, also at free surfaces where the plain sum loses neighbours.
/// Writes L, dρ/dt and B into `fields`. The vectorised loop (`backend` AVX-512 or AVX2) reorders each
/// list (neighbours inside the support first) and records their number in
/// `scratch.active_pairs`; the plain loop clears it.
#[allow(clippy::too_many_arguments)]
pub fn velocity_gradient<const D: usize>(
    particles: &Particles<D>,
    n_real: usize,
    neighbours: &mut NeighbourList,
    fields: &mut StepFields<D>,
    pairs: PairKernel<'_, D>,
    gradient_correction: bool,
    continuity: ContinuityForm,
    backend: Backend,
    scratch: &mut simd::Scratch,
) {
    let Particles { position, velocity, mass, density, .. } = particles;
    let StepFields { velocity_gradient, density_rate, correction, .. } = fields;
    let (position, velocity, mass, density) = (&position[..], &velocity[..], &mass[..], &density[..]);
    // Variable resolution (§27): both vectorised loops take h_IJ per lane.
    let fast = backend.vectorised() && D <= 3;
    scratch.count_pass(fast);
    let kernel = pairs.kernel;
    let consts = simd::KernelConsts::from(kernel);
    let simd::Scratch { pass_records, active_pairs, own_support_only, .. } = scratch;
    let spacing = simd::pair_spacing(&pairs, false, own_support_only);
    if fast {
        pass_records.resize(position.len(), simd::Record::default());
        pass_records.par_iter_mut().enumerate().with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN).for_each(|(j, r)| {
            for a in 0..D {
                r.0[a] = position[j][a];
                r.0[D + a] = velocity[j][a];
            }
            // V_J = m_J/ρ_J once per particle, not once per pair; the continuity weight of
            // (4.4) m_J, or of (4.4b) V_J.
            let volume = mass[j] / density[j];
            r.0[2 * D] = if continuity == ContinuityForm::Volume { volume } else { mass[j] };
            r.0[2 * D + 1] = volume;
        });
    }
    let records = &pass_records[..];
    let NeighbourList { offsets, indices } = neighbours;
    let simd::ActivePairs { active, kernel_factor } = active_pairs;
    active.resize(n_real, 0);
    // Kernel factors for the momentum pass, only where they stay in the core's cache.
    let cache = fast && indices.len() * std::mem::size_of::<f64>() <= KERNEL_FACTOR_CACHE_BYTES;
    if cache {
        kernel_factor.resize(indices.len(), 0.0);
    } else {
        *kernel_factor = Vec::new();
    }
    let offsets = &offsets[..];
    let lists = DisjointPtr(indices.as_mut_ptr());
    let factors = DisjointPtr(if cache { kernel_factor.as_mut_ptr() } else { std::ptr::null_mut() });
    velocity_gradient[..n_real]
        .par_iter_mut()
        .zip(density_rate[..n_real].par_iter_mut())
        .zip(correction[..n_real].par_iter_mut())
        .zip(active[..n_real].par_iter_mut())
        .enumerate()
        .for_each(|(i, (((l_out, rho_rate), b_out), n_active))| {
            // SAFETY: particle i's list is indices[offsets[i]..offsets[i + 1]]; the ranges of
            // different particles are disjoint, so each closure call owns its slice.
            let list = unsafe { std::slice::from_raw_parts_mut(lists.at(offsets[i]), offsets[i + 1] - offsets[i]) };
            let cache = factors.at(offsets[i]);
            let (mut l, m, drho) = if fast {
                let (l, m, drho, n) =
                    fast_sums(i, list, cache, position, velocity, mass, density, records, kernel, &consts, spacing.as_ref(), backend);
                *n_active = n as u32;
                (l, m, drho)
            } else {
                plain_sums(i, list, position, velocity, mass, density, pairs, continuity == ContinuityForm::Volume)
            };
            if gradient_correction {
                // The vectorised sum is exactly symmetric: its inverse by cofactors, one division.
                let b = if fast && D >= 2 { invert_symmetric_well_conditioned(&m) } else { invert_well_conditioned(&m) };
                *b_out = b.unwrap_or_else(Matrix::<D>::identity);
                l *= *b_out;
            }
            *l_out = l;
            *rho_rate = match continuity {
                ContinuityForm::Mass => drho,
                ContinuityForm::Volume => density[i] * drho,
                // (4.6): the density follows the same (corrected) volumetric rate as the
                // pressure, so a plastic (deviatoric) flow changes neither.
                ContinuityForm::StrainRate => -density[i] * l.trace(),
            };
        });
    if !fast {
        active.clear();
    }
}

/// Largest kernel-factor array (bytes) that the vectorised pass 1 stores for pass 2 (see
/// `crate::simd::ActivePairs::kernel_factor`). Reading a stored factor beats evaluating the kernel again
/// only while the array stays in the core's 2 MiB L2 cache: measured CPU time per
/// particle-step, 1 thread, 15 Dec, stored vs evaluated: 2744 particles (1.3 MB of factors)
/// 0.62 vs 0.66 µs, the paper-size scene (0.6 MB) 2 % less, 10 648 particles (5.6 MB) equal,
/// 103 823 particles (57 MB, from memory) 0.72 vs 0.64 µs — slower.
pub const KERNEL_FACTOR_CACHE_BYTES: usize = 1 << 20;

/// The neighbour sums of particle i, one pair at a time: the reference implementation
/// (and the path on CPUs without AVX-512). The continuity sum weighs each pair by m_J, or by
/// V_J with `volume_weights` (4.4b, the factor ρ_I applied by the caller).
#[inline]
#[allow(clippy::too_many_arguments)]
fn plain_sums<const D: usize>(
    i: usize,
    list: &[u32],
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    mass: &[f64],
    density: &[f64],
    kernel: PairKernel<'_, D>,
    volume_weights: bool,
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
        let grad = kernel.gradient(i, j, &x_ij, r);
        let v_ji = velocity[j] - vi;
        let vol = mass[j] / density[j];
        l += (v_ji * vol) * grad.transpose();
        m -= (x_ij * vol) * grad.transpose();
        drho -= if volume_weights { vol } else { mass[j] } * v_ji.dot(&grad);
    }
    (l, m, drho)
}

/// The same sums in blocks of 8 neighbours (`crate::simd`), and the number of neighbours
/// inside the support, which it moves to the front of `list`.
#[inline]
#[allow(clippy::too_many_arguments)]
fn fast_sums<const D: usize>(
    i: usize,
    list: &mut [u32],
    cache: *mut f64,
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    mass: &[f64],
    density: &[f64],
    records: &[simd::Record],
    kernel: &Kernel<D>,
    consts: &simd::KernelConsts,
    spacing: Option<&simd::PairSpacing<'_>>,
    backend: Backend,
) -> (Matrix<D>, Matrix<D>, f64, usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use crate::kernel::KernelKind;
        use crate::simd::{avx2, avx512};
        let _ = (position, velocity, mass, density);
        let rec = records.as_ptr();
        // SAFETY: `fast` is only set for a resolved `Backend::Avx512` (the CPU has
        // AVX-512F/VL, AVX2 and FMA) or `Backend::Avx2` (AVX2 and FMA), each calling its own
        // loops, and D ≤ 3; `records` holds every particle's record; every index in `list` is
        // a particle.
        let (l, m, drho, n_active) = unsafe {
            match (backend, kernel.kind) {
                (Backend::Avx2, KernelKind::CubicSpline) => {
                    avx2::velocity_gradient_sums_packed::<D, avx2::Cubic>(i, list, rec, cache, consts, spacing)
                }
                (Backend::Avx2, KernelKind::WendlandC2) => {
                    avx2::velocity_gradient_sums_packed::<D, avx2::Wendland>(i, list, rec, cache, consts, spacing)
                }
                (_, KernelKind::CubicSpline) => {
                    avx512::velocity_gradient_sums_packed::<D, avx512::Cubic>(i, list, rec, cache, consts, spacing)
                }
                (_, KernelKind::WendlandC2) => {
                    avx512::velocity_gradient_sums_packed::<D, avx512::Wendland>(i, list, rec, cache, consts, spacing)
                }
            }
        };
        (Matrix::<D>::from_fn(|a, b| l[a][b]), Matrix::<D>::from_fn(|a, b| m[a][b]), drho, n_active)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (consts, records, cache, backend, spacing);
        let (l, m, drho) = plain_sums(i, list, position, velocity, mass, density, PairKernel::uniform(kernel), false);
        (l, m, drho, list.len())
    }
}

/// As [`invert_well_conditioned`] for a symmetric 2×2 or 3×3 matrix, by cofactors of the
/// matrix scaled by its largest entry (the same determinant test), with one division.
#[inline]
fn invert_symmetric_well_conditioned<const D: usize>(m: &Matrix<D>) -> Option<Matrix<D>> {
    // The largest |entry| (a symmetric matrix: the upper triangle suffices).
    let mut scale = 0.0f64;
    for a in 0..D {
        for b in a..D {
            scale = scale.max(m[(a, b)].abs());
        }
    }
    if !(scale > 0.0) || !scale.is_finite() {
        return None;
    }
    let s = 1.0 / scale;
    match D {
        3 => {
            let (a, b, c) = (m[(0, 0)] * s, m[(0, 1)] * s, m[(0, 2)] * s);
            let (d, e, f) = (m[(1, 1)] * s, m[(1, 2)] * s, m[(2, 2)] * s);
            // Cofactors of [[a b c] [b d e] [c e f]] (symmetric).
            let c00 = d * f - e * e;
            let c01 = c * e - b * f;
            let c02 = b * e - c * d;
            let det = a * c00 + b * c01 + c * c02;
            if !(det.abs() >= 1e-3) {
                return None;
            }
            let k = s / det;
            let c11 = a * f - c * c;
            let c12 = b * c - a * e;
            let c22 = a * d - b * b;
            let v = [c00 * k, c01 * k, c02 * k, c11 * k, c12 * k, c22 * k];
            Some(Matrix::<D>::from_fn(|i, j| {
                let (i, j) = if i <= j { (i, j) } else { (j, i) };
                v[[[0, 1, 2], [1, 3, 4], [2, 4, 5]][i][j]]
            }))
        }
        2 => {
            let (a, b, d) = (m[(0, 0)] * s, m[(0, 1)] * s, m[(1, 1)] * s);
            let det = a * d - b * b;
            if !(det.abs() >= 1e-3) {
                return None;
            }
            let k = s / det;
            let v = [[d * k, -b * k], [-b * k, a * k]];
            Some(Matrix::<D>::from_fn(|i, j| v[i][j]))
        }
        _ => invert_well_conditioned(m),
    }
}

/// A per-pair array (the lists' indices, the kernel factors; or null) shared by the parallel
/// loop: each particle writes only the entries of its own list.
struct DisjointPtr<T>(*mut T);
// SAFETY: used only to form disjoint per-particle ranges (see `velocity_gradient`).
unsafe impl<T> Send for DisjointPtr<T> {}
unsafe impl<T> Sync for DisjointPtr<T> {}
impl<T> DisjointPtr<T> {
    /// The entries from `offset` (a list start) on, or null.
    #[inline]
    fn at(&self, offset: usize) -> *mut T {
        if self.0.is_null() {
            self.0
        } else {
            self.0.wrapping_add(offset)
        }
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
