//! Shepard smoothing of the stress against odd–even modes (`[sph.stress_smoothing]`,
//! docs/theory.md (23.2)–(23.3)): every `interval` steps, before the stress update, each real
//! particle's stress is blended with the Shepard average of its body's neighbours,
//! σ_I ← (1 − θ) σ_I + θ ⟨σ⟩_I. The strain energy this removes (or adds) is booked as numerical
//! dissipation, and the particle's stress work is moved by the same amount, so the plastic
//! dissipation W − U is untouched and the energy balance (16.8) still closes.

use super::roughness::shepard_stress;
use super::Simulation;
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// Applies (23.2) with weight θ = `weight` to every deformable body and books (23.3).
    pub(super) fn smooth_stress(&mut self, weight: f64) {
        let n = self.state.n_real;
        // The ghosts' stress from their sources' current values (the average reads them).
        self.workspace.ghosts.update_state(&mut self.state.particles, &mut self.workspace.fields, n);
        let (p, list) = (&self.state.particles, &self.workspace.sph_neighbours);
        let kernel = self.model.pair_kernel(p);
        let smoothed = &mut self.workspace.smoothed_stress;
        smoothed.resize(n, Default::default());
        smoothed
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, s)| *s = p.stress[i] * (1.0 - weight) + shepard_stress(i, list.of(i), p, kernel) * weight);
        let particles = &mut self.state.particles;
        let mut change = Vec::with_capacity(self.model.bodies.len());
        for body in self.model.bodies.iter().filter(|b| !b.rigid) {
            let e = *self.model.scene.materials[body.material].elastic();
            let r = body.range.clone();
            // ΔU_I = V_I (u(σ_new) − u(σ_old)), (23.3); the stress work e moves by ΔU_I/m_I.
            let du: Vec<f64> = particles.stress[r.clone()]
                .par_iter_mut()
                .zip(particles.internal_energy[r.clone()].par_iter_mut())
                .zip(smoothed[r.clone()].par_iter())
                .zip(particles.density[r.clone()].par_iter())
                .zip(particles.mass[r.clone()].par_iter())
                .map(|((((sigma, work), new), rho), m)| {
                    let du = m / rho * (e.strain_energy_density(new) - e.strain_energy_density(sigma));
                    *sigma = *new;
                    *work += du / m;
                    du
                })
                .collect();
            change.push(super::energy::deterministic_sum(&du));
        }
        self.state.energy.add_step(0.0, -change.iter().sum::<f64>(), 0.0);
    }
}
