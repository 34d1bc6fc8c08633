//! The simulation state: everything a restart needs and nothing that can be recomputed from
//! it (ARCHITECTURE.md, "State and workspace"). Halo exchange moves exactly this; the
//! [`crate::workspace::Workspace`] is rebuilt from it, but for the order pass 1 leaves its
//! neighbour lists in, which is why a checkpoint also carries the lists
//! (`crate::simulation::Carried`).

use crate::material::PlasticPoint;
use crate::math::{Matrix, Vector};
use crate::monitor::EnergyAccount;
use crate::particles::Particles;

/// The state of a run at the end of a step.
#[derive(Clone, Debug, Default)]
pub struct State<const D: usize> {
    /// The particles' physical fields: the first `n_real` entries are the real particles (each
    /// body a contiguous range); the tail holds the mirror ghosts, rewritten from their sources
    /// every step (workspace in all but storage: the gather loops index them beside the real
    /// particles).
    pub particles: Particles<D>,
    /// Number of real particles.
    pub n_real: usize,
    /// Plastic state per body, per particle of its range (indexed from the range's start);
    /// empty for elastic and rigid bodies.
    pub plastic: Vec<Vec<PlasticPoint>>,
    /// Deformation gradient F of every particle under the total-Lagrangian formulation (ghosts
    /// mirrored from their sources); empty under the updated-Lagrangian one.
    pub deformation_gradient: Vec<Matrix<D>>,
    /// Simulated time t (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Size of the last step (s).
    pub dt: f64,
    /// The stable step of the first step (s): a collapse below 1/1000 of it is an instability.
    pub initial_stable_dt: f64,
    /// Work and dissipation integrated so far.
    pub energy: EnergyAccount,
    /// Positions of the real particles at the last neighbour rebuild (the Verlet-skin
    /// reference: when the next rebuild happens depends on it).
    pub rebuild_position: Vec<Vector<D>>,
    /// The particle order and what the re-sort policy remembers of it.
    pub order: ParticleOrder,
}

/// The order of the real particles: which index holds which id, and the locality measures the
/// re-sort trigger compares (`crate::simulation::resort`).
#[derive(Clone, Debug, Default)]
pub struct ParticleOrder {
    /// Current index of the real particle of each id (`particles.id` inverted); empty until the
    /// first permutation (id = index), which saves its 4 B per particle in runs that never
    /// re-sort.
    pub index_of_id: Vec<u32>,
    /// Index spread of the lists of the last rebuild.
    pub index_spread: f64,
    /// The index spread right after the last re-sort, or of the set-up order if none.
    pub spread_reference: f64,
    /// A re-sort has happened since the lists were last measured.
    pub resorted_since_measure: bool,
    /// Neighbour rebuilds so far.
    pub rebuilds: u64,
    /// Re-sorts into spatial order so far.
    pub resorts: u64,
}

impl<const D: usize> State<D> {
    /// Current index of the real particle with creation index `id`.
    pub fn index_of_id(&self, id: u32) -> usize {
        let map = &self.order.index_of_id;
        if map.is_empty() {
            id as usize
        } else {
            map[id as usize] as usize
        }
    }
}
