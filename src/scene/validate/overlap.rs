//! Bodies may touch but not overlap (rigid bodies may overlap each other, not deformable ones).
//!
//! Each particle stands for the cube (2D: square) of side dx centred on it, dx its own lattice's
//! spacing (a refined zone's inside one, docs/theory.md §27). Two particles of different bodies
//! overlap if the centre of one lies in the closed cell of the coarser one:
//! |Δx_k| ≤ ½·dx_coarse on every axis. Bodies that touch face to face have
//! |Δx| = ½(dx_a + dx_b) > ½·dx_coarse along the normal, so touching is never an overlap;
//! two lattices that interpenetrate always have such a pair, whatever the dimension. (The
//! earlier rule, a distance below ½·dx_fine, missed two identical 3D cubes offset by 0.3 dx on
//! every axis: their nearest particles are 0.3·√3 = 0.52 dx apart.)
//!
//! Pairs of bodies are found by sort-and-sweep of their bounding boxes along the axis over
//! which the bodies spread most (O(B log B) plus the pairs whose boxes overlap on that axis),
//! and the particles of a pair by the solver's [`CellGrid`] over the particles of each body
//! that lie near the other's box (found by binary search along the sweep axis).

use super::format::{num, point_str, short};
use super::Checker;
use crate::error::Result;
use crate::math::Vector;
use crate::neighbours::CellGrid;
use crate::scene::Body;
use std::cell::OnceCell;

/// A particle whose offset is within this factor of half the coarser spacing overlaps (so an
/// offset of exactly ½·dx, two lattices interleaved, does so despite round-off).
const GROW: f64 = 1.0 + 1e-9;

/// An axis-aligned box (the first D components).
pub(super) type BoundingBox = ([f64; 3], [f64; 3]);

/// The furthest apart (Euclidean) two particles of spacings up to `coarse` can be and overlap.
fn reach(coarse: f64, dim: usize) -> f64 {
    0.5 * coarse * GROW * (dim as f64).sqrt()
}

/// Whether `p` and `q` overlap for the coarser spacing `coarse`.
fn overlapping(p: &[f64; 3], q: &[f64; 3], coarse: f64, dim: usize) -> bool {
    (0..dim).all(|k| (p[k] - q[k]).abs() <= 0.5 * coarse * GROW)
}

fn near(p: &[f64; 3], b: &BoundingBox, margin: f64, dim: usize) -> bool {
    (0..dim).all(|k| p[k] >= b.0[k] - margin && p[k] <= b.1[k] + margin)
}

/// The first particle of `query` (in order) that overlaps one of `other`, with its partner of
/// lowest index: (index in `other`, index in `query`). Only the particles `o` of `other` and
/// `q` of `query` (each ascending) take part: those near the other body's box. Each particle's
/// spacing is in `other_dx` / `query_dx`; `coarse` bounds them all (it sizes the search).
fn first_overlap<const D: usize>(
    (other, other_dx): (&[[f64; 3]], &[f64]),
    (query, query_dx): (&[[f64; 3]], &[f64]),
    o: &[usize],
    q: &[usize],
    coarse: f64,
) -> Option<(usize, usize)> {
    if o.is_empty() || q.is_empty() {
        return None;
    }
    let positions: Vec<Vector<D>> =
        o.iter().map(|&i| &other[i]).chain(q.iter().map(|&i| &query[i])).map(|p| Vector::<D>::from_fn(|k, _| p[k])).collect();
    // The grid's neighbours are strictly closer than its radius: widen it a little so that a
    // pair at exactly the reach is a candidate.
    let radius = reach(coarse, D) * GROW;
    let grid = CellGrid::<D>::build(&positions, radius);
    let n = o.len();
    for (m, &qi) in q.iter().enumerate() {
        let mut found: Option<usize> = None;
        grid.for_each_neighbour(&positions, n + m, radius, |j| {
            if j < n && found.is_none_or(|k| o[j] < k) && overlapping(&other[o[j]], &query[qi], other_dx[o[j]].max(query_dx[qi]), D) {
                found = Some(o[j]);
            }
        });
        if let Some(j) = found {
            return Some((j, qi));
        }
    }
    None
}

/// The particles of a body sorted along one axis, so that those near a box are found by
/// binary search: O(log N + those in the box's slab) per pair of bodies instead of O(N), which
/// matters for one large body touched by many small ones.
struct Sorted {
    axis: usize,
    /// Particle indices in increasing coordinate along `axis`.
    order: Vec<usize>,
    coordinate: Vec<f64>,
}

impl Sorted {
    fn new(points: &[[f64; 3]], axis: usize) -> Self {
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| points[a][axis].total_cmp(&points[b][axis]));
        let coordinate = order.iter().map(|&i| points[i][axis]).collect();
        Sorted { axis, order, coordinate }
    }

    /// The particles within `margin` of `b`, ascending.
    fn near(&self, points: &[[f64; 3]], b: &BoundingBox, margin: f64, dim: usize) -> Vec<usize> {
        let (lo, hi) = (b.0[self.axis] - margin, b.1[self.axis] + margin);
        let start = self.coordinate.partition_point(|&x| x < lo);
        let end = self.coordinate.partition_point(|&x| x <= hi);
        let mut out: Vec<usize> = self.order[start..end.max(start)].iter().copied().filter(|&i| near(&points[i], b, margin, dim)).collect();
        out.sort_unstable();
        out
    }
}

