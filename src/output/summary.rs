//! Run summary (`summary.json`): what ran, how long it took, where the time went and how it
//! ended — the record to compare runs, machines and thread counts by.
//!
//! Example (abridged):
//!
//! ```json
//! {
//!   "scene": "uniaxial_cube_linear",
//!   "dimension": 3,
//!   "particles": 8000,
//!   "steps": 12000,
//!   "simulated_time_s": 0.001,
//!   "wall_time_s": 41.2,
//!   "particle_steps_per_second": 2330097.08,
//!   "final_energy_balance_error": 0.0012,
//!   "threads": 2,
//!   "version": "0.1.0",
//!   "neighbour_mean_count": 56.3,
//!   "neighbour_rebuilds": 41,
//!   "resorts": 0,
//!   "density_rate": "continuity",
//!   "stage_time_s": { "neighbour_search": 3.1, "velocity_gradient": 9.0, "constitutive_update": 6.2,
//!                     "forces": 17.5, "integration": 2.0, "output": 3.4 },
//!   "status": "completed",
//!   "stability": { "largest_energy_balance_error": 0.0013, "largest_energy_balance_to_bound": 0.03,
//!                  "energy_balance_bound": 0.05,
//!                  "cause": null, "particle": null, "body": null,
//!                  "clumping_checks": 241, "clumping_warnings": 0, "max_clumped_particles": 0,
//!                  "smallest_distance_over_dx": 0.93,
//!                  "last_good_snapshot": null, "detection_snapshot": null },
//!   "volume_error": { "block": -0.0004 },
//!   "largest_volume_error": { "block": -0.0005 },
//!   "stress_roughness": { "block": 0.21 },
//!   "largest_stress_roughness": { "block": 0.35 },
//!   "failed_particles": { "block": 12 }
//! }
//! ```
//!
//! `status` is `"completed"`, `"unstable: <diagnosis>"`, `"write_failed"` (an output file
//! could not be written: `error` names it and the OS error; `null` otherwise) or `"interrupted"`
//! (SIGINT/SIGTERM; `simulated_time_s` is the time reached); `stability` is what the detectors
//! (docs/theory.md (15.4)–(15.9)) saw: the cause, particle id and body of a stop, and the two
//! snapshots written then (the last state that passed the checks, and the state at detection). Non-finite numbers (e.g. the balance
//! error of a run that blew up) are written as JSON `null`. In 2D, energies are per metre of
//! thickness. `failed_particles` appears only when a material has a failure strain.

use crate::error::{Error, Result};
use serde::{Serialize, Serializer};
use std::path::Path;
use std::time::Duration;

/// The stages of one time step, as timed by the solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    NeighbourSearch,
    VelocityGradient,
    ConstitutiveUpdate,
    Forces,
    Integration,
    Output,
}

/// Accumulated wall time per stage (s). Serialised as a map keyed by the snake_case stage name.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    pub neighbour_search: f64,
    pub velocity_gradient: f64,
    pub constitutive_update: f64,
    pub forces: f64,
    pub integration: f64,
    pub output: f64,
}

impl StageTimes {
    /// Adds `d` to `stage`.
    #[inline]
    pub fn add(&mut self, stage: Stage, d: Duration) {
        *self.get_mut(stage) += d.as_secs_f64();
    }

    pub fn get_mut(&mut self, stage: Stage) -> &mut f64 {
        match stage {
            Stage::NeighbourSearch => &mut self.neighbour_search,
            Stage::VelocityGradient => &mut self.velocity_gradient,
            Stage::ConstitutiveUpdate => &mut self.constitutive_update,
            Stage::Forces => &mut self.forces,
            Stage::Integration => &mut self.integration,
            Stage::Output => &mut self.output,
        }
    }

    /// Sum over all stages (s).
    pub fn total(&self) -> f64 {
        self.neighbour_search + self.velocity_gradient + self.constitutive_update + self.forces + self.integration + self.output
    }
}

/// How the run ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunStatus {
    Completed,
    /// Stopped because the state went unstable; the diagnosis says what and where.
    Unstable(String),
    /// Stopped because an output file could not be written; the message names the file and
    /// the OS error (also in `error`).
    WriteFailed(String),
    /// Stopped by SIGINT/SIGTERM at the end of a step (`simulated_time_s` is the time
    /// reached); a final snapshot and a checkpoint were written.
    Interrupted,
}

impl Serialize for RunStatus {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            RunStatus::Completed => s.serialize_str("completed"),
            RunStatus::Unstable(d) => s.serialize_str(&format!("unstable: {d}")),
            RunStatus::WriteFailed(_) => s.serialize_str("write_failed"),
            RunStatus::Interrupted => s.serialize_str("interrupted"),
        }
    }
}

