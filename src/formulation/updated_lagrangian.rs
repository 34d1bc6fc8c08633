//! The paper's updated-Lagrangian sums (docs/theory.md §4–§7): neighbours in the current
//! configuration, the velocity gradient of `crate::kinematics`, the momentum sum of
//! `crate::forces` ((5.2), or its Bonet–Lok form (5.3) with the correction), penalty contact (13.3);
//! with `[sph.ul_hourglass]` the hourglass control of `super::ul_stabilisation` (23.4)–(23.7).

use super::{ul_stabilisation, Formulation};
use crate::forces::{self, ForceModel, PenaltyContact, SurfaceContact};
use crate::kinematics;
use crate::math::{in_plane, Vector};
use crate::scene::{ContactModel, HourglassScaling};
use crate::simulation::Model;
use crate::state::State;
use crate::workspace::{StepFields, Workspace};
use rayon::prelude::*;

/// The updated-Lagrangian formulation; it keeps nothing of its own (its lists are the
/// workspace's).
#[derive(Clone, Copy, Debug, Default)]
pub struct UpdatedLagrangian;

impl<const D: usize> Formulation<D> for UpdatedLagrangian {
    fn neighbours_follow_particles(&self) -> bool {
        true
    }

    fn mean_neighbours(&self, workspace: &Workspace<D>) -> f64 {
        workspace.sph_neighbours.mean_count()
    }

    fn neighbour_count(&self, workspace: &Workspace<D>, i: usize) -> usize {
        workspace.sph_neighbours.of(i).len()
    }

    fn velocity_gradient(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, dt: f64) {
        kinematics::velocity_gradient(
            &state.particles,
            state.n_real,
            &mut ws.sph_neighbours,
            &mut ws.fields,
            model.pair_kernel(&state.particles),
            model.scene.sph.gradient_correction,
            model.continuity,
            model.backend,
            &mut ws.simd,
        );
        if model.scene.sph.ul_hourglass.is_some() {
            ul_stabilisation::advance(state, ws, dt);
        }
    }

    /// X = σ/ρ², w = m ((5.2)), or X = σBᵀ, w = m/ρ with the correction (docs/theory.md
    /// (3.7)); R of the artificial stress (3.9).
    fn stress_factors(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>) {
        let n = state.n_real;
        let ast = model.artificial_stress;
        let corrected = model.scene.sph.gradient_correction;
        let p = &state.particles;
        let StepFields { momentum_factor, pair_weight, correction, artificial_stress, .. } = &mut ws.fields;
        momentum_factor[..n]
            .par_iter_mut()
            .zip(pair_weight[..n].par_iter_mut())
            .zip(p.stress[..n].par_iter())
            .zip(p.density[..n].par_iter())
            .zip(p.mass[..n].par_iter())
            .zip(correction[..n].par_iter())
            .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
            .for_each(|(((((x, w), sigma), rho), m), b)| {
                if corrected {
                    *x = in_plane::<D>(sigma) * b.transpose();
                    *w = m / rho;
                } else {
                    *x = in_plane::<D>(sigma) / (rho * rho);
                    *w = *m;
                }
            });
        if let Some(a) = ast {
            artificial_stress[..n]
                .par_iter_mut()
                .zip(p.stress[..n].par_iter())
                .zip(p.density[..n].par_iter())
                .for_each(|((r, sigma), rho)| *r = a.tensor::<D>(&in_plane::<D>(sigma), *rho));
        }
        ws.ghosts.update_state(&mut state.particles, &mut ws.fields, n);
        if let Some(u) = model.scene.sph.ul_hourglass {
            ul_stabilisation::moduli(state, ws, model, u.alpha, u.scaling == HourglassScaling::Tangent);
        }
    }

    /// (14.7) over the current SPH lists and positions.
    fn pressure_area_vector(&self, state: &State<D>, ws: &Workspace<D>, model: &Model<D>, i: usize) -> Vector<D> {
        crate::pressure::Surface {
            particles: &state.particles,
            neighbours: &ws.sph_neighbours,
            kernel: model.pair_kernel(&state.particles),
        }
        .area_vector(i)
    }

    fn accelerations(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, kick_dt: f64) {
        let penalty = model.scene.contact.model == ContactModel::Penalty;
        let friction = model.scene.contact.friction.filter(|_| penalty);
        if friction.is_some() {
            ws.surface_normals.update(
                model.bodies.iter().map(|b| b.rigid),
                &state.particles,
                state.n_real,
                &ws.sph_neighbours,
                &ws.contact_neighbours,
                model.pair_kernel(&state.particles),
                &ws.ghosts.source,
                &ws.ghosts.sign,
            );
        }
        let contact = (penalty && friction.is_none()).then_some(PenaltyContact { modulus: &ws.contact_modulus });
        let surface_contact =
            friction.map(|friction| SurfaceContact { modulus: &ws.contact_modulus, normals: &ws.surface_normals, friction, kick_dt });
        let force_model = ForceModel {
            kernel: &model.kernel,
            variable_resolution: model.variable_resolution,
            sound_speed: &ws.sound_speed,
            corrected: model.scene.sph.gradient_correction,
            viscosity: model.viscosity,
            artificial_stress: model.artificial_stress,
            contact,
            surface_contact,
            backend: model.backend,
        };
        forces::accelerations(
            &mut state.particles,
            &ws.fields,
            state.n_real,
            &ws.sph_neighbours,
            &ws.contact_neighbours,
            &force_model,
            &mut ws.force_work,
            &mut ws.simd,
        );
        if model.scene.sph.ul_hourglass.is_some() {
            ul_stabilisation::add_forces(state, ws, model, kick_dt);
        }
    }
}
