//! The description level of symmetry detection: the mirror image of each part of a scene about a
//! plane x_a = p (docs/theory.md (28.1), (28.2)) and the test that it is a part of the scene
//! again, to a tolerance (28.3). Positions and lengths compare to [`LENGTH_TOLERANCE`] × the
//! smallest spacing; loads and coefficients to [`VALUE_TOLERANCE`] relative.

use crate::scene::geometry;
use crate::scene::{Body, Boundary, BoundaryKind, InitialVelocity, Region, Scene, Shape, SymmetryPlane, Wall, Within};

/// Positions and lengths (m) agree within this fraction of the scene's smallest spacing: the
/// tolerance the lattice itself allows a box side ([`geometry::WHOLE_SPACINGS_TOLERANCE`]),
/// far above the round-off of coordinates written in a file (~1e-16 relative) and far below
/// any change that moves a lattice site (half a spacing).
pub const LENGTH_TOLERANCE: f64 = 1e-6;

/// Loads, velocities and coefficients agree within this relative difference (they are either
/// written as the same number or differ by far more).
pub const VALUE_TOLERANCE: f64 = 1e-9;

/// The mirror map x ↦ x with x_a replaced by 2p − x_a (28.1).
pub fn point(x: &[f64; 3], plane: &SymmetryPlane) -> [f64; 3] {
    let mut y = *x;
    y[plane.axis] = 2.0 * plane.position - x[plane.axis];
    y
}

/// The image of a vector (velocity, traction, wall normal): its component a flips (28.2).
pub fn vector(v: &[f64; 3], plane: &SymmetryPlane) -> [f64; 3] {
    let mut w = *v;
    w[plane.axis] = -v[plane.axis];
    w
}

/// The comparison of two descriptions in `dim` dimensions.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Absolute tolerance on positions and lengths (m).
    pub length: f64,
    pub dim: usize,
}

impl Tolerance {
    pub fn of(scene: &Scene) -> Self {
        let dx = scene.bodies.iter().map(|b| b.spacing).fold(f64::INFINITY, f64::min);
        Tolerance { length: LENGTH_TOLERANCE * dx, dim: scene.dimension }
    }
    fn same_len(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= self.length
    }
    fn points(&self, a: &[f64; 3], b: &[f64; 3]) -> bool {
        (0..self.dim).all(|k| self.same_len(a[k], b[k]))
    }
    fn value(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= VALUE_TOLERANCE * a.abs().max(b.abs())
    }
    fn values(&self, a: &[f64; 3], b: &[f64; 3]) -> bool {
        (0..self.dim).all(|k| self.value(a[k], b[k]))
    }
}

/// The mirror image of a shape, or `None` if the scene format cannot write it (a tube or shell
/// kept on the positive side of the plane's own axis: its image is the negative half).
pub fn shape(s: &Shape, plane: &SymmetryPlane) -> Option<Shape> {
    let a = plane.axis;
    Some(match *s {
        Shape::Box { min, max } => {
            let (mut lo, mut hi) = (min, max);
            lo[a] = 2.0 * plane.position - max[a];
            hi[a] = 2.0 * plane.position - min[a];
            Shape::Box { min: lo, max: hi }
        }
        Shape::Cylinder { centre, axis, radius, length } => Shape::Cylinder { centre: point(&centre, plane), axis, radius, length },
        Shape::Sphere { centre, radius } => Shape::Sphere { centre: point(&centre, plane), radius },
        Shape::Tube { centre, axis, inner_radius, outer_radius, length, keep_positive } => {
            if keep_positive[a] {
                return None;
            }
            Shape::Tube { centre: point(&centre, plane), axis, inner_radius, outer_radius, length, keep_positive }
        }
        Shape::Shell { centre, inner_radius, outer_radius, keep_positive } => {
            if keep_positive[a] {
                return None;
            }
            Shape::Shell { centre: point(&centre, plane), inner_radius, outer_radius, keep_positive }
        }
    })
}

/// Two shapes are the same to the tolerance (2D: the x, y components only).
pub fn same_shape(s: &Shape, t: &Shape, tol: &Tolerance) -> bool {
    match (s, t) {
        (Shape::Box { min: a0, max: a1 }, Shape::Box { min: b0, max: b1 }) => tol.points(a0, b0) && tol.points(a1, b1),
        (Shape::Cylinder { centre: c, axis: x, radius: r, length: l }, Shape::Cylinder { centre: d, axis: y, radius: q, length: m }) => {
            x == y && tol.points(c, d) && tol.same_len(*r, *q) && tol.same_len(*l, *m)
        }
        (Shape::Sphere { centre: c, radius: r }, Shape::Sphere { centre: d, radius: q }) => tol.points(c, d) && tol.same_len(*r, *q),
        (
            Shape::Tube { centre: c, axis: x, inner_radius: ri, outer_radius: ro, length: l, keep_positive: k },
            Shape::Tube { centre: d, axis: y, inner_radius: qi, outer_radius: qo, length: m, keep_positive: j },
        ) => x == y && k == j && tol.points(c, d) && tol.same_len(*ri, *qi) && tol.same_len(*ro, *qo) && tol.same_len(*l, *m),
        (
            Shape::Shell { centre: c, inner_radius: ri, outer_radius: ro, keep_positive: k },
            Shape::Shell { centre: d, inner_radius: qi, outer_radius: qo, keep_positive: j },
        ) => k == j && tol.points(c, d) && tol.same_len(*ri, *qi) && tol.same_len(*ro, *qo),
        _ => false,
    }
}