/// The contents of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub scene: String,
    pub dimension: usize,
    pub particles: usize,
    pub steps: u64,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    /// particles × steps / wall time.
    pub particle_steps_per_second: f64,
    pub final_energy_balance_error: f64,
    pub threads: usize,
    /// sphsolid version (`CARGO_PKG_VERSION`).
    pub version: String,
    pub neighbour_mean_count: f64,
    /// Neighbour-list rebuilds (set-up included).
    pub neighbour_rebuilds: u64,
    /// Re-sorts of the particles into spatial order (`sph.reorder`).
    pub resorts: u64,
    /// How ρ was advanced (docs/theory.md §4): "continuity" (4.4), "volume_weighted_continuity"
    /// (4.4b, bodies of different densities sharing the SPH sums), "strain_rate" (4.6), or
    /// "reference" (total-Lagrangian, ρ₀/det F (12.4)).
    pub density_rate: &'static str,
    pub stage_time_s: StageTimes,
    pub status: RunStatus,
    pub stability: StabilityRecord,
    /// Per deformable body, the volume error beyond elastic compression at the end,
    /// (Σ V (1 + p/K) − V₀)/V₀ (docs/theory.md (15.10)).
    pub volume_error: indexmap::IndexMap<String, f64>,
    /// Per deformable body, the volume error (15.10) of largest magnitude over the output times.
    pub largest_volume_error: indexmap::IndexMap<String, f64>,
    /// Per deformable body, the stress roughness (docs/theory.md (23.1)) at the last output time.
    pub stress_roughness: indexmap::IndexMap<String, f64>,
    /// Per deformable body, the largest stress roughness (23.1) over the output times.
    pub largest_stress_roughness: indexmap::IndexMap<String, f64>,
    /// Per body whose material can fail, the failed particles at the end (docs/theory.md §26);
    /// left out of the file when no material can fail.
    #[serde(skip_serializing_if = "indexmap::IndexMap::is_empty")]
    pub failed_particles: indexmap::IndexMap<String, u64>,
    /// Why the run stopped, when an output file could not be written (status `write_failed`).
    pub error: Option<String>,
    /// A distributed run's ranks, their particles and halos (docs/theory.md §29); left out of
    /// the file of a run on one process.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distributed: Option<crate::distributed::RankLoad>,
}

/// The instability detectors' record of a run (`stability` in summary.json).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StabilityRecord {
    /// Largest |energy-balance error| (16.8) over the checked steps (start-up included).
    pub largest_energy_balance_error: f64,
    /// Largest ratio of that error to its bound (15.7) at the same step (< 1: never near).
    pub largest_energy_balance_to_bound: f64,
    /// The bound (15.7) at the last step (with its start-up allowance).
    pub energy_balance_bound: f64,
    /// The detector that stopped the run (its name), if any.
    pub cause: Option<String>,
    /// Id and body of the particle it named.
    pub particle: Option<u32>,
    pub body: Option<String>,
    /// Clumping (15.9): checks made, checks that found a clumped particle (warnings), most
    /// clumped particles in one check, smallest same-body pair distance over dx.
    pub clumping_checks: u64,
    pub clumping_warnings: u64,
    pub max_clumped_particles: u64,
    pub smallest_distance_over_dx: Option<f64>,
    /// After a stop: the snapshot of the last state that passed every check, and of the state
    /// at detection (file names in the output folder).
    pub last_good_snapshot: Option<String>,
    pub detection_snapshot: Option<String>,
}

impl Summary {
    /// A summary with the rate derived from `particles`, `steps` and `wall_time_s`, the crate
    /// version and the current rayon thread count filled in; the remaining fields are set by the
    /// caller (they start at zero / `Completed`).
    pub fn new(scene: impl Into<String>, dimension: usize, particles: usize, steps: u64, wall_time_s: f64) -> Self {
        let rate = if wall_time_s > 0.0 { particles as f64 * steps as f64 / wall_time_s } else { 0.0 };
        Summary {
            scene: scene.into(),
            dimension,
            particles,
            steps,
            simulated_time_s: 0.0,
            wall_time_s,
            particle_steps_per_second: rate,
            final_energy_balance_error: 0.0,
            threads: rayon::current_num_threads(),
            version: env!("CARGO_PKG_VERSION").to_owned(),
            neighbour_mean_count: 0.0,
            neighbour_rebuilds: 0,
            resorts: 0,
            density_rate: "continuity",
            stage_time_s: StageTimes::default(),
            status: RunStatus::Completed,
            stability: StabilityRecord::default(),
            volume_error: indexmap::IndexMap::new(),
            largest_volume_error: indexmap::IndexMap::new(),
            stress_roughness: indexmap::IndexMap::new(),
            largest_stress_roughness: indexmap::IndexMap::new(),
            failed_particles: indexmap::IndexMap::new(),
            error: None,
            distributed: None,
        }
    }

    /// Writes the summary as pretty-printed JSON at `path` (temporary file + rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut text = serde_json::to_string_pretty(self).map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
        text.push('\n');
        super::atomic::write_replace(path, |w| std::io::Write::write_all(w, text.as_bytes()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_json_has_every_key_and_status_text() {
        let mut s = Summary::new("cube", 3, 1000, 50, 2.0);
        s.stage_time_s.add(Stage::Forces, Duration::from_millis(1500));
        s.status = RunStatus::Unstable("particle 7 velocity NaN".into());
        s.final_energy_balance_error = f64::NAN;
        let v: serde_json::Value = serde_json::from_str(&serde_json::to_string_pretty(&s).unwrap()).unwrap();
        assert_eq!(v["particle_steps_per_second"], 25000.0);
        assert_eq!(v["stage_time_s"]["forces"], 1.5);
        assert_eq!(v["status"], "unstable: particle 7 velocity NaN");
        assert!(v["final_energy_balance_error"].is_null());
        assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
        assert!(v["stability"]["cause"].is_null() && v["stability"]["clumping_warnings"] == 0, "{v}");
        assert!(v["volume_error"].is_object());
        for key in ["neighbour_search", "velocity_gradient", "constitutive_update", "forces", "integration", "output"] {
            assert!(v["stage_time_s"][key].is_number(), "{key}");
        }
    }
}
