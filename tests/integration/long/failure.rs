//! Ductile failure (docs/theory.md §26) carried to perforation: the pipe of
//! `scenes/pipe_perforation.toml` driven by the rigid beam at 2 m/s (the scene) and at 1 m/s.
//!
//! What must hold, each against an independent measure:
//! - the crown is perforated: the plug under the beam moves one wall thickness (2 mm) past the
//!   wall beside it before the beam has travelled 3 mm (without failure the plug and the wall
//!   move together; the paper's Fig. 12 run dents the wall by 0.05 mm);
//! - the drive is quasi-static (issue 15, item 4): the pipe's kinetic energy is under 1 % of the
//!   plastic dissipation at perforation, and the beam's force–displacement curves at the two speeds
//!   agree within 2 % (relative L2) while the pipe is dented, up to the last output before the first
//!   failure — a curve that depended on the speed would be dynamics, not the pipe's strength. After
//!   the first failure the curves are compared and printed but not held to 2 % (measured 25 Dec:
//!   3.17 % L2 to 3 mm, both perforated at 2.50 mm; docs/theory.md §26);
//! - the torn curve is reproducible: a third run at 2 m/s × (1 + 10⁻⁴), whose inertia differs from
//!   the first's by 2·10⁻⁴ relative, agrees with it to 0.1 % through the tearing, to 3 mm (measured
//!   0.001 %). Until 25 Dec it did not (6.5–9.3 % to 3 mm): the aluminium pipe's densities under
//!   the steel beam came from the paper's mass-weighted continuity sum (4.4), which weighs a steel
//!   neighbour as aluminium of 2.9 times the volume; with (4.4b) the tearing is one well-defined
//!   sequence, so what still separates 2 from 1 m/s after failure is the drive speed;
//! - the energy balance holds as for every run (the detectors of §15 stop the run otherwise).
//!
//! Cost: about 3–4 min on 2 cores (three runs; the full tier, not in `cargo test-fast`).
//!
//! At the paper's own drive, 0.1 m/s (`scenes/pipe_perforation_paper_speed.toml`), the
//! quasi-static question does not arise; `pipe_is_perforated_at_the_papers_speed` checks the
//! perforation there and the 2 m/s curve against it before the first failure. It takes 0.6
//! million steps (about 10 min on 2 cores), so it is ignored by default and says so:
//! `cargo test --release --test integration -- --ignored papers_speed`.

use sphsolid::figures::perforation::{analyse, relative_l2, Perforation, PerforationSpec};
use sphsolid::run::{run, RunOptions};
use sphsolid::scene::{self, InitialVelocity};
use std::path::{Path, PathBuf};

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// Runs the 2 m/s scene with the beam at `speed` (m/s) until it has travelled `travel` (m).
fn drive(speed: f64, travel: f64) -> (Perforation, PerforationSpec, PathBuf) {
    drive_scene("pipe_perforation.toml", speed, travel)
}

