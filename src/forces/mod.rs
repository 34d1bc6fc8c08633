//! Stage 5 of a step under the updated-Lagrangian formulation: accelerations. The momentum equation (docs/theory.md (5.2), the paper's eq. 10) with artificial viscosity (6.3)
//! and artificial stress over the SPH neighbours of the same body, and the penalty contact
//! between bodies, in one gather loop per particle.
//!
//! Sign convention: Cauchy stress σ (tension positive), so (5.2) reads
//! a_I = Σ_J m_J (σ_I/ρ_I² + σ_J/ρ_J² + (R_I + R_J) f_IJⁿ − Π_IJ 1) · ∇_I W_IJ
//! with Monaghan's Π_IJ ≥ 0 (see the sign note after docs/theory.md (6.3)).
//!
//! With the Bonet–Lok gradient correction the stress term takes the variationally consistent
//! form of Bonet & Lok (1999), a_I = (1/ρ_I) Σ_J V_J (σ_I B_Iᵀ + σ_J B_Jᵀ) · ∇_I W_IJ: the
//! momentum equation whose work is exactly the stress power σ:L of the corrected gradient, so
//! energy balances ((5.4); (5.2) with a corrected L misses it by several per cent at free surfaces).
//! Both are a_I = s_I Σ_J w_J (X_I + X_J)·∇_I W_IJ with per-particle X, w, s — one loop.
//! The vectorised loop (`crate::simd`) packs each particle's x, v, m, ρ and X in two 64-byte
//! records first (X only up to `crate::simd::Scratch::packed_x_max_particles`; larger scenes
//! gather it), and sums only over the neighbours that the velocity-gradient pass found inside
//! the support (`crate::simd::ActivePairs`; the same positions). The plain pair loop is the
//! reference, beside the dispatch to the vectorised one (`fast_sums`).

pub mod artificial_stress;
pub mod artificial_viscosity;
pub mod contact;
pub mod surface_contact;

use crate::kernel::PairKernel;
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::simd::{self, Backend};
use crate::workspace::StepFields;
pub use artificial_stress::ArtificialStressTerm;
pub use artificial_viscosity::MonaghanViscosity;
pub use contact::PenaltyContact;
use rayon::prelude::*;
pub use surface_contact::{SurfaceContact, SurfaceNormals};

/// Per-particle by-products of the force stage that the energy monitor needs.
#[derive(Clone, Debug, Default)]
pub struct ForceWork {
    /// m_I v_I · a_I(viscosity + artificial stress) (W): the power of the numerical forces.
    pub numerical_power: Vec<f64>,
    /// Half the penalty energy of I's contact pairs (J), so the sum over particles counts each pair once.
    pub contact_energy: Vec<f64>,
}

/// Everything the force loop needs besides the particles.
pub struct ForceModel<'a, const D: usize> {
    /// The scene's kernel (the largest support).
    pub kernel: &'a crate::kernel::Kernel<D>,
    /// Variable resolution: the pairs then take h_IJ of `Particles::support` (docs/theory.md (27.1)).
    pub variable_resolution: bool,
    /// Sound speed c of each particle (m/s), ghosts included.
    pub sound_speed: &'a [f64],
    /// Bonet–Lok form of the stress term (X = σBᵀ, w = V, s = 1/ρ) (5.3) instead of (5.2).
    pub corrected: bool,
    pub viscosity: Option<MonaghanViscosity>,
    pub artificial_stress: Option<ArtificialStressTerm>,
    pub contact: Option<PenaltyContact<'a>>,
    /// The surface-normal contact with friction (14.14)–(14.19), in place of `contact`.
    pub surface_contact: Option<SurfaceContact<'a, D>>,
    /// The pair loops to run (resolved: `Plain`, `Avx512` or `Avx2`).
    pub backend: Backend,
}

