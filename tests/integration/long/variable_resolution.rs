//! Issue 14, items 1–4: variable resolution (docs/theory.md §27). Bodies of different spacings
//! keep their own lattices' neighbour counts; across a refined zone's interface the corrected
//! gradient stays exact for an affine velocity, a P-wave passes with little reflection, and
//! momentum and energy are conserved as on one lattice.

use crate::common;
use common::*;
use sphsolid::math::Vector;
use sphsolid::scene::refine::Refine;
use sphsolid::scene::{ContactModel, InitialVelocity, Scene, Shape, SymmetryPlane};
use sphsolid::Simulation;

fn zone(min: [f64; 3], max: [f64; 3], spacing: f64) -> Refine {
    Refine { min, max, spacing }
}

/// `two_blocks_2d` as shipped, and with the left block at 1/10 of its spacing.
fn two_blocks(ratio: f64) -> Scene {
    let mut s = sphsolid::scene::load(&shipped_scene_path("two_blocks_2d.toml")).unwrap();
    s.bodies[0].spacing /= ratio;
    s
}

/// Item 1: the fine body has the neighbours of its own lattice. Before per-particle h it had
/// those of the coarse body's h: 1563 at 10:1 (issue 14). The bound 20 % is the issue's.
#[test]
fn a_fine_body_among_coarse_ones_keeps_its_own_neighbour_count() {
    // The uniform lattice: both blocks at the fine spacing (the same surface-to-volume share).
    let mut both = two_blocks(10.0);
    both.bodies[1].spacing = both.bodies[0].spacing;
    let uniform = Simulation::<2>::new(&both).unwrap().mean_neighbours();
    let sim = Simulation::<2>::new(&two_blocks(10.0)).unwrap();
    let mixed = sim.mean_neighbours();
    eprintln!("two_blocks_2d mean SPH neighbours: uniform {uniform:.2}, left block at 1/10 spacing {mixed:.2}");
    assert!((mixed / uniform - 1.0).abs() <= 0.2, "mean neighbours {mixed:.2} vs uniform {uniform:.2}");
}

/// The body of the transition tests: a box at `dx` with a centred zone at `dx / ratio`.
fn refined_box(dim: usize, dx: f64, ratio: f64) -> Scene {
    let z = if dim == 3 { 0.004 } else { 0.0 };
    let mut s = box_scene(dim, [0.0; 3], [0.008, 0.004, z], dx, elastic(2700.0, 70e9, 0.3));
    let zmax = if dim == 3 { 0.003 } else { 0.0 };
    s.bodies[0].refine = vec![zone([0.002, 0.001, 0.001], [0.006, 0.003, zmax], dx / ratio)];
    s
}

/// Item 3: v = A x + b gives L = A at every particle, across the 2:1 and 4:1 interfaces (h
/// jumping there, and graded as in (27.8)) and at the surface, with the Bonet–Lok correction
/// (the correction restores linear consistency for any particle set, so round-off is the bound:
/// 1e-10 relative, as on one lattice).
#[test]
fn affine_velocity_gives_the_exact_gradient_across_2_to_1_and_4_to_1_interfaces() {
    fn worst<const D: usize>(ratio: f64, graded: bool) -> f64 {
        let mut scene = refined_box(D, 0.5e-3, ratio);
        scene.sph.graded_support = graded;
        let mut sim = Simulation::<D>::new(&scene).unwrap();
        let (a, b) = affine_field::<D>();
        for i in 0..sim.n_real() {
            let x = sim.particles().position[i];
            sim.state.particles.velocity[i] = a * x + b;
        }
        sim.compute_velocity_gradient();
        (0..sim.n_real()).map(|i| (sim.velocity_gradient()[i] - a).norm() / a.norm()).fold(0.0, f64::max)
    }
    for (ratio, graded) in [(2.0, false), (4.0, false), (2.0, true), (4.0, true)] {
        let (e2, e3) = (worst::<2>(ratio, graded), worst::<3>(ratio, graded));
        eprintln!("{ratio}:1 interface (graded h: {graded}): worst relative error of L, 2D {e2:.2e}, 3D {e3:.2e}");
        assert!(e2 < 1e-10 && e3 < 1e-10, "{ratio}:1, graded {graded}: 2D {e2:e}, 3D {e3:e}");
    }
}

fn momentum<const D: usize>(sim: &Simulation<D>) -> (Vector<D>, f64) {
    let p = sim.particles();
    let mut total = Vector::<D>::zeros();
    let mut scale = 0.0;
    for i in 0..sim.n_real() {
        total += p.velocity[i] * p.mass[i];
        scale += p.mass[i] * p.velocity[i].norm();
    }
    (total, scale)
}

