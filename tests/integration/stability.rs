//! Issue 11, items 1–2: every instability detector (docs/theory.md (15.4)–(15.9)) stops the
//! run it is meant for, with the right cause, within a stated number of steps of the fault, and
//! names the particle and body; the cases that used to end "completed" now stop. Each
//! case is a shipped scene with a stated edit, so the expectation (a blow-up, or a fault put in
//! by hand) is independent of the detector under test.

use crate::common;
use common::{edited_shipped_scene as edited, shipped_scene_path as scene_path};
use sphsolid::scene::Scene;
use sphsolid::simulation::{Cause, Detector, Diagnosis, CLUMP_INTERVAL};
use sphsolid::{Error, Simulation};

/// Steps until a detector stops the run (or `max_steps`): the steps taken and the finding.
fn run_until_stop<const D: usize>(sim: &mut Simulation<D>, max_steps: u64) -> Option<(u64, Diagnosis)> {
    while sim.steps() < max_steps && sim.time() < sim.scene().run.end_time {
        match sim.step(f64::INFINITY) {
            Ok(()) => {}
            Err(Error::Unstable { .. }) => {
                let d = sim.diagnosis().cloned().expect("an Unstable stop records its diagnosis");
                return Some((sim.steps(), d));
            }
            Err(e) => panic!("unexpected error: {e}"),
        }
    }
    None
}

/// The stable step (15.2) of a scene at set-up (s).
fn stable_step<const D: usize>(scene: &Scene) -> f64 {
    Simulation::<D>::new(scene).unwrap().stable_time_step()
}

/// A NaN put into one particle's velocity between two steps is stopped by the end of the next
/// step (one step after the fault); the named particle is of the same body and within two
/// kernel supports of it (the NaN spreads through the two pair loops of the step, one support
/// each; the lowest-numbered non-finite particle is named).
#[test]
fn nan_velocity_in_one_particle_is_stopped_within_one_step() {
    let scene = edited("two_blocks_2d.toml", &[]);
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    for _ in 0..10 {
        sim.step(f64::INFINITY).unwrap();
    }
    let i = sim.n_real() / 3;
    let (x, body) = (sim.particles().position[i], sim.bodies()[sim.particles().body[i] as usize].name.clone());
    sim.state.particles.velocity[i][1] = f64::NAN;
    let err = sim.step(f64::INFINITY).unwrap_err();
    let d = sim.diagnosis().unwrap().clone();
    eprintln!("{err}");
    assert_eq!(d.cause, Cause::NonFinite);
    assert_eq!(d.step, 11, "one step after the fault");
    assert_eq!(d.body.as_deref(), Some(body.as_str()));
    let j = sim.index_of_id(d.particle.unwrap());
    let r = (sim.state.particles.initial_position[j] - x).norm();
    assert!(r <= 2.0 * sim.kernel().support_radius, "named particle {r} m from the fault");
    assert!(err.to_string().contains(&format!("of body `{body}`")) && err.to_string().contains("velocity"), "{err}");
}

/// A NaN stress spreads through the forces within the step; the check at its end stops it.
#[test]
fn nan_stress_is_stopped_within_one_step() {
    let scene = edited("two_blocks_2d.toml", &[]);
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    for _ in 0..10 {
        sim.step(f64::INFINITY).unwrap();
    }
    sim.state.particles.stress[7].0[0] = f64::NAN;
    let (steps, d) = run_until_stop(&mut sim, 100).expect("stopped");
    eprintln!("stopped at step {steps}: {}", d.message);
    assert_eq!(d.cause, Cause::NonFinite);
    assert_eq!(steps, 11, "one step after the fault");
}

/// The first case: two_blocks_2d at 100× the stable step used to end "completed" with a
/// balance error of 0.99999. Now stopped, before the end (12 steps), by a detector of the
/// blow-up (the speed limit or the balance), at most 12 steps after the fault (step 1).
#[test]
fn dt_100x_the_stable_step_is_stopped() {
    let base = edited("two_blocks_2d.toml", &[]);
    let dt = 100.0 * stable_step::<2>(&base);
    let scene = edited("two_blocks_2d.toml", &[("cfl = 0.3", &format!("cfl = 0.3\ndt = {dt:e}\nallow_unstable_dt = true"))]);
    let end_steps = (scene.run.end_time / dt).ceil() as u64;
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let (steps, d) = run_until_stop(&mut sim, u64::MAX).expect("stopped");
    eprintln!("Δt = 100 × stable: stopped at step {steps} of {end_steps}: {}", d.message);
    assert!(matches!(d.cause, Cause::Speed | Cause::EnergyBalance), "{:?}", d.cause);
    assert!(steps < end_steps, "stopped only at the end");
    assert!(d.particle.is_some() || d.cause == Cause::EnergyBalance);
}

