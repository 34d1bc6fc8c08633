//! Validation does not hang on big scenes (issue 13, item 5): its work grows as O(n log n) in
//! the number of probes and of bodies, not O(n²).
//!
//! Each scene is built as text, and the time of `scene::parse` at n and 4n is compared: an
//! O(n log n) check takes ~4–5× as long at 4n, an O(n²) one 16×; the test asserts < 8, which
//! a loaded CI machine still meets (the ratio does not depend on the machine's speed, and the
//! best of three runs of each size takes the noise of a shared core out). The sizes are large
//! enough (≥ 0.05 s at n) that the fixed cost of parsing a small file does not hide the trend.
//! The bound — 250 000 probes checked in under 2 s — is asserted loosely (10 s), since
//! a slow CI machine may be several times slower than a developer's.

use sphsolid::scene;
use std::fmt::Write;
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// `two_blocks_2d` (its probes removed) with `n` probes inside the left block.
fn probes_scene(n: usize) -> String {
    let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_blocks_2d.toml")).unwrap();
    let mut text = base[..base.find("[[probes]]").expect("the base has probes")].to_string();
    for i in 0..n {
        let (x, y) = (0.0005 + 0.009 * (i % 1000) as f64 / 1000.0, 0.0005 + 0.005 * (i / 1000 % 1000) as f64 / 1000.0);
        writeln!(text, "[[probes]]\nname = \"p{i}\"\npoint = [{x}, {y}]").unwrap();
    }
    text
}

/// `n` small 2D blocks (2 × 2 particles, a spacing apart) on a square grid.
fn bodies_scene(n: usize) -> String {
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

/// The tests of this file run one at a time (cargo runs tests in parallel threads), so that
/// one's timing does not include another's work (cargo runs the test binaries one after
/// another, so other files' tests do not overlap these).
static SERIAL: Mutex<()> = Mutex::new(());

/// `n` small 2D blocks (2 × 2 particles) standing on one plate 10 particles thick, touching
/// it: every block is a candidate pair with the plate, whose particle count grows with n.
fn blocks_on_a_plate(n: usize) -> String {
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

/// The best of `runs` times of parsing `text` (which must be valid).
fn parse_time(text: &str, runs: usize) -> Duration {
    (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            let s = scene::parse(text, Path::new("big.toml")).unwrap_or_else(|e| panic!("{e}"));
            let t = t0.elapsed();
            drop(s);
            t
        })
        .min()
        .unwrap()
}

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn assert_sub_quadratic(what: &str, n: usize, make: fn(usize) -> String) {
    let _serial = one_at_a_time();
    let (small, large) = (make(n), make(4 * n));
    let (t1, t4) = (parse_time(&small, 3), parse_time(&large, 3));
    let ratio = t4.as_secs_f64() / t1.as_secs_f64();
    eprintln!("{what}: n = {n}: {t1:?}, 4n: {t4:?}, ratio {ratio:.2} (O(n log n) ~4.5, O(n²) 16)");
    assert!(ratio < 8.0, "{what}: validation time grows {ratio:.1}× from n = {n} to 4n: quadratic (n: {t1:?}, 4n: {t4:?})");
}

#[test]
fn probes_are_checked_in_n_log_n() {
    assert_sub_quadratic("probes", 20_000, probes_scene);
}

#[test]
fn bodies_are_checked_in_n_log_n() {
    assert_sub_quadratic("bodies", 5_000, bodies_scene);
}

#[test]
fn bodies_touching_one_large_body_are_checked_in_n_log_n() {
    assert_sub_quadratic("blocks on a plate", 1_500, blocks_on_a_plate);
}

#[test]
fn a_quarter_million_probes_check_in_seconds() {
    let _serial = one_at_a_time();
    let text = probes_scene(250_000);
    let t = parse_time(&text, 1);
    eprintln!("250 000 probes: {t:?}");
    assert!(t < Duration::from_secs(10), "250 000 probes took {t:?} (the issue's bound is 2 s on a developer's machine)");
}

#[test]
fn fifty_thousand_bodies_check_in_seconds() {
    let _serial = one_at_a_time();
    let text = bodies_scene(50_000);
    let t = parse_time(&text, 1);
    eprintln!("50 000 bodies: {t:?}");
    assert!(t < Duration::from_secs(20), "50 000 bodies took {t:?}");
}