/// Runs scene `name` with the beam at `speed` (m/s) until it has travelled `travel` (m).
fn drive_scene(name: &str, speed: f64, travel: f64) -> (Perforation, PerforationSpec, PathBuf) {
    let mut scene = scene::load(&scene_path(name)).unwrap();
    for body in scene.bodies.iter_mut().filter(|b| b.rigid) {
        body.initial_velocity = InitialVelocity::Uniform([0.0, 0.0, -speed]);
    }
    scene.run.end_time = travel / speed;
    // The same output displacements at both speeds: 0.1 mm of travel.
    scene.run.output_interval = 1.0e-4 / speed;
    let out = std::env::temp_dir().join(format!("sphsolid-failure-{}-{speed}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let result = run(&scene, &RunOptions { out_dir: out.clone(), quiet: true, ..Default::default() }).unwrap();
    assert_eq!(result.summary.status, sphsolid::output::summary::RunStatus::Completed);
    assert!(result.summary.failed_particles["pipe"] > 0);
    let spec = PerforationSpec::of_scene(&scene).unwrap();
    assert_eq!(spec.drive_speed, speed);
    (analyse(&out, &spec).unwrap(), spec, out)
}

#[test]
fn pipe_is_perforated_quasi_statically() {
    let (fast, spec, fast_dir) = drive(2.0, 3.0e-3);
    let (slow, _, slow_dir) = drive(1.0, 3.0e-3);
    let (nudged, _, nudged_dir) = drive(2.0 * (1.0 + 1e-4), 3.0e-3);
    for (name, r) in [("2 m/s", &fast), ("1 m/s", &slow)] {
        let k = r.perforated_at.unwrap_or_else(|| panic!("{name}: not perforated by 3 mm; plug depth {:?}", r.curve.last()));
        let at = r.curve[k];
        let peak = r.curve[r.peak];
        // The rigid beam's kinetic energy is constant; the rest is the pipe's.
        let pipe_kinetic = at.kinetic - r.curve[0].kinetic;
        eprintln!(
            "{name}: perforated at {:.2} mm of travel (t = {:.3e} s), force there {:.0} N; peak {:.0} N at {:.2} mm; \
             pipe kinetic {:.2e} J, plastic {:.3} J, viscous {:.3} J, external {:.3} J",
            at.displacement * 1e3,
            at.time,
            at.force,
            peak.force,
            peak.displacement * 1e3,
            pipe_kinetic,
            at.plastic_dissipation,
            at.viscous_dissipation,
            at.external_work
        );
        assert!(at.plug_depth >= spec.wall_thickness);
        assert!(
            pipe_kinetic.abs() < 0.01 * at.plastic_dissipation,
            "{name}: kinetic {pipe_kinetic} J against plastic {} J",
            at.plastic_dissipation
        );
    }
    let whole = relative_l2(&slow.curve, &fast.curve, 3.0e-3);
    assert!(slow.first_failure_at.is_some() && fast.first_failure_at.is_some());
    let up_to = slow.intact_until().min(fast.intact_until());
    let dented = relative_l2(&slow.curve, &fast.curve, up_to);
    eprintln!(
        "beam force–displacement, 2 against 1 m/s: relative L2 {:.2} % to the last output before the first failure ({:.2} mm), {:.2} % to 3 mm",
        100.0 * dented,
        up_to * 1e3,
        100.0 * whole
    );
    assert!(up_to >= 0.5e-3, "the first failure at {:.2} mm leaves too little curve to compare", up_to * 1e3);
    assert!(dented < 0.02, "the two drive speeds differ by {:.2} % (L2) before failure: not quasi-static", 100.0 * dented);
    let nudged_whole = relative_l2(&nudged.curve, &fast.curve, 3.0e-3);
    let nudged_dented = relative_l2(&nudged.curve, &fast.curve, up_to);
    eprintln!(
        "beam force–displacement, 2 m/s against 2 m/s × (1 + 1e-4): relative L2 {:.3} % to the first failure, {:.3} % to 3 mm",
        100.0 * nudged_dented,
        100.0 * nudged_whole
    );
    assert!(nudged_dented < 1e-3, "a 1e-4 change of speed moved the dented curve by {:.3} %", 100.0 * nudged_dented);
    assert!(nudged_whole < 1e-3, "a 1e-4 change of speed moved the torn curve by {:.3} % to 3 mm", 100.0 * nudged_whole);
    let _ = std::fs::remove_dir_all(fast_dir);
    let _ = std::fs::remove_dir_all(slow_dir);
    let _ = std::fs::remove_dir_all(nudged_dir);
}

/// The paper's drive, 0.1 m/s, to 3 mm: the crown is perforated, the pipe's kinetic energy is
/// under the 1 % of the plastic work, and the 2 m/s scene's curve
/// agrees with this one within the 2 % up to the last output before either run's first
/// failure (the interval in which a particle fails holds the tearing already) — the
/// evidence, against the paper's own condition rather than a second fast run, that the
/// shipped 2 m/s drive is quasi-static while the wall is dented. After the first failure the
/// two are compared and printed, not bounded (see the file's doc: the order of single
/// particles' failures decides the torn curve).
#[test]
#[ignore = "0.6 million steps at the paper's 0.1 m/s, about 10 min on 2 cores: cargo test --release --test integration -- --ignored papers_speed"]
fn pipe_is_perforated_at_the_papers_speed() {
    let (paper, spec, paper_dir) = drive_scene("pipe_perforation_paper_speed.toml", 0.1, 3.0e-3);
    let (fast, _, fast_dir) = drive(2.0, 3.0e-3);
    let k = paper.perforated_at.unwrap_or_else(|| panic!("0.1 m/s: not perforated by 3 mm; plug depth {:?}", paper.curve.last()));
    let at = paper.curve[k];
    let pipe_kinetic = at.kinetic - paper.curve[0].kinetic;
    eprintln!(
        "0.1 m/s: perforated at {:.2} mm of travel (t = {:.3e} s), mean force there {:.0} N, largest mean force {:.0} N at {:.2} mm; \
         pipe kinetic {:.2e} J, plastic {:.3} J, viscous {:.4} J, external {:.3} J",
        at.displacement * 1e3,
        at.time,
        at.mean_force,
        paper.curve[paper.peak_mean].mean_force,
        paper.curve[paper.peak_mean].displacement * 1e3,
        pipe_kinetic,
        at.plastic_dissipation,
        at.viscous_dissipation,
        at.external_work
    );
    assert!(at.plug_depth >= spec.wall_thickness);
    assert!(pipe_kinetic.abs() < 0.01 * at.plastic_dissipation, "kinetic {pipe_kinetic} J against plastic {} J", at.plastic_dissipation);
    assert!(paper.first_failure_at.is_some() && fast.first_failure_at.is_some());
    let up_to = paper.intact_until().min(fast.intact_until());
    let dented = relative_l2(&paper.curve, &fast.curve, up_to);
    let perforated = fast.perforated_at.map_or(3.0e-3, |j| fast.curve[j].displacement).max(at.displacement);
    eprintln!(
        "beam force–displacement, 2 against 0.1 m/s: relative L2 {:.2} % to the last output before the first failure ({:.2} mm), {:.2} % to the later perforation ({:.2} mm), {:.2} % to 3 mm",
        100.0 * dented,
        up_to * 1e3,
        100.0 * relative_l2(&paper.curve, &fast.curve, perforated),
        perforated * 1e3,
        100.0 * relative_l2(&paper.curve, &fast.curve, 3.0e-3)
    );
    assert!(up_to >= 0.5e-3, "the first failure at {:.2} mm leaves too little curve to compare", up_to * 1e3);
    assert!(dented < 0.02, "2 m/s differs from the paper's 0.1 m/s by {:.2} % (L2) before failure: not quasi-static", 100.0 * dented);
    let _ = std::fs::remove_dir_all(paper_dir);
    let _ = std::fs::remove_dir_all(fast_dir);
}
