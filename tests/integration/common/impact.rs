//! The bar impact of tests/integration/walls.rs and tests/integration/long/contact_friction.rs: a plastic aluminium bar
//! 10 × 20 mm (plane strain, power hardening of the paper's scenes) at 100 m/s onto y = 0, as
//! the half model x ≥ 0; what stops it (a symmetry plane, a wall, a body) each test adds.

use super::box_scene;
use sphsolid::material::{Elastic, Hardening, Material, PlasticIntegrator, VonMises};
use sphsolid::scene::*;
use sphsolid::Simulation;

/// The bar at spacing `dx` (m), body 0, its bottom layer half a spacing above y = 0.
pub fn bar(dx: f64) -> Scene {
    let alu = Material::VonMises(VonMises {
        elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
        yield_stress: 100e6,
        hardening: Hardening::Power { c: 0.002, n: 10.0 },
        integrator: PlasticIntegrator::RadialReturn,
        failure_strain: f64::INFINITY,
    });
    let mut s = box_scene(2, [0.0; 3], [0.01, 0.02, 0.0], dx, alu);
    s.bodies[0].initial_velocity = InitialVelocity::Uniform([0.0, -100.0, 0.0]);
    s.sph.artificial_viscosity = Some(ArtificialViscosity { alpha: 1.0, beta: 2.0 });
    s.symmetry.push(SymmetryPlane { axis: 0, position: 0.0 });
    s
}

/// The foot half-width (m) after 30 µs: the largest x of the bar's layer that started at the
/// bottom.
pub fn foot(s: &Scene, dx: f64) -> f64 {
    let mut sim = Simulation::<2>::new(s).unwrap();
    while sim.time() < 3e-5 {
        sim.step(3e-5 - sim.time()).unwrap();
    }
    let p = sim.particles();
    (0..sim.n_real()).filter(|&i| p.body[i] == 0 && p.initial_position[i][1] < dx).map(|i| p.position[i][0]).fold(0.0, f64::max)
}
