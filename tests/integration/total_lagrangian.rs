//! The total-Lagrangian formulation (`src/total_lagrangian.rs`, docs/theory.md §12): closed-form
//! checks of its kinematics, its conservation of momentum, its symmetry-plane ghosts and its
//! independence of the thread count. The oscillating plate (tests/integration/long/oscillating_plate.rs) is its
//! accuracy test.

use crate::common;
use common::*;
use sphsolid::math::Vector;
use sphsolid::scene::{self, *};
use sphsolid::Simulation;
use std::path::Path;

fn total_lagrangian(mut scene: Scene, alpha: f64) -> Scene {
    scene.sph.formulation = Formulation::TotalLagrangian;
    scene.sph.hourglass_control = alpha;
    scene
}

/// Worst relative error of L against an imposed affine field v = A x + b over all particles.
fn affine_error<const D: usize>(sim: &mut Simulation<D>) -> f64 {
    let (a, b) = affine_field::<D>();
    for i in 0..sim.n_real() {
        let x = sim.particles().position[i];
        sim.state.particles.velocity[i] = a * x + b;
    }
    sim.compute_velocity_gradient();
    (0..sim.n_real()).map(|i| (sim.velocity_gradient()[i] - a).norm() / a.norm()).fold(0.0, f64::max)
}

/// Ḟ of an affine field is A·F and L = Ḟ F⁻¹ = A exactly, at every particle (surfaces
/// included, thanks to B₀), and still after the body has deformed: that holds only if the F
/// integrated step by step equals the F of the current positions (F is linear in x).
fn affine_check<const D: usize>() -> (f64, f64) {
    let max = [0.01, 0.008, 0.006];
    let mut scene = total_lagrangian(box_scene(D, [0.0; 3], max, 0.0005, elastic(2700.0, 70e9, 0.3)), 1.0);
    scene.sph.artificial_viscosity = Some(ArtificialViscosity { alpha: 0.2, beta: 0.0 });
    scene.bodies[0].initial_velocity = InitialVelocity::CantileverMode { amplitude: 0.001, clamp_x: 0.0, length: 0.01 };
    let mut sim = Simulation::<D>::new(&scene).unwrap();
    let initial_velocity = sim.particles().velocity.clone();
    let before = affine_error(&mut sim);
    sim.state.particles.velocity = initial_velocity;
    for _ in 0..200 {
        sim.step(f64::INFINITY).unwrap();
    }
    let moved = (0..sim.n_real()).map(|i| (sim.particles().position[i] - sim.particles().initial_position[i]).norm()).fold(0.0, f64::max);
    assert!(moved > 1e-7, "the body did not deform ({moved:e} m)");
    (before, affine_error(&mut sim))
}

#[test]
fn affine_velocity_gives_the_exact_gradient_before_and_after_deforming() {
    let (b2, a2) = affine_check::<2>();
    let (b3, a3) = affine_check::<3>();
    eprintln!("total-Lagrangian affine L: 2D {b2:.2e} (after 200 steps {a2:.2e}), 3D {b3:.2e} ({a3:.2e})");
    // Round-off of sums of ~20–60 terms of size |A|: 1e-10 as for the corrected updated sums.
    for e in [b2, a2, b3, a3] {
        assert!(e < 1e-10, "{e:e}");
    }
}

/// Pair forces (stress, hourglass, viscosity) are antisymmetric: a free body keeps its momentum.
#[test]
fn free_body_conserves_linear_momentum() {
    let mut scene = total_lagrangian(box_scene(2, [0.0; 3], [0.1, 0.02, 0.0], 0.002, elastic(1000.0, 2.0e6, 0.3975)), 1.0);
    scene.sph.artificial_viscosity = Some(ArtificialViscosity { alpha: 0.5, beta: 0.0 });
    scene.bodies[0].initial_velocity = InitialVelocity::CantileverMode { amplitude: 0.01, clamp_x: 0.0, length: 0.1 };
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let momentum =
        |s: &Simulation<2>| (0..s.n_real()).fold(Vector::<2>::zeros(), |p, i| p + s.particles().velocity[i] * s.particles().mass[i]);
    let scale: f64 = (0..sim.n_real()).map(|i| sim.particles().mass[i] * sim.particles().velocity[i].norm()).sum();
    let p0 = momentum(&sim);
    for _ in 0..2000 {
        sim.step(f64::INFINITY).unwrap();
    }
    let drift = (momentum(&sim) - p0).norm() / scale;
    eprintln!("total-Lagrangian free body: momentum drift {drift:.2e} of Σ m|v| after 2000 steps");
    assert!(drift < 1e-10, "{drift:e}");
}

fn punch(name: &str) -> Scene {
    let mut s = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap();
    s.sph.formulation = Formulation::TotalLagrangian;
    s.sph.hourglass_control = 1.0;
    s.bodies[0].spacing = 1.0e-3;
    s.boundaries[0].region.max[2] = 1.0e-3; // the bottom layer at this spacing
    s.boundaries[1].region.min[2] = 4.0e-3; // the top layer
    s
}

/// Mirror ghosts carry F (as S F S) and the PK1 factor: the quarter model of the centred punch
/// gives a quarter of the full model's force.
#[test]
fn quarter_model_matches_full_model() {
    let run = |name: &str, steps: usize| -> f64 {
        let mut sim = Simulation::<3>::new(&punch(name)).unwrap();
        for _ in 0..steps {
            sim.step(f64::INFINITY).unwrap();
        }
        sim.boundary_groups[1].reaction[2]
    };
    let full = run("punch_centred.toml", 400);
    let quarter = run("punch_centred_quarter.toml", 400);
    let rel = (4.0 * quarter - full).abs() / full.abs();
    eprintln!("total-Lagrangian centred punch after 400 steps: full {full:.4} N, 4 × quarter {:.4} N ({rel:.2e})", 4.0 * quarter);
    assert!(full.abs() > 0.0);
    // The two models sum the same pairs in a different order: round-off only.
    assert!(rel < 1e-9, "{rel:e}");
}

/// Gather loops only: one thread and two give the same bits.
#[test]
fn one_and_two_threads_give_identical_results() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut scene = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/oscillating_plate.toml")).unwrap();
            scene.bodies[0].spacing = 0.004;
            scene.sph.artificial_viscosity = Some(ArtificialViscosity { alpha: 0.1, beta: 0.0 });
            let mut sim = Simulation::<2>::new(&scene).unwrap();
            for _ in 0..300 {
                sim.step(f64::INFINITY).unwrap();
            }
            (sim.particles().position.clone(), sim.particles().stress.clone(), sim.energy_report().balance_error)
        })
    };
    let (x1, s1, e1) = run(1);
    let (x2, s2, e2) = run(2);
    assert!(x1 == x2 && s1 == s2 && e1.to_bits() == e2.to_bits(), "1 and 2 threads differ");
}
