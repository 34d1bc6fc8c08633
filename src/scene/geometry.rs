//! Particle lattices: filling a [`Shape`] with particles and selecting the particles of a
//! [`Region`].
//!
//! Every shape is filled on a *cell-centred* cubic lattice of spacing dx, so each particle
//! stands for a cell of volume dx^D and a body's volume is `count · dx^D`:
//!
//! - **Box** `[min, max]`: particles at `min + (i + ½)·dx`, `i = 0 … n−1`, with
//!   `n = round((max − min)/dx)` per axis. The validator requires `(max − min)/dx` to be within
//!   1e-6 of a whole number, so the box holds exactly `n` cells per axis and its faces lie on
//!   cell faces (a 10 × 10 × 5 mm box at 1 mm has 500 particles).
//! - **Cylinder, tube, sphere**: along a cylinder's or tube's axis (3D) the same rule as the box
//!   over `[centre − length/2, centre + length/2]` (whole number of spacings, flat end faces
//!   on cell faces). Across the round section the lattice is centred on `centre`: with
//!   `n = ceil(2R/dx)` sites per axis at `centre + (i + ½ − n/2)·dx` (so the lattice is
//!   symmetric about the centre, and is the cell-centred lattice of the bounding box when 2R/dx
//!   is whole), keeping the sites with `r ≤ R` (tube: `inner ≤ r ≤ outer`), where r is the
//!   distance from the axis (sphere: from the centre). Round-off is absorbed by a tolerance of
//!   1e-9·dx on the radii.
//! - In 2D a cylinder or a sphere is a disc and a tube a ring, in the x-y plane.
//!
//! Particles are returned in a deterministic order: x fastest, then y, then z.
//! Positions are `[f64; 3]`; in 2D the third component is 0.

use super::{Region, Shape};

/// How close to a whole number `(max − min)/dx` must be for a box side (and a cylinder's length).
pub const WHOLE_SPACINGS_TOLERANCE: f64 = 1e-6;

/// Relative tolerance of [`select`] and [`Region::contains`]: a point within
/// `1e-9 · max(|min|, |max|, max − min)` of a region's face counts as inside, so that lattice
/// coordinates computed with round-off (9.5 × 0.001 = 0.0095000000000000001…) are selected by a
/// region whose face is written at the nominal coordinate.
pub const REGION_TOLERANCE: f64 = 1e-9;

/// Number of lattice cells along an extent: `Ok(n)` if `extent/spacing` is within
/// [`WHOLE_SPACINGS_TOLERANCE`] of the whole number `n`, else `Err(extent/spacing)`.
pub fn whole_spacings(extent: f64, spacing: f64) -> Result<usize, f64> {
    let ratio = extent / spacing;
    let n = ratio.round();
    if ratio.is_finite() && (ratio - n).abs() <= WHOLE_SPACINGS_TOLERANCE && n >= 0.0 {
        Ok(n as usize)
    } else {
        Err(ratio)
    }
}

/// Axis-aligned bounding box `(min, max)` of a shape (the first `dim` components are used).
pub fn bounding_box(shape: &Shape, dim: usize) -> ([f64; 3], [f64; 3]) {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    match *shape {
        Shape::Box { min, max } => {
            lo = min;
            hi = max;
        }
        Shape::Cylinder { centre, axis, radius, length } => {
            for k in 0..dim {
                let half = if dim == 3 && k == axis { 0.5 * length } else { radius };
                lo[k] = centre[k] - half;
                hi[k] = centre[k] + half;
            }
        }
        Shape::Tube { centre, axis, outer_radius, length, .. } => {
            for k in 0..dim {
                let half = if dim == 3 && k == axis { 0.5 * length } else { outer_radius };
                lo[k] = centre[k] - half;
                hi[k] = centre[k] + half;
            }
        }
        Shape::Sphere { centre, radius } => {
            for k in 0..dim {
                lo[k] = centre[k] - radius;
                hi[k] = centre[k] + radius;
            }
        }
        Shape::Shell { centre, outer_radius, .. } => {
            for k in 0..dim {
                lo[k] = centre[k] - outer_radius;
                hi[k] = centre[k] + outer_radius;
            }
        }
    }
    if let Shape::Tube { centre, keep_positive, .. } | Shape::Shell { centre, keep_positive, .. } = *shape {
        for k in 0..dim {
            if keep_positive[k] {
                lo[k] = centre[k];
            }
        }
    }
    for k in dim..3 {
        lo[k] = 0.0;
        hi[k] = 0.0;
    }
    (lo, hi)
}