/// Item 3: a free refined body in a non-uniform motion: every pair force is antisymmetric
/// (h_IJ = h_JI), so the momentum stays at its initial value to round-off (1e-12 of Σ m|v| after
/// 400 steps; one lattice gives ~1e-15 per step), and nothing dissipates, so the energy balance
/// closes within 1 % as in the uniform tests (`tests/integration/collision.rs`).
#[test]
fn a_refined_body_conserves_momentum_and_energy() {
    let mut sim = Simulation::<2>::new(&refined_box(2, 0.5e-3, 2.0)).unwrap();
    for i in 0..sim.n_real() {
        let x = sim.particles().position[i];
        let v = Vector::<2>::new(5.0 * (x[1] / 0.004 * std::f64::consts::PI).sin(), 3.0 * (x[0] / 0.008 * 3.0).cos());
        sim.state.particles.velocity[i] = v;
    }
    // The energy account starts from the state set here.
    let e = sim.energy_state();
    sim.state.energy.start(&e);
    let (p0, scale) = momentum(&sim);
    let mut balance = 0.0f64;
    for k in 0..400 {
        sim.step(f64::INFINITY).unwrap();
        if k % 20 == 19 {
            balance = balance.max(sim.energy_report().balance_error.abs());
        }
    }
    let dp = (momentum(&sim).0 - p0).norm() / scale;
    eprintln!("refined body, 400 steps: momentum drift {dp:.2e} of Σ m|v|, worst energy balance error {:.3} %", 100.0 * balance);
    assert!(dp < 1e-12, "momentum drift {dp:e}");
    assert!(balance < 0.01, "energy balance error {balance}");
}

/// Item 1 and 3: bodies of spacings 1 : 1/4 collide through the penalty contact: momentum to
/// round-off (1e-10 of Σ m|v|, the bound of `tests/integration/collision.rs`) and the energy balance within
/// 1 %, as two bodies of one spacing.
#[test]
fn bodies_of_different_spacings_collide_conserving_momentum_and_energy() {
    let dx = 1e-3;
    let mut scene = box_scene(2, [0.0; 3], [0.01, 0.006, 0.0], dx, elastic(2700.0, 68.6e9, 0.3));
    scene.contact.model = ContactModel::Penalty;
    let mut second = scene.bodies[0].clone();
    second.name = "fine".into();
    second.spacing = dx / 4.0;
    second.shape = Shape::Box { min: [0.011 + dx, 0.002, 0.0], max: [0.017 + dx, 0.008, 0.0] };
    second.initial_velocity = InitialVelocity::Uniform([-20.0, 3.0, 0.0]);
    scene.bodies[0].initial_velocity = InitialVelocity::Uniform([20.0, 0.0, 0.0]);
    scene.bodies.push(second);
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let (p0, scale) = momentum(&sim);
    let (mut balance, mut peak) = (0.0f64, 0.0f64);
    while sim.time() < 60e-6 {
        sim.step(f64::INFINITY).unwrap();
        if sim.steps().is_multiple_of(20) {
            let r = sim.energy_report();
            balance = balance.max(r.balance_error.abs());
            peak = peak.max(r.contact_energy + r.strain_energy);
        }
    }
    let dp = (momentum(&sim).0 - p0).norm() / scale;
    eprintln!(
        "1 : 1/4 collision: momentum drift {dp:.2e}, worst energy balance error {:.3} %, peak strain + contact {peak:.3e} J/m",
        100.0 * balance
    );
    assert!(peak > 0.0, "the bodies never met");
    assert!(dp < 1e-10, "momentum drift {dp:e}");
    assert!(balance < 0.01, "energy balance error {balance}");
}

/// A laterally confined strip (mirror planes y = 0 and y = H): coarse x < 15 mm, and with
/// `refined` the zone x > 15 mm at half the spacing, its h graded to the coarse h near the
/// interface when `graded` (`sph.graded_support`, (27.8)).
fn strip(refined: bool, graded: bool) -> Simulation<2> {
    let dx = 0.25e-3;
    let mut s = box_scene(2, [0.0; 3], [0.03, 0.004, 0.0], dx, elastic(2700.0, 68.6e9, 0.3));
    s.symmetry = vec![SymmetryPlane { axis: 1, position: 0.0 }, SymmetryPlane { axis: 1, position: 0.004 }];
    if refined {
        s.bodies[0].refine = vec![zone([0.015, 0.0, 0.0], [0.03, 0.004, 0.0], dx / 2.0)];
    }
    s.sph.graded_support = graded;
    Simulation::<2>::new(&s).unwrap()
}

