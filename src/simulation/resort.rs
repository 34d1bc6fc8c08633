//! Neighbour rebuilds and the re-sort policy: mirror ghosts, per-particle material constants
//! and the SPH/contact lists at every rebuild, and before a rebuild, when locality is lost, the
//! re-sort of each body's particles into Z-order of their search-radius cell, carrying every
//! per-particle array and index.

use super::{Model, Simulation};
use crate::boundary::{GhostBand, Ghosts};
use crate::math::Vector;
use crate::neighbours::{CellGrid, NeighbourList};
use crate::scene::{ContactModel, Reorder};
use rayon::prelude::*;
use std::time::Instant;

impl<const D: usize> Simulation<D> {
    /// The neighbour rebuild of a step: first the re-sort into spatial order when it is due
    /// ([`Self::resort_due`]), then ghosts and lists ([`Self::build_neighbours`]).
    pub(super) fn rebuild_neighbours(&mut self) {
        if self.resort_due() {
            let t0 = Instant::now();
            self.sort_spatially();
            self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
        }
        self.build_neighbours();
    }

    /// Mirror ghosts, per-particle material constants and the neighbour lists: SPH neighbours
    /// (same body, or any body under the paper's contact model) and contact neighbours
    /// (other bodies, penalty model); then their index spread, for the re-sort trigger.
    fn build_neighbours(&mut self) {
        let t0 = Instant::now();
        let n_real = self.state.n_real;
        let (model, state, ws) = (&self.model, &mut self.state, &mut self.workspace);
        let band = if model.variable_resolution && !model.scene.symmetry.is_empty() {
            let (h, reach) = (&state.particles.support[..n_real], 1.0 + model.scene.sph.skin);
            let largest = h.iter().copied().fold(0.0, f64::max);
            GhostBand::PerParticle(h.iter().map(|&h_i| reach * (0.5 * (h_i + largest))).collect())
        } else {
            GhostBand::Uniform(model.search_radius)
        };
        ws.ghosts = Ghosts::generate(&mut state.particles, &mut ws.fields, n_real, &model.scene.symmetry, &band);
        material_constants(model, state, ws);
        // Free the old lists first: the rebuild's peak is then one set of lists.
        ws.sph_neighbours = NeighbourList::default();
        ws.contact_neighbours = NeighbourList::default();
        ws.simd.active_pairs.reset();
        let all = if model.variable_resolution {
            // Each pair within its own h_IJ (1 + skin) (27.2).
            let p = &state.particles;
            CellGrid::lists_by_support(&p.position, n_real, &p.support, 1.0 + model.scene.sph.skin, model.backend)
        } else {
            let grid = CellGrid::build(&state.particles.position, model.search_radius).with_backend(model.backend);
            grid.neighbour_list_of_first(&state.particles.position, n_real, model.search_radius)
        };
        let body = &state.particles.body;
        let (sph, contact) = match model.scene.contact.model {
            ContactModel::Sph => (all, NeighbourList::empty(n_real)),
            ContactModel::Penalty => all.split(|i, j| body[i] == body[j]),
            ContactModel::None => {
                let (s, _) = all.split(|i, j| body[i] == body[j]);
                (s, NeighbourList::empty(n_real))
            }
        };
        ws.simd.own_support_only = one_lattice_flags(model, &sph, &state.particles.support);
        ws.sph_neighbours = sph;
        ws.contact_neighbours = contact;
        state.rebuild_position.clear();
        state.rebuild_position.extend_from_slice(&state.particles.position[..n_real]);
        let spread = self.measure_index_spread();
        let order = &mut self.state.order;
        order.index_spread = spread;
        if order.rebuilds == 0 || order.resorted_since_measure {
            order.spread_reference = spread;
            order.resorted_since_measure = false;
        }
        order.rebuilds += 1;
        self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
    }

