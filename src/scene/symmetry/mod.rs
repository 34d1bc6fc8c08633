//! Symmetry found for the user (docs/theory.md §28): the planes x_a = p (normal along x, y or z)
//! about which a whole validated [`Scene`] is mirror-symmetric, and the reduced model that keeps
//! the positive side of them with `[[symmetry]]` planes.
//!
//! A plane is a symmetry if every part that acts on the physics mirrors into a part of the scene
//! ([`mirror`]): each body into itself or an identical body (shape, material, spacing,
//! rigidity, initial velocity with its normal component flipped), each boundary into a boundary
//! of the same kind and ramp on the image body with the mirrored region and load (velocity and
//! traction components along the normal flip, pressure is a scalar), each wall into a wall, each
//! existing symmetry plane into itself. The contact settings are scene-wide and mirror into
//! themselves; probes are outputs, not required to be symmetric (a reduced model mirrors those
//! on the removed side onto the kept side). The description test is then confirmed on the
//! particle lattice ([`lattice`]): the mirrored lattice and boundary sets map onto themselves
//! to round-off, which also catches lattice-phase problems (a row of sites on the plane).
//!
//! Only one plane per axis can be a symmetry of a bounded scene (two parallel mirror planes
//! would make it periodic), and it must be the mid-plane of the bodies' union: that is the only
//! candidate tested per axis. [`reduce`] writes the reduced scene file.

pub mod lattice;
pub mod mirror;
pub mod reduce;

use super::{Scene, SymmetryPlane};
use mirror::Tolerance;

/// Axis names for messages.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// "x = 0.005 m": the position to 12 significant digits (a midpoint such as 0.00125000000000000002
/// of written coordinates reads as written).
pub fn plane_name(plane: &SymmetryPlane) -> String {
    let p: f64 = format!("{:.11e}", plane.position).parse().unwrap_or(plane.position);
    format!("{} = {} m", AXES[plane.axis], p)
}

/// What the test found for the candidate plane of one axis.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The scene is symmetric about the plane and the reduced model keeps the same lattice on
    /// the kept side: `sphsolid reduce` can cut it.
    Reducible,
    /// The scene is symmetric, but no reduced model reproduces the full one exactly (why).
    SymmetricOnly(String),
    /// The scene is not symmetric about the plane (the first part that breaks it).
    NotSymmetric(String),
    /// The scene already has a `[[symmetry]]` plane on this axis (it is already reduced there).
    Existing,
}

/// The candidate plane of one axis and what was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    pub plane: SymmetryPlane,
    pub outcome: Outcome,
}

impl Detection {
    pub fn is_symmetric(&self) -> bool {
        matches!(self.outcome, Outcome::Reducible | Outcome::SymmetricOnly(_))
    }
    /// One line for `sphsolid check`.
    pub fn describe(&self) -> String {
        let at = plane_name(&self.plane);
        match &self.outcome {
            Outcome::Reducible => format!("{at}: symmetric (reducible)"),
            Outcome::SymmetricOnly(why) => format!("{at}: symmetric, not reducible: {why}"),
            Outcome::NotSymmetric(why) => format!("{at}: not symmetric: {why}"),
            Outcome::Existing => format!("{at}: already a [[symmetry]] plane of the scene"),
        }
    }
}

/// The candidate plane of each axis of the scene (x, y; and z in 3D) and whether the scene is
/// symmetric about it, reducible there, or already reduced there.
pub fn detect(scene: &Scene) -> Vec<Detection> {
    (0..scene.dimension).map(|axis| detect_axis(scene, axis)).collect()
}

/// The planes of [`detect`] that `sphsolid reduce` can cut.
pub fn reducible_planes(detections: &[Detection]) -> Vec<SymmetryPlane> {
    detections.iter().filter(|d| d.outcome == Outcome::Reducible).map(|d| d.plane).collect()
}

fn detect_axis(scene: &Scene, axis: usize) -> Detection {
    if let Some(existing) = scene.symmetry.iter().find(|s| s.axis == axis) {
        return Detection { plane: *existing, outcome: Outcome::Existing };
    }
    // The mid-plane of the union of the bodies' bounding boxes (the only candidate).
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for b in &scene.bodies {
        let (l, h) = super::geometry::bounding_box(&b.shape, scene.dimension);
        lo = lo.min(l[axis]);
        hi = hi.max(h[axis]);
    }
    let plane = SymmetryPlane { axis, position: 0.5 * (lo + hi) };
    let outcome = match description(scene, &plane) {
        Err(why) => Outcome::NotSymmetric(why),
        Ok(images) => match lattice::confirm(scene, &plane, &images) {
            Err(lattice::Fault::Asymmetric(why)) => Outcome::NotSymmetric(why),
            Err(lattice::Fault::Irreducible(why)) => Outcome::SymmetricOnly(why),
            Ok(()) => match twin_bodies(scene, &images.bodies) {
                Some(why) => Outcome::SymmetricOnly(why),
                None => match reduce::unsupported_cut(scene, &plane) {
                    Some(why) => Outcome::SymmetricOnly(why),
                    None => Outcome::Reducible,
                },
            },
        },
    };
    Detection { plane, outcome }
}

