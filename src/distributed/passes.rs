//! The one interface between a distributed run and the step: [`DistributedPasses`], a
//! [`Formulation`] that runs the two pair passes (velocity gradient, forces) on this rank's
//! particles only and gathers every rank's results, in rank order, into the full simulation
//! that every rank keeps (docs/theory.md (29.5)). Everything else of the step — kicks,
//! constraints, ghosts, the stress update, walls, pressure loads, energies, reactions, the
//! detectors, outputs — runs on that full simulation with the serial code, so it is correct
//! across rank boundaries by construction, and the same on every rank. The step itself has no
//! test of "distributed".
//!
//! At each neighbour rebuild of the full simulation the rank's piece ([`Local`]) is rebuilt:
//! the partition is kept while its imbalance is within [`REBALANCE_IMBALANCE`] and redrawn
//! otherwise (29.2) — the piece changes hands then (migration), with nothing to send, since
//! every rank holds the full state.
//!
//! A formulation that holds its own lists fixed at set-up (total-Lagrangian, docs/theory.md
//! §12) has no rebuilds: the piece is built once, from those lists and their work, and the
//! formulation's piece (`Formulation::restrict`: the per-pair reference data of the owned
//! particles, the per-particle data of the piece's entries) runs the passes on it; the
//! velocity-gradient results then carry the advanced F, whose ghost images are made on the
//! full state.

use super::comm::Comm;
use super::local::{self, Local};
use super::partition::{imbalance, particle_work, split_by_work, REBALANCE_IMBALANCE};
use crate::formulation::Formulation;
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::simulation::Model;
use crate::state::State;
use crate::workspace::Workspace;
use std::ops::Range;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A communicator the passes can hold (the run loop calls it from one thread at a time).
pub type SharedComm = Arc<dyn Comm + Send + Sync>;

/// What a distributed run reports of its ranks (summary.json's `distributed`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RankLoad {
    pub ranks: usize,
    /// Real particles each rank computes, at the last rebuild.
    pub particles_per_rank: Vec<usize>,
    /// Halo entries (other ranks' particles and mirror ghosts) of each rank, at the last rebuild.
    pub halo_per_rank: Vec<usize>,
    /// Largest rank's neighbour work over the mean at the last rebuild (29.2).
    pub imbalance: f64,
    /// Times the partition was redrawn.
    pub repartitions: u64,
    /// This rank's seconds in the gathers of the pass results.
    pub communication_s: f64,
    /// Pass results gathered (two per step).
    pub exchanges: u64,
}

struct Pieces<const D: usize> {
    local: Option<Local<D>>,
    /// The formulation's piece when it holds per-particle data (`Formulation::restrict`);
    /// `None`: the inner formulation runs on the piece as it is.
    formulation: Option<Box<dyn Formulation<D>>>,
    ranges: Vec<Range<usize>>,
    /// The full simulation's rebuild count the piece was built at.
    built_at: u64,
}

/// The pair passes of `inner` split over the ranks of `comm`.
pub struct DistributedPasses<const D: usize> {
    inner: Box<dyn Formulation<D>>,
    comm: SharedComm,
    pieces: Mutex<Pieces<D>>,
    load: Arc<Mutex<RankLoad>>,
}

impl<const D: usize> DistributedPasses<D> {
    /// Wraps `inner`. `load` is filled as the run goes.
    pub fn new(inner: Box<dyn Formulation<D>>, comm: SharedComm, load: Arc<Mutex<RankLoad>>) -> Self {
        load.lock().expect("rank load").ranks = comm.size();
        let pieces = Pieces { local: None, formulation: None, ranges: Vec::new(), built_at: u64::MAX };
        DistributedPasses { inner, comm, pieces: Mutex::new(pieces), load }
    }

    /// Rebuilds this rank's piece if the full simulation rebuilt its lists since.
    fn ensure_piece(&self, pieces: &mut Pieces<D>, state: &mut State<D>, ws: &Workspace<D>) {
        if pieces.built_at == state.order.rebuilds && pieces.local.is_some() {
            return;
        }
        let n = state.n_real;
        let own_lists = self.inner.own_lists();
        let work: Vec<u64> = (0..n)
            .map(|i| {
                particle_work(match own_lists {
                    Some(l) => l.of(i).len(),
                    None => {
                        ws.sph_neighbours.of(i).len() + if ws.contact_neighbours.is_empty() { 0 } else { ws.contact_neighbours.of(i).len() }
                    }
                })
            })
            .collect();
        let p = self.comm.size();
        let covers = pieces.ranges.len() == p && pieces.ranges.last().is_some_and(|r| r.end == n);
        let mut load = self.load.lock().expect("rank load");
        if !covers || imbalance(&work, &pieces.ranges) > REBALANCE_IMBALANCE {
            pieces.ranges = split_by_work(&work, p);
            load.repartitions += 1;
        }
        load.imbalance = imbalance(&work, &pieces.ranges);
        let owned = pieces.ranges[self.comm.rank()].clone();
        let mut piece = Local::build(state, ws, owned.clone(), own_lists);
        // A formulation with its own lists must give the piece its data in the piece's numbering.
        pieces.formulation = piece.own_lists.take().map(|lists| {
            self.inner.restrict(owned, &piece.global, lists).expect("a formulation holding its own lists restricts them to a piece")
        });
        // Every rank builds its piece from the same full state: the halo sizes are known
        // here only for this rank, so they travel once per rebuild.
        let halos = self.comm.all_gather(&[piece.halo_len() as f64]);
        load.halo_per_rank = halos.iter().map(|h| h[0] as usize).collect();
        load.particles_per_rank = pieces.ranges.iter().map(Range::len).collect();
        pieces.local = Some(piece);
        pieces.built_at = state.order.rebuilds;
    }

