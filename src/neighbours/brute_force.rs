//! O(N²) neighbour search: the reference the cell grid is tested against.

use super::cell_grid::distance_squared;
use super::NeighbourList;
use crate::math::Vector;

/// All pairs with |x_i − x_j| < radius, each list in increasing index order.
pub fn neighbour_list<const D: usize>(positions: &[Vector<D>], radius: f64) -> NeighbourList {
    let r2 = radius * radius;
    let mut offsets = vec![0];
    let mut indices = Vec::new();
    for (i, xi) in positions.iter().enumerate() {
        for (j, xj) in positions.iter().enumerate() {
            if i != j && distance_squared(xi, xj) < r2 {
                indices.push(j as u32);
            }
        }
        offsets.push(indices.len());
    }
    NeighbourList::new(offsets, indices)
}