/// Approximate particle count of `fill(shape, spacing, dim)` (the shape's volume over dx^D),
/// cheap to evaluate before filling; used to refuse absurd spacings.
pub fn estimated_count(shape: &Shape, spacing: f64, dim: usize) -> f64 {
    use std::f64::consts::PI;
    let cell = spacing.powi(dim as i32);
    let volume = match *shape {
        Shape::Box { min, max } => (0..dim).map(|k| (max[k] - min[k]).abs()).product::<f64>(),
        Shape::Cylinder { radius, length, .. } => {
            if dim == 2 {
                PI * radius * radius
            } else {
                PI * radius * radius * length
            }
        }
        Shape::Tube { inner_radius, outer_radius, length, keep_positive, .. } => {
            let ring = PI * (outer_radius * outer_radius - inner_radius * inner_radius).abs();
            let part = kept_fraction(&keep_positive, dim);
            if dim == 2 {
                ring * part
            } else {
                ring * length * part
            }
        }
        Shape::Shell { inner_radius, outer_radius, keep_positive, .. } => {
            let part = kept_fraction(&keep_positive, dim);
            if dim == 2 {
                PI * (outer_radius * outer_radius - inner_radius * inner_radius).abs() * part
            } else {
                4.0 / 3.0 * PI * (outer_radius.powi(3) - inner_radius.powi(3)).abs() * part
            }
        }
        Shape::Sphere { radius, .. } => {
            if dim == 2 {
                PI * radius * radius
            } else {
                4.0 / 3.0 * PI * radius.powi(3)
            }
        }
    };
    volume / cell
}

/// The share of a round shape that `keep_positive` keeps: ½ per listed axis (the shape is
/// symmetric about each plane through its centre).
fn kept_fraction(keep_positive: &[bool; 3], dim: usize) -> f64 {
    0.5f64.powi(keep_positive[..dim].iter().filter(|&&k| k).count() as i32)
}

/// Membership test of a lattice site in a shape.
pub type Membership = Box<dyn Fn(&[f64; 3]) -> bool>;

/// One lattice axis: `n` coordinates `start + (i + ½)·dx`.
fn axis_sites(start: f64, n: usize, spacing: f64) -> Vec<f64> {
    (0..n).map(|i| start + (i as f64 + 0.5) * spacing).collect()
}

/// Sites along a whole-spacing extent `[lo, hi]` (`n = round((hi − lo)/dx)`).
fn flat_axis(lo: f64, hi: f64, spacing: f64) -> Vec<f64> {
    let n = ((hi - lo) / spacing).round().max(0.0) as usize;
    axis_sites(lo, n, spacing)
}

/// Sites across a round section of radius `radius` centred on `centre`, symmetric about it.
fn round_axis(centre: f64, radius: f64, spacing: f64) -> Vec<f64> {
    let n = ((2.0 * radius / spacing) - WHOLE_SPACINGS_TOLERANCE).ceil().max(1.0) as usize;
    axis_sites(centre - 0.5 * n as f64 * spacing, n, spacing)
}

/// As [`round_axis`] with an even number of sites, so that no site lies on the plane through
/// the centre and the sites on its positive side are a whole half (`keep_positive`): the
/// mirror images of a symmetry plane there then fall on the lattice.
fn even_round_axis(centre: f64, radius: f64, spacing: f64) -> Vec<f64> {
    let half = ((radius / spacing) - WHOLE_SPACINGS_TOLERANCE).ceil().max(1.0) as usize;
    axis_sites(centre - half as f64 * spacing, 2 * half, spacing)
}

/// The sites of a tube's or shell's cross-section axis: [`round_axis`], or with `keep_positive`
/// only the positive half of [`even_round_axis`] (a quarter or octant model).
fn wall_axis(centre: f64, outer_radius: f64, spacing: f64, keep_positive: bool) -> Vec<f64> {
    if keep_positive {
        even_round_axis(centre, outer_radius, spacing).into_iter().filter(|&x| x > centre).collect()
    } else {
        round_axis(centre, outer_radius, spacing)
    }
}

