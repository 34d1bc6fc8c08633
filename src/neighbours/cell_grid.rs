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
    /// Coordinates in cell order, one array per axis (`sorted_coord[a][k]` = x_a of particle
    /// `sorted[k]`): the candidate scan reads them contiguously, 8 at a time where it can.
    sorted_coord: [Vec<f64>; D],
    /// The candidate scan's loops (resolved; [`CellGrid::with_backend`]).
    backend: crate::simd::Backend,
}

/// What one chunk of scanners of [`CellGrid::neighbour_list_by_support`] found: the real
/// scanners' own counts and hits, and the (smaller real particle, scanner) pairs to add to the
/// smaller one's list.
type ScanChunk = (Vec<usize>, Vec<u32>, Vec<(u32, u32)>);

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

        let mut grid = CellGrid {
            origin: lo,
            inv_cell_size,
            dims,
            strides,
            cell_start: Vec::new(),
            sorted: Vec::new(),
            sorted_coord: std::array::from_fn(|_| Vec::new()),
            backend: crate::simd::Backend::Auto.resolve().unwrap_or(crate::simd::Backend::Plain),
        };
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
        for a in 0..D {
            grid.sorted_coord[a] = sorted.par_iter().map(|&j| positions[j as usize][a]).collect();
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
        self.for_each_cell_around(&c, |a, b| {
            for (t, &j) in (a..b).zip(&self.sorted[a..b]) {
                let j = j as usize;
                let xj = Vector::<D>::from_fn(|k, _| self.sorted_coord[k][t]);
                if j != i && distance_squared(xi, &xj) < r2 {
                    f(j);
                }
            }
        });
    }

    /// Calls `f(a, b)` with the range `sorted[a..b]` of each of the 3^D cells around cell `c`
    /// that lie in the grid, in a fixed order (the first axis fastest).
    #[inline(always)]
    fn for_each_cell_around(&self, c: &[usize; D], f: impl FnMut(usize, usize)) {
        let lo = std::array::from_fn(|k| c[k].saturating_sub(1));
        let hi = std::array::from_fn(|k| (c[k] + 1).min(self.dims[k] - 1));
        self.for_each_cell_in_box(&lo, &hi, f);
    }

    /// The grid scanning candidates with `backend`'s loops (a resolved backend; the default is
    /// the fastest this CPU has). The lists are the same either way.
    pub fn with_backend(mut self, backend: crate::simd::Backend) -> Self {
        self.backend = backend.resolve().unwrap_or(crate::simd::Backend::Plain);
        self
    }

    /// Writes into `buf[..k]` the neighbours j ≠ i with |x_i − x_j| < radius (in the order of
    /// [`Self::for_each_neighbour`]) and returns k; branch-free in the candidate test (every
    /// candidate is written, the count advances only for a neighbour), since about 85 % of
    /// the candidates in the 3^D cells are rejected and a branch on them mispredicts.
    #[inline]
    fn neighbours_into(&self, positions: &[Vector<D>], i: usize, radius: f64, buf: &mut Vec<u32>) -> usize {
        let xi = &positions[i];
        let r2 = radius * radius;
        let c = self.cell_coords(xi);
        let (fast, avx2) = (self.backend.vectorised(), self.backend == crate::simd::Backend::Avx2);
        let mut k = 0usize;
        self.for_each_cell_around(&c, |a, b| {
            if buf.len() < k + (b - a) {
                buf.resize(k + (b - a) + 256, 0);
            }
            let out = &mut buf[k..k + (b - a)];
            #[cfg(target_arch = "x86_64")]
            if fast {
                let coords: [&[f64]; D] = std::array::from_fn(|d| &self.sorted_coord[d][a..b]);
                let idx = &self.sorted[a..b];
                // SAFETY: `fast` only for a resolved `Backend::Avx512` (the CPU has
                // AVX-512F/VL) or, with `avx2`, `Backend::Avx2` (AVX2); all slices have b − a
                // entries.
                k += unsafe {
                    if avx2 {
                        crate::simd::avx2::select_within::<D>(xi, &coords, idx, i as u32, r2, out)
                    } else {
                        crate::simd::avx512::select_within::<D>(xi, &coords, idx, i as u32, r2, out)
                    }
                };
                return;
            }
            let _ = (fast, avx2);
            let mut q = 0usize;
            for (t, &j) in (a..b).zip(&self.sorted[a..b]) {
                let xj = Vector::<D>::from_fn(|d, _| self.sorted_coord[d][t]);
                out[q] = j;
                q += ((j as usize != i) & (distance_squared(xi, &xj) < r2)) as usize;
            }
            k += q;
        });
        k
    }

    /// Neighbour lists of all particles within `radius`, gathered in parallel; the result is
    /// the same for any number of threads.
    pub fn neighbour_list(&self, positions: &[Vector<D>], radius: f64) -> NeighbourList {
        self.neighbour_list_of_first(positions, positions.len(), radius)
    }

    /// Neighbour lists (among all binned particles) of the first `n` particles only — the real
    /// particles, when mirror ghosts follow them.
    pub fn neighbour_list_of_first(&self, positions: &[Vector<D>], n: usize, radius: f64) -> NeighbourList {
        // Two passes (count, then fill each particle's slot in place): the lists are built
        // straight into their final, exactly sized array, so a rebuild never holds a second
        // copy of them (peak memory), at the price of searching twice.
        const CHUNK: usize = 1024;
        let mut offsets = vec![0usize; n + 1];
        offsets[1..].par_chunks_mut(CHUNK).enumerate().for_each(|(chunk, counts)| {
            let start = chunk * CHUNK;
            let mut buf = Vec::new();
            for (k, c) in counts.iter_mut().enumerate() {
                *c = self.neighbours_into(positions, start + k, radius, &mut buf);
            }
        });
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut indices = vec![0u32; offsets[n]];
        // Split the array at the chunk boundaries and fill the chunks in parallel.
        let mut slices = Vec::with_capacity(n.div_ceil(CHUNK));
        let mut rest = &mut indices[..];
        for chunk in 0..n.div_ceil(CHUNK) {
            let (a, b) = (offsets[chunk * CHUNK], offsets[((chunk + 1) * CHUNK).min(n)]);
            let (head, tail) = rest.split_at_mut(b - a);
            slices.push((chunk, head));
            rest = tail;
        }
        slices.into_par_iter().for_each(|(chunk, out)| {
            let start = chunk * CHUNK;
            let end = (start + CHUNK).min(n);
            let mut buf = Vec::new();
            let mut k = 0;
            for i in start..end {
                let m = self.neighbours_into(positions, i, radius, &mut buf);
                out[k..k + m].copy_from_slice(&buf[..m]);
                k += m;
            }
        });
        NeighbourList::new(offsets, indices)
    }
    /// Neighbour lists of the first `n` particles when particles have different supports
    /// (variable resolution, docs/theory.md (27.2)): j is a neighbour of i when
    /// |x_i − x_j| < `reach` · ½(h_i + h_j), h = `support`.
    ///
    /// The grid's cells need only be as large as the smallest radius, `reach` · min h: every
    /// binned particle s (ghosts too) scans the cells within its own `reach` · h_s and keeps the
    /// t with h_t ≤ h_s, whose pair radius is at most that; so each pair is found by its particle
    /// of larger support, and one found by the strictly larger one is added to the smaller's list
    /// as well. A fine particle then scans a fine particle's neighbourhood, not a coarse one's,
    /// and the pairs are exactly those of a search at the largest radius. Each list: its own scan's
    /// hits in cell order, then the pairs its larger neighbours found, by their index; the same
    /// for any number of threads.
    pub fn neighbour_list_by_support(&self, positions: &[Vector<D>], n: usize, support: &[f64], reach: f64) -> NeighbourList {
        const CHUNK: usize = 1024;
        let total = positions.len();
        assert_eq!(support.len(), total, "one support radius per binned particle");
        let chunks: Vec<ScanChunk> = (0..total.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let (mut counts, mut own, mut up) = (Vec::new(), Vec::new(), Vec::new());
                for s in chunk * CHUNK..((chunk + 1) * CHUNK).min(total) {
                    let before = own.len();
                    let (xs, hs) = (&positions[s], support[s]);
                    // Widened by 1e-9 so that the rounding of x ± r cannot drop a cell.
                    let r = reach * hs * (1.0 + 1e-9);
                    self.for_each_cell_in_box(&self.cell_coords(&xs.add_scalar(-r)), &self.cell_coords(&xs.add_scalar(r)), |a, b| {
                        for (k, &t) in (a..b).zip(&self.sorted[a..b]) {
                            let t = t as usize;
                            let ht = support[t];
                            if t == s || ht > hs {
                                continue;
                            }
                            let xt = Vector::<D>::from_fn(|d, _| self.sorted_coord[d][k]);
                            // The expression of every variable-resolution list (27.2), symmetric in s and t.
                            let radius = reach * (0.5 * (hs + ht));
                            if distance_squared(xs, &xt) < radius * radius {
                                if s < n {
                                    own.push(t as u32);
                                }
                                if t < n && ht < hs {
                                    up.push((t as u32, s as u32));
                                }
                            }
                        }
                    });
                    if s < n {
                        counts.push(own.len() - before);
                    }
                }
                (counts, own, up)
            })
            .collect();
        let mut added = vec![0usize; n];
        for (_, _, up) in &chunks {
            for &(t, _) in up {
                added[t as usize] += 1;
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0usize);
        let own_counts = chunks.iter().flat_map(|c| c.0.iter().copied());
        for (i, c) in own_counts.enumerate() {
            offsets.push(offsets[i] + c + added[i]);
        }
        let mut indices = vec![0u32; offsets[n]];
        // Own hits first, then the added pairs in scanner order (chunks and scanners ascend).
        let mut fill = vec![0usize; n];
        let mut i = 0usize;
        for (counts, own, _) in &chunks {
            let mut k = 0;
            for &c in counts {
                indices[offsets[i]..offsets[i] + c].copy_from_slice(&own[k..k + c]);
                fill[i] = offsets[i] + c;
                k += c;
                i += 1;
            }
        }
        for (_, _, up) in &chunks {
            for &(t, s) in up {
                let slot = &mut fill[t as usize];
                indices[*slot] = s;
                *slot += 1;
            }
        }
        NeighbourList::new(offsets, indices)
    }

    /// [`Self::neighbour_list_by_support`] on a grid of `positions` built for it: cells of the
    /// smallest radius, `reach` · min h.
    pub fn lists_by_support(
        positions: &[Vector<D>],
        n: usize,
        support: &[f64],
        reach: f64,
        backend: crate::simd::Backend,
    ) -> NeighbourList {
        let smallest = support.iter().copied().fold(f64::INFINITY, f64::min);
        CellGrid::build(positions, reach * smallest).with_backend(backend).neighbour_list_by_support(positions, n, support, reach)
    }

    /// Calls `f(a, b)` with the range `sorted[a..b]` of every cell from `lo` to `hi` (inclusive,
    /// per axis), the first axis fastest.
    #[inline]
    fn for_each_cell_in_box(&self, lo: &[usize; D], hi: &[usize; D], mut f: impl FnMut(usize, usize)) {
        let mut c = *lo;
        loop {
            let lin: usize = (0..D).map(|k| c[k] * self.strides[k]).sum();
            f(self.cell_start[lin] as usize, self.cell_start[lin + 1] as usize);
            let mut k = 0;
            loop {
                if k == D {
                    return;
                }
                if c[k] < hi[k] {
                    c[k] += 1;
                    break;
                }
                c[k] = lo[k];
                k += 1;
            }
        }
    }
}
