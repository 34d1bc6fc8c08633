//! The ladder of a study: a scene rescaled to a particle spacing, every body and boundary
//! region rebuilt there.
//!
//! **Spacing.** A level's spacing h is that of the scene's finest body; every body's spacing is
//! scaled by the same factor s = h / h_scene, so bodies keep their spacing ratios. A fixed
//! `run.dt` is scaled by s too, and `run.max_steps` by 1/s.
//!
//! **Regions (the layer rule).** A boundary region bound that cuts its body is either
//! *physical* (a footprint edge: kept in place at every spacing) or a *layer selection* (the
//! fixed bottom layer, the footprint's top layer: kept at the same number of particle layers).
//! A bound is a layer selection when the region runs out through one face of the body's
//! lattice box along that axis and the slice it cuts off is a whole number k of spacings
//! thinner than the kernel's support h = `sph.support_ratio`·dx: features thinner than the
//! kernel are resolution artefacts, not geometry. It moves to the same face ∓ k·dx at the new
//! spacing — the rule `tests/integration/long/verification.rs` applies by hand to the punch's fixed bottom and
//! footprint (one layer at every spacing). Every other bound stays where it is. Each level is
//! checked to leave every boundary at least one particle.

use crate::scene::{geometry, Scene, Shape};

/// A bound moved by the layer rule (for the report): boundary, axis, which bound, layers.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerBound {
    pub boundary: usize,
    pub axis: usize,
    /// `true` for the region's max bound (a layer at the body's min face), `false` for its min.
    pub upper: bool,
    pub layers: usize,
}

/// Relative tolerance for "a whole number of spacings".
const WHOLE: f64 = 1e-6;

/// The reference spacing of a scene (m): its finest body's.
pub fn scene_spacing(scene: &Scene) -> f64 {
    scene.bodies.iter().map(|b| b.spacing).fold(f64::INFINITY, f64::min)
}

/// The lattice box of a body at spacing `dx`: particle bounding box widened by dx/2.
fn lattice_box(shape: &Shape, dx: f64, dim: usize) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = geometry::points_bounding_box(&geometry::fill(shape, dx, dim), dim);
    for k in 0..dim {
        lo[k] -= 0.5 * dx;
        hi[k] += 0.5 * dx;
    }
    (lo, hi)
}

/// The layer bounds of a scene at its own spacings (the layer rule above).
pub fn layer_bounds(scene: &Scene) -> Vec<LayerBound> {
    let d = scene.dimension;
    let mut out = Vec::new();
    for (i, b) in scene.boundaries.iter().enumerate() {
        let body = &scene.bodies[b.body];
        let dx = body.spacing;
        let (lo, hi) = lattice_box(&body.shape, dx, d);
        let thin = scene.sph.support_ratio * dx;
        for k in 0..d {
            let tol = 1e-9 * (hi[k] - lo[k]);
            let (rmin, rmax) = (b.region.min[k], b.region.max[k]);
            let whole = |t: f64| {
                let n = t / dx;
                (n.round() >= 1.0 && (n - n.round()).abs() <= WHOLE).then_some(n.round() as usize)
            };
            // A slice at the min face: region from below the face to rmax inside the body.
            if rmin <= lo[k] + tol && rmax > lo[k] + tol && rmax < hi[k] - tol && rmax - lo[k] < thin {
                if let Some(n) = whole(rmax - lo[k]) {
                    out.push(LayerBound { boundary: i, axis: k, upper: true, layers: n });
                }
            }
            // A slice at the max face.
            if rmax >= hi[k] - tol && rmin < hi[k] - tol && rmin > lo[k] + tol && hi[k] - rmin < thin {
                if let Some(n) = whole(hi[k] - rmin) {
                    out.push(LayerBound { boundary: i, axis: k, upper: false, layers: n });
                }
            }
        }
    }
    out
}

