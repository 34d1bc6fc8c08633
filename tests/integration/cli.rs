//! The command-line program as a user meets it: results independent of the thread count
//! (issue 2, item 10e), bad scenes refused before anything is written, and an unstable run
//! stopped with a diagnosis while its earlier output is kept.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// Runs `scene` on 1 and 2 threads: every output file but summary.json (which holds wall times)
/// must be byte-identical. Returns the number of files compared.
fn assert_thread_independent(scene: &Path, label: &str) -> usize {
    assert_thread_independent_with(scene, label, &[])
}

/// As [`assert_thread_independent`], with `extra` arguments to both runs (e.g. a backend).
fn assert_thread_independent_with(scene: &Path, label: &str, extra: &[&str]) -> usize {
    let mut dirs = Vec::new();
    for threads in ["1", "2"] {
        let out = temp_dir(&format!("{label}_threads{threads}"));
        let st = bin()
            .args(["run", scene.to_str().unwrap(), "--quiet", "--threads", threads])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .status()
            .unwrap();
        assert!(st.success(), "{label}: run on {threads} thread(s) failed");
        dirs.push(out);
    }
    let mut names: Vec<_> = std::fs::read_dir(&dirs[0]).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert!(names.len() > 8, "{label}: expected snapshots and histories, got {names:?}");
    let mut other: Vec<_> = std::fs::read_dir(&dirs[1]).unwrap().map(|e| e.unwrap().file_name()).collect();
    other.sort();
    assert_eq!(names, other, "{label}: the two runs wrote different files");
    for name in &names {
        if name == "summary.json" {
            continue;
        }
        let a = std::fs::read(dirs[0].join(name)).unwrap();
        let b = std::fs::read(dirs[1].join(name)).unwrap();
        assert!(a == b, "{label}: {name:?} differs between 1 and 2 threads");
    }
    let summary = std::fs::read_to_string(dirs[1].join("summary.json")).unwrap();
    assert!(summary.contains("\"threads\": 2") && summary.contains("\"status\": \"completed\""), "{summary}");
    for d in dirs {
        std::fs::remove_dir_all(d).ok();
    }
    names.len() - 1
}

#[test]
fn one_and_two_threads_give_bit_identical_outputs() {
    assert_thread_independent(&scene_path("two_blocks_2d.toml"), "two_blocks_2d");
}

/// Variable resolution (issue 14, docs/theory.md §27) keeps results independent of the thread
/// count: the per-particle h, the pair h_IJ and the per-particle Verlet trigger are evaluated in
/// each particle's own gather, and the sums are still taken in fixed blocks. Two scenes: the
/// colliding `two_blocks_2d` with nested 0.5 and 0.25 mm zones at the left block's contact face
/// (free bodies moving 1.2 mm: neighbour rebuilds and re-sorts across the zone, contact between
/// a refined and a plain body), and the shipped refined punch (3D, three lattices, a symmetry
/// plane through all of them) to 4 µs.
#[test]
fn refined_scenes_give_bit_identical_outputs_on_one_and_two_threads() {
    let left = "max = [0.01, 0.006]\n";
    let zones = "max = [0.01, 0.006]\n\
[[bodies.refine]]\n\
region = { min = [0.006, 0.001], max = [0.01, 0.005] }\n\
spacing = 0.5e-3\n\
[[bodies.refine]]\n\
region = { min = [0.008, 0.002], max = [0.01, 0.004] }\n\
spacing = 0.25e-3\n";
    // Scenes in a folder of this test's own (`write_scene`'s is shared and cleared by others).
    let d = temp_dir("refined_scenes");
    std::fs::create_dir_all(&d).unwrap();
    let two = d.join("two_blocks_refined.toml");
    std::fs::write(&two, two_blocks_with(left, zones).replacen("name = \"two_blocks_2d\"", "name = \"two_blocks_refined\"", 1)).unwrap();
    let n = assert_thread_independent(&two, "two_blocks_refined");
    let punch = std::fs::read_to_string(scene_path("punch_offset_refined.toml")).unwrap();
    let (end, every) = ("end_time = 1.0e-4", "output_interval = 1.0e-5");
    assert!(punch.contains(end) && punch.contains(every), "fixture text not in the scene");
    let short = punch.replacen(end, "end_time = 4.0e-6", 1).replacen(every, "output_interval = 1.0e-6", 1);
    let short_path = d.join("punch_offset_refined_short.toml");
    std::fs::write(&short_path, short).unwrap();
    let m = assert_thread_independent(&short_path, "punch_offset_refined");
    std::fs::remove_dir_all(&d).ok();
    eprintln!(
        "refined scenes: {n} files (two_blocks_refined) and {m} files (punch_offset_refined to 4 µs) byte-identical on 1 and 2 threads"
    );
}

