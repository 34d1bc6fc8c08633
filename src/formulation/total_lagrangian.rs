//! The total-Lagrangian formulation (docs/theory.md §12): the SPH sums of the paper taken in the
//! reference (initial) configuration X instead of the current one. Neighbours, kernel gradients
//! ∇₀W_IJ = ∇W(X_I − X_J) and the Bonet–Lok correction B₀ are computed once; particles never
//! change neighbours, so the tensile instability of the updated-Lagrangian sums cannot arise
//! (Vignjevic, Reveles & Campbell 2006) and no artificial stress is needed.
//!
//! Per step, with V₀ = m/ρ₀ and everything at the real particles:
//!
//! - deformation gradient (docs/theory.md (12.2)–(12.3))  F_I = Σ_J V₀_J (x_J − x_I) ⊗ ∇₀W_IJ · B₀_I, advanced as
//!   F ← F + Δt Ḟ with Ḟ_I = Σ_J V₀_J (v_J − v_I) ⊗ ∇₀W_IJ · B₀_I (exact for the leapfrog drift,
//!   since F is linear in x);
//! - velocity gradient for the unchanged stress update (Jaumann rate, plasticity), (12.3)–(12.4):
//!   L = Ḟ F_mid⁻¹ with F_mid = ½(Fⁿ + Fⁿ⁺¹); density ρ = ρ₀ / det F;
//! - momentum (Bonet & Lok 1999, reference form), (12.5)–(12.6): a_I = (1/ρ₀_I) Σ_J V₀_J (P_I B₀_Iᵀ + P_J B₀_Jᵀ)
//!   ∇₀W_IJ with the first Piola–Kirchhoff stress P = det F · σ F⁻ᵀ — the exact adjoint of Ḟ, so
//!   the stress power balances the kinetic energy pair by pair;
//! - hourglass control (Ganzenmüller 2015), (12.7): the corrected F does not see zero-energy modes, so
//!   each pair is pulled towards the separation F predicts,
//!   f_I = ½ α E Σ_J V₀_I V₀_J W₀_IJ / |X_IJ|² · [((F_I + F_J) X_IJ − 2 x_IJ) · x̂_IJ] x̂_IJ;
//!   with `sph.hourglass_scaling = "tangent"` (12.9) α E becomes the smaller of the pair's
//!   α E_t, the uniaxial tangent of yielded material (α E where ε̄p = 0);
//! - artificial viscosity (optional), (12.8): Monaghan's Π_IJ from the current x_IJ, v_IJ with the
//!   reference gradient, a_I −= Σ_J m_J Π_IJ ∇₀W_IJ.
//!
//! Hourglass and viscous forces are the "numerical" forces of the energy account. All loops are
//! gathers over each particle's own list, so the result does not depend on the thread count.
//! The reference configuration suits bodies that do not tear or flow far: the plate, the punch,
//! the cube; fragmentation and sliding contact need the updated-Lagrangian sums.

