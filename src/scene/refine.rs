//! Refined zones of a body (`[[bodies.refine]]`, docs/theory.md §27): boxes inside a body of
//! any shape filled at a finer spacing, nested allowed. Each zone's faces lie on the cell faces
//! of the lattice around it and its spacing divides that lattice's by a whole number (the
//! validator checks both, `validate/refine.rs`), so every cell of the body's box belongs to
//! exactly one lattice: the particles' volumes dx_I^D tile a box body without gap or overlap
//! (27.3), and a round body up to the staircase of each lattice at its curved surface.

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
        let inside = geometry::membership(shape, z.spacing, dim);
        for p in sites.into_iter().filter(|p| owner(p, zones, dim) == Some(k) && inside(p)) {
            points.push(p);
            spacings.push(z.spacing);
        }
    }
    (points, spacings)
}

/// Sites tested per axis of a cut cell in [`estimated_counts`] for a round body: at most this
/// many, so the estimate's cost is bounded whatever the spacings.
const SAMPLES_PER_AXIS: usize = 64;

/// The particle count of each lattice of a body of `shape` at `spacing` with `zones`, without
/// making the particles: the body's box cut along every zone face into cells, each cell owned,
/// like a site, by the finest zone holding its centre (27.3), its volume over that lattice's
/// cell dx^D. A box body's count is exact. A round body's cell counts the owning lattice's
/// sites in it that lie inside the shape ([`sites_inside`]), exact where no axis of a cell
/// holds more than [`SAMPLES_PER_AXIS`] sites and a sampled share beyond. Returns `(spacing, count)` per lattice, the body's first. The resource estimate
/// (docs/theory.md (24.1)) counts a refined body by it before filling.
pub fn estimated_counts(shape: &Shape, spacing: f64, zones: &[Refine], dim: usize) -> Vec<(f64, f64)> {
    let (min, max) = geometry::cell_box(shape, spacing, dim);
    let round = !matches!(shape, Shape::Box { .. });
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
        counts[slot].1 += if round {
            let origin = if slot == 0 { min } else { zones[slot - 1].min };
            sites_inside(shape, &origin, counts[slot].0, &cuts, &centre, dim)
        } else {
            volume / counts[slot].0.powi(dim as i32)
        };
    }
    counts
}

/// The number of sites of the lattice that owns the cut cell centred at `centre` (its faces in
/// `cuts`; the lattice's cell faces from `origin`, `spacing`) that lie in the cell, half-open
/// [a, b) per axis so that a site on a cut is counted once, and inside `shape`. Every site is
/// tested unless an axis holds more than [`SAMPLES_PER_AXIS`] of them; then every m-th is, and
/// the count is the share inside times the cell's sites.
fn sites_inside(shape: &Shape, origin: &[f64; 3], spacing: f64, cuts: &[Vec<f64>], centre: &[f64; 3], dim: usize) -> f64 {
    let mut axes: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
    let mut sites = 1usize;
    for k in 0..dim {
        let i = cuts[k].partition_point(|&c| c < centre[k]) - 1;
        let (a, b) = (cuts[k][i], cuts[k][i + 1]);
        let first = ((a - origin[k]) / spacing - 0.5).floor() as i64;
        let on_axis: Vec<f64> =
            (first..).map(|j| origin[k] + (j as f64 + 0.5) * spacing).skip_while(|&x| x < a).take_while(|&x| x < b).collect();
        sites *= on_axis.len();
        let every = on_axis.len().div_ceil(SAMPLES_PER_AXIS).max(1);
        axes[k] = on_axis.into_iter().step_by(every).collect();
    }
    if sites == 0 {
        return 0.0;
    }
    let contains = geometry::membership(shape, spacing, dim);
    let (mut inside, mut tested) = (0usize, 0usize);
    for &z in &axes[2] {
        for &y in &axes[1] {
            for &x in &axes[0] {
                tested += 1;
                inside += usize::from(contains(&[x, y, if dim == 3 { z } else { 0.0 }]));
            }
        }
    }
    sites as f64 * inside as f64 / tested as f64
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
            let est = estimated_counts(&shape, 1.0, &zones, dim);
            for spacing in [1.0, 0.5, 0.25] {
                let made = s.iter().filter(|&&x| x == spacing).count() as f64;
                let counted: f64 = est.iter().filter(|(x, _)| *x == spacing).map(|(_, n)| n).sum();
                assert!((counted - made).abs() < 1e-9 * made.max(1.0), "{dim}D spacing {spacing}: estimated {counted}, filled {made}");
            }
        }
    }

    /// A round body: the pipe of `scenes/pipe_perforation.toml` (tube along x, radii 3.5 and
    /// 5.5 mm, 32 mm long, 1 mm) with its crown at 0.5 mm and a nested 0.25 mm zone. The fine
    /// sites keep to the wall, no two sites overlap, the volume is the tube's to within the
    /// uniform 1 mm lattice's own staircase error (6.1 %; the finer crown only lowers it), and
    /// the estimate gives the filled counts exactly.
    #[test]
    fn zones_in_a_tube_keep_to_its_wall_and_are_counted_before_filling() {
        use std::f64::consts::PI;
        let shape =
            Shape::Tube { centre: [0.0; 3], axis: 0, inner_radius: 3.5e-3, outer_radius: 5.5e-3, length: 0.032, keep_positive: [false; 3] };
        let zones = [
            Refine { min: [-4e-3, -5.5e-3, 1.5e-3], max: [4e-3, 5.5e-3, 5.5e-3], spacing: 0.5e-3 },
            Refine { min: [-2e-3, -3e-3, 3e-3], max: [2e-3, 3e-3, 5.5e-3], spacing: 0.25e-3 },
        ];
        let exact = PI * (5.5e-3f64.powi(2) - 3.5e-3f64.powi(2)) * 0.032;
        let (uniform, _) = fill(&shape, 1e-3, &[], 3);
        let uniform_error = (uniform.len() as f64 * 1e-9 / exact - 1.0).abs();
        let (p, s) = fill(&shape, 1e-3, &zones, 3);
        for (q, dx) in p.iter().zip(&s) {
            let r = (q[1] * q[1] + q[2] * q[2]).sqrt();
            assert!(r > 3.5e-3 - 1e-12 && r < 5.5e-3 + 1e-12, "a site of {dx} m at r = {r} m outside the wall");
        }
        let volume: f64 = s.iter().map(|d| d.powi(3)).sum();
        let error = (volume / exact - 1.0).abs();
        eprintln!("tube volume: refined lattices {error:.4} off, the uniform 1 mm lattice {uniform_error:.4}");
        assert!(error <= uniform_error.max(0.01), "volume off by {error:.4} (uniform lattice {uniform_error:.4})");
        for a in 0..p.len() {
            for b in a + 1..p.len() {
                let d2: f64 = (0..3).map(|k| (p[a][k] - p[b][k]).powi(2)).sum();
                assert!(d2.sqrt() > 0.99 * s[a].min(s[b]), "sites {a} and {b} overlap");
            }
        }
        let est = estimated_counts(&shape, 1e-3, &zones, 3);
        for spacing in [1e-3, 0.5e-3, 0.25e-3] {
            let made = s.iter().filter(|&&x| x == spacing).count() as f64;
            let counted: f64 = est.iter().filter(|(x, _)| *x == spacing).map(|(_, n)| n).sum();
            assert!(made > 0.0);
            // No cell axis holds more than SAMPLES_PER_AXIS sites here, so the count is exact.
            assert!((counted - made).abs() < 1e-9 * made, "spacing {spacing}: estimated {counted}, filled {made}");
        }
    }
}
