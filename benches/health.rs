//! What the instability detectors (docs/theory.md (15.4)–(15.9)) cost against the step they
//! watch, on the `step_3d_elastic_plastic` cubes of `benches/step.rs` (10 k and 100 k
//! particles, 1 and 2 threads): the whole step (detectors included), the light pass the step
//! runs at its end (`sweep_after_step`: velocities, accelerations, masses, contact energies;
//! the stress side is folded into the stress update), the full pass used off the step
//! (`sweep`), the clumping pair check (every `CLUMP_INTERVAL` steps) and the copy of the
//! state the run loop keeps every `LAST_GOOD_INTERVAL` steps. Prints each one's share of the
//! step time per step (the pass every step, the others divided by their interval).
//!
//! Run: `cargo bench --bench health` (about a minute).

#[path = "common/bench_scene.rs"]
mod bench_scene;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use sphsolid::run::LAST_GOOD_INTERVAL;
use sphsolid::simulation::CLUMP_INTERVAL;
use sphsolid::Simulation;
use std::time::{Duration, Instant};

/// Mean wall time of `f` over `reps` calls (s).
fn mean_time(reps: usize, mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    for _ in 0..reps {
        f();
    }
    t0.elapsed().as_secs_f64() / reps as f64
}

fn health(c: &mut Criterion) {
    let pools: Vec<(usize, rayon::ThreadPool)> =
        [1, 2].iter().map(|&t| (t, rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap())).collect();
    let mut group = c.benchmark_group("health_3d");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    for (side, label) in [(22usize, "10k"), (47, "100k")] {
        let mut sc = bench_scene::bench_cube(side);
        sc.run.end_time = 1.0;
        sc.run.output_interval = 1.0;
        let mut sim = pools[1].1.install(|| Simulation::<3>::new(&sc).unwrap());
        for (threads, pool) in &pools {
            pool.install(|| {
                let step = mean_time(20, || sim.step(f64::INFINITY).unwrap());
                let after = mean_time(50, || {
                    std::hint::black_box(sim.sweep_after_step());
                });
                let sweep = mean_time(50, || {
                    std::hint::black_box(sim.sweep());
                });
                let clump = mean_time(10, || {
                    std::hint::black_box(sim.check_clumping());
                });
                let copy = mean_time(10, || {
                    std::hint::black_box(sim.state.clone());
                });
                eprintln!(
                    "health {label}, {threads} thread(s): step {:.3} ms; per step: end-of-step pass {:.2} % (full pass {:.2} %), clumping {:.2} % (1/{CLUMP_INTERVAL}), last-good copy {:.2} % (1/{LAST_GOOD_INTERVAL})",
                    1e3 * step,
                    100.0 * after / step,
                    100.0 * sweep / step,
                    100.0 * clump / (step * CLUMP_INTERVAL as f64),
                    100.0 * copy / (step * LAST_GOOD_INTERVAL as f64)
                );
            });
            group.bench_function(BenchmarkId::new(format!("end_of_step_pass_{threads}thread"), label), |b| {
                b.iter(|| pool.install(|| std::hint::black_box(sim.sweep_after_step())))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, health);
criterion_main!(benches);