    /// Whether this rebuild re-sorts the particles first, by `sph.reorder`: `off` never,
    /// `always` at every rebuild, `auto` when the lists of the last rebuild have an index spread
    /// ([`Self::index_spread`]) above both [`RESORT_SPREAD_GROWTH`] × its value after the last
    /// re-sort (or of the set-up order) and [`RESORT_MIN_SPREAD`]. Never when the formulation
    /// holds its neighbours by index (total-Lagrangian).
    fn resort_due(&self) -> bool {
        if !self.formulation.neighbours_follow_particles() {
            return false;
        }
        let order = &self.state.order;
        match self.model.scene.sph.reorder {
            Reorder::Off => false,
            Reorder::Always => true,
            Reorder::Auto => {
                order.rebuilds > 0
                    && order.index_spread > RESORT_MIN_SPREAD
                    && order.index_spread > RESORT_SPREAD_GROWTH * order.spread_reference
            }
        }
    }

    /// Mean |i − j| over the SPH neighbour pairs (i, j) of the same body among real particles:
    /// how far apart in memory a particle's neighbours are. Rigid motion leaves it unchanged
    /// (it reads indices, not positions); it grows only as neighbourhoods mix. Pairs of
    /// different bodies are left out, since no order of the bodies' contiguous ranges brings
    /// them together; ghosts are left out, since they follow all real particles. Integer sums:
    /// exact, so the same for any thread count.
    fn measure_index_spread(&self) -> f64 {
        let n = self.state.n_real;
        let list = &self.workspace.sph_neighbours;
        let body = &self.state.particles.body;
        let (sum, count) = (0..n)
            .into_par_iter()
            .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
            .map(|i| {
                let mut sum = 0u64;
                let mut count = 0u64;
                for &j in list.of(i) {
                    let j = j as usize;
                    if j < n && body[j] == body[i] {
                        sum += i.abs_diff(j) as u64;
                        count += 1;
                    }
                }
                (sum, count)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if count == 0 {
            0.0
        } else {
            sum as f64 / count as f64
        }
    }

    /// Mean |i − j| over the same-body SPH neighbour pairs of the last neighbour rebuild
    /// (particles apart in memory; see the re-sort trigger): about N/3 for a random order,
    /// about the particles of one lattice layer for the set-up order or a spatial sort.
    pub fn index_spread(&self) -> f64 {
        self.state.order.index_spread
    }

    /// Re-sorts the real particles into spatial order now and rebuilds the neighbours (a
    /// benchmark, a test, or a caller who knows the order is poor); nothing when the
    /// formulation holds its neighbours by index (total-Lagrangian).
    pub fn resort(&mut self) {
        if !self.formulation.neighbours_follow_particles() {
            return;
        }
        let t0 = Instant::now();
        self.sort_spatially();
        self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
        self.build_neighbours();
    }

    /// Reorders the real particles so that the new particle k is the old particle `order[k]`,
    /// carrying all their state, and rebuilds the neighbours: results change only by the order
    /// of the sums (tests; benchmarks of a poor order). Panics if `order` is not a permutation
    /// of `0..n_real` that maps each body's range onto itself, or under the total-Lagrangian
    /// formulation.
    pub fn permute_particles(&mut self, order: &[u32]) {
        assert!(
            self.formulation.neighbours_follow_particles(),
            "the total-Lagrangian reference holds its neighbours by index: no permutation"
        );
        assert_eq!(order.len(), self.state.n_real, "a permutation of the real particles");
        for b in &self.model.bodies {
            let r = b.range.start as u32..b.range.end as u32;
            assert!(order[b.range.clone()].iter().all(|k| r.contains(k)), "the permutation moves a particle out of body `{}`", b.name);
        }
        self.state.particles.truncate(self.state.n_real);
        self.apply_permutation(order);
        self.build_neighbours();
    }

    /// Sorts the real particles of each body by the Z-order (Morton) key of their cell in a
    /// grid of cell size = the search radius, ties by id, so the order is a function of the
    /// positions and ids alone (not of the order before; identical for any thread count).
    /// Drops the ghosts; the caller rebuilds ghosts and lists.
    fn sort_spatially(&mut self) {
        let n = self.state.n_real;
        self.state.particles.truncate(n);
        let keys = spatial_keys(&self.state.particles.position[..n], self.model.search_radius);
        let mut order: Vec<u32> = Vec::with_capacity(n);
        for b in &self.model.bodies {
            let mut entries: Vec<(u64, u32, u32)> = b.range.clone().map(|i| (keys[i], self.state.particles.id[i], i as u32)).collect();
            entries.par_sort_unstable();
            order.extend(entries.iter().map(|e| e.2));
        }
        drop(keys);
        self.apply_permutation(&order);
        self.state.order.resorts += 1;
        self.state.order.resorted_since_measure = true;
    }

    /// Permutes (new k = old `order[k]`) the real particles (ghosts truncated) and everything
    /// that holds their index or per-particle data: plastic states, constraints, surface
    /// forces, the damping mask, the rebuild positions, F (`[sph.ul_hourglass]`), the force
    /// by-products, the id map. The
    /// neighbour lists and ghosts are stale afterwards (the caller rebuilds them).
    fn apply_permutation(&mut self, order: &[u32]) {
        let n = self.state.n_real;
        let (model, state, ws) = (&mut self.model, &mut self.state, &mut self.workspace);
        debug_assert_eq!(state.particles.len(), n);
        state.particles.permute(order, &mut ws.permute_cycles);
        model.damped = gathered(&model.damped, order);
        for (b, plastic) in model.bodies.iter().zip(state.plastic.iter_mut()).filter(|(_, p)| !p.is_empty()) {
            let start = b.range.start;
            *plastic = b.range.clone().map(|k| plastic[order[k] as usize - start]).collect();
        }
        let mut new_index = vec![0u32; n];
        for (k, &old) in order.iter().enumerate() {
            new_index[old as usize] = k as u32;
        }
        for c in model.constraints.iter_mut() {
            c.particle = new_index[c.particle] as usize;
        }
        for f in model.surface_forces.iter_mut() {
            f.particle = new_index[f.particle] as usize;
        }
        for i in model.pressure_loads.iter_mut().flat_map(|l| l.particles.iter_mut()) {
            *i = new_index[*i] as usize;
        }
        if state.rebuild_position.len() == n {
            state.rebuild_position = gathered(&state.rebuild_position, order);
        }
        // F of the updated-Lagrangian hourglass control (23.4); the ghosts' follow at the next step.
        if !state.deformation_gradient.is_empty() {
            state.deformation_gradient = gathered(&state.deformation_gradient[..n], order);
        }
        for v in [&mut ws.force_work.numerical_power, &mut ws.force_work.contact_energy] {
            if v.len() == n {
                *v = gathered(v, order);
            }
        }
        let map = &mut state.order.index_of_id;
        map.resize(n, 0);
        for (k, &id) in state.particles.id.iter().enumerate() {
            map[id as usize] = k as u32;
        }
    }

    /// Rebuilds ghosts and neighbour lists now, re-sorting first if `sph.reorder` says so
    /// (benchmarks, tests; the step rebuilds by itself when a particle has moved more than
    /// half the skin). Nothing when the formulation's neighbours are fixed (total-Lagrangian).
    pub fn force_neighbour_rebuild(&mut self) {
        if !self.formulation.neighbours_follow_particles() {
            return;
        }
        self.rebuild_neighbours();
    }
}

/// Sound speed and penalty modulus of every particle (ghosts included), from its body's
/// material: set at every rebuild, and after a restart.
/// The vectorised loops' per-particle flags for `lists` (`simd::Scratch::own_support_only`):
/// under variable resolution, whether all of a particle's neighbours have its support; empty
/// for one support radius.
pub(super) fn one_lattice_flags<const D: usize>(model: &Model<D>, lists: &NeighbourList, support: &[f64]) -> Vec<bool> {
    if model.variable_resolution {
        crate::simd::own_support_only(lists, support)
    } else {
        Vec::new()
    }
}

pub(super) fn material_constants<const D: usize>(
    model: &crate::simulation::Model<D>,
    state: &crate::state::State<D>,
    ws: &mut crate::workspace::Workspace<D>,
) {
    ws.sound_speed.clear();
    ws.contact_modulus.clear();
    for &b in &state.particles.body {
        let m = model.material_of(b as usize).elastic();
        ws.sound_speed.push(m.sound_speed());
        ws.contact_modulus.push(model.scene.contact.stiffness * m.p_wave_modulus());
    }
}

/// `v` reordered by `order` (new k = old `order[k]`), for the solver's arrays outside
/// `Particles` (a re-sort is rare: a copy is fine there).
fn gathered<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize]).collect()
}