/// The mean of v_x over each lattice column x (the strip is uniform in y) of the coarse particles
/// x < 15 mm, by initial x (column keys in 0.1 µm), in order of x.
fn coarse_columns(sim: &Simulation<2>) -> Vec<(i64, f64)> {
    let mut cols: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
    let p = sim.particles();
    for i in 0..sim.n_real() {
        let x = p.initial_position[i][0];
        if x < 15e-3 {
            let c = cols.entry((x * 1e7).round() as i64).or_insert((0.0, 0));
            c.0 += p.velocity[i][0];
            c.1 += 1;
        }
    }
    cols.into_iter().map(|(k, (s, n))| (k, s / n as f64)).collect()
}

/// The largest |long-wave| and |grid-scale| parts of a column profile over the columns x < 13 mm:
/// the long-wave part is the [¼, ½, ¼] average of neighbouring columns, which removes the
/// lattice's shortest wave (k = π/dx, alternating columns) exactly and changes a wave of the
/// pulse's length w = 6 dx by less than (k dx)²/4 ≈ 0.7 %; the grid-scale part is the rest.
fn long_and_grid_parts(cols: &[(i64, f64)]) -> (f64, f64) {
    let (mut long, mut grid) = (0.0f64, 0.0f64);
    for w in cols.windows(3) {
        if w[1].0 < 130_000 {
            let f = 0.25 * w[0].1 + 0.5 * w[1].1 + 0.25 * w[2].1;
            long = long.max(f.abs());
            grid = grid.max((w[1].1 - f).abs());
        }
    }
    (long, grid)
}

/// Item 3: a right-going P-wave pulse (v = V exp(−((x − x₀)/w)²), σxx = −ρ c_p v, σyy = σzz =
/// ν/(1 − ν) σxx: uniaxial strain) crosses the 2:1 interface at x = 15 mm. The material is the
/// same on both sides, so the physical reflection is zero; what comes back is the lattices'
/// (27.5): |R| ≲ (dx/w)² for the jump in the discrete dispersion, (1/6)² = 2.8 % for w = 6 dx.
/// Measured on Δv_x = v_x(refined) − v_x(all-coarse run) averaged over each coarse column
/// x < 13 mm once the pulse has crossed, relative to V, with both runs at one fixed Δt (the
/// refined run's: the lattice's start-up tail depends on Δt, 1.2 % of V at the coarse run's own
/// step, and cancels only at the same one), split as in (27.5): the long-wave reflection (the
/// pulse's own content, the quantity (27.5) bounds) and the grid-scale packet (the k = π/dx_c
/// mode the interface's force error excites, which (27.5) does not cover). The refined run is
/// made with h jumping at the interface (the default) and with the graded h of (27.8)
/// (`sph.graded_support = true`), both measured.
#[test]
fn a_p_wave_crosses_a_2_to_1_interface_with_small_reflection() {
    let (v0, x0, w) = (0.1, 7.5e-3, 1.5e-3);
    let (e, nu, rho): (f64, f64, f64) = (68.6e9, 0.3, 2700.0);
    let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let c = (m / rho).sqrt();
    // The pulse's centre to 12.5 mm past its start: a long-wave reflection is back at ~10 mm.
    let t_end = 5e-3 / c + (15e-3 - x0) / c;
    // One Δt for both runs, below both stable steps (|v| ≤ V changes them by < 1e-4).
    let dt = 0.95 * strip(true, true).stable_time_step();
    let run = |refined: bool, graded: bool| {
        let mut sim = strip(refined, graded);
        for i in 0..sim.n_real() {
            let x = sim.particles().position[i][0];
            let v = v0 * (-((x - x0) / w).powi(2)).exp();
            sim.state.particles.velocity[i] = Vector::<2>::new(v, 0.0);
            let sxx = -rho * c * v;
            let s = &mut sim.state.particles.stress[i].0;
            s[0] = sxx;
            s[1] = nu / (1.0 - nu) * sxx;
            s[2] = nu / (1.0 - nu) * sxx;
        }
        let e = sim.energy_state();
        sim.state.energy.start(&e);
        while sim.time() < t_end {
            sim.step(dt.min(t_end - sim.time())).unwrap();
        }
        sim
    };
    let coarse = run(false, false);
    let cc = coarse_columns(&coarse);
    let reflected = |refined: &Simulation<2>| {
        let rc = coarse_columns(refined);
        assert_eq!(cc.iter().map(|c| c.0).collect::<Vec<_>>(), rc.iter().map(|c| c.0).collect::<Vec<_>>());
        let difference: Vec<(i64, f64)> = rc.iter().zip(&cc).map(|(r, c)| (r.0, r.1 - c.1)).collect();
        let (long, grid) = long_and_grid_parts(&difference);
        (long / v0, grid / v0)
    };
    let (refined, jump) = (run(true, true), run(true, false));
    let ((r_long, r_grid), (j_long, j_grid)) = (reflected(&refined), reflected(&jump));
    let (own_long, own_grid) = long_and_grid_parts(&cc);
    let p = refined.particles();
    let transmitted = (0..refined.n_real()).filter(|&i| p.initial_position[i][0] > 15e-3).map(|i| p.velocity[i][0]).fold(0.0, f64::max);
    eprintln!(
        "P-wave through 2:1, graded h: reflected long-wave |Δv|/V = {r_long:.3e}, grid-scale {r_grid:.3e} (h jumping at the \
         interface: {j_long:.3e} / {j_grid:.3e}); the coarse run's own content there {:.3e} / {:.3e}; transmitted peak v/V = {:.4} \
         (c_p = {c:.0} m/s)",
        own_long / v0,
        own_grid / v0,
        transmitted / v0
    );
    assert!(transmitted / v0 > 0.9, "the pulse did not cross: peak {transmitted}");
    // Target (27.5) on the long-wave reflection: r < (dx/w)² = 2.8 %.
    assert!(r_long < (1.0f64 / 6.0).powi(2), "long-wave reflection {r_long:.3e} above (dx/w)² = 2.8 %");
    // The grid-scale packet: no target met (missed; (27.7)). Measured (24 Dec run of this test)
    // with the graded h 6.15 % (long-wave 1.32 %), with h jumping 12.8 % (long-wave 1.81 %; the
    // same as on 21 Dec, before h_I was stored apart from dx). Each bound records its measured
    // value + 10 % of it, so a regression fails.
    assert!(j_long < (1.0f64 / 6.0).powi(2), "long-wave reflection with h jumping {j_long:.3e} above (dx/w)² = 2.8 %");
    assert!(r_grid < 0.068, "grid-scale packet {r_grid:.3e} above its recorded 6.15 % + 10 %");
    assert!(j_grid < 0.141, "grid-scale packet with h jumping {j_grid:.3e} above its recorded 12.8 % + 10 %");
}

