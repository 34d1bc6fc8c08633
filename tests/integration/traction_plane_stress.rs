//! Boundary conditions and the 2D plane-stress path (issue 2, items 2 and 7):
//!
//! - A traction p on the free end of a bar whose other end is fixed, ramped smoothly and held,
//!   with damping to settle: the axial stress in the bar's middle third is p (equilibrium), and
//!   the reaction at the fixed end balances the applied force. Tolerance 1 %: the residual
//!   dynamic oscillation after the settle time is well below that (measured below).
//! - Plane stress: a thin free bar carries a long wave at the bar speed sqrt(E/ρ) (plane strain
//!   would give sqrt(E/((1 − ν²)ρ)), 4.8 % faster for ν = 0.3); 2 % as for the P-wave test.

use crate::common;
use common::*;
use sphsolid::scene::*;
use sphsolid::Simulation;

#[test]
fn end_traction_is_carried_by_the_bar_in_equilibrium() {
    let dx = 1e-3;
    let (l, w) = (0.02, 0.004);
    let mut scene = box_scene(2, [0.0; 3], [l, w, 0.0], dx, elastic(2700.0, 68.6e9, 0.3));
    scene.plane = PlaneMode::Stress;
    scene.run.damping = 1.5e5;
    let p = 10e6;
    scene.boundaries.push(Boundary {
        kind: BoundaryKind::Fixed,
        body: 0,
        region: Region { min: [-1.0; 3], max: [dx, 1.0, 1.0] },
        ramp: Ramp::None,
    });
    scene.boundaries.push(Boundary {
        kind: BoundaryKind::Traction { traction: [p, 0.0, 0.0] },
        body: 0,
        region: Region { min: [l - dx, -1.0, -1.0], max: [1.0; 3] },
        ramp: Ramp::Smooth { duration: 2e-5 },
    });
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    while sim.time() < 1.2e-4 {
        sim.step(f64::INFINITY).unwrap();
    }
    let mid: Vec<usize> = (0..sim.n_real())
        .filter(|&i| {
            let x = sim.particles().initial_position[i][0];
            x > l / 3.0 && x < 2.0 * l / 3.0
        })
        .collect();
    let mean_sxx = mid.iter().map(|&i| sim.particles().stress[i].0[0]).sum::<f64>() / mid.len() as f64;
    let reaction = sim.boundary_groups[0].reaction[0];
    let applied = p * w; // N per metre of thickness
    let max_szz = (0..sim.n_real()).map(|i| sim.particles().stress[i].0[2].abs()).fold(0.0, f64::max);
    eprintln!(
        "traction: mean σxx {:.4e} Pa vs {p:.4e} ({:.3} %); reaction {reaction:.4e} N/m vs −{applied:.4e} ({:.3} %); max |σzz| {max_szz:.2e} Pa",
        mean_sxx,
        100.0 * relative_error(mean_sxx, p),
        100.0 * relative_error(-reaction, applied)
    );
    assert!(relative_error(mean_sxx, p) < 0.01);
    assert!(relative_error(-reaction, applied) < 0.01);
    assert!(max_szz < 1e-6 * p, "plane stress must keep σzz = 0");
}

#[test]
fn bar_wave_speed_in_plane_stress() {
    let dx = 1e-3;
    let mut scene = box_scene(2, [0.0; 3], [0.1, 0.004, 0.0], dx, elastic(2700.0, 68.6e9, 0.3));
    scene.plane = PlaneMode::Stress;
    let v0 = 0.1;
    scene.boundaries.push(Boundary {
        kind: BoundaryKind::Velocity { velocity: [-v0, 0.0, 0.0], components: [true, false, false] },
        body: 0,
        region: Region { min: [-1.0; 3], max: [dx, 1.0, 1.0] },
        ramp: Ramp::Smooth { duration: 4e-6 },
    });
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let e = *sim.material_of(0).elastic();
    let c_bar = (e.youngs_modulus / e.density).sqrt();
    let stations: Vec<usize> = [0.03, 0.07].iter().map(|&x| sim.nearest_particle(&[x, 0.0015, 0.0])).collect();
    let mut arrivals = [f64::NAN; 2];
    let mut last = [0.0; 2];
    let mut last_t = 0.0;
    while sim.time() < 0.095 / c_bar && arrivals.iter().any(|a| a.is_nan()) {
        sim.step(f64::INFINITY).unwrap();
        for k in 0..2 {
            // Mean over the cross-section's particles at the station would smooth the same way;
            // one particle suffices at this width.
            let v = -sim.particles().velocity[stations[k]][0];
            if arrivals[k].is_nan() && last[k] < 0.5 * v0 && v >= 0.5 * v0 {
                arrivals[k] = last_t + (0.5 * v0 - last[k]) / (v - last[k]) * (sim.time() - last_t);
            }
            last[k] = v;
        }
        last_t = sim.time();
    }
    let dist = sim.particles().initial_position[stations[1]][0] - sim.particles().initial_position[stations[0]][0];
    let c = dist / (arrivals[1] - arrivals[0]);
    eprintln!("plane stress bar: measured {c:.1} m/s, sqrt(E/ρ) = {c_bar:.1} m/s, error {:.3} %", 100.0 * relative_error(c, c_bar));
    assert!(relative_error(c, c_bar) < 0.02);
}
