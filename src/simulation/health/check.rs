//! Judging a state: each detector against its bound, the diagnosis naming cause, step,
//! time, particle and body, and the clumping pair check on its cadence (docs/theory.md §15,
//! (15.4)–(15.9)).

use super::{Cause, Detector, Diagnosis, Sweep, BALANCE_STARTUP_ALLOWANCE, CLUMP_INTERVAL};
use crate::neighbours::CellGrid;
use crate::simulation::Simulation;
use crate::Result;
use rayon::prelude::*;

impl<const D: usize> Simulation<D> {
    /// Runs every detector on the current state (the end of a step); records and returns the
    /// first finding as an [`crate::Error::Unstable`].
    pub fn check_stability(&mut self) -> Result<()> {
        self.check_with(self.sweep())
    }

    /// [`Self::check_stability`] at the end of a step, on the measures the step folded.
    pub(in crate::simulation) fn check_after_step(&mut self) -> Result<()> {
        self.check_with(self.sweep_after_step())
    }

    fn check_with(&mut self, sweep: Sweep) -> Result<()> {
        let n = self.state.steps;
        let account = &self.state.energy;
        let e = &sweep.energy;
        self.health.scale =
            self.health.scale.max(e.kinetic.abs()).max((e.strain + e.plastic).abs()).max(account.external_work.abs()).max(e.stored().abs());
        let scale = self.health.scale;
        let balance = if scale > 0.0 { (account.total(e) - account.initial()) / scale } else { 0.0 };
        if balance.abs() > self.health.largest_balance_error {
            self.health.largest_balance_error = balance.abs();
        }
        if let Some(bound) = self.health.balance_bound(n) {
            self.health.largest_balance_to_bound = self.health.largest_balance_to_bound.max(balance.abs() / bound);
        }
        let clump_due = n.is_multiple_of(CLUMP_INTERVAL);
        let mut found = None;
        for d in self.health.detectors.clone() {
            let diagnosis = match d {
                Detector::NonFinite => sweep.non_finite.map(|i| self.particle_diagnosis(&d, i)),
                Detector::DensityRatio { min, max } => {
                    if sweep.thinnest.0 < min {
                        Some(self.particle_diagnosis(&d, sweep.thinnest.1))
                    } else if sweep.densest.0 > max {
                        Some(self.particle_diagnosis(&d, sweep.densest.1))
                    } else {
                        None
                    }
                }
                Detector::Speed { limit } => (sweep.fastest.0 > limit * limit).then(|| self.particle_diagnosis(&d, sweep.fastest.1)),
                Detector::EnergyBalance { bound } => {
                    let limit = bound + BALANCE_STARTUP_ALLOWANCE / (n.max(1) as f64);
                    // `!(≤)` also catches a NaN balance.
                    (!(balance.abs() <= limit)).then(|| {
                        self.whole_model_diagnosis(
                            Cause::EnergyBalance,
                            balance,
                            limit,
                            format!("the energy-balance error (16.8) is {balance:.4e}, beyond ±{limit:.4e} (stability.energy_balance = {bound} plus the start-up allowance {BALANCE_STARTUP_ALLOWANCE}/{n}); kinetic energy {:.4e} J, strain energy {:.4e} J, plastic dissipation {:.4e} J", e.kinetic, e.strain, e.plastic),
                        )
                    })
                }
                Detector::NegativeEnergy { tolerance } => {
                    let floor = -tolerance * scale;
                    let (name, value) = if e.strain < e.plastic { ("strain energy", e.strain) } else { ("plastic dissipation", e.plastic) };
                    (scale > 0.0 && value < floor).then(|| {
                        self.whole_model_diagnosis(
                            Cause::NegativeEnergy,
                            value / scale,
                            -tolerance,
                            format!(
                                "the {name} is {value:.4e} J, below −{tolerance} × E_scale = {floor:.4e} J (stability.negative_energy)"
                            ),
                        )
                    })
                }
                Detector::Clumping { distance, fraction } => {
                    if clump_due {
                        self.clumping_check(distance, fraction)
                    } else {
                        None
                    }
                }
            };
            if diagnosis.is_some() {
                found = diagnosis;
                break;
            }
        }
        match found {
            Some(d) => {
                let err = self.unstable(&d.message);
                self.health.diagnosis = Some(d);
                Err(err)
            }
            None => Ok(()),
        }
    }

