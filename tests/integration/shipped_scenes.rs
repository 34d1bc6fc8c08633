//! Issue 10, item 7: every shipped scene runs. Each `.toml` in `scenes/` (read from the folder,
//! so a scene added later is covered without touching this file) is loaded, set up and stepped
//! a few times; the state must stay finite and healthy and the energy balance sane. The paper's
//! hypervelocity impact is also checked with the paper's fixed Δt = 1e-6 s, which the README
//! says is refused (about 70× the stable step) and, allowed, stops with a diagnosis.
//!
//! And the README's claim for the head-on collision: the quarter model's bottom reaction × 4
//! equals the full model's to 1e-6 (relative, at every output time of the whole run).

use sphsolid::error::Error;
use sphsolid::scene::{self, BoundaryKind, Scene};
use sphsolid::Simulation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Steps per scene in the smoke test: enough for the kick–drift–kick, the stress update, the
/// contact and the boundary impulses to have acted, cheap even for bench_3d (103 823 particles).
const SMOKE_STEPS: u64 = 5;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn shipped_scene_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .expect("scenes/ exists")
        .map(|e| e.expect("readable scenes/ entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn load(path: &Path) -> Scene {
    scene::load(path).unwrap_or_else(|e| panic!("{}: refused: {e}", path.display()))
}

/// What the smoke run of one scene measured.
struct Smoke {
    particles: usize,
    time: f64,
    balance_error: f64,
    setup_s: f64,
    steps_s: f64,
}

/// Sets up `scene` and takes `SMOKE_STEPS` steps, checking the state after each.
fn smoke<const D: usize>(scene: &Scene) -> Result<Smoke, String> {
    let t0 = Instant::now();
    let mut sim = Simulation::<D>::new(scene).map_err(|e| format!("set-up failed: {e}"))?;
    let setup_s = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    for k in 0..SMOKE_STEPS {
        sim.step(f64::INFINITY).map_err(|e| format!("step {k}: {e}"))?;
        sim.check_health().map_err(|e| format!("after step {k}: {e}"))?;
    }
    let steps_s = t0.elapsed().as_secs_f64();
    if sim.steps() != SMOKE_STEPS || !(sim.time() > 0.0 && sim.time().is_finite()) {
        return Err(format!("after {SMOKE_STEPS} steps: steps = {}, t = {:e} s", sim.steps(), sim.time()));
    }
    let p = &sim.particles();
    for i in 0..sim.n_real() {
        let finite = p.position[i].iter().chain(p.velocity[i].iter()).chain(p.acceleration[i].iter()).all(|v| v.is_finite())
            && p.stress[i].is_finite()
            && p.density[i].is_finite()
            && p.density[i] > 0.0;
        if !finite {
            return Err(format!("particle {} has a non-finite or non-positive field", p.id[i]));
        }
    }
    for g in &sim.boundary_groups {
        if !g.reaction.iter().all(|v| v.is_finite()) {
            return Err(format!("boundaries[{}]: non-finite reaction {:?}", g.boundary, g.reaction));
        }
    }
    let r = sim.energy_report();
    let energies = [
        r.kinetic,
        r.strain_energy,
        r.plastic_dissipation,
        r.numerical_dissipation,
        r.damping_dissipation,
        r.contact_energy,
        r.external_work,
    ];
    if !energies.iter().chain([&r.balance_error]).all(|v| v.is_finite()) {
        return Err(format!("non-finite energies {r:?}"));
    }
    if r.kinetic < 0.0 || r.strain_energy < 0.0 {
        return Err(format!("negative kinetic or strain energy {r:?}"));
    }
    // A few steps of a stable leapfrog keep the balance to a small fraction of the run's
    // largest energy: measured ≤ 1e-3 after 5 steps, except in the damped (quasi-static)
    // uniaxial cubes, whose start-up error is first order in Δt/t (−0.116 after 5 steps,
    // −0.061 after 10, −0.012 after 50; −1e-3 at the first output, −4e-6 at the end).
    let bound = if scene.run.damping > 0.0 { 0.2 } else { 0.01 };
    if r.balance_error.abs() > bound {
        return Err(format!("energy balance error {:.3e} after {SMOKE_STEPS} steps (bound {bound})", r.balance_error));
    }
    Ok(Smoke { particles: sim.n_real(), time: sim.time(), balance_error: r.balance_error, setup_s, steps_s })
}

#[test]
fn every_shipped_scene_runs_a_few_steps() {
    let files = shipped_scene_files();
    assert!(!files.is_empty(), "no scene files in {}", scenes_dir().display());
    let mut failures = Vec::new();
    for path in &files {
        let result = match scene::load(path) {
            Ok(scene) if scene.dimension == 2 => smoke::<2>(&scene),
            Ok(scene) => smoke::<3>(&scene),
            Err(e) => Err(format!("refused: {e}")),
        };
        let name = path.file_name().unwrap().to_string_lossy();
        match result {
            Ok(s) => eprintln!(
                "{name}: {} particles, {SMOKE_STEPS} steps to t = {:.3e} s, energy balance {:.1e}; set-up {:.2} s, steps {:.2} s",
                s.particles, s.time, s.balance_error, s.setup_s, s.steps_s
            ),
            Err(e) => {
                eprintln!("{name}: FAILED: {e}");
                failures.push(format!("{name}: {e}"));
            }
        }
    }
    assert!(failures.is_empty(), "shipped scenes that do not run:\n{}", failures.join("\n"));
}

fn hypervelocity_with_paper_dt() -> Scene {
    let mut scene = load(&scenes_dir().join("paper_hypervelocity_2d.toml"));
    assert_eq!(scene.run.dt, None, "the shipped hypervelocity scene runs at the stable step (no fixed dt)");
    scene.run.dt = Some(1.0e-6); // the paper's Δt
    scene
}

#[test]
fn the_papers_hypervelocity_time_step_is_refused() {
    let scene = hypervelocity_with_paper_dt();
    match Simulation::<2>::new(&scene) {
        Err(Error::UnstableTimeStep { file, dt, limit }) => {
            eprintln!("refused: Δt = {dt:e} s is {:.1}× the stable limit {limit:.4e} s", dt / limit);
            assert_eq!(file, scenes_dir().join("paper_hypervelocity_2d.toml"));
            assert_eq!(dt, 1.0e-6);
            // The README and the scene's header say ~70×.
            assert!((50.0..100.0).contains(&(dt / limit)), "Δt / limit = {}", dt / limit);
        }
        Err(e) => panic!("refused, but with the wrong error: {e}"),
        Ok(_) => panic!("the paper's Δt = 1e-6 s was accepted"),
    }
}

#[test]
fn the_papers_hypervelocity_time_step_allowed_stops_with_a_diagnosis() {
    let mut scene = hypervelocity_with_paper_dt();
    scene.run.allow_unstable_dt = true;
    let mut sim = Simulation::<2>::new(&scene).expect("allowed");
    // Note: stepping to output times as `sphsolid run` does, the output interval (1e-7 s) caps
    // the fixed step, so this runs at 1e-7 s, ~7× the stable step.
    match run_to_outputs(&mut sim, |_| {}) {
        Err(Error::Unstable { step, diagnosis, .. }) => eprintln!("stopped at step {step}, Δt = {:e} s: {diagnosis}", sim.state.dt),
        Err(e) => panic!("stopped with the wrong error: {e}"),
        Ok(()) => panic!("ran to the end at the paper's Δt without a diagnosis"),
    }
}

/// Steps to each output time and on to the end as `sphsolid run` does (`src/run.rs`: a step
/// never passes the next output time; the health check at each output), calling `at_output`
/// at t = 0 and at each output time.
fn run_to_outputs<const D: usize>(sim: &mut Simulation<D>, mut at_output: impl FnMut(&Simulation<D>)) -> Result<(), Error> {
    let (end, interval) = (sim.scene().run.end_time, sim.scene().run.output_interval);
    let eps = 1e-12 * end;
    at_output(sim);
    let mut next = interval;
    while sim.time() < end - eps {
        let target = next.min(end);
        sim.step(target - sim.time())?;
        if sim.time() >= target - eps {
            sim.check_health()?;
            at_output(sim);
            next += interval;
        }
    }
    Ok(())
}

/// Runs a scene whole, stepping to each output time as `sphsolid run` does, and returns its
/// particle count and, at t = 0 and each output time, the reaction of its one fixed boundary.
fn fixed_boundary_reactions(path: &Path) -> (usize, Vec<(f64, [f64; 3])>) {
    let scene = load(path);
    assert_eq!(scene.dimension, 3);
    let fixed: Vec<usize> =
        scene.boundaries.iter().enumerate().filter(|(_, b)| matches!(b.kind, BoundaryKind::Fixed)).map(|(k, _)| k).collect();
    assert_eq!(fixed.len(), 1, "{}: expected one fixed (bottom) boundary", path.display());
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    let g = sim.boundary_groups.iter().position(|g| g.boundary == fixed[0]).expect("the fixed boundary has a group");
    let mut out = Vec::new();
    run_to_outputs(&mut sim, |sim| {
        let r = sim.boundary_groups[g].reaction;
        out.push((sim.time(), [r[0], r[1], r[2]]));
    })
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (sim.n_real(), out)
}

#[test]
fn headon_quarter_bottom_reaction_times_four_equals_the_full_models() {
    // The quarter model (x, y ≥ 5 mm, symmetry planes x = 5 mm and y = 5 mm) carries a quarter
    // of the vertical load; its horizontal reactions balance the symmetry planes' and are not
    // comparable (the full model's are zero by symmetry), so only z is compared.
    let t0 = Instant::now();
    let (n_full, full) = fixed_boundary_reactions(&scenes_dir().join("paper_headon_collision.toml"));
    let (n_quarter, quarter) = fixed_boundary_reactions(&scenes_dir().join("paper_headon_collision_quarter.toml"));
    eprintln!("full {n_full} particles, quarter {n_quarter}; both runs {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(full.len(), quarter.len());
    assert!(full.len() >= 13, "{} output times", full.len());
    let mut worst = 0.0f64;
    for ((tf, f), (tq, q)) in full.iter().zip(&quarter) {
        assert!((tf - tq).abs() <= 1e-12 * tf.abs().max(1e-300), "output times {tf:e} vs {tq:e}");
        let rel = if f[2] == 0.0 && q[2] == 0.0 { 0.0 } else { (4.0 * q[2] - f[2]).abs() / f[2].abs() };
        eprintln!(
            "t = {tf:.3e} s: full Fz = {:.9e} N, 4 × quarter Fz = {:.9e} N, relative difference {rel:.2e} (full Fx, Fy = {:.1e}, {:.1e} N)",
            f[2],
            4.0 * q[2],
            f[0],
            f[1]
        );
        worst = worst.max(rel);
    }
    let peak = full.iter().map(|(_, f)| f[2].abs()).fold(0.0, f64::max);
    assert!(peak > 1.0, "no load reached the bottom (peak |Fz| = {peak:e} N)");
    eprintln!("worst relative difference {worst:.2e} (README: 1e-6)");
    assert!(worst <= 1e-6, "quarter × 4 vs full bottom reaction: worst relative difference {worst:.3e} > 1e-6");
}
