//! Bodies may touch but not overlap (rigid bodies may overlap each other, not deformable ones).
//!
//! Two particles of different bodies overlap if they are closer than half the smaller spacing,
//! or — for different spacings, where that alone could miss a fine body buried in a coarse one
//! — if the finer particle lies inside the coarser particle's cell shrunk by the finer
//! half-spacing (|Δx_k| < ½(dx_coarse − dx_fine) on every axis). Face-to-face contact
//! (|Δx| = ½(dx_a + dx_b) along the normal) is not an overlap. The candidates come from the
//! solver's [`CellGrid`], which keeps this O(N).

use super::format::{num, point_str, short};
use super::Checker;
use crate::error::Result;
use crate::math::Vector;
use crate::neighbours::CellGrid;
use crate::scene::{geometry, Body};

/// Below these a distance or an offset counts as an overlap (so that touching, at exactly the
/// limit, does not through round-off).
const SHRINK: f64 = 1.0 - 1e-9;

/// The two tests for a pair of bodies.
struct Limits {
    fine: f64,
    coarse: f64,
    /// Half the smaller spacing.
    distance: f64,
    /// ½(dx_coarse − dx_fine): 0 for equal spacings.
    cell: f64,
}

impl Limits {
    /// The furthest apart two particles can be and still overlap.
    fn reach(&self, dim: usize) -> f64 {
        self.distance.max(self.cell * (dim as f64).sqrt())
    }

    /// `Some(true)` if `p` and `q` are too close, `Some(false)` if the finer lies in the
    /// coarser one's cell, `None` if they do not overlap.
    fn test(&self, p: &[f64; 3], q: &[f64; 3], dim: usize) -> Option<bool> {
        let d2: f64 = (0..dim).map(|k| (p[k] - q[k]).powi(2)).sum();
        if d2 < (self.distance * SHRINK).powi(2) {
            return Some(true);
        }
        let buried = self.cell > 0.0 && (0..dim).all(|k| (p[k] - q[k]).abs() < self.cell * SHRINK);
        buried.then_some(false)
    }
}

/// The first particle of `query` (in order) that overlaps one of `other`, with its partner of
/// lowest index: (index in `other`, index in `query`, too close rather than buried).
fn first_overlap<const D: usize>(other: &[[f64; 3]], query: &[[f64; 3]], limits: &Limits) -> Option<(usize, usize, bool)> {
    let positions: Vec<Vector<D>> = other.iter().chain(query).map(|p| Vector::<D>::from_fn(|k, _| p[k])).collect();
    let radius = limits.reach(D);
    let grid = CellGrid::<D>::build(&positions, radius);
    let n = other.len();
    for (m, q) in query.iter().enumerate() {
        let mut found: Option<(usize, bool)> = None;
        grid.for_each_neighbour(&positions, n + m, radius, |j| {
            if j < n && found.is_none_or(|(k, _)| j < k) {
                if let Some(close) = limits.test(&other[j], q, D) {
                    found = Some((j, close));
                }
            }
        });
        if let Some((j, close)) = found {
            return Some((j, m, close));
        }
    }
    None
}

impl Checker<'_> {
    pub(super) fn overlaps(&self, bodies: &[Body], particles: &[Vec<[f64; 3]>]) -> Result<()> {
        let dim = self.dim;
        let boxes: Vec<_> = particles.iter().map(|p| geometry::points_bounding_box(p, dim)).collect();
        for a in 0..bodies.len() {
            for b in a + 1..bodies.len() {
                if bodies[a].rigid && bodies[b].rigid {
                    continue;
                }
                let (sa, sb) = (bodies[a].spacing, bodies[b].spacing);
                let (fine, coarse) = (sa.min(sb), sa.max(sb));
                let limits = Limits { fine, coarse, distance: 0.5 * fine, cell: 0.5 * (coarse - fine) };
                let reach = limits.reach(dim);
                let ((lo_a, hi_a), (lo_b, hi_b)) = (boxes[a], boxes[b]);
                if (0..dim).any(|k| lo_a[k] > hi_b[k] + reach || lo_b[k] > hi_a[k] + reach) {
                    continue;
                }
                // Query with the smaller body.
                let (other, query) = if particles[a].len() >= particles[b].len() { (a, b) } else { (b, a) };
                let found = match dim {
                    2 => first_overlap::<2>(&particles[other], &particles[query], &limits),
                    _ => first_overlap::<3>(&particles[other], &particles[query], &limits),
                };
                let Some((i, j, close)) = found else {
                    continue;
                };
                let (p, q) = (&particles[other][i], &particles[query][j]);
                let (pa, pb) = if other == a { (p, q) } else { (q, p) };
                let d: f64 = (0..dim).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
                let why = if close {
                    format!("less than half the smaller spacing ({} m)", num(limits.distance))
                } else {
                    format!(
                        "so the finer particle lies inside the coarser one's cell (spacings {} and {} m)",
                        num(limits.fine),
                        num(limits.coarse)
                    )
                };
                return Err(self.err(
                    format!("bodies[{b}].shape"),
                    format!(
                        "body \"{}\" overlaps body \"{}\" (bodies[{a}]): particles at {} and {} are {} m apart, {why}; move the shapes apart (touching is fine)",
                        bodies[b].name,
                        bodies[a].name,
                        point_str(pb, dim),
                        point_str(pa, dim),
                        short(d),
                    ),
                ));
            }
        }
        Ok(())
    }
}
