//! Resources checked before the first step (issue 13, item 4): `check` and `run` print the
//! memory, wall-time and output estimates (docs/theory.md §24) and refuse a scene above the
//! machine's available memory before allocating it, and output above `run.max_output_bytes`.
//! (A fixed `run.dt` above the stable step and `output_interval = 1e-300` refused by `check`,
//! and `--threads` checked before the pool: `tests/integration/cli_input.rs`.)

use sphsolid::resources::{self, Budget};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-cli-resources-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The case: the plate at dx = 10 µm (48 M particles, about 1 KB each: ~50 GB) passed
/// `check` and aborted in the allocator. Now refused at once, with the estimate, by `check` and
/// `run` under a 1 GB address-space limit: filling the lattice alone would need 1.15 GB, so a
/// refusal there proves nothing was allocated for it.
#[test]
fn the_plate_at_10_micrometres_is_refused_before_allocating() {
    let d = temp_dir("plate");
    let text = shipped("oscillating_plate.toml");
    assert_eq!(text.matches("spacing = 0.002").count(), 1);
    let p = write_scene(&d, "plate_10um.toml", &text.replace("spacing = 0.002", "spacing = 1.0e-5"));
    // The estimate (24.1): 0.24 m × 0.02 m / (1e-5 m)² particles, h = 2 dx, skin 0.1.
    let n = 0.24 * 0.02 / 1.0e-10;
    let expected = resources::memory_bytes(2, true, n, resources::expected_neighbours(2.0 * 1.1 * 1.0e-5, 1.0e-5, 2));
    assert!(expected > 4.0e10, "at least the issue's ~47 GB order: {expected:e}");
    let Some(available) = resources::memory_available() else {
        eprintln!("SKIPPED the_plate_at_10_micrometres_is_refused_before_allocating: no MemAvailable in /proc/meminfo on this system");
        return;
    };
    if available >= expected {
        eprintln!(
            "SKIPPED the_plate_at_10_micrometres_is_refused_before_allocating: this machine has {} available, more than the plate's estimated {}",
            resources::gigabytes(available),
            resources::gigabytes(expected)
        );
        return;
    }
    let out = d.join("out");
    for args in [vec!["check".to_string()], vec!["run".into(), "--quiet".into(), "--out".into(), out.display().to_string()]] {
        let cmd = format!("ulimit -v 1000000 && exec \"$0\" {} \"$1\"", args.join(" "));
        let o = Command::new("sh").arg("-c").arg(&cmd).arg(env!("CARGO_BIN_EXE_sphsolid")).arg(&p).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(&format!("{}: field `bodies[0].spacing`", p.display())), "{e}");
        assert!(
            e.contains("about 4.800e7 particles") && e.contains(&format!("an estimated {} of memory", resources::gigabytes(expected))),
            "{e}"
        );
        assert!(e.contains("MemAvailable") && e.contains("--ignore-memory-limit"), "{e}");
        assert!(o.stdout.is_empty());
    }
    assert!(!out.exists(), "the refused run created its folder");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_memory_budget_refuses_and_its_override_accepts() {
    let text = shipped("punch_offset.toml");
    let file = Path::new("punch_offset.toml");
    let (_, estimate) = sphsolid::scene::parse_checked(&text, file, &Budget::unchecked()).unwrap();
    // 4000 particles: above a budget of half the estimate, within one of twice.
    let tight = Budget { memory_bytes: Some(0.5 * estimate.memory_bytes), source: "a test budget".into() };
    let e = sphsolid::scene::parse_checked(&text, file, &tight).unwrap_err().to_string();
    assert!(e.starts_with("punch_offset.toml: field `bodies[0].spacing`: ") && e.contains("(a test budget)"), "{e}");
    let roomy = Budget { memory_bytes: Some(2.0 * estimate.memory_bytes), source: "a test budget".into() };
    assert!(sphsolid::scene::parse_checked(&text, file, &roomy).is_ok());
    // The flag reaches the budget.
    let o = bin()
        .arg("check")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/punch_offset.toml"))
        .arg("--ignore-memory-limit")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("(available memory not checked: --ignore-memory-limit)"));
}

