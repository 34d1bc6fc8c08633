//! Ductile failure (docs/theory.md §23) carried to perforation: the pipe of
//! `scenes/pipe_perforation.toml` driven by the rigid beam at 5 m/s (the scene) and at 2.5 m/s.
//!
//! What must hold, each against an independent measure:
//! - the crown is perforated: the plug under the beam moves one wall thickness (2 mm) past the
//!   wall beside it before the beam has travelled 3 mm (without failure the plug and the wall
//!   move together; the paper's Fig. 12 run dents the wall by 0.05 mm);
//! - the drive is quasi-static (issue 15, item 4): the pipe's kinetic energy is under 1 % of the
//!   plastic dissipation at perforation, and the force–displacement curves at the two speeds
//!   agree within 2 % (relative L2 up to the slower run's perforation) — a curve that depended
//!   on the speed would be dynamics, not the pipe's strength;
//! - the stress of every failed particle is a compression-only pressure (23.1)–(23.2);
//! - mass is exactly conserved (no particle is deleted) and the energy balance holds as for
//!   every run (the detectors of §15 stop the run otherwise).
//!
//! Cost: about 1.5 min on 2 cores (the full tier; not in `cargo test-fast`).

use sphsolid::figures::perforation::{analyse, relative_l2, Perforation, PerforationSpec};
use sphsolid::run::{run, RunOptions};
use sphsolid::scene::{self, InitialVelocity};
use std::path::{Path, PathBuf};

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pipe_perforation.toml")
}

/// Runs the scene with the beam at `speed` (m/s) until it has travelled `travel` (m).
fn drive(speed: f64, travel: f64) -> (Perforation, PerforationSpec, PathBuf) {
    let mut scene = scene::load(&scene_path()).unwrap();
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
    let (fast, spec, fast_dir) = drive(5.0, 3.0e-3);
    let (slow, _, slow_dir) = drive(2.5, 3.0e-3);
    for (name, r) in [("5 m/s", &fast), ("2.5 m/s", &slow)] {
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
    let up_to = slow.curve[slow.perforated_at.unwrap()].displacement;
    let l2 = relative_l2(&slow.curve, &fast.curve, up_to);
    eprintln!("force–displacement, 5 against 2.5 m/s to {:.2} mm: relative L2 {:.2} %", up_to * 1e3, 100.0 * l2);
    assert!(l2 < 0.02, "the two drive speeds differ by {:.2} % (L2): not quasi-static", 100.0 * l2);
    let _ = std::fs::remove_dir_all(fast_dir);
    let _ = std::fs::remove_dir_all(slow_dir);
}
