//! Big scenes built as text, for the validation's scaling tests (tests/integration/scene_scaling.rs)
//! and its benchmark (benches/scene_validation.rs): many probes, many bodies, many bodies on one.
#![allow(dead_code)]

use std::fmt::Write;
use std::path::Path;

/// `two_blocks_2d` (its probes removed) with `n` probes inside the left block.
pub fn probes_scene(n: usize) -> String {
    let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_blocks_2d.toml")).unwrap();
    let mut text = base[..base.find("[[probes]]").expect("the base has probes")].to_string();
    for i in 0..n {
        let (x, y) = (0.0005 + 0.009 * (i % 1000) as f64 / 1000.0, 0.0005 + 0.005 * (i / 1000 % 1000) as f64 / 1000.0);
        writeln!(text, "[[probes]]\nname = \"p{i}\"\npoint = [{x}, {y}]").unwrap();
    }
    text
}

/// `n` small 2D blocks (2 × 2 particles, a spacing apart) on a square grid.
pub fn bodies_scene(n: usize) -> String {
    let mut text = String::from(
        "name = \"many\"\ndimension = 2\n[run]\nend_time = 1.0e-5\noutput_interval = 1.0e-5\n\
         [materials.al]\ndensity = 2700.0\nyoungs_modulus = 68.6e9\npoisson_ratio = 0.3\n",
    );
    let side = (n as f64).sqrt().ceil() as usize;
    for i in 0..n {
        let (x, y) = (0.003 * (i % side) as f64, 0.003 * (i / side) as f64);
        writeln!(
            text,
            "[[bodies]]\nname = \"b{i}\"\nmaterial = \"al\"\nspacing = 1.0e-3\nshape = {{ type = \"box\", min = [{x}, {y}], max = [{}, {}] }}",
            x + 0.002,
            y + 0.002
        )
        .unwrap();
    }
    text
}

/// `n` small 2D blocks (2 × 2 particles) standing on one plate 10 particles thick, touching
/// it: every block is a candidate pair with the plate, whose particle count grows with n.
pub fn blocks_on_a_plate(n: usize) -> String {
    let length = 0.003 * n as f64;
    let mut text = format!(
        "name = \"plate\"\ndimension = 2\n[run]\nend_time = 1.0e-5\noutput_interval = 1.0e-5\n\
         [materials.al]\ndensity = 2700.0\nyoungs_modulus = 68.6e9\npoisson_ratio = 0.3\n\
         [[bodies]]\nname = \"plate\"\nmaterial = \"al\"\nspacing = 1.0e-3\nshape = {{ type = \"box\", min = [0.0, -0.01], max = [{length}, 0.0] }}\n"
    );
    for i in 0..n {
        let x = 0.003 * i as f64;
        writeln!(
            text,
            "[[bodies]]\nname = \"b{i}\"\nmaterial = \"al\"\nspacing = 1.0e-3\nshape = {{ type = \"box\", min = [{x}, 0.0], max = [{}, 0.002] }}",
            x + 0.002
        )
        .unwrap();
    }
    text
}
