//! What validating a big scene costs (issue 13, item 5: "250 000 probes checked in under 2 s"):
//! `scene::parse` — reading, checking every field, the overlap and probe tests — of a 2D scene
//! with 250 000 probes and of one with 50 000 bodies. The scaling itself (O(n log n), not
//! O(n²)) is asserted in tests/integration/scene_scaling.rs as a ratio; the seconds are here.
//!
//! Run: `cargo bench --bench scene_validation` (about 1 min).

#[path = "../tests/integration/common/big_scenes.rs"]
mod big_scenes;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use sphsolid::scene;
use std::path::Path;
use std::time::Duration;

fn validation(c: &mut Criterion) {
    let mut group = c.benchmark_group("scene_validation");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10).measurement_time(Duration::from_secs(10)).warm_up_time(Duration::from_secs(1));
    let probes = big_scenes::probes_scene(250_000);
    group.bench_function("probes_250000", |b| b.iter(|| scene::parse(&probes, Path::new("big.toml")).unwrap()));
    let bodies = big_scenes::bodies_scene(50_000);
    group.bench_function("bodies_50000", |b| b.iter(|| scene::parse(&bodies, Path::new("big.toml")).unwrap()));
    group.finish();
}

criterion_group!(benches, validation);
criterion_main!(benches);