/// The AVX2 backend's fixed-order lane sums keep results independent of the thread count too:
/// `two_blocks_2d` (2D, contact, whole run) and `punch_centred` to 10 µs (3D, viscosity, the
/// kernel factors stored by pass 1 for pass 2), both with `--backend avx2`. Skipped (SKIPPED on
/// stderr) on a CPU without AVX2 and FMA.
#[test]
fn avx2_backend_gives_bit_identical_outputs_on_one_and_two_threads() {
    if !sphsolid::simd::Backend::avx2_available() {
        eprintln!("SKIPPED avx2 thread independence: this CPU has no AVX2 and FMA; nothing was compared");
        return;
    }
    let n = assert_thread_independent_with(&scene_path("two_blocks_2d.toml"), "two_blocks_2d_avx2", &["--backend", "avx2"]);
    let d = temp_dir("avx2_scenes");
    std::fs::create_dir_all(&d).unwrap();
    let punch = std::fs::read_to_string(scene_path("punch_centred.toml")).unwrap();
    let (end, every) = ("end_time = 1.0e-4", "output_interval = 1.0e-5");
    assert!(punch.contains(end) && punch.contains(every), "fixture text not in the scene");
    let short = punch.replacen(end, "end_time = 1.0e-5", 1).replacen(every, "output_interval = 1.0e-6", 1);
    let short_path = d.join("punch_centred_short.toml");
    std::fs::write(&short_path, short).unwrap();
    let m = assert_thread_independent_with(&short_path, "punch_centred_avx2", &["--backend", "avx2"]);
    std::fs::remove_dir_all(&d).ok();
    eprintln!("avx2: {n} files (two_blocks_2d) and {m} files (punch_centred to 10 µs) byte-identical on 1 and 2 threads");
}

fn write_scene(name: &str, text: &str) -> PathBuf {
    let d = temp_dir("scenes");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn two_blocks_with(from: &str, to: &str) -> String {
    let base = std::fs::read_to_string(scene_path("two_blocks_2d.toml")).unwrap();
    assert!(base.contains(from), "fixture text `{from}` not in the scene");
    base.replacen(from, to, 1)
}

/// A refused scene: exit code 2, the message names the file and the field, and no output folder.
#[test]
fn bad_scenes_are_refused_before_anything_is_written() {
    let cases = [
        ("poisson_ratio = 0.3", "poisson_ratio = 0.5", "materials.aluminium.poisson_ratio"),
        ("youngs_modulus = 68.6e9", "youngs_modulus = -1.0", "materials.aluminium.youngs_modulus"),
        ("spacing = 1.0e-3", "spacing = 0.0", "spacing"),
        ("cfl = 0.3", "cfl = 0.3\ncfll = 0.2", "cfll"),
        ("material = \"aluminium\"", "material = \"alu\"", "material"),
        ("min = [0.012, 0.002]", "min = [0.005, 0.002]", "overlap"),
    ];
    for (k, (from, to, field)) in cases.iter().enumerate() {
        let path = write_scene(&format!("bad{k}.toml"), &two_blocks_with(from, to));
        let out = temp_dir(&format!("bad{k}"));
        let o = bin().args(["run", path.to_str().unwrap(), "--quiet", "--out"]).arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(&format!("bad{k}.toml")), "case {k} does not name the file: {err}");
        assert!(err.contains(field), "case {k} does not name `{field}`: {err}");
        assert!(!out.exists(), "case {k} wrote output");
    }
}

