//! What differs between the SPH formulations: which neighbours the sums run over, how the
//! velocity gradient is formed, the per-particle stress factors of the momentum sum, and the
//! accelerations — one [`Formulation`] implementation each, so `Simulation::step` has no
//! formulation tests and a third formulation is one new file here.
//!
//! - [`UpdatedLagrangian`]: the paper's sums in the current configuration (docs/theory.md §4–§7),
//!   neighbours rebuilt as the particles move.
//! - [`TotalLagrangian`]: the same in the reference configuration (docs/theory.md §12), with F.
//! - [`ul_stabilisation`]: the optional hourglass control of the updated-Lagrangian sums
//!   (docs/theory.md (23.4)–(23.7)).

pub mod total_lagrangian;
pub mod ul_stabilisation;
pub mod updated_lagrangian;

use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::simulation::Model;
use crate::state::State;
use crate::workspace::Workspace;
use std::ops::Range;
pub use total_lagrangian::TotalLagrangian;
pub use updated_lagrangian::UpdatedLagrangian;

/// The stages of a step that depend on the formulation. Each reads the state and the model
/// and writes the workspace's fields (and, where the formulation carries some, its state).
pub trait Formulation<const D: usize>: Send + Sync {
    /// Whether the SPH neighbours follow the particles (Verlet-skin rebuilds and re-sorts), or
    /// are fixed at set-up (held by index: no rebuild, no re-sort).
    fn neighbours_follow_particles(&self) -> bool;

    /// Mean number of SPH neighbours of a real particle.
    fn mean_neighbours(&self, workspace: &Workspace<D>) -> f64;

    /// Number of SPH neighbours of real particle i (ghosts included).
    fn neighbour_count(&self, workspace: &Workspace<D>, i: usize) -> usize;

    /// Stage 3: the velocity gradient L and the density rate of the real particles from the
    /// current positions and velocities (ghosts' kinematics already mirrored). `dt` is the step
    /// being taken (s), or 0 for a diagnostic evaluation that leaves the state alone.
    fn velocity_gradient(&self, state: &mut State<D>, workspace: &mut Workspace<D>, model: &Model<D>, dt: f64);

    /// The per-particle factors of the momentum sum (X, w and the artificial stress) from the
    /// updated stress, then the ghosts' copies.
    fn stress_factors(&self, state: &mut State<D>, workspace: &mut Workspace<D>, model: &Model<D>);

    /// Stage 5: the accelerations of the real particles from the SPH sums (and contact), with
    /// the numerical power and contact energy in `workspace.force_work`. `kick_dt` is the step
    /// of the kicks that will apply them (s; 0 at set-up).
    fn accelerations(&self, state: &mut State<D>, workspace: &mut Workspace<D>, model: &Model<D>, kick_dt: f64);

    /// The pressure area vector g_I of real particle i (m^(D−1)), docs/theory.md (14.7): twice
    /// its volume times the kernel gradient of the colour function, in this formulation's
    /// configuration (the reference one mapped by F under total-Lagrangian), so it follows
    /// the deforming surface.
    fn pressure_area_vector(&self, state: &State<D>, workspace: &Workspace<D>, model: &Model<D>, i: usize) -> Vector<D>;

    /// The pair lists the passes run over when the formulation holds them itself (fixed at
    /// set-up: total-Lagrangian); `None` when they are the workspace's.
    fn own_lists(&self) -> Option<&NeighbourList> {
        None
    }

    /// This formulation's passes on a rank's piece (docs/theory.md §29) when it holds data per
    /// particle or pair: real particles `owned` (full indices) are the piece's 0..owned.len(),
    /// `global[k]` is the full index of its entry k, and `lists` are [`Self::own_lists`] of the
    /// owned particles renumbered to the piece's indices in their order. `None` when the
    /// formulation holds nothing of the kind, so its own passes run on the piece as they are.
    fn restrict(&self, _owned: Range<usize>, _global: &[u32], _lists: NeighbourList) -> Option<Box<dyn Formulation<D>>> {
        None
    }

    /// The SPH lists in the order the passes left them, for a checkpoint, when that order lives
    /// outside `workspace` (a distributed run's pieces partition their own copies): on rank 0
    /// the lists of every rank's particles in the full numbering, `None` on the other ranks.
    /// `None` when the workspace's lists are the passes' own. Called on every rank at once.
    fn pass_order_lists(&self, _workspace: &Workspace<D>) -> Option<NeighbourList> {
        None
    }
}