/// Membership of a wall between two radii (m) about `centre`, the distance taken from the axis
/// `axis` (3: from the point), widened by `tol` on both sides.
fn within_wall(centre: [f64; 3], axis: usize, dim: usize, inner_radius: f64, outer_radius: f64, tol: f64) -> Membership {
    let r_max = outer_radius + tol;
    let r_min = (inner_radius - tol).max(0.0);
    Box::new(move |p| {
        let r2 = radial_distance_squared(p, &centre, axis, dim);
        r2 <= r_max * r_max && r2 >= r_min * r_min
    })
}

/// Fills `shape` with particles of spacing `spacing` (m) in `dim` dimensions (2 or 3): the
/// cell-centred lattice described in the module documentation, x fastest, then y, then z.
///
/// The shape is assumed valid (as [`super::validate`] guarantees: positive sizes, whole
/// numbers of spacings along flat extents); a box side that is not a whole number of spacings
/// is rounded to the nearest one.
pub fn fill(shape: &Shape, spacing: f64, dim: usize) -> Vec<[f64; 3]> {
    let (axes, inside) = lattice(shape, spacing, dim);
    let mut points = Vec::with_capacity(axes.iter().map(Vec::len).product());
    for &z in &axes[2] {
        for &y in &axes[1] {
            for &x in &axes[0] {
                let p = [x, y, if dim == 3 { z } else { 0.0 }];
                if inside(&p) {
                    points.push(p);
                }
            }
        }
    }
    points
}

/// The box of the cells of the lattice [`fill`] lays in `shape` at `spacing` (its sites'
/// cells, before the membership test), `(min, max)` (m): the cell faces are at
/// `min + k·spacing`. A refined zone lies in it with its faces on those faces (docs/theory.md
/// (27.3)); for a box it is the box.
pub fn cell_box(shape: &Shape, spacing: f64, dim: usize) -> ([f64; 3], [f64; 3]) {
    let (axes, _) = lattice(shape, spacing, dim);
    let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
    for k in 0..dim {
        if let (Some(&a), Some(&b)) = (axes[k].first(), axes[k].last()) {
            lo[k] = a - 0.5 * spacing;
            hi[k] = b + 0.5 * spacing;
        }
    }
    (lo, hi)
}

/// Whether a point lies in `shape`, as [`fill`] decides for its sites (the round surfaces
/// widened by 1e-9 of `spacing`; a box by its faces, the same tolerance).
pub fn membership(shape: &Shape, spacing: f64, dim: usize) -> Membership {
    if let Shape::Box { min, max } = *shape {
        let tol = 1e-9 * spacing;
        return Box::new(move |p| (0..dim).all(|k| p[k] > min[k] - tol && p[k] < max[k] + tol));
    }
    lattice(shape, spacing, dim).1
}

