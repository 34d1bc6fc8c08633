//! Test support shared by the AVX-512 and AVX2 unit tests: a particle with a pseudo-random
//! scatter of neighbours, packed as the 64-byte records the passes read, and the check of a
//! vectorised pass 1 over it against the scalar sums over the same pairs (docs/theory.md
//! (4.1), (4.2), (4.4)) and the list partition both backends promise.

use super::Record;
use crate::kernel::Kernel;
use crate::math::Vector;

/// Particle 0 at the origin and `n` neighbours in [−1.2, 1.2]³ (some beyond h = 1), with
/// velocities, masses and densities; a deterministic xorshift stream supplies them and, through
/// [`Scatter::next`], whatever else a test needs.
pub struct Scatter {
    pub x: Vec<Vector<3>>,
    pub v: Vec<Vector<3>>,
    pub m: Vec<f64>,
    pub rho: Vec<f64>,
    /// x, v, m, V = m/ρ per particle, as pass 1 reads them.
    pub rec: Vec<Record>,
    state: u64,
}

impl Scatter {
    pub fn new(n_neighbours: usize) -> Self {
        let mut s = Scatter {
            x: Vec::new(),
            v: Vec::new(),
            m: Vec::new(),
            rho: Vec::new(),
            rec: Vec::new(),
            state: 0x9e37_79b9_7f4a_7c15u64 ^ n_neighbours as u64,
        };
        let n = n_neighbours + 1;
        s.x = (0..n).map(|j| if j == 0 { Vector::<3>::zeros() } else { Vector::<3>::from_fn(|_, _| 2.4 * s.next() - 1.2) }).collect();
        s.v = (0..n).map(|_| Vector::<3>::from_fn(|_, _| s.next() - 0.5)).collect();
        s.m = (0..n).map(|_| 1.0 + s.next()).collect();
        s.rho = (0..n).map(|_| 2.0 + s.next()).collect();
        s.rec = (0..n)
            .map(|j| {
                let mut r = Record::default();
                for a in 0..3 {
                    r.0[a] = s.x[j][a];
                    r.0[3 + a] = s.v[j][a];
                }
                r.0[6] = s.m[j];
                r.0[7] = s.m[j] / s.rho[j];
                r
            })
            .collect();
        s
    }

    /// The next number of the stream, uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        (self.state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Particle 0's neighbour list as the search leaves it: 1, 2, …, n.
    pub fn list(&self) -> Vec<u32> {
        (1..self.x.len() as u32).collect()
    }

    /// Checks what pass 1 left for particle 0: `list` (from `original`) holds the neighbours
    /// inside the support first, then the skin, each in its old order, unless the list is
    /// longer than `max_partition` (then unchanged, every entry active); `cache[k]` holds the
    /// kernel factor |∇W|/r of each pair inside the support (and 0 for the skin of an
    /// unpartitioned list where `skin_stores_zero`); and L, M (upper triangle) and dρ/dt equal
    /// the scalar sums to 1e-13 of their largest entry.
    #[allow(clippy::too_many_arguments)]
    pub fn check_pass1(
        &self,
        kernel: &Kernel<3>,
        h: f64,
        original: &[u32],
        list: &[u32],
        cache: &[f64],
        (l, mm, drho, n_active): ([[f64; 3]; 3], [[f64; 3]; 3], f64, usize),
        max_partition: usize,
        skin_stores_zero: bool,
    ) {
        let (x, v, m, rho) = (&self.x, &self.v, &self.m, &self.rho);
        let n_neighbours = original.len();
        let inside = |j: u32| {
            let r = x[j as usize].norm();
            r > 0.0 && r < h
        };
        let expect_active: Vec<u32> = original.iter().copied().filter(|&j| inside(j)).collect();
        if n_neighbours <= max_partition {
            let expect: Vec<u32> = expect_active.iter().copied().chain(original.iter().copied().filter(|&j| !inside(j))).collect();
            assert_eq!(list, expect, "{n_neighbours} neighbours: inside first, then the skin, each in order");
            assert_eq!(n_active, expect_active.len());
        } else {
            assert_eq!(list, original, "a list above MAX_PARTITION keeps its order");
            assert_eq!(n_active, list.len());
        }
        let mut ls = [[0.0; 3]; 3];
        let mut ms = [[0.0; 3]; 3];
        let mut drs = 0.0;
        for (k, &j) in list.iter().enumerate() {
            let j = j as usize;
            let x_ij = x[0] - x[j];
            let r = x_ij.norm();
            let g = kernel.gradient(&x_ij, r);
            let vol = m[j] / rho[j];
            let v_ji = v[j] - v[0];
            if inside(j as u32) {
                let factor = if r > 0.0 { g.norm() / r } else { 0.0 };
                let stored = cache[k].abs();
                assert!((stored - factor).abs() <= 1e-14 * factor.max(1.0), "kernel factor of pair {k}: {stored} vs {factor}");
            } else if skin_stores_zero && n_neighbours > max_partition {
                assert_eq!(cache[k], 0.0, "unpartitioned list: pair {k} outside the support stores 0");
            }
            for a in 0..3 {
                for b in 0..3 {
                    ls[a][b] += v_ji[a] * vol * g[b];
                    ms[a][b] -= x_ij[a] * vol * g[b];
                }
            }
            drs -= m[j] * v_ji.dot(&g);
        }
        let scale = ls.iter().flatten().chain(ms.iter().flatten()).fold(drs.abs(), |s, v| s.max(v.abs()));
        for a in 0..3 {
            for b in 0..3 {
                assert!((l[a][b] - ls[a][b]).abs() <= 1e-13 * scale, "L[{a}][{b}]: {} vs {}", l[a][b], ls[a][b]);
                if b >= a {
                    assert!((mm[a][b] - ms[a][b]).abs() <= 1e-13 * scale, "M[{a}][{b}]: {} vs {}", mm[a][b], ms[a][b]);
                }
            }
        }
        assert!((drho - drs).abs() <= 1e-13 * scale, "dρ/dt: {drho} vs {drs}");
    }
}
