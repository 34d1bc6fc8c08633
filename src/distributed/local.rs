//! A rank's piece of the particle passes: its owned real particles (a contiguous range of the
//! full simulation's order) followed by the halo — every other entry its lists reach (real
//! particles of other ranks and mirror ghosts, in the full simulation's order) — with the
//! lists renumbered to these local indices in their original order, so each particle's sums
//! take the same terms in the same order as on one rank (docs/theory.md (29.3)). The lists are
//! the workspace's SPH and contact lists, rebuilt with the particles, or the formulation's own
//! lists fixed at set-up (total-Lagrangian), which the piece renumbers for the formulation's
//! piece (`Formulation::restrict`). Built at every neighbour rebuild of the full simulation
//! (once, with fixed lists); between rebuilds only the fields a pass reads are refreshed
//! (`pack::kinematics`, `pack::stress_state`, `pack::reference_state`).

use super::pack::{self, Put};
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::state::State;
use crate::workspace::Workspace;
use std::ops::Range;

/// The local state and workspace the passes run on.
pub struct Local<const D: usize> {
    /// Global index (in the full simulation's arrays) of each local entry.
    pub global: Vec<u32>,
    /// The owned range (global indices); local 0..owned.len() are these.
    pub owned: Range<usize>,
    pub state: State<D>,
    pub ws: Workspace<D>,
    /// The formulation's own lists (`Formulation::own_lists`) of the owned particles in local
    /// indices, until the formulation's piece takes them; `None` when the passes run over the
    /// workspace's lists (`ws` holds them renumbered).
    pub own_lists: Option<NeighbourList>,
    /// Scratch of the refreshes (one record per entry).
    buf: Vec<f64>,
}

const UNSET: u32 = u32::MAX;

/// The lists of the owned particles renumbered through `local_of` (global → local index).
fn renumber(list: &NeighbourList, owned: &Range<usize>, local_of: &[u32]) -> NeighbourList {
    let mut offsets = Vec::with_capacity(owned.len() + 1);
    offsets.push(0);
    let mut indices = Vec::with_capacity(list.offsets[owned.end] - list.offsets[owned.start]);
    for i in owned.clone() {
        indices.extend(list.of(i).iter().map(|&j| local_of[j as usize]));
        offsets.push(indices.len());
    }
    debug_assert!(indices.iter().all(|&k| k != UNSET));
    NeighbourList::new(offsets, indices)
}