    /// Runs the clumping detector now, off its cadence (benches, tests): its finding, if any
    /// (recorded in the clumping record, not as the run's diagnosis).
    pub fn check_clumping(&mut self) -> Option<Diagnosis> {
        let clumping = self.health.detectors.iter().find_map(|d| match *d {
            Detector::Clumping { distance, fraction } => Some((distance, fraction)),
            _ => None,
        });
        clumping.and_then(|(distance, fraction)| self.clumping_check(distance, fraction))
    }

    /// Volume error beyond elastic compression of each deformable body (docs/theory.md
    /// (15.10)): (Σ_I V_I (1 + p_I/K) − V₀) / V₀ with V = m/ρ, p = −tr σ/3 and V₀ = Σ m/ρ₀;
    /// zero for an elastic volume change (V = V₀(1 − p/K) to first order), so what remains is
    /// volume lost or gained by the method (plastic flow is incompressible). In 2D, areas.
    pub fn volume_errors(&self) -> Vec<(String, f64)> {
        let p = &self.state.particles;
        let mut out = Vec::new();
        for body in &self.model.bodies {
            if body.rigid {
                continue;
            }
            let e = self.model.scene.materials[body.material].elastic();
            let (rho0, k) = (e.density, e.bulk_modulus());
            let now: Vec<f64> = body.range.clone().map(|i| p.mass[i] / p.density[i] * (1.0 - p.stress[i].mean() / k)).collect();
            let initial: Vec<f64> = body.range.clone().map(|i| p.mass[i] / rho0).collect();
            let v0 = crate::simulation::energy::deterministic_sum(&initial);
            out.push((body.name.clone(), (crate::simulation::energy::deterministic_sum(&now) - v0) / v0));
        }
        out
    }

    /// Restarts the energy account (16.8) from the current state, for a state set by hand after
    /// set-up (tests): otherwise the balance detector (15.7) sees the change as an instability.
    pub fn restart_energy_account(&mut self) {
        let s = self.energy_state();
        self.state.energy.start(&s);
        self.health.scale = self.state.energy.scale();
    }

    /// The detector list, to change a bound or drop a detector (tests and studies; a scene sets
    /// the bounds through `[stability]`).
    pub fn detectors_mut(&mut self) -> &mut Vec<Detector> {
        &mut self.health.detectors
    }

    fn whole_model_diagnosis(&self, cause: Cause, value: f64, bound: f64, text: String) -> Diagnosis {
        Diagnosis {
            cause,
            step: self.state.steps,
            time: self.state.time,
            particle: None,
            body: None,
            value,
            bound,
            message: format!("unstable ({}): {text}", cause.name()),
        }
    }

