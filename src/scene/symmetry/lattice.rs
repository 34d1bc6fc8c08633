//! The lattice level of symmetry detection (docs/theory.md (28.4)): the particles the solver
//! will make, mirrored, must land on particles of the image body to round-off, and each
//! boundary's particle set on its image boundary's set. A description can be symmetric while
//! its lattice is not (a site grid shifted by part of a spacing against the plane); and a
//! lattice with a row of sites on the plane is symmetric but cannot be cut there.

use super::mirror;
use super::{Images, AXES};
use crate::scene::{geometry, Body, Scene, SymmetryPlane};
use std::collections::HashMap;

/// A mirrored site matches a site within this fraction of the spacing: round-off of lattice
/// coordinates is ~1e-16 relative to them, a lattice-phase error is at least dx/4 (an odd site
/// count against an even one shifts the sites by dx/2).
pub const LATTICE_TOLERANCE: f64 = 1e-6;

/// Why the lattice does not confirm the plane.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// The particles (or a boundary's particles) do not map onto themselves.
    Asymmetric(String),
    /// They do, but some sites lie on the plane: a reduced model cannot keep half of them.
    Irreducible(String),
}

/// The key grid of a body's sites: half its finest spacing. Under refined zones (docs/theory.md
/// (27.3)) every site of every lattice of the body lies a whole number of half fine spacings
/// from every other (fine sites dx_f apart, a coarse site ½(n + 1) dx_f from the fine ones
/// beside it), and two distinct sites are at least dx_f apart on some axis, so the keys are
/// whole numbers and distinct; with one lattice it is the lattice itself at double density.
pub(super) fn key_grid(body: &Body) -> f64 {
    0.5 * body.refine.iter().map(|z| z.spacing).fold(body.spacing, f64::min)
}

/// The sites of a body's lattices by their coordinates in steps of [`key_grid`] from their
/// lowest corner.
pub(super) struct SiteIndex {
    origin: [f64; 3],
    spacing: f64,
    sites: HashMap<[i64; 3], usize>,
}

impl SiteIndex {
    pub(super) fn new(points: &[[f64; 3]], spacing: f64, dim: usize) -> Self {
        let (origin, _) = geometry::points_bounding_box(points, dim);
        let mut index = SiteIndex { origin, spacing, sites: HashMap::with_capacity(points.len()) };
        for (i, p) in points.iter().enumerate() {
            let key = index.key(p);
            index.sites.insert(key, i);
        }
        index
    }
    fn key(&self, p: &[f64; 3]) -> [i64; 3] {
        let mut k = [0i64; 3];
        for a in 0..3 {
            k[a] = ((p[a] - self.origin[a]) / self.spacing).round() as i64;
        }
        k
    }
    /// The index of the site within [`LATTICE_TOLERANCE`]·dx of `q` (every component), if any.
    pub(super) fn find(&self, points: &[[f64; 3]], q: &[f64; 3]) -> Option<usize> {
        let i = *self.sites.get(&self.key(q))?;
        let tol = LATTICE_TOLERANCE * self.spacing;
        (0..3).all(|a| (points[i][a] - q[a]).abs() <= tol).then_some(i)
    }
}

fn point_str(p: &[f64; 3], dim: usize) -> String {
    let c: Vec<String> = p[..dim].iter().map(|x| format!("{x:.6e}")).collect();
    format!("({}) m", c.join(", "))
}

