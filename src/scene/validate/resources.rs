//! The resource checks of validation (docs/theory.md §24): the memory estimate against the
//! [`Budget`] before any lattice is filled, and the output bytes against `run.max_output_bytes`
//! once the particles are counted; together the scene's [`Estimate`].

use super::format::num;
use super::Checker;
use crate::error::Result;
use crate::resources::{self, Budget, Estimate};
use crate::scene::{Body, Formulation, RunControl, SphSettings};

impl Checker<'_> {
    /// (24.1) from the shapes' volumes and the spacings, before any particle exists: refused
    /// above the budget, naming the spacing of the body with the most particles. Returns the
    /// expected neighbours per particle, averaged over the particles.
    pub(super) fn memory_estimate(&self, bodies: &[Body], sph: &SphSettings, budget: &Budget) -> Result<f64> {
        // Each lattice (a body's own, each refined zone's) at its own spacing, its lists reaching
        // its own h (1 + skin) (docs/theory.md (27.2)).
        let lattices: Vec<Vec<(f64, f64)>> = bodies.iter().map(|b| b.estimated_counts(self.dim)).collect();
        let counts: Vec<f64> = lattices.iter().map(|l| l.iter().map(|(_, n)| n).sum()).collect();
        let total: f64 = counts.iter().sum();
        let radius = |dx: f64| sph.support_ratio * dx * (1.0 + sph.skin);
        let neighbours =
            lattices.iter().flatten().map(|&(dx, n)| n * resources::expected_neighbours(radius(dx), dx, self.dim)).sum::<f64>()
                / total.max(1.0);
        let tl = sph.formulation == Formulation::TotalLagrangian;
        let need = resources::memory_bytes(self.dim, tl, total, neighbours);
        let Some(available) = budget.memory_bytes else { return Ok(neighbours) };
        if need <= available {
            return Ok(neighbours);
        }
        let (i, b) = bodies.iter().enumerate().zip(&counts).max_by(|a, b| a.1.total_cmp(b.1)).map(|(ib, _)| ib).expect("a body");
        let per = (need - resources::BASE_BYTES) / total;
        Err(self.err(
            format!("bodies[{i}].spacing"),
            format!(
                "spacing {} m makes about {:.3e} particles{}, which need an estimated {} of memory ({:.0} B per particle at {:.0} expected neighbours, README \"Resources\"), more than the {} this machine has available ({}); use a coarser spacing, or pass --ignore-memory-limit to try anyway",
                num(b.spacing),
                total,
                if bodies.len() > 1 { format!(" ({:.3e} in body \"{}\")", counts[i], b.name) } else { String::new() },
                resources::gigabytes(need),
                per,
                neighbours,
                resources::gigabytes(available),
                budget.source,
            ),
        ))
    }

    /// The whole estimate once the particles are counted and the stable step is known; refuses
    /// an output above `run.max_output_bytes`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn output_estimate(
        &self,
        run: &RunControl,
        max_output_bytes: f64,
        sph: &SphSettings,
        particles: usize,
        neighbours: f64,
        stable_step: f64,
        probes: usize,
        boundaries: usize,
    ) -> Result<Estimate> {
        if !(max_output_bytes > 0.0) {
            return Err(self.err("run.max_output_bytes", format!("got {}; must be > 0 (bytes)", num(max_output_bytes))));
        }
        let n = particles as f64;
        let snapshots = (run.end_time / run.output_interval).ceil() + 1.0;
        let time_step = run.dt.unwrap_or(stable_step);
        let output_bytes = snapshots * resources::output_bytes_per_time(n, probes, boundaries);
        if output_bytes > max_output_bytes {
            let per = resources::output_bytes_per_time(n, probes, boundaries);
            return Err(self.err(
                "run.output_interval",
                format!(
                    "{} s with end_time = {} s makes {snapshots:.0} snapshots of {n:.0} particles, about {} of output, more than `run.max_output_bytes` = {}; use a larger output_interval (>= {} s) or raise run.max_output_bytes",
                    num(run.output_interval),
                    num(run.end_time),
                    resources::gigabytes(output_bytes),
                    resources::gigabytes(max_output_bytes),
                    super::format::short(run.end_time / (max_output_bytes / per - 1.0).max(1.0)),
                ),
            ));
        }
        Ok(Estimate {
            dimension: self.dim,
            particles: n,
            neighbours,
            memory_bytes: resources::memory_bytes(self.dim, sph.formulation == Formulation::TotalLagrangian, n, neighbours),
            time_step,
            fixed_time_step: run.dt.is_some(),
            steps: (run.end_time / time_step).ceil(),
            snapshots,
            output_bytes,
        })
    }
}
