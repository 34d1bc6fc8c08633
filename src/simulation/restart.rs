//! Restart from a checkpoint: a simulation freshly set up from the same scene takes over the
//! checkpoint's [`State`] and the workspace content that carries history ([`Carried`]), so
//! that its next step is bit for bit the step the original run took next.
//!
//! What is carried beside the state, and why: the SPH and contact lists (pass 1 partitions
//! each SPH list in place, so their order depends on every step since the last rebuild, and
//! the sums' round-off with it; ARCHITECTURE.md), the mirror-ghost maps (built at the last
//! rebuild, from the positions then), the per-step fields (under the total-Lagrangian
//! formulation B₀ and V₀ live there; the others are rewritten before they are read, and are
//! carried so that no step reads a set-up value), the force pass's power and contact energy
//! (read by the energy report), the boundaries' reactions and the detectors' record.
//! Rebuilt instead: the model's particle indices (renumbered from the ids), the sound speeds
//! and penalty moduli (from the bodies), the backend's scratch (rewritten by every pass).

use super::{HealthRecord, Simulation};
use crate::boundary::Ghosts;
use crate::forces::ForceWork;
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::output::StageTimes;
use crate::state::State;
use crate::workspace::StepFields;

/// The workspace content and run records a restart takes over with the state.
#[derive(Clone, Debug, Default)]
pub struct Carried<const D: usize> {
    pub sph_neighbours: NeighbourList,
    pub contact_neighbours: NeighbourList,
    pub ghosts: Ghosts<D>,
    pub fields: StepFields<D>,
    pub force_work: ForceWork,
    /// Each boundary group's reaction of the last step (N; N/m in 2D), in scene order.
    pub reactions: Vec<Vector<D>>,
    pub health: HealthRecord,
    /// Wall time per stage so far (s): the summary of a resumed run adds its own.
    pub stage_times: StageTimes,
}

impl<const D: usize> Simulation<D> {
    /// The carried part of this simulation, for a checkpoint.
    pub fn carried(&self) -> Carried<D> {
        let ws = &self.workspace;
        Carried {
            sph_neighbours: ws.sph_neighbours.clone(),
            contact_neighbours: ws.contact_neighbours.clone(),
            ghosts: ws.ghosts.clone(),
            fields: ws.fields.clone(),
            force_work: ws.force_work.clone(),
            reactions: self.boundary_groups.iter().map(|g| g.reaction).collect(),
            health: self.health.record(),
            stage_times: self.stage_times,
        }
    }

    /// Takes over `state` and `carried` (from a checkpoint of a run of this simulation's
    /// scene). Refuses, leaving `self` unchanged, data that do not fit the set-up: another
    /// particle count or body layout, an id map that is not a permutation within the bodies,
    /// arrays of inconsistent lengths, lists that point outside the particles.
    pub fn restore(&mut self, mut state: State<D>, carried: Carried<D>) -> std::result::Result<(), String> {
        self.check_fits(&state, &carried)?;
        // The support radii are set-up's (from the scene, (27.8)), not stored: each particle
        // takes that of its id, each ghost its source's.
        let n = state.n_real;
        let mut by_id = vec![0.0; n];
        for (&id, &h) in self.state.particles.id[..n].iter().zip(&self.state.particles.support) {
            by_id[id as usize] = h;
        }
        let p = &mut state.particles;
        p.support = p.id[..n].iter().map(|&id| by_id[id as usize]).collect();
        for &s in &carried.ghosts.source {
            p.support.push(p.support[s as usize]);
        }
        // The model's indices are those of this simulation's order (set-up may already have
        // re-sorted): each goes to the checkpoint's index of the same id.
        let ids = &self.state.particles.id;
        let index_of = |k: usize| state.index_of_id(ids[k]);
        for c in self.model.constraints.iter_mut() {
            c.particle = index_of(c.particle);
        }
        for f in self.model.surface_forces.iter_mut() {
            f.particle = index_of(f.particle);
        }
        let mut damped = vec![true; state.n_real];
        for (k, &d) in self.model.damped.iter().enumerate() {
            damped[index_of(k)] = d;
        }
        self.model.damped = damped;
        for (g, r) in self.boundary_groups.iter_mut().zip(&carried.reactions) {
            g.reaction = *r;
        }
        self.health.set_record(carried.health);
        self.stage_times = carried.stage_times;
        let ws = &mut self.workspace;
        ws.sph_neighbours = carried.sph_neighbours;
        ws.contact_neighbours = carried.contact_neighbours;
        ws.ghosts = carried.ghosts;
        ws.fields = carried.fields;
        ws.force_work = carried.force_work;
        ws.simd.active_pairs.reset();
        self.state = state;
        // The set-up's flags describe the set-up's lists, not the checkpoint's.
        self.workspace.simd.own_support_only =
            super::resort::one_lattice_flags(&self.model, &self.workspace.sph_neighbours, &self.state.particles.support);
        super::resort::material_constants(&self.model, &self.state, &mut self.workspace);
        Ok(())
    }

