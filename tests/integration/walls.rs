//! Rigid walls with Coulomb friction (issue 15, item 6; docs/theory.md (14.11)–(14.13)): an
//! aluminium block (10 × 5 mm, plane strain, dx = 0.5 mm) sliding at 1 m/s along the wall
//! y = 0 under a normal load, a traction of 0.1 MPa on its top ramped over 20 µs.

use crate::common;
use common::*;
use sphsolid::scene::*;
use sphsolid::Simulation;

const L: f64 = 0.01;
const H: f64 = 0.005;
const LOAD: f64 = 1e5;

fn sliding_block(friction: f64) -> Scene {
    let dx = 5e-4;
    let mut s = box_scene(2, [0.0; 3], [L, H, 0.0], dx, elastic(2700.0, 68.6e9, 0.3));
    s.bodies[0].initial_velocity = InitialVelocity::Uniform([1.0, 0.0, 0.0]);
    s.boundaries.push(Boundary {
        kind: BoundaryKind::Traction { traction: [0.0, -LOAD, 0.0] },
        body: 0,
        region: Region { min: [-1.0, H - dx, -1.0], max: [1.0; 3] },
        ramp: Ramp::Smooth { duration: 2e-5 },
    });
    s.walls.push(Wall { point: [0.0; 3], normal: [0.0, 1.0, 0.0], friction });
    s
}

fn momentum(sim: &Simulation<2>) -> (f64, f64) {
    let p = sim.particles();
    (0..sim.n_real()).fold((0.0, 0.0), |(x, y), i| (x + p.mass[i] * p.velocity[i][0], y + p.mass[i] * p.velocity[i][1]))
}

/// µ = 0: the wall pushes along its normal only, so the tangential momentum is that of the
/// start to round-off over 200 µs (bound 1e-6 relative, the issue's), while the wall carries
/// the load (the block stays in front of it).
#[test]
fn frictionless_wall_keeps_tangential_momentum() {
    let s = sliding_block(0.0);
    let mut sim = Simulation::<2>::new(&s).unwrap();
    let (px0, _) = momentum(&sim);
    while sim.time() < 2e-4 {
        sim.step(f64::INFINITY).unwrap();
    }
    let (px, _) = momentum(&sim);
    let lowest = (0..sim.n_real()).map(|i| sim.particles().position[i][1]).fold(f64::INFINITY, f64::min);
    eprintln!("µ = 0: p_x {px:.12e} vs {px0:.12e} (relative {:.2e}); lowest particle y = {lowest:.3e} m", (px - px0).abs() / px0);
    assert!((px - px0).abs() / px0 < 1e-6);
    assert!(lowest > 0.0);
}

/// µ = 0.3: the block decelerates at a = µ N / M (N = LOAD·L, M = ρ L H) while it slides.
/// Measured from the x-momentum between 50 µs (after the ramp) and 250 µs, corrected by the
/// y-momentum change over the window (the normal force's part that went into bouncing rather
/// than balancing the load: ∫ΣF_n dt = N Δt + Δp_y). Tolerance 2 % (the issue's).
#[test]
fn coulomb_friction_decelerates_the_block() {
    let mu = 0.3;
    let s = sliding_block(mu);
    let mut sim = Simulation::<2>::new(&s).unwrap();
    while sim.time() < 5e-5 {
        sim.step(5e-5 - sim.time()).unwrap();
    }
    let (px1, py1, t1) = {
        let (x, y) = momentum(&sim);
        (x, y, sim.time())
    };
    while sim.time() < 2.5e-4 {
        sim.step(2.5e-4 - sim.time()).unwrap();
    }
    let (px2, py2) = momentum(&sim);
    let dt = sim.time() - t1;
    let m = 2700.0 * L * H;
    let n = LOAD * L;
    let a = -(px2 - px1) / (m * dt);
    let expected = mu * (n * dt + (py2 - py1)) / (m * dt);
    let coulomb = mu * n / m;
    eprintln!(
        "µ = 0.3: a = {a:.2} m/s² vs µN/M = {coulomb:.2} ({:+.3} %), with the bounce correction {expected:.2} ({:+.3} %)",
        100.0 * (a / coulomb - 1.0),
        100.0 * (a / expected - 1.0)
    );
    assert!(relative_error(a, coulomb) < 0.02);
}

