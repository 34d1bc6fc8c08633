//! Validation does not hang on big scenes (issue 13, item 5): its work grows as O(n log n) in
//! the number of probes and of bodies, not O(n²).
//!
//! Each scene is built as text, and the time of `scene::parse` at n and 4n is compared: an
//! O(n log n) check takes ~4–5× as long at 4n, an O(n²) one 16×; the test asserts < 8, which
//! a loaded CI machine still meets (the ratio does not depend on the machine's speed, and the
//! best of three runs of each size takes the noise of a shared core out). The sizes are large
//! enough (≥ 0.05 s at n) that the fixed cost of parsing a small file does not hide the trend.
//! The bound — 250 000 probes checked in under 2 s — is a speed, so it is measured by
//! the criterion benchmark `cargo bench --bench scene_validation`, not asserted here.

use sphsolid::scene;
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::common::big_scenes::{blocks_on_a_plate, bodies_scene, probes_scene};

/// The tests of this file run one at a time (cargo runs tests in parallel threads), so that
/// one's timing does not include another's work (cargo runs the test binaries one after
/// another, so other files' tests do not overlap these).
static SERIAL: Mutex<()> = Mutex::new(());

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
