//! Issue 2, item 10a: an affine velocity field v = A x + b has the velocity gradient A. With the
//! Bonet–Lok correction the SPH gradient reproduces it at every particle (to round-off:
//! 1e-10 relative).
//!
//! Without the correction the difference-form sum gives L = A·M with
//! M = Σ_J V_J (x_J − x_I) ⊗ ∇_I W_IJ. In the interior of a regular lattice M is isotropic,
//! M = c·I, but c is the *discrete* second kernel moment, not 1: measured 1 − c = 0.92 % (2D)
//! and 1.83 % (3D) for the cubic spline at h = 2.4 dx. So the uncorrected interior gradient is
//! exact only up to that lattice moment (the 1e-10 of the issue is not reachable without the
//! correction); the test checks that the interior error is that same constant at every interior
//! particle (to 1e-10 — i.e. nothing but the moment), below 2 %, and that surface particles
//! are far off (the boundary deficiency the correction removes).

use crate::common;
use common::*;
use sphsolid::Simulation;

fn check<const D: usize>(correction: bool) -> (f64, f64, f64) {
    let max = [0.01, 0.008, 0.006];
    let mut scene = box_scene(D, [0.0; 3], max, 0.0005, elastic(2700.0, 70e9, 0.3));
    scene.sph.gradient_correction = correction;
    let mut sim = Simulation::<D>::new(&scene).unwrap();
    let (a, b) = affine_field::<D>();
    for i in 0..sim.n_real() {
        let x = sim.particles().position[i];
        sim.state.particles.velocity[i] = a * x + b;
    }
    sim.compute_velocity_gradient();
    let h = sim.kernel().support_radius;
    let (mut worst_all, mut lo, mut hi) = (0.0f64, f64::INFINITY, 0.0f64);
    for i in 0..sim.n_real() {
        let x = sim.particles().position[i];
        let err = (sim.velocity_gradient()[i] - a).norm() / a.norm();
        worst_all = worst_all.max(err);
        let interior = (0..D).all(|k| x[k] > h && x[k] < max[k] - h);
        if interior {
            lo = lo.min(err);
            hi = hi.max(err);
        }
    }
    (worst_all, lo, hi)
}

#[test]
fn corrected_gradient_is_exact_everywhere_2d_and_3d() {
    let (all2, _, _) = check::<2>(true);
    let (all3, _, _) = check::<3>(true);
    eprintln!("corrected: worst relative error 2D {all2:.2e}, 3D {all3:.2e}");
    assert!(all2 < 1e-10 && all3 < 1e-10, "2D {all2:e}, 3D {all3:e}");
}

#[test]
fn uncorrected_gradient_is_the_lattice_moment_in_the_interior() {
    let (all2, lo2, hi2) = check::<2>(false);
    let (all3, lo3, hi3) = check::<3>(false);
    eprintln!("uncorrected: interior 2D {lo2:.4e}..{hi2:.4e}, 3D {lo3:.4e}..{hi3:.4e}; worst (surface) 2D {all2:.2e} 3D {all3:.2e}");
    assert!(hi2 - lo2 < 1e-10 && hi3 - lo3 < 1e-10, "interior error not uniform: 2D {lo2:e}..{hi2:e}, 3D {lo3:e}..{hi3:e}");
    assert!(hi2 < 0.02 && hi3 < 0.02, "2D {hi2:e}, 3D {hi3:e}");
    // The boundary deficiency the correction exists for: surface particles are visibly off.
    assert!(all2 > 1e-2 && all3 > 1e-2);
}