/// Impact on a frictionless wall against the same impact on a symmetry plane (the exact
/// frictionless rigid wall for a body pressed onto it): a plastic aluminium bar 10 × 20 mm
/// (plane strain, dx = 0.5 mm, power hardening of the paper's scenes) at 100 m/s onto y = 0,
/// foot half-width (largest x of the layer that started at the bottom) after 30 µs. The
/// issue's target is 1 %; it is met at 0.125 mm (+0.30 %,
/// `long::contact_friction::impacts_on_a_frictionless_wall_and_rigid_slab_match_the_symmetry_plane_at_0_125_mm`),
/// not at this spacing: the penalty wall gives a foot 1.66 %
/// narrower than the symmetry plane (11.177 vs 11.366 mm). The cause, measured with variants of
/// the wall (docs/theory.md §14, "Where a frictionless wall differs from a symmetry plane"): the
/// spring's fixed rest length ½dx keeps the half-cell under the bottom layer at its initial
/// thickness, which the plane lets compress with the material, and the bottom layer's velocity
/// gradient is one-sided; completing the sums alone changes nothing (11.177 mm), a rest length
/// following F alone makes it worse (−2.04 %), both together remove the gap (−0.02 %). The
/// assertion records the measured gap (bound 2 %); `foot_gap_closes_with_the_spacing` measures
/// dx = 0.25 mm: −1.00 % (11.51 vs 11.63 mm).
#[test]
fn impact_on_a_frictionless_wall_matches_the_symmetry_plane() {
    let (r_plane, r_wall) = impact_feet(5e-4);
    assert!(relative_error(r_wall, r_plane) < 0.02);
}

/// The gap of the test above closes with the spacing: at dx = 0.25 mm the wall's foot is nearer
/// the symmetry plane's than at 0.5 mm (measured −1.004 % against −1.66 %; about 5 s). A wall
/// model whose error did not fall with the spacing would fail here. Where the 0.25 mm gap sits
/// (measured, largest x of each initial layer after 30 µs, layers 0–3 from the bottom): on the
/// symmetry plane 11.629, 11.610, 11.584, 11.556 mm (the foot flares), on the wall 11.512,
/// 11.516, 11.519, 11.514 mm (no flare): −1.0, −0.8, −0.6, −0.4 %, a boundary layer of the
/// bottom few spacings, where the wall leaves the SPH sums cut (a free surface loaded by point
/// springs) and the mirror ghosts complete them. Not the stand-off (the wall's bottom layer sits
/// at 0.128 mm against the plane's 0.107 mm, which at constant volume narrows the foot by
/// ≈ 0.1 % only) nor the stiffness (κ = 2 moves the foot by −0.14 %, away from the plane). So
/// the 1 % target is missed at 0.25 mm by 0.004 % (met at 0.125 mm, +0.30 %, in the full tier). Completing the sums alone does not close it
/// (0.5 mm: 11.177 mm with the plane's mirror images and the spring together); the images in the
/// kinematic sums with a rest length ½dx|Fᵀn| do (−0.02 % at 0.5 mm), but in the push-only form
/// tried (images switched on by contact) the sliding blocks above fail their energy balance, so
/// it is not shipped (docs/theory.md §14).
#[test]
fn foot_gap_closes_with_the_spacing() {
    let (coarse_plane, coarse_wall) = impact_feet(5e-4);
    let (fine_plane, fine_wall) = impact_feet(2.5e-4);
    assert!(relative_error(fine_wall, fine_plane) < relative_error(coarse_wall, coarse_plane));
}

/// Foot half-widths (m) of the bar's impact on a symmetry plane and on a frictionless wall.
fn impact_feet(dx: f64) -> (f64, f64) {
    let base = common::impact::bar(dx);
    let mut plane = base.clone();
    plane.symmetry.push(SymmetryPlane { axis: 1, position: 0.0 });
    let mut wall = base;
    wall.walls.push(Wall { point: [0.0; 3], normal: [0.0, 1.0, 0.0], friction: 0.0 });
    let (r_plane, r_wall) = (common::impact::foot(&plane, dx), common::impact::foot(&wall, dx));
    eprintln!(
        "dx = {dx:e} m: foot half-width: symmetry plane {:.4} mm, frictionless wall {:.4} mm ({:+.2} %)",
        r_plane * 1e3,
        r_wall * 1e3,
        100.0 * (r_wall / r_plane - 1.0)
    );
    (r_plane, r_wall)
}