impl<const D: usize> Local<D> {
    /// The piece of `owned` from the full state and workspace just after a neighbour rebuild;
    /// `own_lists` are the formulation's lists if it holds them (the halo is then what they
    /// reach, and the piece's workspace lists are empty).
    pub fn build(full: &mut State<D>, ws: &Workspace<D>, owned: Range<usize>, own_lists: Option<&NeighbourList>) -> Self {
        let total = full.particles.len();
        let mut local_of = vec![UNSET; total];
        let mut global: Vec<u32> = owned.clone().map(|i| i as u32).collect();
        for (k, i) in owned.clone().enumerate() {
            local_of[i] = k as u32;
        }
        // The halo in the full order: sorted, so the same on any rank count.
        let mut halo: Vec<u32> = Vec::new();
        let reach: Vec<&NeighbourList> = match own_lists {
            Some(l) => vec![l],
            None => vec![&ws.sph_neighbours, &ws.contact_neighbours],
        };
        for list in reach {
            if list.is_empty() {
                continue;
            }
            for i in owned.clone() {
                halo.extend(list.of(i).iter().copied().filter(|&j| !owned.contains(&(j as usize))));
            }
        }
        halo.sort_unstable();
        halo.dedup();
        for &j in &halo {
            local_of[j as usize] = global.len() as u32;
            global.push(j);
        }
        let mut state = State::<D> { n_real: owned.len(), ..State::default() };
        let mut buf = Vec::new();
        for &g in &global {
            pack::particle_fields(&mut full.particles, &mut Put { index: g as usize, out: &mut buf });
        }
        let mut get = pack::Get { index: 0, buf: &buf, push: true };
        for k in 0..global.len() {
            get.index = k;
            pack::particle_fields(&mut state.particles, &mut get);
        }
        let mut lws = Workspace::<D>::default();
        lws.fields.resize(&state.particles.mass, !ws.fields.artificial_stress.is_empty());
        let own_lists = own_lists.map(|l| renumber(l, &owned, &local_of));
        if own_lists.is_some() {
            lws.sph_neighbours = NeighbourList::empty(owned.len());
            lws.contact_neighbours = NeighbourList::empty(owned.len());
        } else {
            lws.sph_neighbours = renumber(&ws.sph_neighbours, &owned, &local_of);
            lws.contact_neighbours = if ws.contact_neighbours.is_empty() {
                NeighbourList::empty(owned.len())
            } else {
                renumber(&ws.contact_neighbours, &owned, &local_of)
            };
        }
        let by_entry = |v: &[f64]| global.iter().map(|&g| v[g as usize]).collect::<Vec<f64>>();
        lws.sound_speed = by_entry(&ws.sound_speed);
        lws.contact_modulus = by_entry(&ws.contact_modulus);
        // B (the total-Lagrangian B₀ lives there for the whole run; the updated-Lagrangian
        // pass 1 rewrites it), F and the hourglass moduli where the formulation keeps them.
        lws.fields.correction = global.iter().map(|&g| ws.fields.correction[g as usize]).collect();
        if !full.deformation_gradient.is_empty() {
            state.deformation_gradient = global.iter().map(|&g| full.deformation_gradient[g as usize]).collect();
        }
        if !ws.hourglass_modulus.is_empty() {
            lws.hourglass_modulus = by_entry(&ws.hourglass_modulus);
        }
        // The reference positions X of (23.5) come with every force pass (`refresh_stress`).
        lws.first_particle = owned.start;
        lws.simd.packed_x_max_particles = ws.simd.packed_x_max_particles;
        // A piece's list of particle k is the full list of owned particle k, renumbered.
        lws.simd.own_support_only = ws.simd.own_support_only.get(owned.clone()).map(<[bool]>::to_vec).unwrap_or_default();
        Local { global, owned, state, ws: lws, own_lists, buf }
    }

    /// Entries of the halo (other ranks' particles and mirror ghosts).
    pub fn halo_len(&self) -> usize {
        self.global.len() - self.owned.len()
    }

    /// Before the velocity-gradient pass: x, v of every entry from the full state (the kicks,
    /// constraints, drift and the ghosts' mirroring happened there).
    pub fn refresh_kinematics(&mut self, full: &mut State<D>) {
        self.buf.clear();
        for &g in &self.global {
            pack::kinematics(&mut full.particles, &mut Put { index: g as usize, out: &mut self.buf });
        }
        let mut get = pack::Get { index: 0, buf: &self.buf, push: false };
        for k in 0..self.global.len() {
            get.index = k;
            pack::kinematics(&mut self.state.particles, &mut get);
        }
    }

    /// Before the force pass: ρ, σ and the momentum factors of every entry, and F, the
    /// hourglass moduli and the reference positions where the run keeps them (F of the halo
    /// changed in the velocity-gradient pass of its owner, α E_t in the stress update; the
    /// piece's own pass 1 rewrites its reference positions for the owned particles only).
    pub fn refresh_stress(&mut self, full: &mut State<D>, ws: &mut Workspace<D>) {
        // The full state may have started keeping these after the piece was built.
        let n = self.global.len();
        if !full.deformation_gradient.is_empty() {
            self.state.deformation_gradient.resize(n, crate::math::Matrix::<D>::identity());
        }
        if !ws.hourglass_modulus.is_empty() {
            self.ws.hourglass_modulus.resize(n, 0.0);
        }
        if !ws.reference_position.is_empty() {
            self.ws.reference_position.clear();
            self.ws.reference_position.extend(self.global.iter().map(|&g| ws.reference_position[g as usize]));
        }
        self.buf.clear();
        for &g in &self.global {
            let put = &mut Put { index: g as usize, out: &mut self.buf };
            pack::stress_state(&mut full.particles, &mut ws.fields, put);
            pack::reference_state(&mut full.deformation_gradient, &mut ws.hourglass_modulus, put);
        }
        let mut get = pack::Get { index: 0, buf: &self.buf, push: false };
        for k in 0..self.global.len() {
            get.index = k;
            pack::stress_state(&mut self.state.particles, &mut self.ws.fields, &mut get);
            pack::reference_state(&mut self.state.deformation_gradient, &mut self.ws.hourglass_modulus, &mut get);
        }
    }

