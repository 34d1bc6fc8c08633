//! Neighbour search: a uniform cell grid (cell size ≥ search radius) built by counting sort in
//! O(N), and compressed (CSR) neighbour lists gathered per particle in parallel. The brute-force
//! O(N²) search is kept as the reference for tests.

pub mod brute_force;
pub mod cell_grid;

pub use cell_grid::CellGrid;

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
