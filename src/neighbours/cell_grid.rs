//! Uniform cell grid. Cells are at least as large as the search radius, so all neighbours of a
//! particle lie in its own cell and the 3^D − 1 cells around it.

use super::NeighbourList;
use crate::math::Vector;
use rayon::prelude::*;

/// Particles binned into cells by a stable counting sort (O(N)).
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    origin: Vector<D>,
    inv_cell_size: f64,
    dims: [usize; D],
    strides: [usize; D],
    /// Particles of cell c are `sorted[cell_start[c]..cell_start[c + 1]]`, in index order.
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
}

/// Squared distance, the one expression every search uses (so brute force and grid agree bit for bit).
#[inline]
pub fn distance_squared<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> f64 {
    (a - b).norm_squared()
}

impl<const D: usize> CellGrid<D> {
    /// Bins `positions` into cells of size ≥ `radius` (enlarged if the bounding box would need
    /// more than about 4 cells per particle, e.g. after a particle escaped).
    pub fn build(positions: &[Vector<D>], radius: f64) -> Self {
        assert!(radius > 0.0, "search radius must be positive");
        let n = positions.len();
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        // Bounding box of the finite positions only: a particle at ±inf or NaN (a run gone
        // unstable) would otherwise make the box infinite and the cell-size loop below endless.
        // Such a particle is clamped into a border cell and, its distances being inf or NaN,
        // has no neighbours.
        for p in positions {
            if p.iter().all(|v| v.is_finite()) {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
        }
        if !(0..D).all(|k| lo[k] <= hi[k]) {
            lo = Vector::<D>::zeros();
            hi = lo;
        }
        // hi − lo can still overflow to inf for finite coordinates of opposite sign near f64::MAX.
        let extent: [f64; D] = std::array::from_fn(|k| (hi[k] - lo[k]).min(f64::MAX));
        // Slightly larger than the radius: floor() of the cell coordinate can then never put two
        // particles closer than `radius` two cells apart through round-off.
        let mut cell_size = radius * (1.0 + 1e-9);
        let max_cells = 4.0 * n as f64 + 64.0;
        loop {
            let cells: f64 = (0..D).map(|k| (extent[k] / cell_size).floor() + 1.0).product();
            if cells <= max_cells {
                break;
            }
            cell_size *= 1.5;
        }
        let inv_cell_size = 1.0 / cell_size;
        let mut dims = [1usize; D];
        for k in 0..D {
            dims[k] = (extent[k] * inv_cell_size).floor() as usize + 1;
        }
        let mut strides = [1usize; D];
        for k in 1..D {
            strides[k] = strides[k - 1] * dims[k - 1];
        }
        let ncells: usize = dims.iter().product();

        let mut grid = CellGrid { origin: lo, inv_cell_size, dims, strides, cell_start: Vec::new(), sorted: Vec::new() };
        let cell_of: Vec<u32> = positions.par_iter().map(|p| grid.cell_index(p) as u32).collect();
        let mut count = vec![0u32; ncells + 1];
        for &c in &cell_of {
            count[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut sorted = vec![0u32; n];
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = &mut fill[c as usize];
            sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
        grid.cell_start = count;
        grid.sorted = sorted;
        grid
    }

    #[inline]
    fn cell_coords(&self, p: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let f = ((p[k] - self.origin[k]) * self.inv_cell_size).floor();
            c[k] = (f.max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }

    #[inline]
    fn cell_index(&self, p: &Vector<D>) -> usize {
        let c = self.cell_coords(p);
        (0..D).map(|k| c[k] * self.strides[k]).sum()
    }

    /// Calls `f(j)` for every particle j ≠ i with |x_i − x_j| < radius, in a fixed order.
    #[inline]
    pub fn for_each_neighbour(&self, positions: &[Vector<D>], i: usize, radius: f64, mut f: impl FnMut(usize)) {
        let xi = &positions[i];
        let r2 = radius * radius;
        let c = self.cell_coords(xi);
        let combos = 3usize.pow(D as u32);
        'cells: for m in 0..combos {
            let mut rest = m;
            let mut lin = 0usize;
            for k in 0..D {
                let off = (rest % 3) as isize - 1;
                rest /= 3;
                let ck = c[k] as isize + off;
                if ck < 0 || ck >= self.dims[k] as isize {
                    continue 'cells;
                }
                lin += ck as usize * self.strides[k];
            }
            let (a, b) = (self.cell_start[lin] as usize, self.cell_start[lin + 1] as usize);
            for &j in &self.sorted[a..b] {
                let j = j as usize;
                if j != i && distance_squared(xi, &positions[j]) < r2 {
                    f(j);
                }
            }
        }
    }

    /// Neighbour lists of all particles within `radius`, gathered in parallel; the result is
    /// the same for any number of threads.
    pub fn neighbour_list(&self, positions: &[Vector<D>], radius: f64) -> NeighbourList {
        self.neighbour_list_of_first(positions, positions.len(), radius)
    }

    /// Neighbour lists (among all binned particles) of the first `n` particles only — the real
    /// particles, when mirror ghosts follow them.
    pub fn neighbour_list_of_first(&self, positions: &[Vector<D>], n: usize, radius: f64) -> NeighbourList {
        const CHUNK: usize = 2048;
        let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let start = chunk * CHUNK;
                let end = (start + CHUNK).min(n);
                let mut counts = Vec::with_capacity(end - start);
                let mut idx = Vec::with_capacity((end - start) * 64);
                for i in start..end {
                    let before = idx.len();
                    self.for_each_neighbour(positions, i, radius, |j| idx.push(j as u32));
                    counts.push((idx.len() - before) as u32);
                }
                (counts, idx)
            })
            .collect();
        let total: usize = parts.iter().map(|p| p.1.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(total);
        offsets.push(0);
        for (counts, idx) in parts {
            for c in counts {
                let last = *offsets.last().unwrap();
                offsets.push(last + c as usize);
            }
            indices.extend_from_slice(&idx);
        }
        NeighbourList { offsets, indices }
    }
}
