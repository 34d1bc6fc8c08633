//! Issue 2, item 10c: the Gray–Monaghan–Swift (2001) oscillating plate, 2D plane strain
//! (docs/theory.md (19.3)–(19.4)): a cantilever L = 0.2 m, H = 0.02 m, clamped beside the free
//! span, started with the first-mode velocity. Its first period must be within 5 % of thin-plate
//! theory (T ≈ 0.254 s) at the test's resolution, and closer at half the spacing. Thin-plate theory
//! ignores shear and rotary inertia (≈ 1–2 % at H/L = 0.1) and the clamp's compliance, so 5 %
//! leaves room for those and for the SPH error; the FEM modal period of the same plate is the
//! sharper reference (reference/cantilever_modal.csv).
//!
//! Two formulations are run. The shipped scene (`scenes/oscillating_plate.toml`) uses the
//! total-Lagrangian sums (`src/total_lagrangian.rs`, h = 2 dx, hourglass α = 1): it has no tensile
//! instability, needs neither artificial stress nor viscosity, and converges to the FEM period
//! (measured +4.43 % at dx = 2 mm, +1.70 % at 1 mm against thin-plate theory; α = 0 reads
//! +4.61 % at 2 mm; h = 2.4 dx reads +5.15 % and +1.91 %). That is the test of items 10c and the
//! FEM comparison of issue 4.
//!
//! The paper's updated-Lagrangian sums need the artificial stress ε = 0.3 (and viscosity
//! α = 0.1 — without a little viscosity a short-wave mode grows after ~0.05 s at dx = 2 mm):
//! T = 0.316 s at dx = 4 mm (+24.5 %), 0.280 s at dx = 2 mm (+10.4 %) and, not run here
//! (5 min), 0.271 s at 1 mm (+6.5 %; measured by the earlier `accuracy_cost` example): the
//! convergence slows (order 1.3, then 0.7). Without the artificial stress the plate is stiffer at dx = 2 mm
//! (+5.7 %) but at dx = 1.25 mm the tensile instability grows within the first period, so it
//! stays on; the GMS term cancels up to 30 % of the tensile pair force between nearest
//! neighbours, which is what softens the plate. The test records that: the error shrinks at
//! half the spacing, and the 2 mm error is the measured 10.4 % (bound 11 %, so a regression
//! fails) — the 5 % is met by the total-Lagrangian scene, not by this one.
//!
//! The period is read from the modal velocity q̇(t) = Σ m v_y φ(x) with φ the initial mode
//! shape (`sphsolid::verification_report::period::first_period_of_initial_mode`): its zero crossings, down then up, are
//! half a period apart.

use crate::common;
use common::*;
use sphsolid::analytical::cantilever;
use sphsolid::scene::{self, *};
use sphsolid::Simulation;

/// A shipped plate scene at spacing dx.
fn shipped(file: &str, spacing: f64) -> Scene {
    let mut scene = scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(file)).unwrap();
    scene.bodies[0].spacing = spacing;
    scene
}

/// The plate with the updated-Lagrangian sums (artificial stress and a little viscosity on).
fn period(spacing: f64) -> f64 {
    let scene = shipped("oscillating_plate_updated_lagrangian.toml", spacing);
    assert_eq!(scene.sph.formulation, Formulation::UpdatedLagrangian);
    assert!(scene.sph.artificial_stress.is_some());
    measure_period(scene)
}

/// First period (s) from the modal velocity, and the energy-balance error when it is read.
fn measure_period(scene: Scene) -> f64 {
    measure(scene).0
}

fn measure(scene: Scene) -> (f64, f64) {
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let period =
        sphsolid::verification_report::period::first_period_of_initial_mode(&mut sim, 0.5).unwrap().expect("the tip did not swing back");
    (period, sim.energy_report().balance_error)
}

#[test]
fn updated_lagrangian_first_period_records_the_artificial_stress_softening() {
    let e = sphsolid::material::Elastic { density: 1000.0, youngs_modulus: 2.0e6, poisson_ratio: 0.3975 };
    let theory = cantilever::thin_plate_period(0.2, 0.02, &e);
    let coarse = period(0.004);
    let fine = period(0.002);
    let (ec, ef) = (relative_error(coarse, theory), relative_error(fine, theory));
    eprintln!(
        "oscillating plate, updated-Lagrangian + artificial stress: theory {theory:.4} s; dx = 4 mm: {coarse:.4} s ({:.2} %), dx = 2 mm: {fine:.4} s ({:.2} %)",
        100.0 * ec,
        100.0 * ef,
    );
    assert!(ef < ec, "no convergence");
    assert!(ef < 0.11, "dx = 2 mm: {:.2} % (recorded 10.4 %)", 100.0 * ef);
}

/// The shipped scene (total-Lagrangian sums, h = 2·dx, hourglass control α = 1) at spacing dx.
fn shipped_plate(spacing: f64) -> Scene {
    let scene = shipped("oscillating_plate.toml", spacing);
    assert_eq!(scene.sph.formulation, Formulation::TotalLagrangian);
    scene
}

#[test]
fn total_lagrangian_first_period_within_5_percent_and_converging_to_the_fem() {
    let e = sphsolid::material::Elastic { density: 1000.0, youngs_modulus: 2.0e6, poisson_ratio: 0.3975 };
    let theory = cantilever::thin_plate_period(0.2, 0.02, &e);
    let (coarse, balance_coarse) = measure(shipped_plate(0.002));
    let (fine, balance_fine) = measure(shipped_plate(0.001));
    let (ec, ef) = (relative_error(coarse, theory), relative_error(fine, theory));
    let fem = common::reference::Reference::load("cantilever_modal.csv");
    let fem_period = fem.header_f64("finest_period_s");
    let (ec_fem, ef_fem) = (relative_error(coarse, fem_period), relative_error(fine, fem_period));
    eprintln!(
        "oscillating plate, total-Lagrangian: theory {theory:.5} s, FEM {fem_period:.5} s; dx = 2 mm: {coarse:.5} s ({:+.2} % / FEM {:+.2} %), dx = 1 mm: {fine:.5} s ({:+.2} % / FEM {:+.2} %); energy balance {balance_coarse:.2e}, {balance_fine:.2e}",
        100.0 * (coarse / theory - 1.0),
        100.0 * (coarse / fem_period - 1.0),
        100.0 * (fine / theory - 1.0),
        100.0 * (fine / fem_period - 1.0),
    );
    // Issue 2, 10c: within 5 % of thin-plate theory at the test's resolution (dx = 2 mm, ten
    // particles through the thickness), and closer at half the spacing.
    assert!(ec < 0.05, "dx = 2 mm: {:.2} % from thin-plate theory", 100.0 * ec);
    assert!(ef < ec, "no convergence");
    // Issue 4: within 3 % of the scikit-fem modal period of the same plate at dx = 1 mm.
    assert!(ef_fem < 0.03, "dx = 1 mm: {:.2} % from the FEM", 100.0 * ef_fem);
    assert!(ef_fem < ec_fem);
    // The hourglass forces are booked as numerical work (with the end-of-kick velocity), so the
    // energy balance closes to time-integration error: measured 4.5e-7 / 2.3e-7 (at 0.6 s: 1.8e-6); 1e-4
    // leaves room for the finer run without hiding a missed work term (which shows as 1e-3–1e-2).
    assert!(balance_coarse.abs() < 1e-4 && balance_fine.abs() < 1e-4, "{balance_coarse:e}, {balance_fine:e}");
}