/// Writes `acceleration` of the first `n_real` particles (docs/theory.md (5.5)–(5.6); contact (13.3)) and the
/// work by-products.
#[allow(clippy::too_many_arguments)]
pub fn accelerations<const D: usize>(
    particles: &mut Particles<D>,
    fields: &StepFields<D>,
    n_real: usize,
    sph_neighbours: &NeighbourList,
    contact_neighbours: &NeighbourList,
    model: &ForceModel<'_, D>,
    work: &mut ForceWork,
    scratch: &mut simd::Scratch,
) {
    work.numerical_power.resize(n_real, 0.0);
    work.contact_energy.resize(n_real, 0.0);
    let Particles { position, velocity, mass, density, acceleration, spacing, support, body, .. } = particles;
    let StepFields { momentum_factor, pair_weight, artificial_stress, .. } = fields;
    let (position, velocity, mass, density, factor, weight, r_art, spacing) = (
        &position[..],
        &velocity[..],
        &mass[..],
        &density[..],
        &momentum_factor[..],
        &pair_weight[..],
        &artificial_stress[..],
        &spacing[..],
    );
    let pair_data = surface_contact::PairData { spacing, mass, body: &body[..] };
    let kernel = PairKernel::new(model.kernel, spacing, &support[..], model.variable_resolution);
    let sound_speed = model.sound_speed;
    let corrected = model.corrected;
    // The vectorised loops cover the stress, viscosity and artificial-stress terms; variable
    // resolution (§27): h_IJ per lane. Artificial stress with a fractional exponent, or under
    // variable resolution (its f_IJ needs W(Δp_IJ, h_IJ) per pair), runs the plain loop.
    let art_fast = model.artificial_stress.is_none_or(|a| a.whole_exponent.is_some() && !model.variable_resolution);
    let fast = model.backend.vectorised() && art_fast && D <= 3;
    let art = model.artificial_stress.map_or(simd::ArtConsts::default(), |a| simd::ArtConsts {
        norm: kernel.kernel.normalisation(),
        inv_w: a.inv_w_spacing,
        exponent: a.whole_exponent.unwrap_or(0) as u32,
    });
    scratch.count_pass(fast);
    let consts = simd::KernelConsts::from(kernel.kernel);
    // X's records cost 64 bytes per particle: large scenes gather X instead (memory target).
    let pack_x = position.len() <= scratch.packed_x_max_particles;
    let simd::Scratch { pass_records, momentum_records, active_pairs, own_support_only, .. } = scratch;
    let pair_spacing = simd::pair_spacing(&kernel, model.viscosity.is_some(), own_support_only);
    if fast {
        pack_records(position, velocity, mass, density, factor, weight, sound_speed, pass_records, momentum_records, pack_x);
    }
    let (records, xrecords) = (&pass_records[..], &momentum_records[..]);
    acceleration[..n_real]
        .par_iter_mut()
        .zip(work.numerical_power.par_iter_mut())
        .zip(work.contact_energy.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((acc, num_power), contact_energy))| {
            let xi = position[i];
            let vi = velocity[i];
            #[cfg(target_arch = "x86_64")]
            let vectorised = fast.then(|| {
                let cache = active_pairs.kernel_factors_of(sph_neighbours, i);
                fast_sums(
                    i,
                    active_pairs.of(sph_neighbours, i),
                    cache,
                    records,
                    xrecords,
                    pack_x,
                    sound_speed,
                    factor,
                    weight,
                    model,
                    &consts,
                    pair_spacing.as_ref(),
                    r_art,
                    pair_data.body,
                    &art,
                )
            });
            // No other CPU resolves to the vectorised backend (`Backend::resolve`).
            #[cfg(not(target_arch = "x86_64"))]
            let vectorised: Option<(Vector<D>, Vector<D>)> = None;
            let (a_stress, a_num) = if let Some(sums) = vectorised {
                sums
            } else {
                let mut a_stress = Vector::<D>::zeros();
                let mut a_num = Vector::<D>::zeros();
                for &j in sph_neighbours.of(i) {
                    let j = j as usize;
                    let x_ij = xi - position[j];
                    let r = x_ij.norm();
                    let grad = kernel.gradient(i, j, &x_ij, r);
                    a_stress += ((factor[i] + factor[j]) * grad) * weight[j];
                    if let Some(av) = &model.viscosity {
                        let pi = av.of_pair(&kernel, i, j).pi(
                            &x_ij,
                            r,
                            &(vi - velocity[j]),
                            density[i],
                            density[j],
                            sound_speed[i],
                            sound_speed[j],
                        );
                        a_num -= grad * (mass[j] * pi);
                    }
                    // Within a body only (docs/theory.md (7.3)): across a contact that shares the
                    // sums the term is no tensile-instability fix but a repulsion that feeds energy.
                    if let Some(ast) = model.artificial_stress.as_ref().filter(|_| pair_data.body[i] == pair_data.body[j]) {
                        let f = ast.pair_weight(&kernel, i, j, r);
                        a_num += ((r_art[i] + r_art[j]) * grad) * (mass[j] * f);
                    }
                }
                (a_stress, a_num)
            };
            let mut a = if corrected { a_stress / density[i] } else { a_stress };
            let mut e_contact = 0.0;
            let mut nonpotential_power = 0.0; // friction and the rest of (14.17)
            if let Some(sc) = &model.surface_contact {
                for &j in contact_neighbours.of(i) {
                    let j = j as usize;
                    let pf = sc.pair(i, j, &pair_data, &(xi - position[j]), &(vi - velocity[j]));
                    a += pf.force / mass[i];
                    e_contact += 0.5 * pf.energy;
                    nonpotential_power += pf.nonconservative.dot(&vi);
                }
            } else if let Some(pc) = &model.contact {
                for &j in contact_neighbours.of(i) {
                    let j = j as usize;
                    let (f, e) = pc.pair(i, j, &(xi - position[j]), spacing[i], spacing[j]);
                    a += f / mass[i];
                    e_contact += 0.5 * e;
                }
            }
            *acc = a + a_num;
            let p = mass[i] * vi.dot(&a_num);
            // Without surface contact, bit for bit the sum of before (−0.0 + 0.0 is +0.0).
            *num_power = if model.surface_contact.is_some() { p + nonpotential_power } else { p };
            *contact_energy = e_contact;
        });
}

