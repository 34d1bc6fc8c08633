//! What the pressure loads (docs/theory.md (14.7)–(14.10)) cost: the area vectors of the loaded
//! particles are recomputed every step; this compares that pass with the whole step, on the
//! shipped quarter ring (`thick_cylinder_pressure_2d.toml`) at dx = 0.25 mm (3 770 particles)
//! and on the hollow-sphere octant at dx = 1 mm (tests/integration/common/vessel.rs), 1 thread.
//!
//! Run: `cargo bench --bench pressure` (about 20 s).

#[path = "../tests/integration/common/vessel.rs"]
#[allow(dead_code)]
mod vessel;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use sphsolid::Simulation;
use std::time::Duration;

fn pressure(c: &mut Criterion) {
    // One thread: the pass's share of the step, not the pool's scaling.
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    let mut group = c.benchmark_group("pressure");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    {
        let mut ring = Simulation::<2>::new(&vessel::cylinder(2.5e-4)).unwrap();
        eprintln!("ring: {} particles, {} loaded", ring.n_real(), ring.pressure_surface(0).len());
        group.bench_function("ring_step", |b| b.iter(|| ring.step(f64::INFINITY).unwrap()));
        group.bench_function("ring_area_vectors", |b| b.iter(|| std::hint::black_box(ring.pressure_surface(0))));
        let mut ball = Simulation::<3>::new(&vessel::sphere(1e-3)).unwrap();
        eprintln!("sphere octant: {} particles, {} loaded", ball.n_real(), ball.pressure_surface(0).len());
        group.bench_function("sphere_step", |b| b.iter(|| ball.step(f64::INFINITY).unwrap()));
        group.bench_function("sphere_area_vectors", |b| b.iter(|| std::hint::black_box(ball.pressure_surface(0))));
    }
    group.finish();
}

criterion_group!(benches, pressure);
criterion_main!(benches);
