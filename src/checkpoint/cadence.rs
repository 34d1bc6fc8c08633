//! The run loop's side of checkpoints: when the next one is due (each multiple of
//! `--checkpoint-every` simulated seconds), and what the loop adds to the simulation's state
//! (its progress, the outputs' positions, the wall seconds of earlier sessions).

use super::{write_with_lists, OutputDiagnostics, RunProgress, SceneIdentity};
use crate::output::OutputDir;
use crate::simulation::Simulation;
use crate::state::State;
use crate::Result;
use std::path::PathBuf;
use std::time::Instant;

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

    /// Writes the checkpoint (nothing if the scene file could not be read: a scene built in code,
    /// or on a distributed run's ranks other than 0). `at`: the next output time (s), the next
    /// progress tenth and the run's output-time diagnostics so far. `sph`: the SPH lists in
    /// pass order when they are not the workspace's ([`Simulation::pass_order_lists`]).
    /// `clocks`: the run's wall clock and its stepping clock.
    pub fn write<const D: usize>(
        &self,
        sim: &Simulation<D>,
        sph: Option<&crate::neighbours::NeighbourList>,
        out: &OutputDir,
        last_good: Option<&State<D>>,
        at: (f64, u64, OutputDiagnostics),
        clocks: (&Instant, &Instant),
    ) -> Result<Option<PathBuf>> {
        let (wall, step_start) = clocks;
        let Some(identity) = &self.identity else { return Ok(None) };
        let (next_output, next_tenth, diagnostics) = at;
        let progress = RunProgress {
            next_output,
            next_tenth,
            diagnostics,
            wall_s: self.wall_before + wall.elapsed().as_secs_f64(),
            step_s: self.step_before + step_start.elapsed().as_secs_f64(),
            outputs: out.positions(&crate::output::resume::APPENDED_FILES)?,
        };
        write_with_lists(out.path(), sim, sph.unwrap_or(&sim.workspace.sph_neighbours), last_good, &progress, identity).map(Some)
    }
}