/// Records of every particle (ghosts included) for the vectorised loop: x, v, m, ρ and, with
/// `pack_x`, X (then w, c where they fit, in 2D); see `simd::Record`.
#[allow(clippy::too_many_arguments)]
fn pack_records<const D: usize>(
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    mass: &[f64],
    density: &[f64],
    factor: &[crate::math::Matrix<D>],
    weight: &[f64],
    sound_speed: &[f64],
    records: &mut Vec<simd::Record>,
    xrecords: &mut Vec<simd::Record>,
    pack_x: bool,
) {
    let n = position.len();
    records.resize(n, simd::Record::default());
    let min_len = crate::particles::LIGHT_LOOP_MIN_LEN;
    records.par_iter_mut().enumerate().with_min_len(min_len).for_each(|(j, r)| {
        for a in 0..D {
            r.0[a] = position[j][a];
            r.0[D + a] = velocity[j][a];
        }
        r.0[2 * D] = mass[j];
        r.0[2 * D + 1] = density[j];
    });
    if !pack_x {
        *xrecords = Vec::new();
        return;
    }
    xrecords.resize(n, simd::Record::default());
    xrecords.par_iter_mut().enumerate().with_min_len(min_len).for_each(|(j, x)| {
        let f = factor[j].as_slice();
        let k = f.len().min(8);
        x.0[..k].copy_from_slice(&f[..k]);
        if D * D + 2 <= 8 {
            x.0[D * D] = weight[j];
            x.0[D * D + 1] = sound_speed[j];
        }
    });
}