/// The axis over which the box centres spread most.
fn widest_axis(boxes: &[BoundingBox], dim: usize) -> usize {
    let spread = |k: usize| {
        let c = boxes.iter().map(|b| 0.5 * (b.0[k] + b.1[k]));
        c.clone().fold(f64::NEG_INFINITY, f64::max) - c.fold(f64::INFINITY, f64::min)
    };
    (0..dim).max_by(|&a, &b| spread(a).total_cmp(&spread(b))).unwrap_or(0)
}

/// The pairs (a < b) of bodies whose boxes, each grown by its `margin`, overlap, sorted.
pub(super) fn candidate_pairs(boxes: &[BoundingBox], margin: &[f64], dim: usize) -> Vec<(usize, usize)> {
    let n = boxes.len();
    // Sweep along the axis over which the box centres spread most.
    let axis = widest_axis(boxes, dim);
    let lo = |i: usize| boxes[i].0[axis] - margin[i];
    let hi = |i: usize| boxes[i].1[axis] + margin[i];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| lo(a).total_cmp(&lo(b)));
    let mut pairs = Vec::new();
    for (s, &a) in order.iter().enumerate() {
        for &b in &order[s + 1..] {
            if lo(b) > hi(a) {
                break;
            }
            let m = margin[a] + margin[b];
            if (0..dim).all(|k| boxes[a].0[k] <= boxes[b].1[k] + m && boxes[b].0[k] <= boxes[a].1[k] + m) {
                pairs.push((a.min(b), a.max(b)));
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

impl Checker<'_> {
    pub(super) fn overlaps(
        &self,
        bodies: &[Body],
        particles: &[Vec<[f64; 3]>],
        spacings: &[Vec<f64>],
        boxes: &[BoundingBox],
    ) -> Result<()> {
        let dim = self.dim;
        // Half of each body's reach: two bodies further apart than the sum cannot overlap.
        let margin: Vec<f64> = bodies.iter().map(|b| reach(b.spacing, dim)).collect();
        // Each body's particles sorted along the sweep axis, made when first needed.
        let axis = widest_axis(boxes, dim);
        let sorted: Vec<OnceCell<Sorted>> = (0..bodies.len()).map(|_| OnceCell::new()).collect();
        for (a, b) in candidate_pairs(boxes, &margin, dim) {
            if bodies[a].rigid && bodies[b].rigid {
                continue;
            }
            let (sa, sb) = (bodies[a].spacing, bodies[b].spacing);
            let coarse = sa.max(sb);
            // Query with the smaller body.
            let (other, query) = if particles[a].len() >= particles[b].len() { (a, b) } else { (b, a) };
            let radius = reach(coarse, dim);
            let sorted_near = |body: usize, of: usize| {
                sorted[body].get_or_init(|| Sorted::new(&particles[body], axis)).near(&particles[body], &boxes[of], radius, dim)
            };
            let (o, q) = (sorted_near(other, query), sorted_near(query, other));
            let (po, pq) = ((&particles[other][..], &spacings[other][..]), (&particles[query][..], &spacings[query][..]));
            let found = match dim {
                2 => first_overlap::<2>(po, pq, &o, &q, coarse),
                _ => first_overlap::<3>(po, pq, &o, &q, coarse),
            };
            let Some((i, j)) = found else {
                continue;
            };
            let (p, q) = (&particles[other][i], &particles[query][j]);
            // The pair's own spacings (a refined zone's particle has its zone's).
            let (fine, coarse) = {
                let (x, y) = (spacings[other][i], spacings[query][j]);
                (x.min(y), x.max(y))
            };
            let (pa, pb) = if other == a { (p, q) } else { (q, p) };
            let d: f64 = (0..dim).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
            // Coincident up to round-off: say 0, not 1.4e-17.
            let d = if d < 1e-9 * fine { 0.0 } else { d };
            let spacings = if fine == coarse {
                format!("the spacing {} m", num(coarse))
            } else {
                format!("the coarser spacing {} m (spacings {} and {} m)", num(coarse), num(fine), num(coarse))
            };
            return Err(self.err(
                format!("bodies[{b}].shape"),
                format!(
                    "body \"{}\" overlaps body \"{}\" (bodies[{a}]): particles at {} and {} are {} m apart, within half {spacings} on every axis, so one lies inside the other's cell; move the shapes apart (touching is fine)",
                    bodies[b].name,
                    bodies[a].name,
                    point_str(pb, dim),
                    point_str(pa, dim),
                    short(d),
                ),
            ));
        }
        Ok(())
    }
}
