//! The bench_3d scene resized to a cube of `side` particles, shared by `benches/step.rs` and
//! `examples/step_memory.rs` (included by path: neither is a library target).

use sphsolid::scene::{self, Region, Scene, Shape};
use std::path::Path;

/// `scenes/bench_3d.toml` as a cube of `side`³ particles: bottom layer fixed, top layer driven.
pub fn bench_cube(side: usize) -> Scene {
    let mut s = scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench_3d.toml")).unwrap();
    let dx = s.bodies[0].spacing;
    let l = side as f64 * dx;
    s.bodies[0].shape = Shape::Box { min: [0.0; 3], max: [l; 3] };
    s.boundaries[0].region = Region { min: [-1.0; 3], max: [1.0, 1.0, dx] };
    s.boundaries[1].region = Region { min: [-1.0, -1.0, l - dx], max: [1.0; 3] };
    s
}
