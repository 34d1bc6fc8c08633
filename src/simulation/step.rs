//! One time step, the paper's flow chart (Fig. 2) with a leapfrog (kick–drift–kick,
//! docs/theory.md §15): kick and drift, neighbours, velocity gradient, stress update,
//! accelerations, kick; and the stable step that sizes it.

use super::Simulation;
use crate::boundary;
use crate::integrator;
use crate::math::Vector;
use crate::pressure;
use crate::state::State;
use crate::Result;
use rayon::prelude::*;
use std::time::Instant;

impl<const D: usize> Simulation<D> {
    /// The stable step C_cfl · min dx/(c + |v|) over real particles (s).
    pub fn stable_time_step(&self) -> f64 {
        let n = self.state.n_real;
        integrator::stable_time_step(
            self.model.scene.run.cfl,
            &self.state.particles.spacing[..n],
            &self.workspace.sound_speed[..n],
            &self.state.particles.velocity[..n],
        )
    }

    /// Whether a particle has moved more than half the Verlet skin since the last rebuild.
    fn needs_rebuild(&self) -> bool {
        if !self.formulation.neighbours_follow_particles() {
            return false;
        }
        let n = self.state.n_real;
        let (x, x0) = (&self.state.particles.position[..n], &self.state.rebuild_position[..]);
        let min_len = crate::particles::LIGHT_LOOP_MIN_LEN;
        if self.model.variable_resolution {
            // Each particle half of its own skin: a pair's two moves then stay within the
            // skin of its h_IJ (27.2).
            let half = 0.5 * self.model.scene.sph.skin;
            let h = &self.state.particles.support[..n];
            return x.par_iter().zip(x0.par_iter()).zip(h.par_iter()).with_min_len(min_len).any(|((x, x0), h)| {
                let limit = half * h;
                (x - x0).norm_squared() > limit * limit
            });
        }
        let half_skin = 0.5 * self.model.scene.sph.skin * self.model.kernel.support_radius;
        let limit2 = half_skin * half_skin;
        x.par_iter().zip(x0.par_iter()).with_min_len(min_len).any(|(x, x0)| (x - x0).norm_squared() > limit2)
    }

    /// Advances one step; `max_dt` caps the step (to land on output times).
    pub fn step(&mut self, max_dt: f64) -> Result<()> {
        let stable = self.stable_time_step();
        if !stable.is_finite() || stable <= 0.0 {
            // The detectors name the particle (a NaN set from outside since the last step).
            self.check_stability()?;
            return Err(self.unstable("non-finite velocity (the time step limit is not finite)"));
        }
        if self.state.initial_stable_dt == 0.0 {
            self.state.initial_stable_dt = stable;
        }
        if stable < 1e-3 * self.state.initial_stable_dt {
            return Err(self.collapsed_time_step(stable));
        }
        let dt = self.model.scene.run.dt.unwrap_or(stable).min(max_dt);
        let n = self.state.n_real;
        let t_half = self.state.time + 0.5 * dt;
        let t_new = self.state.time + dt;
        for imp in self.workspace.constraint_impulse.iter_mut() {
            *imp = Vector::<D>::zeros();
        }

        // Kick to t + dt/2, prescribe velocities, drift to t + dt.
        let t0 = Instant::now();
        let p = &mut self.state.particles;
        integrator::kick(&mut p.velocity[..n], &p.acceleration[..n], 0.5 * dt);
        let w1 = boundary::apply_velocity_constraints(p, &self.model.constraints, t_half, &mut self.workspace.constraint_impulse);
        integrator::drift(&mut p.position[..n], &p.velocity[..n], dt);
        self.stage_times.integration += t0.elapsed().as_secs_f64();

        // Neighbours (Verlet skin) and ghosts.
        if self.needs_rebuild() {
            self.rebuild_neighbours();
        } else {
            self.workspace.ghosts.update_kinematics(&mut self.state.particles, n);
        }

        // Velocity gradient and continuity (docs/theory.md (4.2)–(4.4), or (12.2)–(12.4)).
        let t0 = Instant::now();
        self.formulation.velocity_gradient(&mut self.state, &mut self.workspace, &self.model, dt);
        self.stage_times.velocity_gradient += t0.elapsed().as_secs_f64();

        // Stress update ((8.2)–(8.3) with the Jaumann rate; plasticity inside the material, §9–§11),
        // after the optional smoothing of the stress it starts from (23.2).
        let t0 = Instant::now();
        if let Some(s) = self.model.scene.sph.stress_smoothing {
            if self.state.steps.is_multiple_of(s.interval) {
                self.smooth_stress(s.weight);
            }
        }
        self.update_stress(dt);
        self.formulation.stress_factors(&mut self.state, &mut self.workspace, &self.model);
        self.stage_times.constitutive_update += t0.elapsed().as_secs_f64();

        // Accelerations at t + dt ((5.6)), tractions and damping.
        self.state.time = t_new;
        let t0 = Instant::now();
        let (traction_power, damping_power) = self.compute_accelerations(dt);
        self.stage_times.forces += t0.elapsed().as_secs_f64();

        // Second kick to t + dt.
        let t0 = Instant::now();
        let p = &mut self.state.particles;
        integrator::kick(&mut p.velocity[..n], &p.acceleration[..n], 0.5 * dt);
        let w2 = boundary::apply_velocity_constraints(p, &self.model.constraints, t_new, &mut self.workspace.constraint_impulse);
        // Velocity-type groups only: a pressure group's reaction is its load's total, set with
        // the accelerations (a traction group's stays zero).
        for g in self.boundary_groups.iter_mut().filter(|g| !g.constraints.is_empty()) {
            let mut sum = Vector::<D>::zeros();
            for c in g.constraints.clone() {
                sum += self.workspace.constraint_impulse[c];
            }
            g.reaction = sum / dt;
        }
        self.stage_times.integration += t0.elapsed().as_secs_f64();

        let numerical_power: f64 = super::energy::deterministic_sum(&self.workspace.force_work.numerical_power);
        self.state.energy.add_step(w1 + w2 + traction_power * dt, -numerical_power * dt, damping_power * dt);
        self.state.dt = dt;
        self.state.steps += 1;
        // The detectors on the new state (15.4)–(15.9).
        self.check_after_step()
    }

