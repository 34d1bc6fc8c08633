//! The full time step, 3D elastic-plastic (the `scenes/bench_3d.toml` block: power-law
//! aluminium, radial return, artificial viscosity, Bonet–Lok correction, bottom fixed, top
//! driven), at h = 2.4·dx on cubic blocks of 22³ ≈ 10 k, 47³ ≈ 100 k and 100³ = 1 M particles,
//! on 1 and 2 threads (explicit rayon pools). Throughput is in particle-steps (criterion's
//! elements/s). Also the neighbour-list rebuild alone (ghosts, grid, lists), in particles/s.
//!
//! Printed to stderr per size: the mean neighbour count within h and within the search radius
//! h·(1 + skin), and the peak resident memory (VmHWM) per particle after set-up and the
//! measured steps (the sizes run in increasing order, so each peak is that size's).
//!
//! Group `step_3d_shuffled` (issue 5, item 2: no cache cliff): the 100 k block with its
//! particles randomly permuted first, stepped in that order (`kept`: every neighbour is a cache
//! miss) and after one re-sort into spatial order (`resorted`), both with `sph.reorder = "off"`
//! so the order stays as set; and, for comparison, the set-up order (`setup_order`, as in the
//! group above). Also prints the wall time of that one re-sort.
//!
//! Group `step_2d_variable_resolution`: see [`variable_resolution`].
//!
//! Run: `cargo bench --bench step` (about 5 minutes; the 1 M case needs ~1 GB and ~30 s to set
//! up); `cargo bench --bench step -- shuffled` for the shuffled group alone.
//! `SPHSOLID_PLAIN_LOOPS=1` measures the plain (non-vectorised) loops (the bench passes it to
//! each simulation as its backend); `SPHSOLID_BACKEND=plain|avx2|avx512|auto` picks any backend
//! (it wins over `SPHSOLID_PLAIN_LOOPS`; a backend this CPU lacks stops the bench at set-up).

#[path = "common/bench_scene.rs"]
mod bench_scene;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput};
use sphsolid::neighbours::CellGrid;
use sphsolid::scene::Scene;
use sphsolid::simd::Backend;
use sphsolid::simulation::SimulationOptions;
use sphsolid::Simulation;
use std::time::Duration;

/// The bench_3d scene resized to a cube of `side` particles, run without output.
/// The simulation options of the bench: the backend named by `SPHSOLID_BACKEND`, else the plain
/// loops with `SPHSOLID_PLAIN_LOOPS=1`, else `auto`.
fn options() -> SimulationOptions {
    let plain = std::env::var("SPHSOLID_PLAIN_LOOPS").is_ok_and(|v| !v.is_empty() && v != "0");
    let backend = match std::env::var("SPHSOLID_BACKEND").as_deref() {
        Ok("plain") => Backend::Plain,
        Ok("avx2") => Backend::Avx2,
        Ok("avx512") => Backend::Avx512,
        Ok("auto") => Backend::Auto,
        Ok(other) if !other.is_empty() => panic!("SPHSOLID_BACKEND={other}: expected plain, avx2, avx512 or auto"),
        _ if plain => Backend::Plain,
        _ => Backend::Auto,
    };
    SimulationOptions { backend, ..SimulationOptions::default() }
}

fn scene(side: usize) -> Scene {
    let mut s = bench_scene::bench_cube(side);
    s.run.end_time = 1.0;
    s.run.output_interval = 1.0;
    s
}

/// Peak resident set size of this process (bytes), from /proc/self/status.
fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
}

fn step(c: &mut Criterion) {
    let pools: Vec<(usize, rayon::ThreadPool)> =
        [1, 2].iter().map(|&t| (t, rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap())).collect();
    let mut group = c.benchmark_group("step_3d_elastic_plastic");
    group.sampling_mode(SamplingMode::Flat);
    for (side, label) in [(22usize, "10k"), (47, "100k"), (100, "1M")] {
        let sc = scene(side);
        let mut sim = pools[1].1.install(|| Simulation::<3>::with_options(&sc, options()).unwrap());
        let n = sim.n_real();
        let h = sim.kernel().support_radius;
        let inside = CellGrid::build(&sim.particles().position, h).neighbour_list(&sim.particles().position, h).mean_count();
        eprintln!(
            "step {label}: {n} particles, mean neighbours {inside:.1} within h, {:.1} within h·(1 + skin); pair loops: {}",
            sim.mean_neighbours(),
            sim.backend().name()
        );
        let (samples, time) = if side >= 100 { (10, 8) } else { (10, 4) };
        group.sample_size(samples).measurement_time(Duration::from_secs(time)).warm_up_time(Duration::from_secs(1));
        group.throughput(Throughput::Elements(n as u64));
        for (threads, pool) in &pools {
            group.bench_function(BenchmarkId::new(format!("{threads}thread"), label), |b| {
                b.iter(|| pool.install(|| sim.step(f64::INFINITY).unwrap()))
            });
        }
        for (threads, pool) in &pools {
            group.bench_function(BenchmarkId::new(format!("rebuild_{threads}thread"), label), |b| {
                b.iter(|| pool.install(|| sim.force_neighbour_rebuild()))
            });
        }
        if let Some(peak) = peak_rss() {
            eprintln!(
                "step {label}: peak resident memory {:.0} MB = {:.0} bytes per particle ({} steps, {} rebuilds so far)",
                peak as f64 / 1e6,
                peak as f64 / n as f64,
                sim.steps(),
                sim.rebuilds()
            );
        }
    }
    group.finish();
}