/// Σ w_J (X_I + X_J)·∇W and the viscous sum of particle i in blocks of 8 (AVX-512) or 4 (AVX2) neighbours
/// (`crate::simd`) over `list`; the same as the plain loop above to round-off.
#[cfg(target_arch = "x86_64")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn fast_sums<const D: usize>(
    i: usize,
    list: &[u32],
    cache: Option<&[f64]>,
    records: &[simd::Record],
    xrecords: &[simd::Record],
    pack_x: bool,
    sound_speed: &[f64],
    factor: &[crate::math::Matrix<D>],
    weight: &[f64],
    model: &ForceModel<'_, D>,
    consts: &simd::KernelConsts,
    pairs: Option<&simd::PairSpacing<'_>>,
    r_art: &[crate::math::Matrix<D>],
    body: &[u32],
    art: &simd::ArtConsts,
) -> (Vector<D>, Vector<D>) {
    {
        use crate::kernel::KernelKind;
        use crate::simd::{avx2, avx512};
        let v = simd::ViscConsts::from(model.viscosity);
        let (rec, xrec, f) = (records.as_ptr(), xrecords.as_ptr(), factor.as_ptr() as *const f64);
        // SAFETY: only called for a resolved `Backend::Avx512` (AVX-512F/VL, AVX2, FMA) or
        // `Backend::Avx2` (AVX2, FMA), each calling its own loops, and D ≤ 3; both record
        // arrays were packed for every particle; nalgebra matrices are contiguous f64
        // (column-major); every index in `list` is a particle.
        let arrays = simd::MomentumArrays {
            cache: cache.map_or(std::ptr::null(), |c| c.as_ptr()),
            rec,
            xrec,
            factor: f,
            weight: weight.as_ptr(),
            sound: sound_speed.as_ptr(),
            art_r: if model.artificial_stress.is_some() { r_art.as_ptr() as *const f64 } else { std::ptr::null() },
            body: body.as_ptr(),
        };
        macro_rules! call {
            ($m:ident, $k:ident, $visc:expr, $xrec:expr, $cached:expr) => {
                call!($m, $k, $visc, $xrec, $cached, false)
            };
            ($m:ident, $k:ident, $visc:expr, $xrec:expr, $cached:expr, $art:expr) => {
                $m::momentum_sums_packed::<D, $m::$k, $visc, $xrec, $cached, $art>(i, list, &arrays, consts, &v, pairs, art)
            };
        }
        // Artificial stress: its weight takes the kernel's value, so the kind matters even
        // with stored factors.
        macro_rules! with_art {
            ($m:ident, $k:ident) => {
                match (cache.is_some(), model.viscosity.is_some(), pack_x) {
                    (true, true, true) => call!($m, $k, true, true, true, true),
                    (true, true, false) => call!($m, $k, true, false, true, true),
                    (true, false, true) => call!($m, $k, false, true, true, true),
                    (true, false, false) => call!($m, $k, false, false, true, true),
                    (false, true, true) => call!($m, $k, true, true, false, true),
                    (false, true, false) => call!($m, $k, true, false, false, true),
                    (false, false, true) => call!($m, $k, false, true, false, true),
                    (false, false, false) => call!($m, $k, false, false, false, true),
                }
            };
        }
        macro_rules! dispatch {
            ($m:ident) => {
                match (cache.is_some(), kernel_kind(model), model.viscosity.is_some(), pack_x) {
                    _ if model.artificial_stress.is_some() => match kernel_kind(model) {
                        KernelKind::CubicSpline => with_art!($m, Cubic),
                        KernelKind::WendlandC2 => with_art!($m, Wendland),
                    },
                    // The stored factors stand for the kernel: its kind no longer matters.
                    (true, _, true, true) => call!($m, Cubic, true, true, true),
                    (true, _, false, true) => call!($m, Cubic, false, true, true),
                    (true, _, true, false) => call!($m, Cubic, true, false, true),
                    (true, _, false, false) => call!($m, Cubic, false, false, true),
                    (false, KernelKind::CubicSpline, true, true) => call!($m, Cubic, true, true, false),
                    (false, KernelKind::CubicSpline, false, true) => call!($m, Cubic, false, true, false),
                    (false, KernelKind::WendlandC2, true, true) => call!($m, Wendland, true, true, false),
                    (false, KernelKind::WendlandC2, false, true) => call!($m, Wendland, false, true, false),
                    (false, KernelKind::CubicSpline, true, false) => call!($m, Cubic, true, false, false),
                    (false, KernelKind::CubicSpline, false, false) => call!($m, Cubic, false, false, false),
                    (false, KernelKind::WendlandC2, true, false) => call!($m, Wendland, true, false, false),
                    (false, KernelKind::WendlandC2, false, false) => call!($m, Wendland, false, false, false),
                }
            };
        }
        // SAFETY: as above; `arrays.cache` (when used) holds one kernel factor per entry of `list`,
        // `arrays.art_r` (with artificial stress) D² values per particle.
        let (a, n) = unsafe {
            if model.backend == simd::Backend::Avx2 {
                dispatch!(avx2)
            } else {
                dispatch!(avx512)
            }
        };
        (Vector::<D>::from_fn(|k, _| a[k]), Vector::<D>::from_fn(|k, _| n[k]))
    }
}

#[inline]
fn kernel_kind<const D: usize>(model: &ForceModel<'_, D>) -> crate::kernel::KernelKind {
    model.kernel.kind
}