/// (27.7): the patch test of the momentum equation across the interface. The strip in uniform
/// uniaxial strain at rest: on one lattice every particle away from the free ends feels no force
/// (reference: zero, round-off 1e-10 of σ/(ρ dx)); with the 2:1 zone the interface particles do.
/// Target zero, missed: the largest |a| ρ dx_c/σ is 0.227 with h jumping at the interface (the
/// default) and 0.0902 with the graded h of (27.8) (`sph.graded_support = true`; 24 Dec run),
/// alternating from column to column, while the net traction on the coarse side stays below 1 %
/// of σ; each bound records the measured value + 10 %, so a regression fails.
#[test]
fn a_uniform_stress_gives_forces_only_at_the_interface() {
    let sigma: f64 = 1.0e6;
    let nu = 0.3;
    let worst = |refined: bool, graded: bool| {
        let mut sim = strip(refined, graded);
        for i in 0..sim.n_real() {
            let s = &mut sim.state.particles.stress[i].0;
            s[0] = -sigma;
            s[1] = -nu / (1.0 - nu) * sigma;
            s[2] = -nu / (1.0 - nu) * sigma;
        }
        // One step short enough that nothing moves: the accelerations of this stress.
        sim.step(1e-14).unwrap();
        let p = sim.particles();
        let (mut worst, mut net) = (0.0f64, 0.0);
        for i in 0..sim.n_real() {
            let x = p.position[i][0];
            // Away from the free ends x = 0 and 30 mm by more than three kernel radii.
            if x > 2e-3 && x < 28e-3 {
                worst = worst.max(p.acceleration[i].norm() * 2700.0 * 0.25e-3 / sigma);
                if x < 15e-3 {
                    net += p.mass[i] * p.acceleration[i][0] / (0.004 * sigma);
                }
            }
        }
        (worst, net.abs())
    };
    let ((uniform, _), (refined, net), (jump, jump_net)) = (worst(false, false), worst(true, true), worst(true, false));
    eprintln!(
        "uniform stress: largest |a| ρ dx_c/σ one lattice {uniform:.2e}, 2:1 interface with graded h {refined:.3e} (net coarse-side \
         traction {net:.2e} σ), with h jumping there {jump:.3e} ({jump_net:.2e} σ)"
    );
    assert!(uniform < 1e-10, "one lattice: {uniform:e}");
    assert!(net < 0.01 && jump_net < 0.01, "net traction {net:e} σ (h jumping: {jump_net:e} σ)");
    assert!(refined < 0.099, "interface force {refined:.3e} above its recorded 0.0902 + 10 %");
    assert!(jump < 0.25, "interface force with h jumping {jump:.3e} above its recorded 0.227 + 10 %");
}