/// `auto` re-sorts when the index spread has grown past this factor of its value after the
/// last re-sort (or of the set-up order). A lattice under small deformation keeps its
/// neighbours, so its spread stays within a few per cent and it never re-sorts (its results
/// stay bit for bit those of `off`); doubling means each particle's neighbours are read from
/// twice the memory span, i.e. whole neighbourhoods have mixed, and a re-sort (measured: less
/// than one neighbour rebuild, which happens every few to tens of steps; a random order steps
/// 2.6–4× slower than a sorted one at 100 k) pays back within a step or two.
pub const RESORT_SPREAD_GROWTH: f64 = 2.0;

/// ... and past this many particles (mean |i − j|): at ~1 kB of state per particle, a spread
/// below it keeps the neighbours within about 1 MB of each particle, inside the L2 cache, so no
/// order can do much better, and small scenes (all the accuracy tests) never re-sort.
pub const RESORT_MIN_SPREAD: f64 = 1024.0;

/// Z-order (Morton) key of each position's cell in a grid of cell size `cell` (m) anchored at
/// the bounding box of the finite positions: 21 bits per axis in 3D, 32 in 2D (cell
/// coordinates beyond are clamped, as is a non-finite position). Particles close in space get
/// close keys, in every direction at once, at every scale: the locality of the order does not
/// depend on the body's shape or size, where a row-by-row (lexicographic) cell order reads each
/// particle's neighbours from a window of a whole cross-section of the body. (Measured on the
/// 100 k and 1 M bench cubes, a lexicographic cell order steps 0–10 % faster than this one,
/// as fast as the set-up order — within the noise of the shared machine; BENCHMARKS.md.)
pub fn spatial_keys<const D: usize>(positions: &[Vector<D>], cell: f64) -> Vec<u64> {
    let bits = 64 / D as u32;
    let max = (1u64 << bits.min(32)) - 1;
    let mut lo = Vector::<D>::repeat(f64::INFINITY);
    for p in positions.iter().filter(|p| p.iter().all(|v| v.is_finite())) {
        lo = lo.inf(p);
    }
    let inv = 1.0 / cell;
    positions
        .par_iter()
        .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
        .map(|p| {
            let mut key = 0u64;
            for k in 0..D {
                // `as u64` saturates (NaN → 0); then clamp to the bits of an axis.
                let c = (((p[k] - lo[k]) * inv).floor().max(0.0) as u64).min(max);
                for b in 0..bits {
                    key |= ((c >> b) & 1) << (b * D as u32 + k as u32);
                }
            }
            key
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cells of a 4 × 4 grid get their Z-order index: x in the even bits, y in the odd ones.
    #[test]
    fn spatial_keys_are_the_z_order_of_the_cells() {
        let cell = 0.5;
        let mut points = Vec::new();
        for y in 0..4 {
            for x in 0..4 {
                // The grid is anchored at the lowest point; all coordinates exact in binary.
                points.push(Vector::<2>::new(0.25 + cell * x as f64, 0.25 + cell * y as f64));
            }
        }
        let keys = spatial_keys(&points, cell);
        let expect = [0u64, 1, 4, 5, 2, 3, 6, 7, 8, 9, 12, 13, 10, 11, 14, 15];
        assert_eq!(keys, expect);
        // 3D: the axes interleave x, y, z from the lowest bit.
        let p3 = [
            Vector::<3>::zeros(),
            Vector::<3>::new(1.0, 0.0, 0.0),
            Vector::<3>::new(0.0, 1.0, 0.0),
            Vector::<3>::new(0.0, 0.0, 1.0),
            Vector::<3>::new(2.0, 2.0, 2.0),
        ];
        assert_eq!(spatial_keys(&p3, 1.0), vec![0, 1, 2, 4, 0b111000]);
        // A non-finite position is clamped, not a panic.
        let bad = [Vector::<3>::zeros(), Vector::<3>::new(f64::NAN, f64::INFINITY, -1.0)];
        let k = spatial_keys(&bad, 1.0);
        assert_eq!(k[0], 0);
    }
}
