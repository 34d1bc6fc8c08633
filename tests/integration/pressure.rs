//! Pressure boundaries (issue 15, item 5; docs/theory.md (14.7)–(14.10)), the fast tier: the
//! surface found from the particles (normals, areas, resultant), the refusal of a region
//! without surface, and the quarter ring against Lamé at two coarse spacings (the fine
//! spacing and the sphere are in tests/integration/long/lame.rs).

use crate::common;
use common::vessel::*;
use sphsolid::analytical::lame::Vessel;
use sphsolid::scene::{BoundaryKind, Region};
use sphsolid::{Error, Simulation};

/// At set-up the bore's area vectors add up to the bore's ∮ n dA = −(a, a) for the quarter
/// ring (outward normal −r̂). Tolerance 1 %: the lattice's staircase bore holds the area of
/// the circle to the lattice's volume error near a curved surface (`geometry` tests: 1.5 % for a
/// ring at 20 dx, cancelling in the sum); measured 0.12 %. The normals follow −r̂ as far as a
/// cubic lattice lets them: the bore is a staircase of faces at 0° and 90° (and, smoothed
/// over h, 45°), and a particle at a step sees the step's faces, so no normal may be off by
/// the 45° of a bare facet (bound 35°), and the area-weighted mean, which the steps' tilts
/// average in, stays under 12° (measured 25.7° worst, 8.95° mean at 20 dx across the wall).
#[test]
fn bore_surface_from_the_particles() {
    let dx = 5e-4;
    let sim = Simulation::<2>::new(&cylinder(dx)).unwrap();
    let surface = sim.pressure_surface(0);
    let p = sim.particles();
    let mut sum = [0.0; 2];
    let (mut worst, mut mean, mut area) = (0.0f64, 0.0, 0.0);
    for &(i, n, a) in &surface {
        let r = p.position[i] / p.position[i].norm();
        let angle = (-n.dot(&r)).clamp(-1.0, 1.0).acos().to_degrees();
        worst = worst.max(angle);
        mean += a * angle;
        area += a;
        sum[0] += a * n[0];
        sum[1] += a * n[1];
        // Only the bore: `within` leaves the outside's particles alone.
        assert!(p.position[i].norm() < A + 2.4 * dx + 1e-9);
    }
    mean /= area;
    eprintln!(
        "bore: {} surface particles, Σ A n = ({:.5e}, {:.5e}) m vs −a = {:.5e}; normals off −r̂: mean {mean:.2}°, worst {worst:.1}°",
        surface.len(),
        sum[0],
        sum[1],
        -A
    );
    for s in sum {
        assert!((s + A).abs() / A < 0.01);
    }
    assert!(mean < 12.0 && worst < 35.0);
}

/// A pressure region that holds no surface particle — inside the wall, or on a symmetry plane —
/// is refused at set-up, naming the boundary and its body.
#[test]
fn pressure_region_without_surface_is_refused() {
    let mut inside = cylinder(5e-4);
    inside.boundaries[0].region = Region { min: [0.0105, 0.0105, 0.0], max: [0.0115, 0.0115, 0.0] };
    if let BoundaryKind::Pressure { within, .. } = &mut inside.boundaries[0].kind {
        *within = None;
    }
    let mut plane = inside.clone();
    plane.boundaries[0].region = Region { min: [0.0, 0.0125, 0.0], max: [0.0005, 0.0175, 0.0] };
    for scene in [inside, plane] {
        match Simulation::<2>::new(&scene) {
            Err(Error::Scene { field, message, .. }) => {
                assert_eq!(field, "boundaries[0].region");
                assert!(message.contains("no surface particle") && message.contains("\"tube\""), "{message}");
            }
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("a region without surface particles was accepted"),
        }
    }
}

/// The quarter ring settles to Lamé at dx = 0.5 and 0.25 mm (20 and 40 particles across the
/// wall), and every error shrinks with the spacing: the radial and hoop stress more than 2h
/// from the surfaces (over p) and the bore layer's displacement (measured: 1.7, 4.7, 3.4 % at
/// 0.5 mm; 0.97, 1.5, 0.46 % at 0.25 mm). tests/integration/long/lame.rs checks the 3 % / 2 % targets at the
/// finest spacing, 0.125 mm.
#[test]
fn quarter_ring_converges_to_lame() {
    let l = lame(Vessel::Cylinder);
    let mut errors = Vec::new();
    for dx in [5e-4, 2.5e-4] {
        let sim = run_to_end::<2>(&cylinder(dx));
        let e = wall_errors(&layers(&sim, &l, dx), &l, dx);
        eprintln!("cylinder dx = {dx:e} m: {e:?}");
        errors.push(e);
    }
    let (c, f) = (errors[0], errors[1]);
    assert!(f.radial < c.radial && f.hoop < c.hoop && f.bore_displacement < c.bore_displacement);
}