/// The mirror image of an initial velocity field, or `None` if it has none in the format (the
/// cantilever mode v_y(x − clamp_x) about an x plane).
fn initial_velocity(v: &InitialVelocity, plane: &SymmetryPlane) -> Option<InitialVelocity> {
    match *v {
        InitialVelocity::Uniform(u) => Some(InitialVelocity::Uniform(vector(&u, plane))),
        // v = (0, A f(x), 0): unchanged by a z mirror; a y mirror flips v_y, i.e. A.
        InitialVelocity::CantileverMode { amplitude, clamp_x, length } => match plane.axis {
            0 => None,
            1 => Some(InitialVelocity::CantileverMode { amplitude: -amplitude, clamp_x, length }),
            _ => Some(v.clone()),
        },
    }
}

fn same_initial_velocity(u: &InitialVelocity, v: &InitialVelocity, tol: &Tolerance) -> bool {
    match (u, v) {
        (InitialVelocity::Uniform(a), InitialVelocity::Uniform(b)) => tol.values(a, b),
        (
            InitialVelocity::CantileverMode { amplitude: a, clamp_x: c, length: l },
            InitialVelocity::CantileverMode { amplitude: b, clamp_x: d, length: m },
        ) => tol.value(*a, *b) && tol.same_len(*c, *d) && tol.same_len(*l, *m),
        _ => false,
    }
}

/// Why `body`'s mirror image is not `other` (same material, spacing, rigidity, shape and
/// initial velocity), or `None` if it is.
pub fn body_mismatch(body: &Body, other: &Body, plane: &SymmetryPlane, tol: &Tolerance) -> Option<&'static str> {
    let Some(image) = shape(&body.shape, plane) else { return Some("its shape is kept on one side of the plane") };
    if !same_shape(&image, &other.shape, tol) {
        return Some("shape");
    }
    if body.material != other.material || body.rigid != other.rigid || !tol.value(body.spacing, other.spacing) {
        return Some("material, spacing or rigidity");
    }
    match initial_velocity(&body.initial_velocity, plane) {
        Some(v) if same_initial_velocity(&v, &other.initial_velocity, tol) => None,
        _ => Some("initial velocity (its component along the plane's normal must flip)"),
    }
}

/// A boundary's region cut to its body's bounding box: the part that can select particles, so
/// that `[-1, 1]` and `[0, 10 mm]` on a 10 mm body are the same region.
fn effective_region(b: &Boundary, scene: &Scene) -> Region {
    let (lo, hi) = geometry::bounding_box(&scene.bodies[b.body].shape, scene.dimension);
    let mut r = b.region;
    for k in 0..scene.dimension {
        r.min[k] = r.min[k].max(lo[k]);
        r.max[k] = r.max[k].min(hi[k]);
    }
    r
}

fn mirror_within(w: &Within, plane: &SymmetryPlane) -> Within {
    Within { centre: point(&w.centre, plane), ..*w }
}

fn same_within(u: &Within, v: &Within, tol: &Tolerance) -> bool {
    // A cylinder's centre along its own axis does not matter.
    u.axis == v.axis && tol.same_len(u.radius, v.radius) && (0..tol.dim).all(|k| k == u.axis || tol.same_len(u.centre[k], v.centre[k]))
}

/// Whether boundary `j` is the mirror image of boundary `i` (on the body `image_body` that is
/// the image of i's body): same kind, ramp, mirrored region (28.3) and mirrored load (28.2).
pub fn boundary_is_image(scene: &Scene, i: usize, j: usize, image_body: usize, plane: &SymmetryPlane, tol: &Tolerance) -> bool {
    let (b, c) = (&scene.boundaries[i], &scene.boundaries[j]);
    if c.body != image_body || b.ramp != c.ramp {
        return false;
    }
    let (rb, rc) = (effective_region(b, scene), effective_region(c, scene));
    let a = plane.axis;
    let mut image = rb;
    image.min[a] = 2.0 * plane.position - rb.max[a];
    image.max[a] = 2.0 * plane.position - rb.min[a];
    if !(tol.points(&image.min, &rc.min) && tol.points(&image.max, &rc.max)) {
        return false;
    }
    match (&b.kind, &c.kind) {
        (BoundaryKind::Fixed, BoundaryKind::Fixed) => true,
        (BoundaryKind::Velocity { velocity: u, components: m }, BoundaryKind::Velocity { velocity: v, components: n }) => {
            let u = vector(u, plane);
            m == n && (0..tol.dim).all(|k| !m[k] || tol.value(u[k], v[k]))
        }
        (BoundaryKind::Traction { traction: u }, BoundaryKind::Traction { traction: v }) => tol.values(&vector(u, plane), v),
        (BoundaryKind::Pressure { pressure: p, within: w }, BoundaryKind::Pressure { pressure: q, within: x }) => {
            tol.value(*p, *q)
                && match (w, x) {
                    (None, None) => true,
                    (Some(w), Some(x)) => same_within(&mirror_within(w, plane), x, tol),
                    _ => false,
                }
        }
        _ => false,
    }
}

/// Whether the mirror image of wall `w` is one of `walls` (the same plane, normal and µ).
pub fn wall_has_image(w: &Wall, walls: &[Wall], plane: &SymmetryPlane, tol: &Tolerance) -> bool {
    let (p, n) = (point(&w.point, plane), vector(&w.normal, plane));
    walls.iter().any(|v| {
        let offset: f64 = (0..tol.dim).map(|k| (v.point[k] - p[k]) * n[k]).sum();
        (0..tol.dim).all(|k| (v.normal[k] - n[k]).abs() <= VALUE_TOLERANCE)
            && offset.abs() <= tol.length
            && tol.value(v.friction, w.friction)
    })
}
