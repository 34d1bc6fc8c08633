//! Refined zones of a body (`[[bodies.refine]]`, docs/theory.md §27): boxes inside a box body
//! filled at a finer spacing, nested allowed. Each zone's faces lie on the cell faces of the
//! lattice around it and its spacing divides that lattice's by a whole number (the validator
//! checks both, `validate/refine.rs`), so every cell of the body belongs to exactly one lattice:
//! the particles' volumes dx_I^D tile the body without gap or overlap (27.3).

use super::geometry;
use super::Shape;

/// Largest ratio between a zone's spacing and the spacing around it (docs/theory.md §27: at
/// 4:1 a coarse particle at the interface already sums over about 2.5^D times its own
/// lattice's neighbours, (27.4)).
pub const MAX_REFINEMENT_RATIO: usize = 4;

/// One refined zone: the box `min`..`max` (m) filled at `spacing` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Refine {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub spacing: f64,
}

impl Refine {
    /// Whether the point lies inside the zone (open box over the first `dim` axes).
    fn contains(&self, p: &[f64; 3], dim: usize) -> bool {
        (0..dim).all(|k| p[k] > self.min[k] && p[k] < self.max[k])
    }
}

/// The zone a lattice site belongs to: of the zones holding it, the finest (the first of equal
/// spacings); `None` for the body's own lattice.
fn owner(p: &[f64; 3], zones: &[Refine], dim: usize) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, z) in zones.iter().enumerate() {
        if z.contains(p, dim) && best.is_none_or(|b| z.spacing < zones[b].spacing) {
            best = Some(k);
        }
    }
    best
}

/// The sites of a body of `shape` at `spacing` with `zones`, and each site's spacing: the body's
/// lattice outside the zones, each zone's lattice where it is the finest (27.3). Without zones,
/// exactly [`geometry::fill`].
pub fn fill(shape: &Shape, spacing: f64, zones: &[Refine], dim: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut points = geometry::fill(shape, spacing, dim);
    if zones.is_empty() {
        let n = points.len();
        return (points, vec![spacing; n]);
    }
    points.retain(|p| owner(p, zones, dim).is_none());
    let mut spacings = vec![spacing; points.len()];
    for (k, z) in zones.iter().enumerate() {
        let sites = geometry::fill(&Shape::Box { min: z.min, max: z.max }, z.spacing, dim);
        for p in sites.into_iter().filter(|p| owner(p, zones, dim) == Some(k)) {
            points.push(p);
            spacings.push(z.spacing);
        }
    }
    (points, spacings)
}

/// The particle count of each lattice of a box body `min`..`max` at `spacing` with `zones`,
/// from the volumes alone (no site is made): the box cut along every zone face into cells,
/// each cell owned, like a site, by the finest zone holding its centre (27.3), its volume
/// over that lattice's cell dx^D. Returns `(spacing, count)` per lattice, the body's first.
/// The resource estimate (docs/theory.md (24.1)) counts a refined body by it before filling.
pub fn estimated_counts(min: [f64; 3], max: [f64; 3], spacing: f64, zones: &[Refine], dim: usize) -> Vec<(f64, f64)> {
    let cuts: Vec<Vec<f64>> = (0..dim)
        .map(|k| {
            let mut c = vec![min[k], max[k]];
            for z in zones {
                c.extend([z.min[k].clamp(min[k], max[k]), z.max[k].clamp(min[k], max[k])]);
            }
            c.sort_by(f64::total_cmp);
            c.dedup();
            c
        })
        .collect();
    let mut counts: Vec<(f64, f64)> = vec![(spacing, 0.0)];
    counts.extend(zones.iter().map(|z| (z.spacing, 0.0)));
    let cells: Vec<usize> = cuts.iter().map(|c| c.len() - 1).collect();
    let total: usize = cells.iter().product();
    for mut n in 0..total {
        let (mut centre, mut volume) = ([0.0; 3], 1.0);
        for k in 0..dim {
            let i = n % cells[k];
            n /= cells[k];
            centre[k] = 0.5 * (cuts[k][i] + cuts[k][i + 1]);
            volume *= cuts[k][i + 1] - cuts[k][i];
        }
        let slot = owner(&centre, zones, dim).map_or(0, |z| z + 1);
        counts[slot].1 += volume / counts[slot].0.powi(dim as i32);
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(spacings: &[f64], dim: usize) -> f64 {
        spacings.iter().map(|s| s.powi(dim as i32)).sum()
    }

    #[test]
    fn nested_zones_tile_the_box_exactly() {
        let shape = Shape::Box { min: [0.0, 0.0, 0.0], max: [8.0, 4.0, 2.0] };
        let zones = [
            Refine { min: [2.0, 0.0, 0.0], max: [6.0, 4.0, 2.0], spacing: 0.5 },
            Refine { min: [3.0, 1.0, 0.5], max: [4.0, 2.0, 1.0], spacing: 0.25 },
        ];
        for dim in [2, 3] {
            let (p, s) = fill(&shape, 1.0, &zones, dim);
            let exact = if dim == 2 { 32.0 } else { 64.0 };
            // Whole cells only: the sum of dx^D is the box volume to round-off.
            assert!((volume(&s, dim) - exact).abs() < 1e-12 * exact, "{dim}D volume {}", volume(&s, dim));
            // No two sites closer than the finer of their spacings (no overlap).
            for a in 0..p.len() {
                for b in a + 1..p.len() {
                    let d2: f64 = (0..dim).map(|k| (p[a][k] - p[b][k]).powi(2)).sum();
                    assert!(d2.sqrt() > 0.99 * s[a].min(s[b]), "sites {a} and {b} overlap");
                }
            }
        }
    }

    #[test]
    fn estimated_counts_are_the_filled_counts() {
        let shape = Shape::Box { min: [0.0, 0.0, 0.0], max: [8.0, 4.0, 2.0] };
        // Nested, disjoint and two overlapping zones of one spacing.
        let zones = [
            Refine { min: [2.0, 0.0, 0.0], max: [6.0, 4.0, 2.0], spacing: 0.5 },
            Refine { min: [3.0, 1.0, 0.5], max: [4.0, 2.0, 1.0], spacing: 0.25 },
            Refine { min: [3.5, 1.5, 0.5], max: [5.0, 3.0, 1.5], spacing: 0.25 },
            Refine { min: [7.0, 0.0, 0.0], max: [8.0, 1.0, 1.0], spacing: 0.5 },
        ];
        for dim in [2, 3] {
            let (_, s) = fill(&shape, 1.0, &zones, dim);
            let est = estimated_counts([0.0; 3], [8.0, 4.0, 2.0], 1.0, &zones, dim);
            for spacing in [1.0, 0.5, 0.25] {
                let made = s.iter().filter(|&&x| x == spacing).count() as f64;
                let counted: f64 = est.iter().filter(|(x, _)| *x == spacing).map(|(_, n)| n).sum();
                assert!((counted - made).abs() < 1e-9 * made.max(1.0), "{dim}D spacing {spacing}: estimated {counted}, filled {made}");
            }
        }
    }
}
