//! Pressure loads against Lamé's thick-walled vessels under internal pressure (issue 15, item
//! 5; docs/theory.md (14.7)–(14.10), (19.5)–(19.6)), the full tier (~7 min in all under load; not in
//! `cargo test-fast`, whose tests/integration/pressure.rs runs the ring at 0.5 and 0.25 mm). Scenes and
//! error measures in tests/integration/common/vessel.rs: stresses as |σ − Lamé|/p in the layers more than
//! 2h from both surfaces, the bore layer's mean radial displacement relative to Lamé's at the
//! same particles. Static states by damping (settled to < 0.05 %).

use crate::common;
use common::vessel::*;
use sphsolid::analytical::lame::Vessel;

/// The quarter ring (plane strain) at dx = 0.125 mm (80 particles across the wall, 15 086
/// particles): radial and hoop stress within 3 % of p through the wall, the bore's displacement
/// within 2 % — the targets (measured 0.69 %, 0.81 %, 0.013 %) — and each error below
/// the 0.25 mm level's (0.97 %, 1.5 %, 0.46 %).
#[test]
fn thick_cylinder_meets_lame() {
    let l = lame(Vessel::Cylinder);
    let mut errors = Vec::new();
    for dx in [2.5e-4, 1.25e-4] {
        let sim = run_to_end::<2>(&cylinder(dx));
        let e = wall_errors(&layers(&sim, &l, dx), &l, dx);
        eprintln!("cylinder dx = {dx:e} m, {} particles: {e:?}", sim.n_real());
        errors.push(e);
    }
    let (c, f) = (errors[0], errors[1]);
    assert!(f.radial < 0.03 && f.hoop < 0.03, "{f:?}");
    assert!(f.bore_displacement < 0.02, "{f:?}");
    assert!(f.radial < c.radial && f.hoop < c.hoop && f.bore_displacement < c.bore_displacement);
}

/// The hollow-sphere octant at dx = 1, 2/3 and 1/2 mm (10, 15 and 20 particles across the wall;
/// 3 666, 12 347 and 29 318 particles; the 0.5 mm level alone took 293 s at a load of 14 on 2
/// cores). At the finest level the radial and hoop stress of the interior layers are within 3 %
/// of p and the bore's displacement within 2 % — the targets, met: 0.52 %, 0.71 %,
/// 0.19 % (2/3 mm: 1.2 %, 1.6 %, 2.56 %; 1 mm: bore 4.3 %). The coarse levels' bore error is
/// mostly the load itself: the bore's area vectors (14.7) add up to 3.3 %, 2.5 % and 1.0 % more
/// than the octant's projected bore πa²/4 at 1, 2/3 and 1/2 mm (the staircase of a doubly curved
/// surface), close to the displacement error at 2/3 mm. The bore error shrinks level by level.
#[test]
fn hollow_sphere_against_lame() {
    let l = lame(Vessel::Sphere);
    let mut errors = Vec::new();
    for dx in [1e-3, 2.0e-3 / 3.0, 5e-4] {
        let sim = run_to_end::<3>(&sphere(dx));
        let e = wall_errors(&layers(&sim, &l, dx), &l, dx);
        eprintln!("sphere dx = {dx:e} m, {} particles: {e:?}", sim.n_real());
        errors.push(e);
    }
    let f = errors[2];
    assert!(f.radial < 0.03 && f.hoop < 0.03, "{f:?}");
    assert!(f.bore_displacement < 0.02, "{f:?}");
    assert!(errors.windows(2).all(|w| w[1].bore_displacement < w[0].bore_displacement), "{errors:?}");
}