    /// The diagnosis of a per-particle detector at real particle `i`.
    fn particle_diagnosis(&self, d: &Detector, i: usize) -> Diagnosis {
        let p = &self.state.particles;
        let b = p.body[i] as usize;
        let body = self.model.bodies[b].name.clone();
        let c = self.health.bodies[b];
        let id = p.id[i];
        let ratio = p.density[i] / c.reference_density;
        let (cause, value, bound, what) = match *d {
            Detector::NonFinite => {
                let fields = [
                    ("position", p.position[i].iter().all(|c| c.is_finite())),
                    ("velocity", p.velocity[i].iter().all(|c| c.is_finite())),
                    ("acceleration", p.acceleration[i].iter().all(|c| c.is_finite())),
                    ("stress", p.stress[i].is_finite()),
                    ("density", p.density[i].is_finite()),
                ];
                let bad: Vec<&str> = fields.iter().filter(|f| !f.1).map(|f| f.0).collect();
                {
                    let verb = if bad.len() == 1 { "is" } else { "are" };
                    (
                        Cause::NonFinite,
                        f64::NAN,
                        f64::NAN,
                        format!(
                            "its {} {verb} not finite (the lowest-numbered such particle: a NaN spreads one kernel support per pair loop)",
                            bad.join(", ")
                        ),
                    )
                }
            }
            Detector::DensityRatio { min, max } => (
                Cause::DensityRatio,
                ratio,
                if ratio < min { min } else { max },
                format!("ρ/ρ₀ = {ratio:.4} is outside [{min}, {max}] (stability.min_density_ratio, max_density_ratio)"),
            ),
            Detector::Speed { limit } => {
                let v = p.velocity[i].norm();
                (
                    Cause::Speed,
                    v,
                    limit,
                    format!("it moves at {v:.4e} m/s, above the limit {limit:.4e} m/s (stability.speed_factor × the largest initial or prescribed speed + the wave speed)"),
                )
            }
            _ => unreachable!("not a per-particle detector"),
        };
        Diagnosis {
            cause,
            step: self.state.steps,
            time: self.state.time,
            particle: Some(id),
            body: Some(body.clone()),
            value,
            bound,
            message: format!("unstable ({}): particle {id} of body `{body}`: {what}", cause.name()),
        }
    }

    /// (15.9): counts, per deformable body, the particles with a same-body neighbour closer
    /// than `distance` · min(dx_I, dx_J); records the count (a warning) and returns a diagnosis
    /// when a body's clumped share exceeds `fraction`.
    fn clumping_check(&mut self, distance: f64, fraction: f64) -> Option<Diagnosis> {
        let n = self.state.n_real;
        let p = &self.state.particles;
        let max_dx = p.spacing[..n].iter().fold(0.0, |a: f64, &b| a.max(b));
        if n == 0 || max_dx <= 0.0 {
            return None;
        }
        let x = &p.position[..n];
        let grid = CellGrid::build(x, distance * max_dx);
        let bodies = &self.model.bodies;
        // (clumped?, smallest distance / dx) per particle; integer counts and a minimum do not
        // depend on the order of the parallel loop.
        let near: Vec<(bool, f64)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let b = p.body[i];
                if bodies[b as usize].rigid {
                    return (false, f64::INFINITY);
                }
                let mut smallest = f64::INFINITY;
                grid.for_each_neighbour(x, i, distance * max_dx, |j| {
                    if p.body[j] == b {
                        let r = (x[i] - x[j]).norm() / p.spacing[i].min(p.spacing[j]);
                        smallest = smallest.min(r);
                    }
                });
                (smallest < distance, smallest)
            })
            .collect();
        let rec = &mut self.health.clumping;
        rec.checks += 1;
        let total = near.iter().filter(|c| c.0).count() as u64;
        if total > 0 {
            rec.warnings += 1;
        }
        rec.max_clumped_particles = rec.max_clumped_particles.max(total);
        let smallest = near.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        if smallest.is_finite() {
            rec.smallest_distance_over_dx = Some(rec.smallest_distance_over_dx.map_or(smallest, |s| s.min(smallest)));
        }
        for body in bodies {
            let r = body.range.clone();
            let count = near[r.clone()].iter().filter(|c| c.0).count();
            let share = count as f64 / r.len().max(1) as f64;
            if share > fraction {
                let worst = r.clone().min_by(|&a, &c| near[a].1.total_cmp(&near[c].1)).unwrap_or(r.start);
                let id = p.id[worst];
                let message = format!(
                    "unstable (clumping): {count} of the {} particles of body `{}` ({:.2} %) have a neighbour closer than {distance} dx, above the share {fraction} (stability.clump_fraction); the closest pair, at particle {id}, is {:.3} dx apart",
                    r.len(),
                    body.name,
                    100.0 * share,
                    near[worst].1
                );
                return Some(Diagnosis {
                    cause: Cause::Clumping,
                    step: self.state.steps,
                    time: self.state.time,
                    particle: Some(id),
                    body: Some(body.name.clone()),
                    value: share,
                    bound: fraction,
                    message,
                });
            }
        }
        None
    }
}