/// Δt = 3 × the stable step at cfl = 0.5 (Courant number 1.5 on dx): the blocks fly free (no
/// stress, nothing to amplify) until the contact, then the energy grows; stopped by the balance
/// before the end of the run (measured: step 198 of 235). At the scene's cfl = 0.3, 3× is
/// Courant 0.9 and the run drifts only slowly (balance error 0.04 at 6e-5 s), not a blow-up.
#[test]
fn dt_3x_the_stable_step_is_stopped() {
    let base = edited("two_blocks_2d.toml", &[("cfl = 0.3", "cfl = 0.5")]);
    let dt = 3.0 * stable_step::<2>(&base);
    let scene = edited("two_blocks_2d.toml", &[("cfl = 0.3", &format!("cfl = 0.5\ndt = {dt:e}\nallow_unstable_dt = true"))]);
    let end_steps = (scene.run.end_time / dt).ceil() as u64;
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let (steps, d) = run_until_stop(&mut sim, u64::MAX).expect("stopped");
    eprintln!("Δt = 3 × stable at cfl 0.5: stopped at step {steps} of {end_steps}: {}", d.message);
    assert_eq!(d.cause, Cause::EnergyBalance);
    assert!(steps < end_steps, "stopped at step {steps}");
}

/// The second case: the head-on collision with A at 5000 m/s and no artificial
/// viscosity used to end "completed" with negative strain energy and plastic dissipation. The
/// rigid block is in contact from step 1; stopped, naming a particle of B, before A has driven
/// one kernel support (2.4 spacings) into B — the depth at which B's contact rows are overrun.
/// (Until 25 Dec it stopped at step 5, within the 10 steps the test then allowed: (4.4) weighed B's
/// contact rows by the steel's masses and their density crossed 2 sooner; with (4.4b) at step 15,
/// A 2.0 spacings in, of a bound of 18 steps.)
#[test]
fn headon_at_5000_m_per_s_without_viscosity_is_stopped() {
    let scene = edited(
        "paper_headon_collision.toml",
        &[("[sph.artificial_viscosity]\nalpha = 0.5\nbeta = 0.0\n", ""), ("velocity = [0.0, 0.0, -0.1]", "velocity = [0.0, 0.0, -5000.0]")],
    );
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    let dx = scene.bodies.iter().find(|b| b.name == "B").unwrap().spacing;
    let bound = (scene.sph.support_ratio * dx / (5000.0 * sim.stable_time_step())).ceil() as u64;
    let (steps, d) = run_until_stop(&mut sim, u64::MAX).expect("stopped");
    eprintln!("head-on 5000 m/s, no viscosity: stopped at step {steps} (bound {bound}): {}", d.message);
    assert!(steps <= bound, "stopped at step {steps}, A {:.1} spacings into B", steps as f64 / bound as f64 * scene.sph.support_ratio);
    assert_eq!(d.body.as_deref(), Some("B"));
    assert!(matches!(d.cause, Cause::DensityRatio | Cause::NegativeEnergy | Cause::NonFinite), "{:?}", d.cause);
}

/// The third case: the 2D hypervelocity impact without artificial viscosity (at the
/// stable step) used to end "completed" with a balance error of 0.10 and a top speed of
/// 1.6e4 m/s. The shipped scene (with viscosity) completes under its stated bounds (the
/// byte-identity check); without viscosity it is stopped before the end (187 steps).
#[test]
fn hypervelocity_without_viscosity_is_stopped() {
    let scene = edited("paper_hypervelocity_2d.toml", &[("[sph.artificial_viscosity]\nalpha = 1.0\nbeta = 2.0\n", "")]);
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let (steps, d) = run_until_stop(&mut sim, u64::MAX).expect("stopped");
    eprintln!("hypervelocity, no viscosity: stopped at step {steps}: {}", d.message);
    assert!(steps < 187, "stopped at step {steps}");
}

/// The fourth case: two_blocks_2d at ±5000 m/s was caught only at the first output
/// time, 50 254 steps after it went wrong. The blocks meet at once (they start touching); now
/// stopped within `CLUMP_INTERVAL` steps.
#[test]
fn two_blocks_at_5000_m_per_s_are_stopped_within_a_few_steps() {
    let scene = edited(
        "two_blocks_2d.toml",
        &[("velocity = [20.0, 0.0]", "velocity = [5000.0, 0.0]"), ("velocity = [-20.0, 3.0]", "velocity = [-5000.0, 3.0]")],
    );
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let (steps, d) = run_until_stop(&mut sim, u64::MAX).expect("stopped");
    eprintln!("two blocks ±5000 m/s: stopped at step {steps}: {}", d.message);
    assert!(steps <= CLUMP_INTERVAL, "stopped at step {steps}");
    assert!(d.body.is_some());
}