fn shuffled(c: &mut Criterion) {
    let pools: Vec<(usize, rayon::ThreadPool)> =
        [1, 2].iter().map(|&t| (t, rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap())).collect();
    let mut group = c.benchmark_group("step_3d_shuffled");
    group.sampling_mode(SamplingMode::Flat);
    let (side, label) = (47usize, "100k");
    let mut sc = scene(side);
    sc.sph.reorder = sphsolid::scene::Reorder::Off;
    let mut kept = pools[1].1.install(|| Simulation::<3>::with_options(&sc, options()).unwrap());
    let n = kept.n_real();
    let set_up = kept.index_spread();
    let order = sphsolid::particles::pseudo_random_permutation(n, 0x2545_f491_4f6c_dd1d);
    pools[1].1.install(|| kept.permute_particles(&order));
    let mut resorted = pools[1].1.install(|| Simulation::<3>::with_options(&sc, options()).unwrap());
    pools[1].1.install(|| resorted.permute_particles(&order));
    let t0 = std::time::Instant::now();
    pools[0].1.install(|| resorted.resort());
    let resort_s = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    pools[0].1.install(|| resorted.force_neighbour_rebuild());
    let rebuild_s = t0.elapsed().as_secs_f64();
    let mut set_up_order = pools[1].1.install(|| Simulation::<3>::with_options(&sc, options()).unwrap());
    eprintln!(
        "shuffled {label}: {n} particles; index spread {set_up:.0} (set-up order), {:.0} (shuffled), {:.0} (re-sorted); one re-sort of the shuffled order with its rebuild {resort_s:.3} s, a rebuild alone {rebuild_s:.3} s (1 thread)",
        kept.index_spread(),
        resorted.index_spread()
    );
    group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    group.throughput(Throughput::Elements(n as u64));
    for (name, sim) in [("kept", &mut kept), ("resorted", &mut resorted), ("setup_order", &mut set_up_order)] {
        for (threads, pool) in &pools {
            group.bench_function(BenchmarkId::new(format!("{name}_{threads}thread"), label), |b| {
                b.iter(|| pool.install(|| sim.step(f64::INFINITY).unwrap()))
            });
        }
    }
    group.finish();
}

/// Group `step_2d_variable_resolution` (issue 14, item 1; docs/theory.md §27): the
/// `scenes/two_blocks_2d.toml` collision with the left block at 1/10 of its spacing (0.1 mm,
/// 6000 particles, beside the right block's 36 at 1 mm: `mixed_1_10`), against a uniform scene
/// of about the same particle count, both blocks at 0.125 mm (6144 particles: `uniform`), on one
/// thread. Under variable resolution the plain pair loops run (the AVX-512 records assume one h),
/// so the uniform scene is also measured on them (`uniform_plain`), which separates the cost of
/// the per-pair h from that of the loops. The target: `mixed_1_10` within 30 % of the
/// uniform scene's particle-steps per second. Run alone: `cargo bench --bench step -- variable`.
fn variable_resolution(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let base = sphsolid::scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_blocks_2d.toml")).unwrap();
    let mut mixed = base.clone();
    mixed.bodies[0].spacing /= 10.0;
    let mut uniform = base;
    for b in &mut uniform.bodies {
        b.spacing = 0.125e-3;
    }
    let plain = SimulationOptions { backend: Backend::Plain, ..SimulationOptions::default() };
    let mut group = c.benchmark_group("step_2d_variable_resolution");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    for (name, scene, opts) in [("mixed_1_10", &mixed, options()), ("uniform", &uniform, options()), ("uniform_plain", &uniform, plain)] {
        let mut sim = pool.install(|| Simulation::<2>::with_options(scene, opts).unwrap());
        let n = sim.n_real();
        eprintln!(
            "variable resolution {name}: {n} particles, mean neighbours {:.1} within h·(1 + skin); pair loops: {}",
            sim.mean_neighbours(),
            sim.backend().name()
        );
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new(name, n), |b| b.iter(|| pool.install(|| sim.step(f64::INFINITY).unwrap())));
    }
    group.finish();
}

/// The 10 k bench block (3D, plastic, viscosity, correction) with the artificial stress of
/// docs/theory.md (7.1)–(7.3) (ε = 0.3, n = 4) against the same block without it, on one
/// thread: `with` on the run's backend (the momentum pass takes the term vectorised since
/// 25 Dec), `with_plain` on the plain loops, `without` on the run's backend. Run alone:
/// `cargo bench --bench step -- artificial`.
fn artificial_stress(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let without = scene(22);
    let mut with = without.clone();
    with.sph.artificial_stress = Some(sphsolid::scene::ArtificialStress { epsilon: 0.3, exponent: 4.0 });
    let plain = SimulationOptions { backend: Backend::Plain, ..SimulationOptions::default() };
    let mut group = c.benchmark_group("step_3d_artificial_stress");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    for (name, scene, opts) in [("with", &with, options()), ("with_plain", &with, plain), ("without", &without, options())] {
        let mut sim = pool.install(|| Simulation::<3>::with_options(scene, opts).unwrap());
        // Past the start, so the block is loaded and has tensile principal stresses.
        for _ in 0..20 {
            pool.install(|| sim.step(f64::INFINITY).unwrap());
        }
        let n = sim.n_real();
        eprintln!("artificial stress {name}: {n} particles; pair loops: {}", sim.backend().name());
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new(name, n), |b| b.iter(|| pool.install(|| sim.step(f64::INFINITY).unwrap())));
    }
    group.finish();
}

criterion_group!(benches, shuffled, step, variable_resolution, artificial_stress);
criterion_main!(benches);