/// Confirms the description test of `plane` on the lattices (28.4).
pub fn confirm(scene: &Scene, plane: &SymmetryPlane, images: &Images) -> Result<(), Fault> {
    let dim = scene.dimension;
    let lattices: Vec<Vec<[f64; 3]>> = scene.bodies.iter().map(|b| b.particles(dim)).collect();
    let indices: Vec<SiteIndex> = scene.bodies.iter().zip(&lattices).map(|(b, p)| SiteIndex::new(p, key_grid(b), dim)).collect();
    // The image of each particle: (28.4) as a map from body i's sites onto body images[i]'s.
    let mut maps: Vec<Vec<usize>> = Vec::with_capacity(lattices.len());
    for (i, b) in scene.bodies.iter().enumerate() {
        let j = images.bodies[i];
        let mut map = Vec::with_capacity(lattices[i].len());
        for p in &lattices[i] {
            let q = mirror::point(p, plane);
            match indices[j].find(&lattices[j], &q) {
                Some(k) => map.push(k),
                None => {
                    return Err(Fault::Asymmetric(format!(
                        "the lattice is not: the mirror image {} of body \"{}\"'s particle at {} is no particle of body \"{}\" (its sites are shifted against the plane by part of a spacing)",
                        point_str(&q, dim),
                        b.name,
                        point_str(p, dim),
                        scene.bodies[j].name
                    )))
                }
            }
        }
        maps.push(map);
    }
    for (i, bc) in scene.boundaries.iter().enumerate() {
        let j = images.boundaries[i];
        let own = geometry::select(&lattices[bc.body], &bc.region, dim);
        let target = geometry::select(&lattices[scene.boundaries[j].body], &scene.boundaries[j].region, dim);
        let mut mapped: Vec<usize> = own.iter().map(|&n| maps[bc.body][n]).collect();
        mapped.sort_unstable();
        if mapped != target {
            return Err(Fault::Asymmetric(format!(
                "the lattice is not: boundaries[{i}] selects {} particles whose mirror images are not the {} particles of boundaries[{j}] (a region face between lattice layers on one side only)",
                own.len(),
                target.len()
            )));
        }
    }
    for (b, p) in scene.bodies.iter().zip(&lattices) {
        let tol = LATTICE_TOLERANCE * b.spacing;
        let on = p.iter().filter(|x| (x[plane.axis] - plane.position).abs() <= tol).count();
        if on > 0 {
            return Err(Fault::Irreducible(format!(
                "body \"{}\" has {on} particles on the plane (an odd number of lattice sites across it along {}); a reduced model would need a lattice shifted by half a spacing, another model",
                b.name, AXES[plane.axis]
            )));
        }
    }
    Ok(())
}

/// The particles of `full` (one body's lattice) on the kept side of every plane (x_a > p).
pub fn kept(full: &[[f64; 3]], planes: &[SymmetryPlane]) -> Vec<[f64; 3]> {
    full.iter().copied().filter(|x| planes.iter().all(|pl| x[pl.axis] > pl.position)).collect()
}

/// Whether `reduced` (a reduced body's lattice) is `kept` of the full body's, site for site
/// within [`LATTICE_TOLERANCE`] of `grid` ([`key_grid`]): the reduced model keeps the full model's particles.
pub fn same_sites(reduced: &[[f64; 3]], kept: &[[f64; 3]], grid: f64, dim: usize) -> bool {
    if reduced.len() != kept.len() {
        return false;
    }
    if reduced.is_empty() {
        return true;
    }
    let index = SiteIndex::new(kept, grid, dim);
    let mut seen = vec![false; kept.len()];
    for p in reduced {
        match index.find(kept, p) {
            Some(k) if !seen[k] => seen[k] = true,
            _ => return false,
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Shape;

    /// A box lattice's kept half is found site for site; a lattice shifted by half a spacing,
    /// or missing a site, is not.
    #[test]
    fn kept_sites_and_shifts() {
        let dx = 1e-3;
        let full = geometry::fill(&Shape::Box { min: [0.0; 3], max: [0.01, 0.004, 0.0] }, dx, 2);
        let plane = SymmetryPlane { axis: 0, position: 0.005 };
        let half = kept(&full, &[plane]);
        assert_eq!(half.len(), 20);
        let cut = geometry::fill(&Shape::Box { min: [0.005, 0.0, 0.0], max: [0.01, 0.004, 0.0] }, dx, 2);
        assert!(same_sites(&cut, &half, dx, 2));
        let shifted: Vec<[f64; 3]> = cut.iter().map(|p| [p[0] + 0.5 * dx, p[1], 0.0]).collect();
        assert!(!same_sites(&shifted, &half, dx, 2));
        // Round-off far below the tolerance is accepted.
        let nudged: Vec<[f64; 3]> = cut.iter().map(|p| [p[0] * (1.0 + 1e-15), p[1], 0.0]).collect();
        assert!(same_sites(&nudged, &half, dx, 2));
        assert!(!same_sites(&cut[1..], &half, dx, 2));
    }
}
