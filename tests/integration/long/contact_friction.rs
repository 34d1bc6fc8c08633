//! Coulomb friction in the penalty contact between bodies, along the surface normals (issue 15,
//! item 6; docs/theory.md (14.14)–(14.17), (19.7)): the aluminium block of tests/integration/walls.rs
//! (10 × 5 mm, plane strain, dx = 0.5 mm, 1 m/s, 0.1 MPa on its top ramped over 20 µs) sliding
//! on a rigid aluminium slab instead of a wall, and the bar impact of tests/integration/walls.rs on a rigid
//! slab instead of a symmetry plane, and at 0.125 mm on both the wall and the slab.

use crate::common;
use common::*;
use sphsolid::scene::*;
use sphsolid::Simulation;

const L: f64 = 0.01;
const H: f64 = 0.005;
const LOAD: f64 = 1e5;
const DX: f64 = 5e-4;

/// A slab of `material` under y = 0 from x = x0 to x1, `thickness` deep: body 1 of `s`.
fn add_slab(s: &mut Scene, x0: f64, x1: f64, thickness: f64, rigid: bool, spacing: f64) {
    s.bodies.push(Body {
        name: "slab".into(),
        material: 0,
        spacing,
        shape: Shape::Box { min: [x0, -thickness, 0.0], max: [x1, 0.0, 0.0] },
        rigid,
        initial_velocity: InitialVelocity::Uniform([0.0; 3]),
        refine: vec![],
    });
}

fn sliding_block(friction: f64, rigid: bool, speed: f64) -> Scene {
    let mut s = box_scene(2, [0.0; 3], [L, H, 0.0], DX, elastic(2700.0, 68.6e9, 0.3));
    s.bodies[0].initial_velocity = InitialVelocity::Uniform([speed, 0.0, 0.0]);
    s.boundaries.push(Boundary {
        kind: BoundaryKind::Traction { traction: [0.0, -LOAD, 0.0] },
        body: 0,
        region: Region { min: [-1.0, H - DX, -1.0], max: [1.0; 3] },
        ramp: Ramp::Smooth { duration: 2e-5 },
    });
    add_slab(&mut s, -0.004, L + 0.004, 0.003, rigid, DX);
    s.contact = Contact { model: ContactModel::Penalty, stiffness: 1.0, friction: Some(friction) };
    s
}

/// Momentum (x, y) of body `b` (kg m/s per metre).
fn momentum(sim: &Simulation<2>, b: u32) -> (f64, f64) {
    let p = sim.particles();
    (0..sim.n_real())
        .filter(|&i| p.body[i] == b)
        .fold((0.0, 0.0), |(x, y), i| (x + p.mass[i] * p.velocity[i][0], y + p.mass[i] * p.velocity[i][1]))
}

fn run_to(sim: &mut Simulation<2>, t: f64) {
    while sim.time() < t {
        sim.step(t - sim.time()).unwrap();
    }
}

/// µ = 0 on a rigid slab: the contact pushes along the slab's surface normal only, so the
/// block's tangential momentum is that of the start to round-off over 200 µs (bound 1e-6
/// relative, the issue's) while the slab carries the load (the block stays above it).
#[test]
fn frictionless_contact_keeps_tangential_momentum() {
    let mut sim = Simulation::<2>::new(&sliding_block(0.0, true, 1.0)).unwrap();
    let (px0, _) = momentum(&sim, 0);
    run_to(&mut sim, 2e-4);
    let (px, _) = momentum(&sim, 0);
    let p = sim.particles();
    let lowest = (0..sim.n_real()).filter(|&i| p.body[i] == 0).map(|i| p.position[i][1]).fold(f64::INFINITY, f64::min);
    eprintln!(
        "µ = 0, rigid slab: block p_x {px:.12e} vs {px0:.12e} (relative {:.2e}); lowest block particle y = {lowest:.3e} m",
        (px - px0).abs() / px0
    );
    assert!((px - px0).abs() / px0 < 1e-6);
    assert!(lowest > 0.0);
}

