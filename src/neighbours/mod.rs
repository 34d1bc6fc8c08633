//! Neighbour search: a uniform cell grid (cell size ≥ search radius) built by counting sort in
//! O(N), and compressed (CSR) neighbour lists gathered per particle in parallel. The brute-force
//! O(N²) search is kept as the reference for tests.

pub mod brute_force;
pub mod cell_grid;

pub use cell_grid::CellGrid;
use rayon::prelude::*;

/// Compressed neighbour lists: the neighbours of particle i are
/// `indices[offsets[i]..offsets[i + 1]]`, in a deterministic order (independent of threads).
/// A particle is not its own neighbour.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
}

impl NeighbourList {
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Mean number of neighbours per particle.
    pub fn mean_count(&self) -> f64 {
        if self.is_empty() { 0.0 } else { self.indices.len() as f64 / self.len() as f64 }
    }
}

impl NeighbourList {
    /// Splits each list by a predicate on (i, j), keeping order: (pairs where it holds, the rest).
    /// When every pair holds (one body) the list itself is returned without a copy, so the
    /// rebuild's peak memory stays at one list.
    pub fn split(self, keep: impl Fn(usize, usize) -> bool + Sync) -> (NeighbourList, NeighbourList) {
        let all_kept = (0..self.len()).into_par_iter().all(|i| self.of(i).iter().all(|&j| keep(i, j as usize)));
        if all_kept {
            let n = self.len();
            return (self, NeighbourList { offsets: vec![0; n + 1], indices: Vec::new() });
        }
        let mut a = NeighbourList { offsets: vec![0], indices: Vec::with_capacity(self.indices.len()) };
        let mut b = NeighbourList { offsets: vec![0], indices: Vec::new() };
        for i in 0..self.len() {
            for &j in self.of(i) {
                if keep(i, j as usize) { a.indices.push(j) } else { b.indices.push(j) }
            }
            a.offsets.push(a.indices.len());
            b.offsets.push(b.indices.len());
        }
        (a, b)
    }
}