    fn check_fits(&self, state: &State<D>, carried: &Carried<D>) -> std::result::Result<(), String> {
        let n = self.state.n_real;
        if state.n_real != n {
            return Err(format!("it holds {} particles, the scene sets up {n}", state.n_real));
        }
        let p = &state.particles;
        let n_all = p.len();
        let lens = [
            p.initial_position.len(),
            p.velocity.len(),
            p.acceleration.len(),
            p.mass.len(),
            p.density.len(),
            p.stress.len(),
            p.strain.len(),
            p.internal_energy.len(),
            p.spacing.len(),
            p.body.len(),
            p.id.len(),
        ];
        let ghosts = carried.ghosts.source.len();
        if n_all < n || lens.iter().any(|&l| l != n_all) || n_all != n + ghosts || carried.ghosts.sign.len() != ghosts {
            return Err("its particle arrays have inconsistent lengths".into());
        }
        if carried.ghosts.source.iter().any(|&s| s as usize >= n) || carried.ghosts.offset.len() != ghosts {
            return Err("its mirror ghosts do not fit the particles".into());
        }
        // Each body's range must hold that body's ids, each once.
        let mut seen = vec![false; n];
        for (b, body) in self.model.bodies.iter().enumerate() {
            for i in body.range.clone() {
                let id = p.id[i] as usize;
                if p.body[i] as usize != b || !body.range.contains(&id) || std::mem::replace(&mut seen[id], true) {
                    return Err(format!("its particle order does not fit body `{}` of the scene", body.name));
                }
            }
        }
        let map = &state.order.index_of_id;
        let identity = map.is_empty() && (0..n).all(|i| p.id[i] as usize == i);
        let inverse = map.len() == n && (0..n).all(|i| map[p.id[i] as usize] as usize == i);
        if !identity && !inverse {
            return Err("its id map does not match its particle order".into());
        }
        for (b, plastic) in state.plastic.iter().enumerate() {
            let expect = self.state.plastic.get(b).map_or(usize::MAX, Vec::len);
            if plastic.len() != expect {
                return Err(format!("its plastic state of body {b} does not fit the scene"));
            }
        }
        if state.plastic.len() != self.state.plastic.len() || state.rebuild_position.len() != n {
            return Err("its plastic state or rebuild positions do not fit the scene".into());
        }
        if !state.deformation_gradient.is_empty() && state.deformation_gradient.len() != n_all
            || state.deformation_gradient.is_empty() != self.state.deformation_gradient.is_empty()
        {
            return Err("its deformation gradients do not fit the scene's formulation".into());
        }
        for (name, list) in [("SPH", &carried.sph_neighbours), ("contact", &carried.contact_neighbours)] {
            let ok = list.offsets.len() == n + 1
                && list.offsets[0] == 0
                && list.offsets.windows(2).all(|w| w[0] <= w[1])
                && list.offsets[n] == list.indices.len()
                && list.indices.iter().all(|&j| (j as usize) < n_all);
            if !ok {
                return Err(format!("its {name} neighbour lists do not fit the particles"));
            }
        }
        let f = &carried.fields;
        let field_lens =
            [f.velocity_gradient.len(), f.density_rate.len(), f.correction.len(), f.momentum_factor.len(), f.pair_weight.len()];
        let stress_ok = f.artificial_stress.is_empty() == self.workspace.fields.artificial_stress.is_empty()
            && (f.artificial_stress.is_empty() || f.artificial_stress.len() == n_all);
        if field_lens.iter().any(|&l| l != n_all) || !stress_ok {
            return Err("its step fields do not fit the particles".into());
        }
        if carried.reactions.len() != self.boundary_groups.len() {
            return Err(format!("it records {} boundary reactions, the scene has {}", carried.reactions.len(), self.boundary_groups.len()));
        }
        Ok(())
    }
}