use super::Formulation;
use crate::forces::MonaghanViscosity;
use crate::kernel::PairKernel;
use crate::math::{in_plane, inverse_and_det, inverse_with_relative_det, Matrix, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::simd;
use crate::simulation::Model;
use crate::state::State;
use crate::workspace::{StepFields, Workspace};
use rayon::prelude::*;
use std::ops::Range;

/// The fixed reference configuration of a total-Lagrangian run (its deformation gradient F is
/// state: `State::deformation_gradient`). All of it is computed from the initial positions.
#[derive(Clone, Debug)]
pub struct TotalLagrangian<const D: usize> {
    /// Pairs within h in the reference configuration (same body, ghosts included), per real particle.
    neighbours: NeighbourList,
    /// ∇₀W_IJ per pair (1/m^(D+1)), one array per component (the vectorised loops read 8
    /// pairs' components at once).
    kernel_gradient: [Vec<f64>; D],
    /// V₀_I V₀_J W₀_IJ / |X_IJ|² per pair (m^(D−2)): the hourglass stiffness without α E.
    hourglass_weight: Vec<f64>,
    /// Reference volume V₀ = m/ρ₀ of every particle (m³; m² per metre in 2D).
    volume: Vec<f64>,
    /// Reference density ρ₀ of every particle (kg/m³).
    reference_density: Vec<f64>,
    /// α E of each real particle's material (Pa).
    hourglass_modulus: Vec<f64>,
    /// Whether the hourglass modulus follows the tangent (12.9): then each pair uses the
    /// smaller of the two particles' α E_t (`Workspace::hourglass_modulus`).
    tangent: bool,
    /// Whether any particle has hourglass control (α E > 0), decided over all particles.
    hourglass: bool,
}

impl<const D: usize> TotalLagrangian<D> {
    /// Takes the current state as the reference: `neighbours` are the SPH neighbours of the
    /// first `n_real` particles in it (pairs beyond h are dropped), `youngs_modulus` is E of each
    /// real particle and `alpha` the dimensionless hourglass coefficient; `tangent` scales it with
    /// the tangent of yielded material (12.9). Writes B₀ into
    /// `fields.correction` and V₀ into `fields.pair_weight`, where they stay (nothing else
    /// writes them in this formulation).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: &Particles<D>,
        fields: &mut StepFields<D>,
        n_real: usize,
        neighbours: &NeighbourList,
        kernel: PairKernel<'_, D>,
        youngs_modulus: &[f64],
        alpha: f64,
        tangent: bool,
    ) -> Self {
        let Particles { initial_position: x0, mass, density, .. } = particles;
        let StepFields { correction, pair_weight, .. } = fields;
        let volume: Vec<f64> = mass.iter().zip(density.iter()).map(|(m, rho)| m / rho).collect();
        // w_J = V₀_J of the momentum sum, constant in this formulation (ghosts copy theirs).
        pair_weight.copy_from_slice(&volume);
        let mut offsets = Vec::with_capacity(n_real + 1);
        let mut indices = Vec::new();
        let mut kernel_gradient: [Vec<f64>; D] = std::array::from_fn(|_| Vec::new());
        let mut hourglass_weight = Vec::new();
        offsets.push(0usize);
        for i in 0..n_real {
            for &j in neighbours.of(i) {
                let x_ij = x0[i] - x0[j as usize];
                let r = x_ij.norm();
                let (ju, k) = (j as usize, kernel.of(i, j as usize));
                // Each pair's own support h_IJ (27.1).
                if r >= k.support_radius || r == 0.0 {
                    continue;
                }
                indices.push(j);
                let g = k.gradient(&x_ij, r);
                for a in 0..D {
                    kernel_gradient[a].push(g[a]);
                }
                hourglass_weight.push(volume[i] * volume[ju] * k.w(r) / (r * r));
            }
            offsets.push(indices.len());
        }
        let neighbours = NeighbourList::new(offsets, indices);
        correction[..n_real].par_iter_mut().enumerate().for_each(|(i, b0)| {
            let mut m = Matrix::<D>::zeros();
            for (k, &j) in pair_range(&neighbours, i).zip(neighbours.of(i)) {
                m += ((x0[j as usize] - x0[i]) * volume[j as usize]) * pair_gradient(&kernel_gradient, k).transpose();
            }
            *b0 = match inverse_with_relative_det(&m) {
                Some((inv, det)) if det.abs() >= 1e-3 => inv,
                _ => Matrix::<D>::identity(),
            };
        });
        TotalLagrangian {
            neighbours,
            kernel_gradient,
            hourglass_weight,
            reference_density: density.clone(),
            volume,
            hourglass_modulus: youngs_modulus.iter().map(|e| alpha * e).collect(),
            hourglass: youngs_modulus.iter().any(|&e| alpha * e > 0.0),
            tangent: tangent && alpha > 0.0,
        }
    }

    /// The reference of a rank's piece (docs/theory.md §29): real particles `owned` (full
    /// indices) become local 0..owned.len(), `global[k]` is the full index of local entry k,
    /// and `lists` are this reference's lists of the owned particles renumbered to local
    /// indices in their order. Each pair keeps its ∇₀W and hourglass weight, each particle
    /// its V₀, ρ₀ and α E: the piece's sums take the full sums' terms in the same order.
    fn piece(&self, owned: Range<usize>, global: &[u32], lists: NeighbourList) -> Self {
        let pairs = self.neighbours.offsets[owned.start]..self.neighbours.offsets[owned.end];
        assert_eq!(lists.indices.len(), pairs.len(), "the piece's lists are the owned particles' lists");
        let by_entry = |v: &[f64]| global.iter().map(|&g| v[g as usize]).collect::<Vec<f64>>();
        TotalLagrangian {
            neighbours: lists,
            kernel_gradient: std::array::from_fn(|a| self.kernel_gradient[a][pairs.clone()].to_vec()),
            hourglass_weight: self.hourglass_weight[pairs].to_vec(),
            volume: by_entry(&self.volume),
            reference_density: by_entry(&self.reference_density),
            hourglass_modulus: self.hourglass_modulus[owned.clone()].to_vec(),
            tangent: self.tangent,
            hourglass: self.hourglass,
        }
    }

    /// Ḟ from the current velocities; with `dt > 0` advances F by Δt and writes
    /// L = Ḟ F_mid⁻¹ and the density rate that lands ρ on ρ₀/det Fⁿ⁺¹; with `dt = 0` (diagnostics)
    /// writes L = Ḟ F⁻¹ and −ρ tr L, leaving F alone.
    fn deformation_rate(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, dt: f64) {
        let n_real = state.n_real;
        let Particles { velocity, density, .. } = &state.particles;
        let StepFields { velocity_gradient, density_rate, correction, .. } = &mut ws.fields;
        let (velocity, density, b0) = (&velocity[..], &density[..], &correction[..]);
        let (nl, grad, vol, rho0) = (&self.neighbours, &self.kernel_gradient, &self.volume, &self.reference_density);
        let fast = model.backend.vectorised() && D <= 3;
        let avx2 = model.backend == simd::Backend::Avx2;
        ws.simd.count_pass(fast);
        state.deformation_gradient[..n_real]
            .par_iter_mut()
            .zip(velocity_gradient[..n_real].par_iter_mut())
            .zip(density_rate[..n_real].par_iter_mut())
            .enumerate()
            .for_each(|(i, ((f, l), rho_rate))| {
                #[cfg(target_arch = "x86_64")]
                let vectorised = fast.then(|| fast_deformation_rate(i, nl, grad, velocity, vol, avx2));
                // No other CPU resolves to the vectorised backend (`Backend::resolve`).
                #[cfg(not(target_arch = "x86_64"))]
                let vectorised: Option<Matrix<D>> = None;
                let mut f_dot = if let Some(f_dot) = vectorised {
                    f_dot
                } else {
                    let vi = velocity[i];
                    let mut f_dot = Matrix::<D>::zeros();
                    for (k, &j) in pair_range(nl, i).zip(nl.of(i)) {
                        let j = j as usize;
                        f_dot += ((velocity[j] - vi) * vol[j]) * pair_gradient(grad, k).transpose();
                    }
                    f_dot
                };
                f_dot *= b0[i];
                if dt > 0.0 {
                    let f_new = *f + f_dot * dt;
                    let (mid_inv, _) = inverse_and_det(&(0.5 * (*f + f_new))).unwrap_or((Matrix::<D>::identity(), 1.0));
                    let det_new = inverse_and_det(&f_new).map_or(f64::NAN, |(_, det)| det);
                    *l = f_dot * mid_inv;
                    *rho_rate = (rho0[i] / det_new - density[i]) / dt;
                    *f = f_new;
                } else {
                    *l = f_dot * inverse_and_det(f).map_or(Matrix::<D>::identity(), |(inv, _)| inv);
                    *rho_rate = -density[i] * l.trace();
                }
            });
        ws.ghosts.update_deformation_gradient(&mut state.deformation_gradient, n_real);
    }
}

