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
///
/// The vectorised velocity-gradient pass may reorder each list in place (neighbours inside the
/// kernel support first); what it records of that partition lives in the backend's scratch
/// (`crate::simd::ActivePairs`), not here.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
}

impl NeighbourList {
    /// Lists from CSR offsets and indices.
    pub fn new(offsets: Vec<usize>, indices: Vec<u32>) -> Self {
        NeighbourList { offsets, indices }
    }
    /// `n` empty lists.
    pub fn empty(n: usize) -> Self {
        NeighbourList::new(vec![0; n + 1], Vec::new())
    }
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
        if self.is_empty() {
            0.0
        } else {
            self.indices.len() as f64 / self.len() as f64
        }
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
            return (self, NeighbourList::empty(n));
        }
        let mut a = NeighbourList::new(vec![0], Vec::with_capacity(self.indices.len()));
        let mut b = NeighbourList::new(vec![0], Vec::new());
        for i in 0..self.len() {
            for &j in self.of(i) {
                if keep(i, j as usize) {
                    a.indices.push(j)
                } else {
                    b.indices.push(j)
                }
            }
            a.offsets.push(a.indices.len());
            b.offsets.push(b.indices.len());
        }
        (a, b)
    }
}