/// A fixed Δt above the stable limit is refused with both numbers; allowed, the run blows up,
/// stops with a diagnosis (exit code 3), and keeps what it wrote before.
#[test]
fn unstable_time_step_is_refused_then_diagnosed() {
    let text = two_blocks_with("cfl = 0.3", "cfl = 0.3\ndt = 2.0e-6");
    let path = write_scene("dt.toml", &text);
    let out = temp_dir("dt");
    let o = bin().args(["run", path.to_str().unwrap(), "--quiet", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("run.dt") && err.contains("2.0000e-6") && err.contains("stable limit"), "{err}");
    assert!(!out.exists());

    let text = two_blocks_with("cfl = 0.3", "cfl = 0.3\ndt = 2.0e-6\nallow_unstable_dt = true\noutput_interval = 2.0e-6");
    let text = text.replacen("output_interval = 1.0e-5\n", "", 1);
    let path = write_scene("dt_allowed.toml", &text);
    let o = bin().args(["run", path.to_str().unwrap(), "--quiet", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("unstable") || err.contains("non-finite") || err.contains("escaping"), "{err}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"unstable"), "{summary}");
    assert!(out.join("snapshot_00000.vtu").exists(), "the first snapshot was not kept");
}

/// `--backend plain` runs the reference loops and agrees with the default backend to round-off
/// (the energy histories: same rows, every value within 1e-9 of its column's scale); an unknown
/// backend is refused by the argument parser with the allowed values and writes nothing.
#[test]
fn backend_flag_selects_the_pair_loops() {
    let mut energy = Vec::new();
    for backend in ["plain", "auto"] {
        let out = temp_dir(&format!("backend-{backend}"));
        let o = bin()
            .args(["run", scene_path("two_blocks_2d.toml").to_str().unwrap(), "--quiet", "--backend", backend, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{backend}: {}", String::from_utf8_lossy(&o.stderr));
        energy.push(std::fs::read_to_string(out.join("energy.csv")).unwrap());
    }
    let rows = |t: &str| -> Vec<Vec<f64>> { t.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect() };
    let (plain, auto) = (rows(&energy[0]), rows(&energy[1]));
    assert_eq!(plain.len(), auto.len());
    // Columns 1..=6 are energies (J/m); the balance error (last) is a ratio near round-off.
    for c in 1..plain[0].len() - 1 {
        let scale = plain.iter().fold(0.0f64, |m, r| m.max(r[c].abs())).max(1e-300);
        for (p, a) in plain.iter().zip(&auto) {
            assert!((p[c] - a[c]).abs() <= 1e-9 * scale, "column {c}: plain {} vs auto {}", p[c], a[c]);
        }
    }
    let out = temp_dir("backend-bad");
    let o =
        bin().args(["run", scene_path("two_blocks_2d.toml").to_str().unwrap(), "--backend", "gpu", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--backend") && err.contains("plain") && err.contains("avx512") && err.contains("avx2"), "{err}");
    assert!(!out.exists());
}

/// `sphsolid check SCENE | head -1`: the reader closes the pipe before the report is printed.
/// The binary ends with the shell's broken-pipe code (128 + SIGPIPE = 141) and no panic, as
/// Unix filters do, instead of the panic of Rust's `println!` on a closed stdout.
#[test]
fn a_closed_stdout_pipe_ends_check_quietly() {
    // The read end is closed before the child starts, so its first write fails: no race.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = bin().arg("check").arg(scene_path("punch_offset.toml")).stdout(writer).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "check panicked on a closed pipe: {stderr}");
    assert_eq!(out.status.code(), Some(141), "exit status {:?}, stderr: {stderr}", out.status);
}