impl<const D: usize> TotalLagrangian<D> {
    /// α E_t = α E · E_t/E (12.9) of every particle into `ws.hourglass_modulus` (one branch on
    /// the material per body), then the ghosts' copies of their sources'.
    fn tangent_moduli(&self, state: &State<D>, ws: &mut Workspace<D>, model: &Model<D>) {
        let n_real = state.n_real;
        let out = &mut ws.hourglass_modulus;
        out.resize(state.particles.len(), 0.0);
        out[..n_real].copy_from_slice(&self.hourglass_modulus);
        for (body, points) in model.bodies.iter().zip(&state.plastic) {
            if points.is_empty() {
                continue;
            }
            let material = &model.scene.materials[body.material];
            out[body.range.clone()].par_iter_mut().zip(points.par_iter()).for_each(|(m, p)| *m *= material.tangent_ratio(p));
        }
        for (k, &s) in ws.ghosts.source.iter().enumerate() {
            out[n_real + k] = out[s as usize];
        }
    }
}

impl<const D: usize> Formulation<D> for TotalLagrangian<D> {
    fn neighbours_follow_particles(&self) -> bool {
        false
    }

    /// Mean number of reference neighbours of a real particle.
    fn mean_neighbours(&self, _workspace: &Workspace<D>) -> f64 {
        self.neighbours.mean_count()
    }

