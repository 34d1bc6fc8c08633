//! Hourglass control for the updated-Lagrangian sums (`[sph.ul_hourglass]`, docs/theory.md
//! (23.4)–(23.7)): the remedy against the odd–even (sublattice) modes that the corrected
//! velocity gradient (4.2) does not see. Each particle carries a deformation gradient F
//! integrated from its own L (23.4); a pair whose current separation differs from the one the
//! pair's mean F predicts from the initial separation is pulled back along its axis, as the
//! total-Lagrangian hourglass force (12.7) does, with the tangent-scaled modulus (12.9) when
//! asked. The pairs are the current SPH lists; the weight W(|X_IJ|) of the initial separation
//! makes the force vanish smoothly for pairs that were not neighbours at the start.
//!
//! Everything here is a gather over each particle's own list (no scatter), so the result does not
//! depend on the thread count; the hot loop has no branch on the material or the settings.

use crate::math::{Matrix, Vector};
use crate::simulation::Model;
use crate::state::State;
use crate::workspace::Workspace;
use rayon::prelude::*;

/// F ← (I − ½Δt L)⁻¹ (I + ½Δt L) F for the real particles (23.4), then the ghosts' mirrored
/// copies F' = S F S, their initial positions X' = S X + offset and the pair moduli of all
/// particles (23.6). Leaves F alone when `dt` is 0 (a diagnostic evaluation of L).
pub fn advance<const D: usize>(state: &mut State<D>, ws: &mut Workspace<D>, dt: f64) {
    let n = state.n_real;
    let total = state.particles.len();
    let f = &mut state.deformation_gradient;
    f.resize(total, Matrix::<D>::identity());
    if dt > 0.0 {
        let l = &ws.fields.velocity_gradient[..n];
        f[..n].par_iter_mut().zip(l.par_iter()).with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN).for_each(|(f, l)| {
            let half = l * (0.5 * dt);
            let id = Matrix::<D>::identity();
            // Cayley (midpoint) update: exact F for constant L to second order in Δt.
            let back = (id - half).try_inverse().unwrap_or(id);
            *f = back * (id + half) * *f;
        });
    }
    let ghosts = &ws.ghosts;
    let x0 = &mut ws.reference_position;
    x0.clear();
    x0.extend_from_slice(&state.particles.initial_position[..n]);
    for k in 0..ghosts.len() {
        let s = ghosts.source[k] as usize;
        f[n + k] = ghosts.mirror_matrix(k, &f[s]);
        x0.push(state.particles.initial_position[s].component_mul(&ghosts.sign[k]) + ghosts.offset[k]);
    }
}

/// α E_t of every particle (Pa) into `ws.hourglass_modulus`, (23.6): α E, times E_t/E (12.9)
/// of yielded material with `tangent`; one branch on the material per body, ghosts copy their
/// sources'.
pub fn moduli<const D: usize>(state: &State<D>, ws: &mut Workspace<D>, model: &Model<D>, alpha: f64, tangent: bool) {
    let n = state.n_real;
    let out = &mut ws.hourglass_modulus;
    out.resize(state.particles.len(), 0.0);
    for (body, points) in model.bodies.iter().zip(&state.plastic) {
        let material = &model.scene.materials[body.material];
        let k = if body.rigid { 0.0 } else { alpha * material.elastic().youngs_modulus };
        let range = &mut out[body.range.clone()];
        if tangent && !points.is_empty() {
            range.par_iter_mut().zip(points.par_iter()).for_each(|(m, p)| *m = k * material.tangent_ratio(p));
        } else {
            range.fill(k);
        }
    }
    for (k, &s) in ws.ghosts.source.iter().enumerate() {
        out[n + k] = out[s as usize];
    }
}

/// Adds the hourglass force (23.5) to the accelerations of the real particles and its power
/// to their numerical power (16.6), taken with the velocity at the end of the coming half
/// kick, v + ½Δt a, as for (12.7). Called after the formulation's own accelerations.
pub fn add_forces<const D: usize>(state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, kick_dt: f64) {
    let n = state.n_real;
    let p = &mut state.particles;
    let (x, v, m, rho) = (&p.position[..], &p.velocity[..], &p.mass[..], &p.density[..]);
    let (x0, f, k) = (&ws.reference_position[..], &state.deformation_gradient[..], &ws.hourglass_modulus[..]);
    // `damped` is in the full numbering; a rank's piece starts at `first_particle`.
    let (list, kernel, free, half_kick) = (&ws.sph_neighbours, &model.kernel, &model.damped[ws.first_particle..], 0.5 * kick_dt);
    p.acceleration[..n].par_iter_mut().zip(ws.force_work.numerical_power[..n].par_iter_mut()).enumerate().for_each(|(i, (acc, power))| {
        let vol_i = m[i] / rho[i];
        let mut force = Vector::<D>::zeros();
        for &j in list.of(i) {
            let j = j as usize;
            let x0_ij = x0[i] - x0[j];
            let r0 = x0_ij.norm();
            let x_ij = x[i] - x[j];
            let r = x_ij.norm();
            // Pairs that start apart by more than h weigh nothing (W = 0); coincident
            // points (r or r0 = 0) cannot occur between distinct particles of one body.
            let weight = vol_i * (m[j] / rho[j]) * kernel.w(r0) / (r0 * r0);
            let e = x_ij / r;
            let error = ((f[i] + f[j]) * x0_ij - 2.0 * x_ij).dot(&e);
            force += e * (0.5 * k[i].min(k[j]) * weight * error);
        }
        let a_hg = force / m[i];
        *acc += a_hg;
        let v_end = if free[i] { v[i] + *acc * half_kick } else { v[i] };
        *power += m[i] * v_end.dot(&a_hg);
    });
}