    /// The owned particles' results of the velocity-gradient pass, flat: L (D²), dρ/dt, B (D²),
    /// and F (D²) where the formulation advances it (total-Lagrangian).
    pub fn velocity_gradient_results(&mut self) -> Vec<f64> {
        let n = self.owned.len();
        let f = &mut self.ws.fields;
        let gradients = &self.state.deformation_gradient;
        let mut out = Vec::with_capacity(n * velocity_gradient_width::<D>(!gradients.is_empty()));
        for k in 0..n {
            pack::Field::put(&f.velocity_gradient[k], &mut out);
            out.push(f.density_rate[k]);
            pack::Field::put(&f.correction[k], &mut out);
            if !gradients.is_empty() {
                pack::Field::put(&gradients[k], &mut out);
            }
        }
        out
    }

    /// The owned particles' results of the force pass, flat: a (D), numerical power, contact
    /// energy.
    pub fn force_results(&self) -> Vec<f64> {
        let n = self.owned.len();
        let (a, w) = (&self.state.particles.acceleration, &self.ws.force_work);
        let mut out = Vec::with_capacity(n * (D + 2));
        for k in 0..n {
            pack::Field::put(&a[k], &mut out);
            out.push(w.numerical_power[k]);
            out.push(w.contact_energy[k]);
        }
        out
    }
}

/// Values per particle of the velocity-gradient results, with or without F.
fn velocity_gradient_width<const D: usize>(with_f: bool) -> usize {
    2 * D * D + 1 + if with_f { D * D } else { 0 }
}

/// Writes a rank's velocity-gradient results (from [`Local::velocity_gradient_results`]) into the
/// full workspace (and F into the full state, where it has one) at its owned range.
pub fn store_velocity_gradient<const D: usize>(state: &mut State<D>, ws: &mut Workspace<D>, range: Range<usize>, values: &[f64]) {
    let with_f = !state.deformation_gradient.is_empty();
    let w = velocity_gradient_width::<D>(with_f);
    assert_eq!(values.len(), range.len() * w, "velocity-gradient results of the wrong size");
    let f = &mut ws.fields;
    for (k, i) in range.enumerate() {
        let r = &values[k * w..(k + 1) * w];
        f.velocity_gradient[i] = pack::Field::get(r);
        f.density_rate[i] = r[D * D];
        f.correction[i] = pack::Field::get(&r[D * D + 1..]);
        if with_f {
            state.deformation_gradient[i] = pack::Field::get(&r[2 * D * D + 1..]);
        }
    }
}

/// Writes a rank's force results (from [`Local::force_results`]) into the full state and
/// workspace at its owned range.
pub fn store_forces<const D: usize>(state: &mut State<D>, ws: &mut Workspace<D>, range: Range<usize>, values: &[f64]) {
    let w = D + 2;
    assert_eq!(values.len(), range.len() * w, "force results of the wrong size");
    for (k, i) in range.enumerate() {
        let r = &values[k * w..(k + 1) * w];
        state.particles.acceleration[i] = <Vector<D> as pack::Field>::get(r);
        ws.force_work.numerical_power[i] = r[D];
        ws.force_work.contact_energy[i] = r[D + 1];
    }
}