    /// Number of reference neighbours of real particle i.
    fn neighbour_count(&self, _workspace: &Workspace<D>, i: usize) -> usize {
        self.neighbours.of(i).len()
    }

    fn velocity_gradient(&self, state: &mut State<D>, workspace: &mut Workspace<D>, model: &Model<D>, dt: f64) {
        self.deformation_rate(state, workspace, model, dt);
    }

    fn own_lists(&self) -> Option<&NeighbourList> {
        Some(&self.neighbours)
    }

    fn restrict(&self, owned: Range<usize>, global: &[u32], lists: NeighbourList) -> Option<Box<dyn Formulation<D>>> {
        Some(Box::new(self.piece(owned, global, lists)))
    }

    /// The momentum factor X_I = P_I B₀_Iᵀ = det F σ F⁻ᵀ B₀ᵀ of every real particle, then the
    /// ghosts' copies (the pair weight V₀ is set once in `new`); with tangent scaling, the
    /// particles' hourglass moduli α E_t (12.9) from the plastic state just updated.
    fn stress_factors(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>) {
        if self.tangent {
            self.tangent_moduli(state, ws, model);
        }
        let n_real = state.n_real;
        let stress = &state.particles.stress;
        let StepFields { momentum_factor, correction, .. } = &mut ws.fields;
        let (f, b0) = (&state.deformation_gradient, &correction[..]);
        momentum_factor[..n_real].par_iter_mut().zip(stress[..n_real].par_iter()).enumerate().for_each(|(i, (x, sigma))| {
            // A singular F (an inverted particle) gives NaN here, which the health check reports.
            let (f_inv, det) = inverse_and_det(&f[i]).unwrap_or((Matrix::<D>::repeat(f64::NAN), f64::NAN));
            *x = (in_plane::<D>(sigma) * f_inv.transpose()) * (det * b0[i].transpose());
        });
        ws.ghosts.update_state(&mut state.particles, &mut ws.fields, n_real);
    }

    /// Accelerations of the real particles: stress, hourglass and (optional) viscous terms.
    /// The numerical power is taken with the velocity at the end of the coming half kick,
    /// v + ½Δt a: the leapfrog applies a over the interval centred there, and the velocity
    /// before the kick would book the hourglass work with a bias of ½Δt m a_num·a per step.
    /// Particles with a prescribed velocity (`free[i]` false) keep theirs.
    /// (14.7) in the reference configuration, g₀ = 2 V₀_I Σ_J V₀_J ∇₀W_IJ, carried to the
    /// current one by Nanson's formula g = det F F⁻ᵀ g₀ (14.7).
    fn pressure_area_vector(&self, state: &State<D>, _ws: &Workspace<D>, _model: &Model<D>, i: usize) -> Vector<D> {
        let mut g0 = Vector::<D>::zeros();
        for (k, &j) in pair_range(&self.neighbours, i).zip(self.neighbours.of(i)) {
            g0 += pair_gradient(&self.kernel_gradient, k) * self.volume[j as usize];
        }
        let (f_inv, det) = inverse_and_det(&state.deformation_gradient[i]).unwrap_or((Matrix::<D>::identity(), 1.0));
        (f_inv.transpose() * g0) * (2.0 * det * self.volume[i])
    }