/// The lattice of [`fill`]: per-axis site coordinates and the membership test on a full point.
fn lattice(shape: &Shape, spacing: f64, dim: usize) -> ([Vec<f64>; 3], Membership) {
    assert!(dim == 2 || dim == 3, "dimension must be 2 or 3");
    assert!(spacing > 0.0, "spacing must be positive");
    let tol = 1e-9 * spacing;
    let mut axes: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
    let inside: Membership = match *shape {
        Shape::Box { min, max } => {
            for k in 0..dim {
                axes[k] = flat_axis(min[k], max[k], spacing);
            }
            Box::new(|_| true)
        }
        Shape::Cylinder { centre, axis, radius, length } => {
            let axis = if dim == 2 { 2 } else { axis };
            for k in 0..dim {
                axes[k] = if k == axis {
                    flat_axis(centre[k] - 0.5 * length, centre[k] + 0.5 * length, spacing)
                } else {
                    round_axis(centre[k], radius, spacing)
                };
            }
            let r_max = radius + tol;
            Box::new(move |p| radial_distance_squared(p, &centre, axis, dim) <= r_max * r_max)
        }
        Shape::Tube { centre, axis, inner_radius, outer_radius, length, keep_positive } => {
            let axis = if dim == 2 { 2 } else { axis };
            for k in 0..dim {
                axes[k] = if k == axis {
                    flat_axis(centre[k] - 0.5 * length, centre[k] + 0.5 * length, spacing)
                } else {
                    wall_axis(centre[k], outer_radius, spacing, keep_positive[k])
                };
            }
            within_wall(centre, axis, dim, inner_radius, outer_radius, tol)
        }
        Shape::Sphere { centre, radius } => {
            for k in 0..dim {
                axes[k] = round_axis(centre[k], radius, spacing);
            }
            let r_max = radius + tol;
            // `axis` 3 is no axis: the distance is taken from the centre point.
            Box::new(move |p| radial_distance_squared(p, &centre, 3, dim) <= r_max * r_max)
        }
        Shape::Shell { centre, inner_radius, outer_radius, keep_positive } => {
            for k in 0..dim {
                axes[k] = wall_axis(centre[k], outer_radius, spacing, keep_positive[k]);
            }
            // `axis` 3 is no axis: the distance is taken from the centre point.
            within_wall(centre, 3, dim, inner_radius, outer_radius, tol)
        }
    };
    (axes, inside)
}

/// Squared distance of `p` from the line through `centre` along `axis` (0, 1, 2), or from
/// the point `centre` if `axis` ≥ `dim`, in the first `dim` components.
fn radial_distance_squared(p: &[f64; 3], centre: &[f64; 3], axis: usize, dim: usize) -> f64 {
    (0..dim).filter(|&k| k != axis).map(|k| (p[k] - centre[k]).powi(2)).sum()
}

/// Indices of the `points` inside `region` (inclusive, with the tolerance
/// [`REGION_TOLERANCE`]), in increasing order.
pub fn select(points: &[[f64; 3]], region: &Region, dim: usize) -> Vec<usize> {
    points.iter().enumerate().filter(|(_, p)| region.contains(&p[..], dim)).map(|(i, _)| i).collect()
}

