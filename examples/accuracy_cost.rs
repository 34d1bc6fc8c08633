//! Accuracy against cost: runs the two FEM-referenced problems at several particle spacings with
//! both formulations and writes `results/accuracy_cost.csv` (error against the FEM's Richardson
//! estimate, CPU seconds, particle-steps), which `verification/plot_accuracy_cost.py` charts
//! beside the FEM's own mesh convergence (wall time per mesh, from `reference/`).
//!
//! Run: `cargo run --release --example accuracy_cost` (one thread, about 5–10 minutes).
//!
//! - Oscillating plate (`scenes/oscillating_plate.toml`, total-Lagrangian, and
//!   `scenes/oscillating_plate_updated_lagrangian.toml`) at dx = 4, 2, 1 mm: first period.
//! - Centred punch, quarter model (`scenes/punch_centred_quarter.toml`, and the same with the
//!   total-Lagrangian sums, hourglass α = 0) at dx = 1, 0.5, 0.25 mm: force at 0.1 mm depth. The
//!   fixed bottom and the footprint select the bottom and top particle layer at every spacing.

#[path = "../tests/common/modal.rs"]
mod modal;
use sphsolid::scene::{self, Formulation, Scene};
use sphsolid::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// CPU seconds of this process (user + system), from /proc/self/stat; NaN elsewhere.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')').map_or(0, |i| i + 2)..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| f.get(k - 3).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(14) + ticks(15)) / 100.0 // USER_HZ is 100 on Linux
}

/// A `# key: value` header line of a reference CSV, first number of the value.
fn header_number(file: &str, key: &str) -> f64 {
    let path = root().join("reference").join(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; regenerate with bash verification/regenerate.sh", path.display()));
    let line =
        text.lines().find(|l| l.starts_with(&format!("# {key}:"))).unwrap_or_else(|| panic!("{}: no header `{key}`", path.display()));
    let value = line[key.len() + 3..].trim();
    value.split_whitespace().next().unwrap().parse().unwrap()
}

struct Row {
    problem: &'static str,
    method: String,
    spacing: f64,
    particles: usize,
    steps: u64,
    cpu_s: f64,
    wall_s: f64,
    value: f64,
    reference: f64,
}

fn plate_period(scene: &Scene) -> (f64, usize, u64) {
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let period = modal::first_period_of_initial_mode(&mut sim, 0.6).unwrap().expect("the plate did not swing back");
    (period, sim.n_real(), sim.steps())
}

fn punch_force(scene: &Scene) -> (f64, usize, u64) {
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let end = scene.run.end_time;
    while sim.time() < end * (1.0 - 1e-12) {
        sim.step(end - sim.time()).unwrap();
    }
    let foot = sim.boundary_groups.iter().position(|g| g.boundary == 1).unwrap();
    (-sim.boundary_groups[foot].reaction[2], sim.n_real(), sim.steps())
}

fn timed(f: impl FnOnce() -> (f64, usize, u64)) -> (f64, usize, u64, f64, f64) {
    let (c0, t0) = (cpu_seconds(), Instant::now());
    let (v, n, s) = f();
    (v, n, s, cpu_seconds() - c0, t0.elapsed().as_secs_f64())
}

fn main() {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().unwrap();
    let load = |name: &str| scene::load(&root().join("scenes").join(name)).unwrap();
    let mut rows = Vec::new();

    let plate_reference = header_number("cantilever_modal.csv", "richardson_period_s");
    for (file, method) in [
        ("oscillating_plate.toml", "SPH total-Lagrangian"),
        ("oscillating_plate_updated_lagrangian.toml", "SPH updated-Lagrangian + artificial stress"),
    ] {
        for dx in [0.004, 0.002, 0.001] {
            let mut s = load(file);
            s.bodies[0].spacing = dx;
            let (value, particles, steps, cpu_s, wall_s) = timed(|| plate_period(&s));
            eprintln!(
                "plate, {method}, dx = {dx} m: T = {value:.5} s ({:+.2} %), {cpu_s:.1} s CPU",
                100.0 * (value / plate_reference - 1.0)
            );
            rows.push(Row {
                problem: "oscillating plate: first period",
                method: method.into(),
                spacing: dx,
                particles,
                steps,
                cpu_s,
                wall_s,
                value,
                reference: plate_reference,
            });
        }
    }

    let punch_reference = header_number("punch_centred_quarter_convergence.csv", "richardson_force_at_final_depth_N");
    for (formulation, method) in
        [(Formulation::UpdatedLagrangian, "SPH updated-Lagrangian"), (Formulation::TotalLagrangian, "SPH total-Lagrangian")]
    {
        for dx in [1.0e-3, 0.5e-3, 0.25e-3] {
            let mut s = load("punch_centred_quarter.toml");
            s.sph.formulation = formulation;
            s.bodies[0].spacing = dx;
            // The bottom layer fixed, the top layer of the footprint driven, at every spacing.
            s.boundaries[0].region.max[2] = dx;
            s.boundaries[1].region.min[2] = 0.005 - dx;
            let (value, particles, steps, cpu_s, wall_s) = timed(|| punch_force(&s));
            eprintln!(
                "punch, {method}, dx = {dx} m: F = {value:.1} N ({:+.2} %), {cpu_s:.1} s CPU",
                100.0 * (value / punch_reference - 1.0)
            );
            rows.push(Row {
                problem: "centred punch (quarter): force at 0.1 mm",
                method: method.into(),
                spacing: dx,
                particles,
                steps,
                cpu_s,
                wall_s,
                value,
                reference: punch_reference,
            });
        }
    }

    let mut out = String::new();
    writeln!(out, "# made by: cargo run --release --example accuracy_cost (sphsolid {}), 1 thread", env!("CARGO_PKG_VERSION")).unwrap();
    writeln!(out, "# reference: Richardson estimates of reference/cantilever_modal.csv ({plate_reference} s) and reference/punch_centred_quarter_convergence.csv ({punch_reference} N)").unwrap();
    writeln!(out, "# cpu_s: user + system CPU seconds of the run (set-up included), wall_s: wall seconds").unwrap();
    writeln!(out, "problem,method,spacing_m,particles,steps,cpu_s,wall_s,value,reference,relative_error").unwrap();
    for r in &rows {
        writeln!(
            out,
            "{},{},{},{},{},{:.3},{:.3},{:.8e},{:.8e},{:.6e}",
            r.problem,
            r.method,
            r.spacing,
            r.particles,
            r.steps,
            r.cpu_s,
            r.wall_s,
            r.value,
            r.reference,
            (r.value - r.reference) / r.reference
        )
        .unwrap();
    }
    let dir = root().join("results");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("accuracy_cost.csv");
    std::fs::write(&path, out).unwrap();
    eprintln!("wrote {}", Path::new(&path).display());
}