/// µ = 0 on an elastic slab (same material, 16 × 3 mm): every pair force is equal and opposite,
/// so the x-momentum of block and slab together is the start's to round-off (1e-12 relative);
/// the block's own changes by what the tilted normals at its two bottom corners (the bisector of
/// (14.14)) and the slab's deformation pass on: measured −2.1e-3 over 200 µs, recorded with the
/// bound 5e-3 (no target: the 1e-6 is for a rigid counterpart, the test above).
#[test]
fn frictionless_contact_between_elastic_bodies_conserves_momentum() {
    let mut sim = Simulation::<2>::new(&sliding_block(0.0, false, 1.0)).unwrap();
    let (px0, _) = momentum(&sim, 0);
    run_to(&mut sim, 2e-4);
    let ((bx, _), (sx, _)) = (momentum(&sim, 0), momentum(&sim, 1));
    eprintln!(
        "µ = 0, elastic slab: total p_x {:.3e} relative; block p_x relative change {:.3e}",
        (bx + sx - px0).abs() / px0,
        (bx - px0) / px0
    );
    assert!((bx + sx - px0).abs() / px0 < 1e-12);
    assert!((bx - px0).abs() / px0 < 5e-3);
}

/// µ = 0.3 on the rigid slab: while the block slides, friction is µ times the normal force
/// (14.16), so from the x-momentum between 50 µs (after the ramp) and 250 µs the deceleration is
/// a = µN/M (N = LOAD·L, M = ρ L H) within 2 % (the issue's), and a = µ (N Δt + Δp_y) / (M Δt)
/// with N Δt + Δp_y the normal impulse the slab actually gave, within 2 % too. Measured +0.106 %
/// and −0.008 %. Before the overlap was taken along the normal and shared along the face
/// (14.18), the block rode arcs of radius d over the slab's particles and read −9.6 % against
/// µN/M (the centripetal part of the normal force, docs/theory.md §14).
#[test]
fn coulomb_friction_between_bodies_decelerates_the_block() {
    let mu = 0.3;
    let mut sim = Simulation::<2>::new(&sliding_block(mu, true, 1.0)).unwrap();
    run_to(&mut sim, 5e-5);
    let ((px1, py1), t1) = (momentum(&sim, 0), sim.time());
    run_to(&mut sim, 2.5e-4);
    let (px2, py2) = momentum(&sim, 0);
    let dt = sim.time() - t1;
    let (m, n) = (2700.0 * L * H, LOAD * L);
    let a = -(px2 - px1) / (m * dt);
    let coulomb = mu * n / m;
    let bounce = mu * (n * dt + (py2 - py1)) / (m * dt);
    eprintln!(
        "µ = 0.3, rigid slab: a = {a:.2} m/s² vs µN/M = {coulomb:.2} ({:+.3} %), with the bounce correction {bounce:.2} ({:+.3} %)",
        100.0 * (a / coulomb - 1.0),
        100.0 * (a / bounce - 1.0)
    );
    assert!(relative_error(a, bounce) < 0.02);
    assert!(relative_error(a, coulomb) < 0.02);
}

/// The bar impact of tests/integration/walls.rs (plastic aluminium 10 × 20 mm half model, 100 m/s, foot
/// half-width after 30 µs) on a rigid slab with µ = 0 against the same impact on a symmetry
/// plane (the exact frictionless rigid wall). Target 1 % (the issue's), not met at this spacing:
/// measured −1.66 % (11.177 vs 11.366 mm), the plane wall's own gap (tests/integration/walls.rs, −1.66 % at
/// 0.5 mm, −1.004 % at 0.25 mm); met at 0.125 mm (+0.30 %, the test above). Its cause, measured on the plane wall (docs/theory.md §14): the
/// contact's fixed rest length, which holds the half-cell under the bottom layer at ½dx while the
/// symmetry plane lets it compress with the material, together with the bottom layer's one-sided
/// velocity gradient; completing the sums alone does not change the foot. With the overlap d − r
/// of (13.1) it read −0.13 %: the slab lattice's bumps, which (14.18) removes, happened to offset
/// that gap. Recorded with the bound 2 %.
#[test]
fn impact_on_a_frictionless_rigid_body_matches_the_symmetry_plane() {
    let (r_plane, r_body) = impact_feet(5e-4);
    assert!(relative_error(r_body, r_plane) < 0.02);
}