/// Bounding box `(min, max)` of a non-empty point set (first `dim` components; the rest 0).
pub fn points_bounding_box(points: &[[f64; 3]], dim: usize) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..dim {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    for k in dim..3 {
        lo[k] = 0.0;
        hi[k] = 0.0;
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn cube(min: [f64; 3], max: [f64; 3]) -> Shape {
        Shape::Box { min, max }
    }

    #[test]
    fn box_counts_and_positions() {
        let p = fill(&cube([0.0; 3], [0.01, 0.01, 0.005]), 1e-3, 3);
        assert_eq!(p.len(), 500);
        // x fastest, cell-centred.
        assert!((p[0][0] - 0.5e-3).abs() < 1e-15 && (p[1][0] - 1.5e-3).abs() < 1e-15);
        assert!((p[10][1] - 1.5e-3).abs() < 1e-15);
        assert!((p[499][2] - 4.5e-3).abs() < 1e-15);
        // The paper's block A: 4 × 4 × 5 mm at 1 mm.
        assert_eq!(fill(&cube([0.0; 3], [0.004, 0.004, 0.005]), 1e-3, 3).len(), 80);
        // 2D: third component ignored and zero.
        let p2 = fill(&cube([-0.04, -0.01, 7.0], [0.2, 0.01, 9.0]), 0.002, 2);
        assert_eq!(p2.len(), 120 * 10);
        assert!(p2.iter().all(|p| p[2] == 0.0));
    }

    #[test]
    fn whole_spacings_tolerance() {
        assert_eq!(whole_spacings(0.01, 0.0005), Ok(20));
        assert_eq!(whole_spacings(0.24, 0.002), Ok(120));
        assert!(whole_spacings(0.0105, 0.001).is_err());
    }

    /// The lattice count of a round shape differs from volume/dx^D by the cells cut by the
    /// surface: at most about (surface area)·dx / dx^D, in practice far less because the
    /// errors of neighbouring cut cells largely cancel (Gauss circle problem). At R = 20 dx the
    /// errors are: disc +0.6 %, ball +0.1 %, ring of inner radius 0.6 R +1.5 % (two cut
    /// perimeters); at R = 40 dx all are below 0.1 % (`print_volume_errors`). The lattice is
    /// deterministic, so these numbers do not fluctuate; the assertions allow 2 %.
    #[test]
    fn round_shapes_volume() {
        let dx: f64 = 1e-3;
        let r = 20.0 * dx;
        let c = [0.1, -0.2, 0.3];
        let tol = 0.02;
        let rel = |count: usize, volume: f64, d: i32| (count as f64 * dx.powi(d) - volume).abs() / volume;

        let disc = fill(&Shape::Cylinder { centre: c, axis: 2, radius: r, length: 0.0 }, dx, 2);
        assert!(rel(disc.len(), PI * r * r, 2) < tol, "disc {}", disc.len());
        let cyl = fill(&Shape::Cylinder { centre: c, axis: 0, radius: r, length: 0.03 }, dx, 3);
        assert!(rel(cyl.len(), PI * r * r * 0.03, 3) < tol, "cylinder {}", cyl.len());
        // Along the axis the count is exact: 30 layers of the same disc.
        assert_eq!(cyl.len() % 30, 0);
        let ring = fill(
            &Shape::Tube { centre: c, axis: 2, inner_radius: 12.0 * dx, outer_radius: r, length: 0.0, keep_positive: [false; 3] },
            dx,
            2,
        );
        assert!(rel(ring.len(), PI * (r * r - 144.0 * dx * dx), 2) < tol, "ring {}", ring.len());
        let tube = fill(
            &Shape::Tube { centre: c, axis: 1, inner_radius: 12.0 * dx, outer_radius: r, length: 0.01, keep_positive: [false; 3] },
            dx,
            3,
        );
        assert!(rel(tube.len(), PI * (r * r - 144.0 * dx * dx) * 0.01, 3) < tol, "tube {}", tube.len());
        let ball = fill(&Shape::Sphere { centre: c, radius: r }, dx, 3);
        assert!(rel(ball.len(), 4.0 / 3.0 * PI * r.powi(3), 3) < tol, "sphere {}", ball.len());
        let disc2 = fill(&Shape::Sphere { centre: c, radius: r }, dx, 2);
        assert_eq!(disc2, disc);
    }

    #[test]
    #[ignore = "prints the lattice volume errors of round shapes"]
    fn print_volume_errors() {
        let dx: f64 = 1e-3;
        for m in [5.0, 10.0, 20.0, 40.0] {
            let r = m * dx;
            let disc = fill(&Shape::Sphere { centre: [0.0; 3], radius: r }, dx, 2).len() as f64 * dx * dx;
            let ball = fill(&Shape::Sphere { centre: [0.0; 3], radius: r }, dx, 3).len() as f64 * dx.powi(3);
            let ring = fill(
                &Shape::Tube { centre: [0.0; 3], axis: 2, inner_radius: 0.6 * r, outer_radius: r, length: 0.0, keep_positive: [false; 3] },
                dx,
                2,
            )
            .len() as f64
                * dx
                * dx;
            println!(
                "R/dx = {m}: disc {:+.4}, ball {:+.4}, ring {:+.4}",
                disc / (PI * r * r) - 1.0,
                ball / (4.0 / 3.0 * PI * r.powi(3)) - 1.0,
                ring / (PI * 0.64 * r * r) - 1.0
            );
        }
    }

    #[test]
    fn round_shapes_are_symmetric_about_the_centre() {
        let dx = 1e-3;
        for r in [2.3e-3, 2.5e-3, 3.0e-3, 7.7e-3] {
            let ball = fill(&Shape::Sphere { centre: [0.0; 3], radius: r }, dx, 3);
            let mut sum = [0.0; 3];
            for p in &ball {
                for k in 0..3 {
                    sum[k] += p[k];
                }
                assert!(p.iter().map(|x| x * x).sum::<f64>().sqrt() <= r * (1.0 + 1e-9));
            }
            for s in sum {
                assert!(s.abs() < 1e-12, "centroid off at r = {r}");
            }
        }
        // A radius below half a spacing still holds the centre particle if 2R/dx ≤ 1.
        assert_eq!(fill(&Shape::Sphere { centre: [0.0; 3], radius: 0.4e-3 }, dx, 3).len(), 1);
    }

    #[test]
    fn region_selection_counts() {
        let block = fill(&cube([0.0; 3], [0.01, 0.01, 0.005]), 0.5e-3, 3);
        assert_eq!(block.len(), 20 * 20 * 10);
        // Bottom layer (z = 0.25 mm) by a generous box.
        let bottom = Region { min: [-1.0, -1.0, -1.0], max: [1.0, 1.0, 0.0005] };
        assert_eq!(select(&block, &bottom, 3).len(), 400);
        // The off-centre punch footprint on the top layer: x ∈ [0.5, 4.5] mm, y ∈ [3, 7] mm.
        let footprint = Region { min: [0.0005, 0.003, 0.0045], max: [0.0045, 0.007, 0.0051] };
        let sel = select(&block, &footprint, 3);
        assert_eq!(sel.len(), 8 * 8);
        assert!(sel.windows(2).all(|w| w[0] < w[1]));
        // A face written at the nominal top-layer coordinate selects the layer (tolerance).
        let cube10 = fill(&cube([0.0; 3], [0.01, 0.01, 0.01]), 1e-3, 3);
        let top = Region { min: [0.0, 0.0, 0.0095], max: [0.01, 0.01, 0.01] };
        assert_eq!(select(&cube10, &top, 3).len(), 100);
        // Between layers: nothing.
        let gap = Region { min: [0.0, 0.0, 0.0096], max: [0.01, 0.01, 0.0099] };
        assert!(select(&cube10, &gap, 3).is_empty());
        // 2D: the z components of the region are ignored.
        let plate = fill(&cube([-0.04, -0.01, 0.0], [0.2, 0.01, 0.0]), 0.002, 2);
        let clamp = Region { min: [-0.05, -0.02, 5.0], max: [0.0, 0.02, 6.0] };
        assert_eq!(select(&plate, &clamp, 2).len(), 20 * 10);
    }

    /// A quarter ring and an octant of a shell: a quarter (an eighth) of the full lattice, with
    /// every site on the kept side and its mirror images on the lattice (no site on a plane).
    #[test]
    fn kept_parts_of_round_shapes() {
        let dx = 1e-3;
        let c = [0.0; 3];
        let full = fill(&Shape::Shell { centre: c, inner_radius: 10.0 * dx, outer_radius: 20.0 * dx, keep_positive: [false; 3] }, dx, 3);
        let octant = fill(&Shape::Shell { centre: c, inner_radius: 10.0 * dx, outer_radius: 20.0 * dx, keep_positive: [true; 3] }, dx, 3);
        assert_eq!(full.len(), 8 * octant.len());
        assert!(octant.iter().all(|p| p.iter().all(|&x| x > 0.0)));
        let ring = Shape::Tube {
            centre: c,
            axis: 2,
            inner_radius: 10.0 * dx,
            outer_radius: 20.0 * dx,
            length: 0.0,
            keep_positive: [true, true, false],
        };
        let quarter = fill(&ring, dx, 2);
        let whole = fill(
            &Shape::Tube { centre: c, axis: 2, inner_radius: 10.0 * dx, outer_radius: 20.0 * dx, length: 0.0, keep_positive: [false; 3] },
            dx,
            2,
        );
        assert_eq!(whole.len(), 4 * quarter.len());
        assert!((quarter.len() as f64 / estimated_count(&ring, dx, 2) - 1.0).abs() < 0.02);
        // In 2D a shell is the same ring as a tube.
        let shell2 =
            fill(&Shape::Shell { centre: c, inner_radius: 10.0 * dx, outer_radius: 20.0 * dx, keep_positive: [true, true, false] }, dx, 2);
        assert_eq!(shell2, quarter);
    }

    #[test]
    fn bounding_boxes() {
        let s =
            Shape::Tube { centre: [1.0, 2.0, 3.0], axis: 2, inner_radius: 0.1, outer_radius: 0.5, length: 4.0, keep_positive: [false; 3] };
        assert_eq!(bounding_box(&s, 3), ([0.5, 1.5, 1.0], [1.5, 2.5, 5.0]));
        assert_eq!(bounding_box(&s, 2), ([0.5, 1.5, 0.0], [1.5, 2.5, 0.0]));
    }
}