    /// Gathers every rank's flat results and stores each at its rank's range.
    fn gather(&self, values: &[f64], ranges: &[Range<usize>], mut store: impl FnMut(Range<usize>, &[f64])) {
        let t0 = Instant::now();
        let all = self.comm.all_gather(values);
        let mut load = self.load.lock().expect("rank load");
        load.communication_s += t0.elapsed().as_secs_f64();
        load.exchanges += 1;
        drop(load);
        for (r, v) in ranges.iter().zip(&all) {
            store(r.clone(), v);
        }
    }
}

impl<const D: usize> Formulation<D> for DistributedPasses<D> {
    fn neighbours_follow_particles(&self) -> bool {
        self.inner.neighbours_follow_particles()
    }

    fn own_lists(&self) -> Option<&NeighbourList> {
        self.inner.own_lists()
    }

    fn mean_neighbours(&self, workspace: &Workspace<D>) -> f64 {
        self.inner.mean_neighbours(workspace)
    }

    fn neighbour_count(&self, workspace: &Workspace<D>, i: usize) -> usize {
        self.inner.neighbour_count(workspace, i)
    }

    fn velocity_gradient(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, dt: f64) {
        let mut pieces = self.pieces.lock().expect("pieces");
        self.ensure_piece(&mut pieces, state, ws);
        let Pieces { local, formulation, ranges, .. } = &mut *pieces;
        let piece = local.as_mut().expect("built above");
        let passes = formulation.as_deref().unwrap_or(&*self.inner);
        piece.refresh_kinematics(state);
        // ρ changed in the last stress update; the force pass's refresh brought it (and F,
        // which only the owner's pass advances).
        passes.velocity_gradient(&mut piece.state, &mut piece.ws, model, dt);
        ws.simd.vectorised_passes = piece.ws.simd.vectorised_passes;
        ws.simd.plain_passes = piece.ws.simd.plain_passes;
        let results = piece.velocity_gradient_results();
        self.gather(&results, ranges, |r, v| local::store_velocity_gradient(state, ws, r, v));
        if model.scene.sph.ul_hourglass.is_some() {
            // F of every real particle is in (each advanced by its owner's pass, (23.4)): the
            // ghosts' mirrored F and X on the full state, which the force pass's pieces read.
            crate::formulation::ul_stabilisation::advance(state, ws, 0.0);
        } else if !state.deformation_gradient.is_empty() {
            ws.ghosts.update_deformation_gradient(&mut state.deformation_gradient, state.n_real);
        }
    }

    fn stress_factors(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>) {
        // Per particle and cheap: every rank does all of them (and the ghosts' copies).
        self.inner.stress_factors(state, ws, model);
    }

    fn accelerations(&self, state: &mut State<D>, ws: &mut Workspace<D>, model: &Model<D>, kick_dt: f64) {
        let mut pieces = self.pieces.lock().expect("pieces");
        self.ensure_piece(&mut pieces, state, ws);
        let Pieces { local, formulation, ranges, .. } = &mut *pieces;
        let piece = local.as_mut().expect("built above");
        let passes = formulation.as_deref().unwrap_or(&*self.inner);
        piece.refresh_kinematics(state);
        piece.refresh_stress(state, ws);
        passes.accelerations(&mut piece.state, &mut piece.ws, model, kick_dt);
        let results = piece.force_results();
        let n = state.n_real;
        ws.force_work.numerical_power.resize(n, 0.0);
        ws.force_work.contact_energy.resize(n, 0.0);
        self.gather(&results, ranges, |r, v| local::store_forces(state, ws, r, v));
    }

    fn pressure_area_vector(&self, state: &State<D>, workspace: &Workspace<D>, model: &Model<D>, i: usize) -> Vector<D> {
        self.inner.pressure_area_vector(state, workspace, model, i)
    }

    /// The pieces' SPH lists, which pass 1 partitions (the full lists keep their rebuild
    /// order), sent to rank 0 in the full numbering and joined in rank order: the lists a run
    /// on one rank would hold now, so a checkpoint resumes on any rank count (docs/theory.md §29).
    /// None with the formulation's own lists: no pass reorders a list then.
    fn pass_order_lists(&self, workspace: &Workspace<D>) -> Option<NeighbourList> {
        if self.inner.own_lists().is_some() {
            return None;
        }
        let pieces = self.pieces.lock().expect("pieces");
        let piece = pieces.local.as_ref()?;
        let mut send = vec![Vec::new(); self.comm.size()];
        send[0] = piece.ws.sph_neighbours.indices.iter().map(|&k| piece.global[k as usize] as f64).collect();
        let got = self.comm.all_to_all(&send);
        if self.comm.rank() != 0 {
            return None;
        }
        let indices: Vec<u32> = got.iter().flatten().map(|&g| g as u32).collect();
        assert_eq!(indices.len(), workspace.sph_neighbours.indices.len(), "the pieces' lists cover the full lists");
        Some(NeighbourList::new(workspace.sph_neighbours.offsets.clone(), indices))
    }
}