/// `check` prints both estimates, labelled, with the numbers of the library's estimate.
#[test]
fn check_prints_the_estimates() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/punch_offset.toml");
    let o = bin().arg("check").arg(&scene).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    let (s, e) = sphsolid::scene::load_checked(&scene, &Budget::unchecked()).unwrap();
    assert_eq!(e.particles, 4000.0);
    // The step is the solver's own initial stable step (15.1), computed by validation alone.
    let sim = sphsolid::Simulation::<3>::new(&s).unwrap();
    assert_eq!(e.time_step, sim.stable_time_step());
    assert_eq!(e.steps, (s.run.end_time / e.time_step).ceil());
    assert_eq!(e.snapshots, 11.0);
    let lines: Vec<&str> = out.lines().filter(|l| l.starts_with("estimate: ")).collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert!(
        lines[0].contains(&format!("memory ≈ {}", resources::gigabytes(e.memory_bytes))) && lines[0].contains("from 4000 particles"),
        "{out}"
    );
    assert!(lines[1].contains("wall time ≈ ") && lines[1].contains("an estimate") && lines[1].contains("11 snapshots"), "{out}");
}

/// 300 snapshots of bench_3d's 103 823 particles (40.6 MB each): 12 GB, above the default
/// 10 GB — refused by `check`, naming the interval and the limit; accepted with the limit raised.
#[test]
fn absurd_output_is_refused_by_check() {
    let d = temp_dir("output");
    let text = shipped("bench_3d.toml");
    assert_eq!(text.matches("output_interval = 1.8e-6").count(), 1);
    let many = text.replace("output_interval = 1.8e-6", "output_interval = 6.0e-9");
    let p = write_scene(&d, "many.toml", &many);
    let o = bin().arg("check").arg(&p).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("field `run.output_interval`") && e.contains("301 snapshots of 103823 particles"), "{e}");
    assert!(e.contains("more than `run.max_output_bytes` = 10.00 GB"), "{e}");
    let raised = many.replace("[run]\n", "[run]\nmax_output_bytes = 2.0e10\n");
    assert_ne!(raised, many);
    let p = write_scene(&d, "raised.toml", &raised);
    let o = bin().arg("check").arg(&p).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("301 snapshots"));
    let p = write_scene(&d, "zero.toml", &text.replace("[run]\n", "[run]\nmax_output_bytes = 0.0\n"));
    let o = bin().arg("check").arg(&p).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("field `run.max_output_bytes`: got 0; must be > 0"));
    std::fs::remove_dir_all(&d).ok();
}

/// Refined zones (issue 14; docs/theory.md (24.1), (27.6)): the estimates count each zone's
/// particles at the zone's spacing and take the step of the finest particles. Before, the
/// memory check counted `punch_offset_refined.toml` as its 1 mm body alone (250 particles for
/// 5171) and the step was that of 1 mm particles (4× too long: a quarter of the steps and of the
/// wall time). References: the filled lattice, the solver's own initial stable step, and the
/// uniform scene at the finest zone's spacing (0.25 mm), whose step is the same (its footprint
/// particles are the fastest at the same spacing).
#[test]
fn refined_zones_are_counted_at_their_spacing_with_their_step() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/punch_offset_refined.toml");
    let (s, e) = sphsolid::scene::load_checked(&path, &Budget::unchecked()).unwrap();
    let sim = sphsolid::Simulation::<3>::new(&s).unwrap();
    let n = sim.n_real() as f64;
    let counted: f64 = s.bodies[0].estimated_counts(3).iter().map(|(_, c)| c).sum();
    // The lattices tile the body exactly (27.3): the volume count is the filled count to round-off.
    assert!((counted - n).abs() < 1e-9 * n, "estimated {counted} particles before filling, {n} filled");
    assert_eq!(e.particles, n);
    assert_eq!(e.time_step, sim.stable_time_step());
    assert_eq!(e.steps, (s.run.end_time / e.time_step).ceil());
    let uniform = shipped("punch_offset.toml");
    assert_eq!(uniform.matches("spacing = 0.5e-3").count(), 1);
    let (_, u) = sphsolid::scene::parse_checked(
        &uniform.replace("spacing = 0.5e-3", "spacing = 0.25e-3"),
        Path::new("u.toml"),
        &Budget::unchecked(),
    )
    .unwrap();
    assert!((e.time_step / u.time_step - 1.0).abs() < 1e-12, "refined step {:e} s, uniform 0.25 mm step {:e} s", e.time_step, u.time_step);
    // The memory check before filling: a budget above the 1 mm body alone (what was counted
    // before) but below the refined body is refused, naming the refined count.
    let coarse = resources::memory_bytes(3, false, 250.0, e.neighbours);
    assert!(coarse < e.memory_bytes);
    let budget = Budget { memory_bytes: Some(0.5 * (coarse + e.memory_bytes)), source: "a test budget".into() };
    let err = sphsolid::scene::load_checked(&path, &budget).unwrap_err().to_string();
    assert!(err.contains(&format!("about {:.3e} particles", n)) && err.contains("(a test budget)"), "{err}");
}