    /// Accelerations from the current state: the formulation's SPH sums, then tractions and
    /// damping; returns (traction power, damping power) in W. `kick_dt` is the step of the
    /// kicks that will apply them (s; 0 at set-up).
    pub(super) fn compute_accelerations(&mut self, kick_dt: f64) -> (f64, f64) {
        self.formulation.accelerations(&mut self.state, &mut self.workspace, &self.model, kick_dt);
        if !self.model.walls.is_empty() {
            let n = self.state.n_real;
            let ws = &mut self.workspace;
            crate::wall::apply_walls(
                &mut self.state.particles,
                &self.model.walls,
                &self.model.damped[..n],
                &ws.contact_modulus,
                kick_dt,
                &mut ws.force_work.numerical_power,
                &mut ws.force_work.contact_energy,
            );
        }
        let pressure_power = self.pressure_loads();
        let State { particles, n_real, time, .. } = &mut self.state;
        let traction_power = boundary::apply_surface_forces(particles, &self.model.surface_forces, *time) + pressure_power;
        let zeta = self.model.scene.run.damping;
        let mut damping_power = 0.0;
        if zeta > 0.0 {
            let damped = &self.model.damped;
            for i in 0..*n_real {
                if damped[i] {
                    particles.acceleration[i] -= particles.velocity[i] * zeta;
                    damping_power += zeta * particles.mass[i] * particles.velocity[i].norm_squared();
                }
            }
        }
        (traction_power, damping_power)
    }

    /// The pressure loads at the current time from the current surface (14.10): forces added
    /// to the accelerations, each load's total as its boundary's reaction; returns their power
    /// (W). Nothing without pressure boundaries.
    fn pressure_loads(&mut self) -> f64 {
        if self.model.pressure_loads.is_empty() {
            return 0.0;
        }
        // The buffers leave the workspace while the area vectors read it.
        let (mut forces, mut totals) =
            (std::mem::take(&mut self.workspace.pressure_forces), std::mem::take(&mut self.workspace.pressure_totals));
        let (state, ws, model, formulation) = (&self.state, &self.workspace, &self.model, &self.formulation);
        let area = |i: usize| formulation.pressure_area_vector(state, ws, model, i);
        pressure::pressure_forces(area, &model.pressure_loads, state.time, &mut forces, &mut totals);
        for (load, total) in self.model.pressure_loads.iter().zip(totals.iter()) {
            self.boundary_groups[load.boundary].reaction = *total;
        }
        let power = pressure::apply_pressure_forces(&mut self.state.particles, &self.model.pressure_loads, &forces);
        self.workspace.pressure_forces = forces;
        self.workspace.pressure_totals = totals;
        power
    }
}