/// The 1 % for an impact with µ = 0, met at dx = 0.125 mm (12 800 particles in the half
/// bar, about 1 min of CPU per run): the bar's foot half-width after 30 µs on the frictionless
/// plane wall (tests/integration/walls.rs) and on the frictionless rigid slab, each against the
/// symmetry plane (the exact frictionless rigid wall) at the same spacing. Measured (24 Dec):
/// plane 11.834 mm, wall and slab both 11.869 mm, +0.30 %. The gap over the spacings 0.5, 0.25
/// and 0.125 mm reads −1.66, −1.00, +0.30 % for both (−0.189, −0.117, +0.035 mm): the wall's
/// boundary-layer error (docs/theory.md §14) falls with the spacing and has crossed zero here,
/// while the plane's own foot still grows with resolution (11.366, 11.629, 11.834 mm), so the
/// crossing is the two converging at their own rates, not a limit of +0.3 %. Bound: the issue's
/// 1 %, for each of the two.
#[test]
fn impacts_on_a_frictionless_wall_and_rigid_slab_match_the_symmetry_plane_at_0_125_mm() {
    let dx = 1.25e-4;
    let mut plane = common::impact::bar(dx);
    let (mut wall, mut body) = (plane.clone(), plane.clone());
    plane.symmetry.push(SymmetryPlane { axis: 1, position: 0.0 });
    wall.walls.push(Wall { point: [0.0; 3], normal: [0.0, 1.0, 0.0], friction: 0.0 });
    add_slab(&mut body, 0.0, 0.016, 0.003, true, dx);
    body.contact = Contact { model: ContactModel::Penalty, stiffness: 1.0, friction: Some(0.0) };
    let r_plane = common::impact::foot(&plane, dx);
    for (label, scene) in [("frictionless wall", &wall), ("frictionless rigid slab", &body)] {
        let r = common::impact::foot(scene, dx);
        eprintln!(
            "dx = {dx:e} m: foot half-width: symmetry plane {:.4} mm, {label} {:.4} mm ({:+.2} %)",
            r_plane * 1e3,
            r * 1e3,
            100.0 * (r / r_plane - 1.0)
        );
        assert!(relative_error(r, r_plane) < 0.01, "{label}: foot {r:e} m against the plane's {r_plane:e} m, more than 1 % apart");
    }
}

/// Foot half-widths (m) of the bar's impact on a symmetry plane and on a frictionless rigid slab.
fn impact_feet(dx: f64) -> (f64, f64) {
    let mut plane = common::impact::bar(dx);
    let mut body = plane.clone();
    plane.symmetry.push(SymmetryPlane { axis: 1, position: 0.0 });
    add_slab(&mut body, 0.0, 0.016, 0.003, true, dx);
    body.contact = Contact { model: ContactModel::Penalty, stiffness: 1.0, friction: Some(0.0) };
    let (r_plane, r_body) = (common::impact::foot(&plane, dx), common::impact::foot(&body, dx));
    eprintln!(
        "dx = {dx:e} m: foot half-width: symmetry plane {:.4} mm, frictionless rigid slab {:.4} mm ({:+.2} %)",
        r_plane * 1e3,
        r_body * 1e3,
        100.0 * (r_body / r_plane - 1.0)
    );
    (r_plane, r_body)
}