/// Negative plastic dissipation (the stress work of body B made negative by hand, 20 J below
/// the stored elastic energy) is stopped at the next step by (15.8), not by another detector.
#[test]
fn negative_plastic_dissipation_is_stopped_at_the_next_step() {
    let scene = edited("paper_headon_collision.toml", &[]);
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    for _ in 0..100 {
        sim.step(f64::INFINITY).unwrap();
    }
    let b = sim.bodies().iter().position(|b| b.name == "B").unwrap();
    let range = sim.bodies()[b].range.clone();
    let mass: f64 = range.clone().map(|i| sim.particles().mass[i]).sum();
    for i in range {
        sim.state.particles.internal_energy[i] -= 20.0 / mass;
    }
    let (steps, d) = run_until_stop(&mut sim, 1000).expect("stopped");
    eprintln!("stopped at step {steps}: {}", d.message);
    assert_eq!(d.cause, Cause::NegativeEnergy);
    assert_eq!(steps, 101);
    assert!(d.message.contains("plastic dissipation"), "{}", d.message);
}

/// Negative strain energy: U = Σ V u with u ≥ 0 is negative only through negative volumes m/ρ,
/// which the density-ratio detector (15.5) names first (the particle); with that detector taken
/// off the list, (15.8) catches the same kind of fault (every density of B negated, so
/// U_strain = −U, checked before a step) as negative strain energy.
#[test]
fn negative_strain_energy_is_stopped_by_density_then_energy() {
    let scene = edited("paper_headon_collision.toml", &[]);
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    for _ in 0..100 {
        sim.step(f64::INFINITY).unwrap();
    }
    let i = sim.nearest_particle(&[0.0045, 0.0045, 0.0045]);
    sim.state.particles.density[i] = -sim.state.particles.density[i];
    let id = sim.particles().id[i];
    let (steps, d) = run_until_stop(&mut sim, 1000).expect("stopped");
    eprintln!("stopped at step {steps}: {}", d.message);
    assert_eq!((d.cause, d.particle, steps), (Cause::DensityRatio, Some(id), 101));

    let mut sim = Simulation::<3>::new(&scene).unwrap();
    sim.detectors_mut().retain(|d| !matches!(d, Detector::DensityRatio { .. }));
    for _ in 0..100 {
        sim.step(f64::INFINITY).unwrap();
    }
    let b = sim.bodies().iter().position(|b| b.name == "B").unwrap();
    for i in sim.bodies()[b].range.clone() {
        sim.state.particles.density[i] = -sim.state.particles.density[i];
    }
    // Checked at once: a step with negative volumes would also break the balance.
    let err = sim.check_stability().unwrap_err();
    let d = sim.diagnosis().unwrap();
    eprintln!("without the density detector: {err}");
    assert_eq!(d.cause, Cause::NegativeEnergy);
    assert!(d.message.contains("strain energy"), "{}", d.message);
}

/// Clumping (15.9): one pair pushed to 0.2 dx is a warning (2 of 60 particles, under the 5 %
/// share); an eighth of a body's particles pushed onto their neighbours (a quarter clumped,
/// counting both of each pair) is a stop naming the
/// body (the run-level stop by clumping: the ±5000 m/s case above).
#[test]
fn clumping_warns_then_stops() {
    let scene = edited("two_blocks_2d.toml", &[]);
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    let dx = 1.0e-3;
    // Particles 0 and 1 are lattice neighbours along x (x fastest) of the first body.
    let x1 = sim.particles().position[1];
    sim.state.particles.position[0] = x1 - sphsolid::math::Vector::<2>::new(0.2 * dx, 0.0);
    assert!(sim.check_clumping().is_none());
    let rec = sim.health().clumping;
    assert_eq!((rec.checks, rec.warnings, rec.max_clumped_particles), (1, 1, 2));
    assert!((rec.smallest_distance_over_dx.unwrap() - 0.2).abs() < 1e-9);

    let body = sim.bodies()[0].range.clone();
    for i in body.clone().step_by(2).take(body.len() / 8) {
        let xj = sim.particles().position[i + 1];
        sim.state.particles.position[i] = xj - sphsolid::math::Vector::<2>::new(0.3 * dx, 0.0);
    }
    let d = sim.check_clumping().expect("a quarter of the body clumped");
    eprintln!("{}", d.message);
    assert_eq!(d.cause, Cause::Clumping);
    assert_eq!(d.body.as_deref(), Some(sim.bodies()[0].name.as_str()));
    let moved = body.len() / 8;
    assert!((d.value - (2 * moved) as f64 / body.len() as f64).abs() < 1e-12, "share {} for {moved} pairs", d.value);
}

