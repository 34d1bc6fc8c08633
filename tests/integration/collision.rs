//! Issue 2, item 10d: two free elastic bodies collide through the penalty contact. Every pair
//! force is computed with the same expression from each side (x_JI = −x_IJ exactly in floating
//! point), so the total linear momentum is conserved to round-off: 1e-10 relative to Σ m|v|.
//! The contact is conservative and nothing dissipates, so the energy balance
//! (kinetic + strain + contact − external work) must close; the leapfrog's O(Δt²) error and
//! the SPH stress-power consistency allow under 1 % (issue).

use crate::common;
use common::*;
use sphsolid::scene::*;
use sphsolid::Simulation;

fn collide<const D: usize>(contact: ContactModel) -> (f64, f64, f64) {
    let dx = 1e-3;
    let z = if D == 3 { 0.004 } else { 0.0 };
    let mut scene = box_scene(D, [0.0, 0.0, 0.0], [0.01, 0.006, z], dx, elastic(2700.0, 68.6e9, 0.3));
    scene.contact.model = contact;
    let mut second = scene.bodies[0].clone();
    second.name = "b2".into();
    // A gap of one spacing between surfaces and a lateral offset, so the impact is oblique.
    second.shape = Shape::Box { min: [0.011 + dx, 0.002, 0.0], max: [0.017 + dx, 0.008, z] };
    second.initial_velocity = InitialVelocity::Uniform([-20.0, 3.0, 0.0]);
    scene.bodies[0].initial_velocity = InitialVelocity::Uniform([20.0, 0.0, 0.0]);
    scene.bodies.push(second);
    let mut sim = Simulation::<D>::new(&scene).unwrap();
    let momentum = |sim: &Simulation<D>| {
        let mut p = sphsolid::math::Vector::<D>::zeros();
        for i in 0..sim.n_real() {
            p += sim.particles().velocity[i] * sim.particles().mass[i];
        }
        p
    };
    let scale: f64 = (0..sim.n_real()).map(|i| sim.particles().mass[i] * sim.particles().velocity[i].norm()).sum();
    let p0 = momentum(&sim);
    let mut worst_balance = 0.0f64;
    let mut peak_contact = 0.0f64;
    // Long enough for approach (gap 2 mm... at 40 m/s closing: 25 µs), contact and separation.
    while sim.time() < 60e-6 {
        sim.step(f64::INFINITY).unwrap();
        if sim.steps().is_multiple_of(20) {
            let r = sim.energy_report();
            worst_balance = worst_balance.max(r.balance_error.abs());
            peak_contact = peak_contact.max(r.contact_energy + r.strain_energy);
        }
    }
    let dp = (momentum(&sim) - p0).norm() / scale;
    (dp, worst_balance, peak_contact)
}

#[test]
fn momentum_and_energy_are_conserved_in_an_oblique_impact_2d() {
    let (dp, balance, peak) = collide::<2>(ContactModel::Penalty);
    eprintln!("2D: momentum drift {dp:.2e}, worst energy balance error {:.3} %, peak strain+contact {peak:.3e} J/m", 100.0 * balance);
    assert!(peak > 0.0, "the bodies never met");
    assert!(dp < 1e-10);
    assert!(balance < 0.01);
}

#[test]
fn momentum_and_energy_are_conserved_in_an_oblique_impact_3d() {
    let (dp, balance, peak) = collide::<3>(ContactModel::Penalty);
    eprintln!("3D: momentum drift {dp:.2e}, worst energy balance error {:.3} %, peak strain+contact {peak:.3e} J", 100.0 * balance);
    assert!(peak > 0.0, "the bodies never met");
    assert!(dp < 1e-10);
    assert!(balance < 0.01);
}