    fn accelerations(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, kick_dt: f64) {
        let n_real = state.n_real;
        let (viscosity, sound_speed, half_kick) = (model.viscosity, &ws.sound_speed[..], 0.5 * kick_dt);
        // `damped` is in the full numbering; a rank's piece starts at `first_particle`.
        let free = &model.damped[ws.first_particle..ws.first_particle + n_real];
        let work = &mut ws.force_work;
        work.numerical_power.resize(n_real, 0.0);
        work.contact_energy.resize(n_real, 0.0);
        let Particles { position, velocity, mass, density, acceleration, initial_position, .. } = &mut state.particles;
        let (x, v, m, rho, factor) = (&position[..], &velocity[..], &mass[..], &density[..], &ws.fields.momentum_factor[..]);
        let (nl, grad, hg, vol, rho0, f) = (
            &self.neighbours,
            &self.kernel_gradient,
            &self.hourglass_weight,
            &self.volume,
            &self.reference_density,
            &state.deformation_gradient,
        );
        let x0 = &initial_position[..];
        let hg_modulus = &self.hourglass_modulus;
        // Tangent scaling (12.9): pair modulus min(α E_t,I, α E_t,J), equal to α E_I bit for
        // bit in elastic material (the pairs are within one body).
        let pair_modulus: &[f64] = if self.tangent { &ws.hourglass_modulus } else { &[] };
        let tangent = self.tangent;
        // The current pair geometry is needed only by the hourglass and viscous terms.
        let hourglass = self.hourglass;
        let with_pair_geometry = hourglass || viscosity.is_some();
        let fast = model.backend.vectorised() && D <= 3;
        let avx2 = model.backend == simd::Backend::Avx2;
        ws.simd.count_pass(fast);
        #[cfg(target_arch = "x86_64")]
        let arrays = simd::avx512::TlArrays {
            factor: factor.as_ptr() as *const f64,
            volume: vol.as_ptr(),
            position: x.as_ptr() as *const f64,
            velocity: v.as_ptr() as *const f64,
            initial_position: x0.as_ptr() as *const f64,
            deformation_gradient: f.as_ptr() as *const f64,
            mass: m.as_ptr(),
            density: rho.as_ptr(),
            sound: sound_speed.as_ptr(),
            hourglass_modulus: if tangent { pair_modulus.as_ptr() } else { std::ptr::null() },
        };
        acceleration[..n_real]
            .par_iter_mut()
            .zip(work.numerical_power.par_iter_mut())
            .zip(work.contact_energy.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((acc, num_power), contact_energy))| {
                #[cfg(target_arch = "x86_64")]
                let vectorised = fast.then(|| fast_force_sums(i, nl, grad, hg, hg_modulus[i], hourglass, viscosity, &arrays, avx2));
                // No other CPU resolves to the vectorised backend (`Backend::resolve`).
                #[cfg(not(target_arch = "x86_64"))]
                let vectorised: Option<(Vector<D>, Vector<D>, Vector<D>)> = None;
                let (a_stress, f_num, a_visc) = if let Some(sums) = vectorised {
                    sums
                } else {
                    let mut a_stress = Vector::<D>::zeros();
                    let mut f_num = Vector::<D>::zeros();
                    let mut a_visc = Vector::<D>::zeros();
                    for (k, &j) in pair_range(nl, i).zip(nl.of(i)) {
                        let j = j as usize;
                        let grad_k = pair_gradient(grad, k);
                        a_stress += ((factor[i] + factor[j]) * grad_k) * vol[j];
                        if !with_pair_geometry {
                            continue;
                        }
                        let x_ij = x[i] - x[j];
                        let r = x_ij.norm();
                        if hourglass && r > 0.0 {
                            let e = x_ij / r;
                            let predicted = (f[i] + f[j]) * (x0[i] - x0[j]);
                            let half = if tangent { 0.5 * pair_modulus[i].min(pair_modulus[j]) } else { 0.5 * hg_modulus[i] };
                            f_num += e * (half * hg[k] * (predicted - 2.0 * x_ij).dot(&e));
                        }
                        if let Some(av) = &viscosity {
                            let pi = av.pi(&x_ij, r, &(v[i] - v[j]), rho[i], rho[j], sound_speed[i], sound_speed[j]);
                            a_visc -= grad_k * (m[j] * pi);
                        }
                    }
                    (a_stress, f_num, a_visc)
                };
                let a_num = f_num / m[i] + a_visc;
                *acc = a_stress / rho0[i] + a_num;
                let v_end = if free[i] { v[i] + *acc * half_kick } else { v[i] };
                *num_power = m[i] * v_end.dot(&a_num);
                *contact_energy = 0.0;
            });
    }
}

