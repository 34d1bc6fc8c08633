//! The energy account and health of a run: stored energies of the state (docs/theory.md §16),
//! the energy report with its balance error, and the checks that stop an unstable run with a
//! diagnosis.

use super::Simulation;
use crate::math::Vector;
use crate::monitor::{EnergyReport, EnergyState};
use crate::{Error, Result};
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// Stored energies now (J; J/m in 2D).
    pub fn energy_state(&self) -> EnergyState {
        let p = &self.state.particles;
        let n = self.state.n_real;
        let kinetic: Vec<f64> = (0..n).map(|i| 0.5 * p.mass[i] * p.velocity[i].norm_squared()).collect();
        let mut strain = 0.0;
        let mut plastic = 0.0;
        for (body, points) in self.model.bodies.iter().zip(&self.state.plastic) {
            if body.rigid {
                continue;
            }
            let e = self.model.scene.materials[body.material].elastic();
            let stored: Vec<f64> = body.range.clone().map(|i| p.mass[i] / p.density[i] * e.strain_energy_density(&p.stress[i])).collect();
            let s = deterministic_sum(&stored);
            strain += s;
            if !points.is_empty() {
                let work: Vec<f64> = body.range.clone().map(|i| p.mass[i] * p.internal_energy[i]).collect();
                plastic += deterministic_sum(&work) - s;
            }
        }
        EnergyState {
            kinetic: deterministic_sum(&kinetic),
            strain,
            plastic,
            contact: deterministic_sum(&self.workspace.force_work.contact_energy),
        }
    }

    pub fn energy_report(&mut self) -> EnergyReport {
        let s = self.energy_state();
        self.state.energy.report(self.state.time, &s)
    }

    /// Checks the state for signs of instability (non-finite values, escaped particles).
    pub fn check_health(&self) -> Result<()> {
        let n = self.state.n_real;
        let p = &self.state.particles;
        let bad = (0..n).into_par_iter().find_first(|&i| !(p.position[i].iter().all(|v| v.is_finite()) && p.stress[i].is_finite()));
        if let Some(i) = bad {
            return Err(self.unstable(&format!("non-finite position or stress at particle {} (body `{}`); the time step or the method settings are unstable for this scene", p.id[i], self.model.bodies[p.body[i] as usize].name)));
        }
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        for x in &p.initial_position[..n] {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let size = (hi - lo).norm().max(1e-12);
        let far = (0..n).into_par_iter().find_first(|&i| (p.position[i] - p.initial_position[i]).norm() > 10.0 * size);
        if let Some(i) = far {
            return Err(
                self.unstable(&format!("particle {} moved more than 10× the model size from its start: particles are escaping", p.id[i]))
            );
        }
        Ok(())
    }

    pub(super) fn unstable(&self, diagnosis: &str) -> Error {
        Error::Unstable { step: self.state.steps, time: self.state.time, diagnosis: diagnosis.to_string() }
    }

    /// The diagnosis of a stable step that collapsed below 1/1000 of the first one.
    pub(super) fn collapsed_time_step(&self, stable: f64) -> Error {
        let p = &self.state.particles;
        let (i, v) = (0..self.state.n_real).map(|i| (i, p.velocity[i].norm())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        self.unstable(&format!(
            "the stable time step collapsed to {stable:.3e} s (from {:.3e} s at the start): particle {} of body `{}` moves at {v:.3e} m/s — the motion is unstable for these settings (more artificial viscosity, a smaller cfl, or a finer spacing may help)",
            self.state.initial_stable_dt,
            p.id[i],
            self.model.bodies[p.body[i] as usize].name
        ))
    }
}

/// Sum in a fixed order (fixed blocks, then the block sums in sequence): the same result for
/// any number of threads.
pub fn deterministic_sum(values: &[f64]) -> f64 {
    const BLOCK: usize = 4096;
    let blocks: Vec<f64> = values.par_chunks(BLOCK).map(|c| c.iter().sum::<f64>()).collect();
    blocks.iter().sum()
}