/// Every shipped scene's set-up passes every detector, and its first steps too (the whole runs
/// are the byte-identity check's).
#[test]
fn detectors_pass_the_shipped_scenes_first_steps() {
    for name in ["two_blocks_2d.toml", "paper_headon_collision.toml", "paper_hypervelocity_2d.toml", "uniaxial_cube_power.toml"] {
        let scene = edited(name, &[]);
        let stopped = match scene.dimension {
            2 => run_until_stop(&mut Simulation::<2>::new(&scene).unwrap(), 60),
            _ => run_until_stop(&mut Simulation::<3>::new(&scene).unwrap(), 60),
        };
        assert!(stopped.is_none(), "{name}: {:?}", stopped.map(|s| s.1.message));
    }
}

fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

/// The CLI on the first case: exit code 3, the same text on stderr and in summary.json
/// (`"status": "unstable: …"`), the cause, particle and body in its `stability` record, and
/// both snapshots (the last good state and the state at detection) on disk and in the .pvd.
#[test]
fn cli_stop_exits_3_with_both_snapshots() {
    let base = edited("two_blocks_2d.toml", &[]);
    let dt = 100.0 * stable_step::<2>(&base);
    let text = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap().replacen(
        "cfl = 0.3",
        &format!("cfl = 0.3\ndt = {dt:e}\nallow_unstable_dt = true"),
        1,
    );
    let dir = std::env::temp_dir().join(format!("sphsolid-stability-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dt100.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let o = bin().args(["run", path.to_str().unwrap(), "--quiet", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let status = summary["status"].as_str().unwrap();
    let line = err.lines().next().unwrap();
    assert_eq!(format!("error: {}", status.strip_prefix("unstable: ").unwrap()), line, "stderr and summary differ");
    assert!(status.starts_with("unstable: run stopped at step "), "{status}");
    let st = &summary["stability"];
    assert!(st["cause"].is_string() && st["body"].is_string() && st["particle"].is_u64(), "{st}");
    let good = st["last_good_snapshot"].as_str().unwrap();
    let bad = st["detection_snapshot"].as_str().unwrap();
    assert_ne!(good, bad);
    assert!(out.join(good).exists() && out.join(bad).exists());
    let pvd = std::fs::read_to_string(out.join("two_blocks_2d.pvd")).unwrap();
    assert!(pvd.contains(good) && pvd.contains(bad), "{pvd}");
}

/// A run whose energy balance is out of bounds never reports "completed": with the bound set
/// below what the stable scene reaches (largest |error| 3.3e-3), exit code 3 and the cause.
#[test]
fn cli_out_of_balance_is_not_completed() {
    let text = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap() + "\n[stability]\nenergy_balance = 1.0e-4\n";
    let dir = std::env::temp_dir().join(format!("sphsolid-stability-balance-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tight.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let o = bin().args(["run", path.to_str().unwrap(), "--quiet", "--out"]).arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stability"]["cause"], "energy balance");
    assert!(summary["status"].as_str().unwrap().starts_with("unstable"));
}

/// The volume error beyond elastic compression (15.10): zero for a purely elastic volume change
/// (ρ = ρ₀(1 + ε) with p = Kε, so V(1 + p/K) = V₀ exactly), and −1 % for a 1 % volume loss at
/// zero stress; rigid bodies are not listed.
#[test]
fn volume_error_is_zero_for_elastic_compression_and_measures_a_loss() {
    let scene = edited("paper_headon_collision.toml", &[]);
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    let b = sim.bodies().iter().position(|b| b.name == "B").unwrap();
    let e = *sim.material_of(b).elastic();
    let (rho0, k) = (e.density, e.bulk_modulus());
    let range = sim.bodies()[b].range.clone();
    let eps = 1.0e-3;
    for i in range.clone() {
        sim.state.particles.density[i] = rho0 * (1.0 + eps);
        sim.state.particles.stress[i] = sphsolid::math::SymTensor::IDENTITY * (-k * eps);
    }
    let v = sim.volume_errors();
    assert_eq!(v.len(), 1, "the rigid block is not listed: {v:?}");
    assert_eq!(v[0].0, "B");
    assert!(v[0].1.abs() < 1e-12, "elastic compression: {}", v[0].1);
    for i in range {
        sim.state.particles.density[i] = rho0 / 0.99;
        sim.state.particles.stress[i] = sphsolid::math::SymTensor::ZERO;
    }
    let v = sim.volume_errors();
    assert!((v[0].1 + 0.01).abs() < 1e-12, "1 % volume loss: {}", v[0].1);
}
