//! Issue 2, item 10b: a longitudinal wave in a laterally confined column travels at the
//! P-wave speed c = sqrt((λ + 2G)/ρ). The column is 2D plane strain between two symmetry
//! planes (so the strain is uniaxial); its end x = 0 is pushed with a smooth velocity ramp.
//! The speed is measured from the arrival of half the driven velocity at two stations 40 mm
//! apart, so start-up and the ramp shape cancel. Tolerance 2 % (issue), about the dispersion
//! of the front at 100 particles per 0.1 m with h = 2.4 dx.

use crate::common;
use common::*;
use sphsolid::scene::{Boundary, BoundaryKind, Ramp, Region, SymmetryPlane};
use sphsolid::Simulation;

fn arrival(times: &[f64], v: &[f64], level: f64) -> f64 {
    for k in 1..v.len() {
        if v[k - 1] < level && v[k] >= level {
            return times[k - 1] + (level - v[k - 1]) / (v[k] - v[k - 1]) * (times[k] - times[k - 1]);
        }
    }
    panic!("front never arrived");
}

fn measured_speed<const D: usize>() -> (f64, f64) {
    let dx = 1e-3;
    let w = 8.0 * dx;
    let mut max = [0.1, w, w];
    if D == 2 {
        max[2] = 0.0;
    }
    let mut scene = box_scene(D, [0.0; 3], max, dx, elastic(2700.0, 68.6e9, 0.3));
    let v0 = 0.1;
    scene.boundaries.push(Boundary {
        kind: BoundaryKind::Velocity { velocity: [-v0, 0.0, 0.0], components: [true, false, false] },
        body: 0,
        region: Region { min: [-1.0; 3], max: [dx, 1.0, 1.0] },
        ramp: Ramp::Smooth { duration: 2e-6 },
    });
    for axis in 1..D {
        scene.symmetry.push(SymmetryPlane { axis, position: 0.0 });
        scene.symmetry.push(SymmetryPlane { axis, position: w });
    }
    let mut sim = Simulation::<D>::new(&scene).unwrap();
    let e = *sim.material_of(0).elastic();
    let mut p1 = [0.03, 0.5 * w, 0.5 * w];
    let mut p2 = [0.07, 0.5 * w, 0.5 * w];
    if D == 2 {
        p1[2] = 0.0;
        p2[2] = 0.0;
    }
    let (i1, i2) = (sim.nearest_particle(&p1), sim.nearest_particle(&p2));
    let (mut t, mut v1, mut v2) = (vec![0.0], vec![0.0], vec![0.0]);
    while sim.time() < 0.09 / e.sound_speed() {
        sim.step(f64::INFINITY).unwrap();
        t.push(sim.time());
        v1.push(-sim.particles().velocity[i1][0]);
        v2.push(-sim.particles().velocity[i2][0]);
    }
    let dist = sim.particles().initial_position[i2][0] - sim.particles().initial_position[i1][0];
    let c = dist / (arrival(&t, &v2, 0.5 * v0) - arrival(&t, &v1, 0.5 * v0));
    (c, e.sound_speed())
}

#[test]
fn p_wave_speed_in_a_confined_column_2d() {
    let (c, exact) = measured_speed::<2>();
    eprintln!("2D: measured {c:.1} m/s, sqrt((λ+2G)/ρ) = {exact:.1} m/s, error {:.3} %", 100.0 * relative_error(c, exact));
    assert!(relative_error(c, exact) < 0.02);
}

#[test]
fn p_wave_speed_in_a_confined_column_3d() {
    let (c, exact) = measured_speed::<3>();
    eprintln!("3D: measured {c:.1} m/s, sqrt((λ+2G)/ρ) = {exact:.1} m/s, error {:.3} %", 100.0 * relative_error(c, exact));
    assert!(relative_error(c, exact) < 0.02);
}
