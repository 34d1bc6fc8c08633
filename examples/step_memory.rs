//! Peak memory per particle of the 3D elastic-plastic step (issue 5), in a fresh process:
//! builds the `scenes/bench_3d.toml` block resized to side³ particles, runs a few steps and
//! one forced neighbour rebuild, and prints the peak resident set (VmHWM) per particle, with
//! the time of the steps and of the rebuild.
//!
//! `cargo run --release --example step_memory -- 100` (side 100: 1 M particles).
//!
//! Scene mode, for the memory formula of `sphsolid::resources` (docs/theory.md (24.1)): any
//! scene rebuilt at a spacing (as `sphsolid study` rebuilds its levels), optionally with another
//! support ratio or formulation, run for a few steps; prints the peak resident set per particle
//! beside the expected neighbour count and the formula's estimate.
//!
//! `cargo run --release --example step_memory -- scenes/bench_3d.toml 2.5e-4 [SUPPORT_RATIO] [ul|tl] [STEPS]`
//!
//! Like `sphsolid run`, everything runs on a worker of the rayon pool (`rayon::scope`), so the
//! parallel loops of a step start from a worker rather than being handed over by the main
//! thread (before 14 Dec the example ran from the main thread: about 10–40 % slower on 1 thread).

#[path = "../benches/common/bench_scene.rs"]
mod bench_scene;

use sphsolid::Simulation;
use std::time::Instant;

fn peak_rss() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok()).unwrap_or(0) * 1024
}

/// CPU time of this process so far (s, user + system, 10 ms resolution), from /proc/self/stat.
fn cpu_time() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    // Fields 14 and 15 of the file (utime, stime) are 12 and 13 after the name.
    let ticks = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn main() {
    let scene_mode = std::env::args().nth(1).is_some_and(|a| a.ends_with(".toml"));
    rayon::scope(|_| if scene_mode { measure_scene() } else { measure() });
}

/// Scene mode (see the module docs).
fn measure_scene() {
    let args: Vec<String> = std::env::args().collect();
    let mut s = sphsolid::scene::load(std::path::Path::new(&args[1])).expect("scene");
    let h: f64 = args.get(2).map(|a| a.parse().expect("spacing (m)")).expect("a spacing (m)");
    s = sphsolid::study::ladder::scene_at_spacing(&s, h, &sphsolid::study::ladder::layer_bounds(&s)).expect("scene at that spacing");
    if let Some(r) = args.get(3) {
        s.sph.support_ratio = r.parse().expect("support ratio");
    }
    match args.get(4).map(String::as_str) {
        Some("tl") => s.sph.formulation = sphsolid::scene::Formulation::TotalLagrangian,
        Some("ul") => s.sph.formulation = sphsolid::scene::Formulation::UpdatedLagrangian,
        _ => {}
    }
    let steps: usize = args.get(5).map_or(5, |a| a.parse().expect("steps"));
    let before = peak_rss();
    match s.dimension {
        2 => run_scene::<2>(&s, steps, before),
        _ => run_scene::<3>(&s, steps, before),
    }
}

fn run_scene<const D: usize>(s: &sphsolid::scene::Scene, steps: usize, before: u64) {
    let mut sim = Simulation::<D>::new(s).unwrap();
    let n = sim.n_real() as f64;
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let per_step = t0.elapsed().as_secs_f64() / steps as f64;
    sim.force_neighbour_rebuild();
    let peak = peak_rss();
    let coarse = s.bodies.iter().filter(|b| !b.rigid).map(|b| b.spacing).fold(0.0, f64::max);
    let radius = s.sph.support_ratio * coarse * (1.0 + s.sph.skin);
    let fine = s.bodies.iter().map(|b| b.spacing).fold(f64::INFINITY, f64::min);
    let expected = sphsolid::resources::expected_neighbours(radius, fine, D);
    let tl = s.sph.formulation == sphsolid::scene::Formulation::TotalLagrangian;
    let estimate = sphsolid::resources::memory_bytes(D, tl, n, expected);
    println!(
        "{}: {D}D {}, support ratio {}, {} particles, {:.1} expected / {:.1} mean neighbours, {} threads: \
         peak resident {:.1} MB ({:.1} MB before set-up) = {:.0} B/particle, ({:.0} B/particle above {:.0} MB); \
         formula {:.1} MB ({:+.1} %); step {:.3e} particle-steps/s",
        s.name,
        if tl { "total-Lagrangian" } else { "updated-Lagrangian" },
        s.sph.support_ratio,
        sim.n_real(),
        expected,
        sim.mean_neighbours(),
        rayon::current_num_threads(),
        peak as f64 / 1e6,
        before as f64 / 1e6,
        peak as f64 / n,
        (peak as f64 - sphsolid::resources::BASE_BYTES) / n,
        sphsolid::resources::BASE_BYTES / 1e6,
        estimate / 1e6,
        100.0 * (estimate / peak as f64 - 1.0),
        n / per_step,
    );
}

fn measure() {
    let side: usize = std::env::args().nth(1).map_or(100, |a| a.parse().expect("side: a whole number"));
    let steps: usize = std::env::args().nth(2).map_or(5, |a| a.parse().expect("steps: a whole number"));
    let s = bench_scene::bench_cube(side);
    let t0 = Instant::now();
    let mut sim = Simulation::<3>::new(&s).unwrap();
    let setup = t0.elapsed().as_secs_f64();
    let n = sim.n_real() as f64;
    let after_setup = peak_rss();
    sim.step(f64::INFINITY).unwrap();
    let (t0, c0) = (Instant::now(), cpu_time());
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let per_step = t0.elapsed().as_secs_f64() / steps as f64;
    let cpu_step = (cpu_time() - c0) / steps as f64;
    let rebuilds = 3;
    let (t0, c0) = (Instant::now(), cpu_time());
    for _ in 0..rebuilds {
        sim.force_neighbour_rebuild();
    }
    let rebuild = t0.elapsed().as_secs_f64() / rebuilds as f64;
    let cpu_rebuild = (cpu_time() - c0) / rebuilds as f64;
    let peak = peak_rss();
    println!(
        "{} particles, {} threads: set-up {setup:.2} s (peak {:.0} B/particle); step {:.3} s = {:.3e} particle-steps/s; \
         rebuild {:.3} s = {:.2} µs/particle; peak resident {:.0} MB = {:.0} bytes/particle; \
         CPU time (all threads) per particle: step {:.3} µs, rebuild {:.2} µs",
        sim.n_real(),
        rayon::current_num_threads(),
        after_setup as f64 / n,
        per_step,
        n / per_step,
        rebuild,
        rebuild / n * 1e6,
        peak as f64 / 1e6,
        peak as f64 / n,
        cpu_step / n * 1e6,
        cpu_rebuild / n * 1e6
    );
}
