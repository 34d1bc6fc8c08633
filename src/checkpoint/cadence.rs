//! The run loop's side of checkpoints: when the next one is due (each multiple of
//! `--checkpoint-every` simulated seconds), and what the loop adds to the simulation's state
//! (its progress, the outputs' positions, the wall seconds of earlier sessions).

use super::{write, RunProgress, SceneIdentity};
use crate::output::OutputDir;
use crate::simulation::Simulation;
use crate::state::State;
use crate::Result;
use std::path::PathBuf;
use std::time::Instant;

/// The appended files a checkpoint records the length and hash of.
pub(crate) const APPENDED_FILES: [&str; 3] = [crate::output::ENERGY_FILE, crate::output::PROBES_FILE, REACTIONS_FILE];
pub(crate) const REACTIONS_FILE: &str = "reactions.csv";

/// The checkpoint side of a run: the scene's identity, the cadence, and the wall and
/// stepping seconds of the run before this session (a resumed run's summary counts both).
pub(crate) struct Cadence {
    pub identity: Option<SceneIdentity>,
    pub every: Option<f64>,
    /// The simulated time of the next checkpoint (s).
    pub next: f64,
    pub wall_before: f64,
    pub step_before: f64,
}

impl Cadence {
    /// The first multiple of the cadence after `t` (s).
    pub fn next_after(&self, t: f64) -> f64 {
        self.every.map_or(f64::INFINITY, |e| e * ((t / e * (1.0 + 1e-12)).floor() + 1.0))
    }

    /// Writes the checkpoint (nothing if the scene file could not be read: a scene built in code).
    #[allow(clippy::too_many_arguments)]
    pub fn write<const D: usize>(
        &self,
        sim: &Simulation<D>,
        out: &OutputDir,
        last_good: Option<&State<D>>,
        next_output: f64,
        next_tenth: u64,
        wall: &Instant,
        step_start: &Instant,
    ) -> Result<Option<PathBuf>> {
        let Some(identity) = &self.identity else { return Ok(None) };
        let progress = RunProgress {
            next_output,
            next_tenth,
            wall_s: self.wall_before + wall.elapsed().as_secs_f64(),
            step_s: self.step_before + step_start.elapsed().as_secs_f64(),
            outputs: out.positions(&APPENDED_FILES)?,
        };
        write(out.path(), sim, last_good, &progress, identity).map(Some)
    }
}