/// The image of each body and each boundary under the mirror (indices into the scene).
#[derive(Clone, Debug)]
pub struct Images {
    pub bodies: Vec<usize>,
    pub boundaries: Vec<usize>,
}

/// The description test (28.3): every body, boundary, wall and existing plane has a mirror
/// image in the scene; `Err` names the first part that has none.
pub fn description(scene: &Scene, plane: &SymmetryPlane) -> Result<Images, String> {
    let tol = Tolerance::of(scene);
    let mut bodies = Vec::with_capacity(scene.bodies.len());
    for (i, b) in scene.bodies.iter().enumerate() {
        // Itself first: the usual case, and a twin only if it is not its own image.
        let image =
            std::iter::once(i).chain(0..scene.bodies.len()).find(|&j| mirror::body_mismatch(b, &scene.bodies[j], plane, &tol).is_none());
        match image {
            Some(j) => bodies.push(j),
            None => {
                let why = mirror::body_mismatch(b, b, plane, &tol).unwrap_or("shape");
                return Err(format!("body \"{}\" mirrors into no body of the scene (not itself: {why})", b.name));
            }
        }
    }
    let mut boundaries = Vec::with_capacity(scene.boundaries.len());
    for (i, b) in scene.boundaries.iter().enumerate() {
        let image = std::iter::once(i)
            .chain(0..scene.boundaries.len())
            .find(|&j| mirror::boundary_is_image(scene, i, j, bodies[b.body], plane, &tol));
        match image {
            Some(j) => boundaries.push(j),
            None => {
                return Err(format!(
                    "boundaries[{i}] (body \"{}\") mirrors into no boundary: its region or its load (components along the normal flip) differ from every boundary's",
                    scene.bodies[b.body].name
                ))
            }
        }
    }
    if let Some(i) = scene.walls.iter().position(|w| !mirror::wall_has_image(w, &scene.walls, plane, &tol)) {
        return Err(format!("walls[{i}] mirrors into no wall"));
    }
    // Existing planes lie on other axes (detect_axis stops at one on this axis): each is its
    // own image.
    Ok(Images { bodies, boundaries })
}

/// A body whose image is another body: the reduced model's mirror ghosts would be of the same
/// body, joined to it through the SPH sums, where the full model has two bodies in contact.
fn twin_bodies(scene: &Scene, images: &[usize]) -> Option<String> {
    let i = images.iter().enumerate().position(|(i, &j)| i != j)?;
    Some(format!(
        "bodies \"{}\" and \"{}\" are mirror images of each other: a reduced model would join them through the plane's mirror particles where the full model has contact between two bodies",
        scene.bodies[i].name, scene.bodies[images[i]].name
    ))
}

/// The lines `sphsolid check` prints: each axis's candidate plane and outcome, then the
/// reduced model by every reducible plane with its particle count (`text` is the scene file's).
pub fn check_lines(scene: &Scene, text: &str) -> Vec<String> {
    let detections = detect(scene);
    let mut lines = vec!["symmetry (docs/theory.md §28; probes need not be symmetric):".to_string()];
    lines.extend(detections.iter().map(|d| format!("  {}", d.describe())));
    let planes = reducible_planes(&detections);
    if planes.is_empty() {
        lines.push("  no reduced model: no plane can be cut".into());
        return lines;
    }
    let names: Vec<&str> = planes.iter().map(|p| AXES[p.axis]).collect();
    match reduce::reduce(text, scene, &planes, &scene.file) {
        Ok(r) => lines.push(format!(
            "  reduced model ({}, planes {}): {} particles of {}; write it with `sphsolid reduce {} -o REDUCED.toml`",
            reduce::fraction_name(planes.len()),
            names.join(", "),
            r.particles,
            r.full_particles,
            scene.file.display()
        )),
        Err(e) => lines.push(format!("  no reduced model: {e}")),
    }
    lines
}