/// ∇₀W of pair k from the per-component arrays.
#[inline]
fn pair_gradient<const D: usize>(grad: &[Vec<f64>; D], k: usize) -> Vector<D> {
    Vector::<D>::from_fn(|a, _| grad[a][k])
}

/// The components' arrays from particle i's first pair on.
#[cfg(target_arch = "x86_64")]
#[inline]
fn gradient_pointers<const D: usize>(nl: &NeighbourList, grad: &[Vec<f64>; D], i: usize) -> [*const f64; D] {
    let start = nl.offsets[i];
    std::array::from_fn(|a| grad[a][start..].as_ptr())
}

/// Ḟ before B₀ of particle i in blocks of 8 (AVX-512) or 4 (AVX2) pairs (`crate::simd`); the plain loop above to
/// round-off.
#[cfg(target_arch = "x86_64")]
#[inline]
fn fast_deformation_rate<const D: usize>(
    i: usize,
    nl: &NeighbourList,
    grad: &[Vec<f64>; D],
    velocity: &[Vector<D>],
    vol: &[f64],
    avx2: bool,
) -> Matrix<D> {
    let (list, g, v) = (nl.of(i), gradient_pointers(nl, grad, i), velocity.as_ptr() as *const f64);
    // SAFETY: only called for a resolved `Backend::Avx512` (AVX-512F/VL, AVX2, FMA) or, with
    // `avx2`, `Backend::Avx2` (AVX2, FMA), and D ≤ 3; the gradient arrays hold one value per
    // pair of i's list; every index in the list is a particle; nalgebra vectors are contiguous
    // f64.
    let s = unsafe {
        if avx2 {
            simd::avx2::tl_deformation_rate_sums::<D>(i, list, g, v, vol.as_ptr())
        } else {
            simd::avx512::tl_deformation_rate_sums::<D>(i, list, g, v, vol.as_ptr())
        }
    };
    Matrix::<D>::from_fn(|a, b| s[a][b])
}

/// The three force sums of particle i in blocks of 8 (AVX-512) or 4 (AVX2) pairs (`crate::simd`); the plain loop
/// above to round-off.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[inline]
fn fast_force_sums<const D: usize>(
    i: usize,
    nl: &NeighbourList,
    grad: &[Vec<f64>; D],
    hg_weight: &[f64],
    hg_modulus: f64,
    hourglass: bool,
    viscosity: Option<MonaghanViscosity>,
    arrays: &simd::avx512::TlArrays,
    avx2: bool,
) -> (Vector<D>, Vector<D>, Vector<D>) {
    use crate::simd::{avx2 as b2, avx512 as b512};
    let v = simd::ViscConsts::from(viscosity);
    let (list, g, w) = (nl.of(i), gradient_pointers(nl, grad, i), hg_weight[nl.offsets[i]..].as_ptr());
    macro_rules! dispatch {
        ($m:ident) => {
            match (hourglass, viscosity.is_some()) {
                (true, true) => $m::tl_force_sums::<D, true, true>(i, list, g, w, hg_modulus, arrays, &v),
                (true, false) => $m::tl_force_sums::<D, true, false>(i, list, g, w, hg_modulus, arrays, &v),
                (false, true) => $m::tl_force_sums::<D, false, true>(i, list, g, w, hg_modulus, arrays, &v),
                (false, false) => $m::tl_force_sums::<D, false, false>(i, list, g, w, hg_modulus, arrays, &v),
            }
        };
    }
    // SAFETY: as in `fast_deformation_rate`; `arrays` points at the particles' arrays (ghosts
    // included) and the hourglass weights hold one value per pair.
    let (st, hg, av) = unsafe {
        if avx2 {
            dispatch!(b2)
        } else {
            dispatch!(b512)
        }
    };
    let vec = |s: [f64; D]| Vector::<D>::from_fn(|a, _| s[a]);
    (vec(st), vec(hg), vec(av))
}

/// Positions of particle i's pairs in the per-pair arrays.
#[inline]
fn pair_range(nl: &NeighbourList, i: usize) -> std::ops::Range<usize> {
    nl.offsets[i]..nl.offsets[i + 1]
}