/// The scene rebuilt at spacing `h` (m; that of its finest body), with the layer bounds of
/// `layers` (from [`layer_bounds`] of the original scene) moved to the new lattice. Refuses
/// (message) a spacing at which a box body's sides are not whole numbers of spacings or a
/// boundary selects no particle.
pub fn scene_at_spacing(scene: &Scene, h: f64, layers: &[LayerBound]) -> Result<Scene, String> {
    let d = scene.dimension;
    let s = h / scene_spacing(scene);
    let mut out = scene.clone();
    for b in &mut out.bodies {
        b.spacing *= s;
        if let Shape::Box { min, max } = b.shape {
            for k in 0..d {
                let n = (max[k] - min[k]) / b.spacing;
                if (n - n.round()).abs() > WHOLE || n.round() < 1.0 {
                    return Err(format!(
                        "spacing {:.4e} m: body `{}` is {:.4e} m along {}, not a whole number of its spacing {:.4e} m (the scene's spacing divided by an integer always is)",
                        h,
                        b.name,
                        max[k] - min[k],
                        ["x", "y", "z"][k],
                        b.spacing
                    ));
                }
            }
        }
    }
    for lb in layers {
        let body = &out.bodies[out.boundaries[lb.boundary].body];
        let (lo, hi) = lattice_box(&body.shape, body.spacing, d);
        let r = &mut out.boundaries[lb.boundary].region;
        if lb.upper {
            r.max[lb.axis] = lo[lb.axis] + lb.layers as f64 * body.spacing;
        } else {
            r.min[lb.axis] = hi[lb.axis] - lb.layers as f64 * body.spacing;
        }
    }
    for (i, b) in out.boundaries.iter().enumerate() {
        let body = &out.bodies[b.body];
        if b.select(&body.particles(d), d).is_empty() {
            return Err(format!("spacing {h:.4e} m: boundaries[{i}] (on body `{}`) selects no particle", body.name));
        }
    }
    out.run.dt = scene.run.dt.map(|dt| dt * s);
    out.run.max_steps = ((scene.run.max_steps as f64) / s).ceil().min(u64::MAX as f64) as u64;
    out.name = format!("{}_dx{}", scene.name, spacing_label(h));
    Ok(out)
}

/// A file-name label of a spacing: micrometres with up to three decimals ("125um", "62.5um").
pub fn spacing_label(h: f64) -> String {
    let um = h * 1e6;
    let s = format!("{um:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}um")
}

/// Particles of a scene at spacing `h` without filling: the scene's count × s^−D (for refusing
/// a ladder before any allocation).
pub fn estimated_particles(scene: &Scene, base_particles: usize, h: f64) -> f64 {
    base_particles as f64 * (scene_spacing(scene) / h).powi(scene.dimension as i32)
}

/// Real particles of a scene (every body filled at its spacing).
pub fn particles(scene: &Scene) -> usize {
    scene.bodies.iter().map(|b| b.particles(scene.dimension).len()).sum()
}

/// The default ladder: `levels` spacings from `h0` down by the ratio `refine`.
pub fn geometric(h0: f64, levels: usize, refine: f64) -> Vec<f64> {
    (0..levels).map(|i| h0 / refine.powi(i as i32)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn punch() -> Scene {
        crate::scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/punch_centred_quarter.toml")).unwrap()
    }

    #[test]
    fn punch_layers_are_the_bottom_and_the_footprint_top() {
        let s = punch();
        let l = layer_bounds(&s);
        // Fixed: z ≤ 0.5 mm = one layer at the bottom; footprint: z ≥ 4.5 mm = one layer at the
        // top. The footprint's x, y edges (7 mm, 4 spacings in) are physical.
        assert_eq!(
            l,
            vec![LayerBound { boundary: 0, axis: 2, upper: true, layers: 1 }, LayerBound { boundary: 1, axis: 2, upper: false, layers: 1 }]
        );
    }

    #[test]
    fn rebuilt_punch_keeps_one_layer_and_the_footprint_edge() {
        let s = punch();
        let l = layer_bounds(&s);
        for &h in &[1e-3, 0.25e-3, 0.125e-3] {
            let t = scene_at_spacing(&s, h, &l).unwrap();
            let pts = t.bodies[0].particles(3);
            let n_side = (5e-3 / h).round() as usize;
            assert_eq!(pts.len(), n_side.pow(3));
            let fixed = t.boundaries[0].select(&pts, 3);
            assert_eq!(fixed.len(), n_side * n_side, "fixed bottom is one layer at h = {h}");
            let foot = t.boundaries[1].select(&pts, 3);
            let edge = (2e-3 / h).round() as usize;
            assert_eq!(foot.len(), edge * edge, "footprint is one layer of 2 × 2 mm at h = {h}");
            assert!((t.boundaries[1].region.max[0] - 7e-3).abs() < 1e-15);
        }
        assert!(scene_at_spacing(&s, 0.3e-3, &l).unwrap_err().contains("whole number"));
    }

    #[test]
    fn labels() {
        assert_eq!(spacing_label(0.125e-3), "125um");
        assert_eq!(spacing_label(62.5e-6), "62.5um");
        assert_eq!(geometric(1.0, 3, 2.0), vec![1.0, 0.5, 0.25]);
    }
}
