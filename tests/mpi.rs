//! Distributed runs under a real MPI launcher (docs/theory.md §29): `mpirun -n 1` and `-n 2`
//! of the binary, outputs compared byte for byte with each other and with the plain run;
//! a checkpoint written on 2 ranks resumes on 1 (and without the launcher) and one written on 1
//! resumes on 2, as the uninterrupted run; a total-Lagrangian run gives the plain run's files
//! too; an instability stops both ranks with one message; a scene refused is refused once. Built
//! without the `mpi` feature, the binary started on 2 ranks must say how to build it.
//!
//! Needs `mpirun` (Debian: openmpi-bin); without one every test prints SKIPPED, unless
//! SPHSOLID_REQUIRE_MPI is set (CI), where a missing launcher fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_sphsolid");

fn mpirun() -> Option<PathBuf> {
    let found = std::env::var_os("PATH").and_then(|paths| std::env::split_paths(&paths).map(|d| d.join("mpirun")).find(|p| p.is_file()));
    if found.is_none() {
        assert!(std::env::var_os("SPHSOLID_REQUIRE_MPI").is_none(), "SPHSOLID_REQUIRE_MPI is set but no mpirun is on PATH");
        eprintln!("SKIPPED: no mpirun on PATH (install openmpi-bin and libopenmpi-dev to run the MPI tests)");
    }
    found
}

/// `mpirun -n ranks sphsolid run scene --out out --threads 1 --quiet --force`.
fn launch(mpirun: &Path, ranks: usize, scene: &Path, out: &Path) -> Output {
    launch_with(mpirun, ranks, scene, &["--out".as_ref(), out.as_os_str(), "--force".as_ref()])
}

/// `mpirun -n ranks sphsolid run scene ARGS --threads 1 --quiet`.
fn launch_with(mpirun: &Path, ranks: usize, scene: &Path, args: &[&std::ffi::OsStr]) -> Output {
    Command::new(mpirun)
        .args(["--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string(), BIN, "run"])
        .arg(scene)
        .args(args)
        .args(["--threads", "1", "--quiet"])
        .output()
        .expect("mpirun starts")
}

fn plain(scene: &Path, out: &Path) -> Output {
    Command::new(BIN).arg("run").arg(scene).arg("--out").arg(out).args(["--threads", "1", "--quiet", "--force"]).output().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-mpi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A shipped scene with text edits (each must occur once), written into `dir`.
fn edited(name: &str, edits: &[(&str, &str)], dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap();
    for (from, to) in edits {
        assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once in {name}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Every output file but summary.json (wall times) is byte for byte the same in `a` and `b`;
/// returns how many were compared.
fn same_outputs(a: &Path, b: &Path) -> usize {
    let mut n = 0;
    for entry in std::fs::read_dir(a).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name == "summary.json" || name.starts_with('.') || name.contains("manifest") {
            continue;
        }
        let x = std::fs::read(a.join(&name)).unwrap();
        let y = std::fs::read(b.join(&name)).unwrap_or_else(|e| panic!("{} lacks {name}: {e}", b.display()));
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
        n += 1;
    }
    n
}

fn ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what} failed ({:?}):\n{}", o.status, String::from_utf8_lossy(&o.stderr));
}

fn compare_ranks(name: &str, edits: &[(&str, &str)]) {
    compare_ranks_in(name.trim_end_matches(".toml"), name, edits);
}

/// [`compare_ranks`] in the scratch folder `tag` (tests of one scene run at the same time).
fn compare_ranks_in(tag: &str, name: &str, edits: &[(&str, &str)]) {
    if !cfg!(feature = "mpi") {
        eprintln!("SKIPPED: {name} on 1 and 2 ranks needs `--features mpi`");
        return;
    }
    let Some(mpirun) = mpirun() else { return };
    let dir = scratch(tag);
    let scene = edited(name, edits, &dir);
    ok(&plain(&scene, &dir.join("plain")), "the plain run");
    ok(&launch(&mpirun, 1, &scene, &dir.join("one")), "the run on 1 rank");
    ok(&launch(&mpirun, 2, &scene, &dir.join("two")), "the run on 2 ranks");
    let n = same_outputs(&dir.join("one"), &dir.join("two"));
    assert!(n >= 4, "{name}: only {n} files compared");
    assert_eq!(same_outputs(&dir.join("plain"), &dir.join("two")), n);
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("two/summary.json")).unwrap()).unwrap();
    let d = &summary["distributed"];
    assert_eq!(d["ranks"], 2, "{summary}");
    let per_rank: Vec<u64> = d["particles_per_rank"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(per_rank.iter().sum::<u64>(), summary["particles"].as_u64().unwrap());
    assert!(per_rank.iter().all(|&k| k > 0), "{per_rank:?}");
    // The plain run's summary has no such record.
    let p: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("plain/summary.json")).unwrap()).unwrap();
    assert!(p.get("distributed").is_none());
    // Only rank 0's folder: the other rank's scratch folder is gone.
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_blocks_2d_on_1_and_2_ranks() {
    compare_ranks("two_blocks_2d.toml", &[("end_time = 6.0e-5", "end_time = 3.0e-5")]);
}

#[test]
fn offset_collision_on_1_and_2_ranks() {
    compare_ranks("paper_offset_collision.toml", &[("end_time = 1.2e-4", "end_time = 2.0e-5")]);
}

#[test]
fn punch_with_symmetry_planes_on_1_and_2_ranks() {
    compare_ranks("punch_centred_quarter.toml", &[("end_time = 1.0e-4", "end_time = 1.0e-5")]);
}

/// The total-Lagrangian formulation (fixed reference lists, F) on the plastic punch with
/// tangent hourglass control: the pieces built once from the reference lists (docs/theory.md §29).
#[test]
fn total_lagrangian_punch_on_1_and_2_ranks() {
    compare_ranks_in(
        "punch_centred_quarter_tl",
        "punch_centred_quarter.toml",
        &[
            ("end_time = 1.0e-4", "end_time = 1.0e-5"),
            ("output_interval = 1.0e-5", "output_interval = 2.5e-6"),
            ("[sph]\n", "[sph]\nformulation = \"total_lagrangian\"\nhourglass_control = 1.0\nhourglass_scaling = \"tangent\"\n"),
        ],
    );
}

/// A run checkpointed on `write` ranks (`--checkpoint-every`, to its end) and resumed with
/// `--resume` on `resume` ranks (0: the plain binary, no launcher) from its last checkpoint,
/// taken between the last two outputs: the folder must end byte for byte as the uninterrupted
/// plain run's. The last snapshot and summary.json are removed before the resume, so the
/// resumed run must write them again from the checkpoint's state (the run's lists in pass
/// order, gathered from the ranks' pieces: docs/theory.md §29).
fn checkpoint_and_resume(tag: &str, write: usize, resume: usize) {
    if !cfg!(feature = "mpi") {
        eprintln!("SKIPPED: checkpoints on MPI ranks need `--features mpi`");
        return;
    }
    let Some(mpirun) = mpirun() else { return };
    let dir = scratch(tag);
    // Outputs at 0, 1, 2 × 10⁻⁵ s; a checkpoint at 1.3 × 10⁻⁵ s. 3D: the vectorised pass 1
    // partitions the lists there (2D runs the plain loops, which keep the rebuild order).
    let scene = edited("paper_offset_collision.toml", &[("end_time = 1.2e-4", "end_time = 2.0e-5")], &dir);
    ok(&plain(&scene, &dir.join("plain")), "the plain run");
    let cut = dir.join("cut");
    let every = ["--out".as_ref(), cut.as_os_str(), "--force".as_ref(), "--checkpoint-every".as_ref(), "1.3e-5".as_ref()];
    ok(&launch_with(&mpirun, write, &scene, &every), &format!("the checkpointed run on {write} ranks"));
    assert!(cut.join("checkpoint.bin").is_file(), "rank 0 wrote the checkpoint");
    let ckpt = std::fs::read(cut.join("checkpoint.bin")).unwrap();
    for f in ["snapshot_00002.vtu", "summary.json"] {
        std::fs::remove_file(cut.join(f)).unwrap();
    }
    let o = if resume == 0 {
        Command::new(BIN).arg("run").arg(&scene).arg("--resume").arg(&cut).args(["--threads", "1", "--quiet"]).output().unwrap()
    } else {
        launch_with(&mpirun, resume, &scene, &["--resume".as_ref(), cut.as_os_str()])
    };
    ok(&o, &format!("the resume on {resume} ranks"));
    assert!(cut.join("snapshot_00002.vtu").is_file(), "the resumed run wrote the last snapshot again");
    assert_eq!(std::fs::read(cut.join("checkpoint.bin")).unwrap(), ckpt, "a resume without --checkpoint-every keeps the checkpoint");
    let n = same_outputs(&dir.join("plain"), &cut);
    assert!(n >= 7, "{n} files compared");
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(cut.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed", "{summary}");
    assert_eq!(summary["distributed"]["ranks"].as_u64(), (resume > 0).then_some(resume as u64), "{summary}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn checkpoint_on_2_ranks_resumes_on_1() {
    checkpoint_and_resume("ckpt21", 2, 1);
}

#[test]
fn checkpoint_on_1_rank_resumes_on_2() {
    checkpoint_and_resume("ckpt12", 1, 2);
}

#[test]
fn checkpoint_on_2_ranks_resumes_without_mpirun() {
    checkpoint_and_resume("ckpt20", 2, 0);
}

/// A density bound the impact breaks at once: both ranks stop (exit 3) at the same step, the
/// diagnosis printed once, and rank 0's summary records it as the plain run's does.
#[test]
fn an_instability_stops_every_rank_with_one_diagnosis() {
    if !cfg!(feature = "mpi") {
        eprintln!("SKIPPED: needs `--features mpi`");
        return;
    }
    let Some(mpirun) = mpirun() else { return };
    let dir = scratch("unstable");
    let scene = edited(
        "two_blocks_2d.toml",
        &[("[materials.aluminium]", "[stability]\nmax_density_ratio = 1.0001\n\n[materials.aluminium]")],
        &dir,
    );
    let p = plain(&scene, &dir.join("plain"));
    assert_eq!(p.status.code(), Some(3), "the plain run stops unstable");
    let o = launch(&mpirun, 2, &scene, &dir.join("two"));
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("error: ").count(), 1, "one message:\n{err}");
    assert!(err.contains("density ratio"), "{err}");
    let plain_err = String::from_utf8_lossy(&p.stderr);
    let line = |s: &str| s.lines().find(|l| l.starts_with("error: ")).unwrap_or_default().to_string();
    assert_eq!(line(&err), line(&plain_err), "the same diagnosis as the plain run");
    same_outputs(&dir.join("plain"), &dir.join("two"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scene refused on every rank (a Courant number out of range) is refused once, by rank 0's
/// message, exit 2, nothing written.
#[test]
fn a_refused_scene_is_refused_once() {
    if !cfg!(feature = "mpi") {
        eprintln!("SKIPPED: needs `--features mpi`");
        return;
    }
    let Some(mpirun) = mpirun() else { return };
    let dir = scratch("refused");
    let scene = edited("punch_centred_quarter.toml", &[("cfl = 0.3", "cfl = -0.3")], &dir);
    let o = launch(&mpirun, 2, &scene, &dir.join("two"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.matches("error: ").count(), 1, "one message:\n{err}");
    assert!(err.contains("run.cfl"), "{err}");
    assert!(!dir.join("two").exists(), "a refused run writes nothing");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Built without the feature and started on 2 ranks: exit 2 and how to build it, once.
#[test]
fn without_the_feature_mpirun_says_how_to_build() {
    if cfg!(feature = "mpi") {
        eprintln!("SKIPPED: this binary has MPI (the message is for builds without it)");
        return;
    }
    let Some(mpirun) = mpirun() else { return };
    let dir = scratch("nofeature");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_blocks_2d.toml");
    let o = launch(&mpirun, 2, &scene, &dir.join("two"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.matches("--features mpi").count(), 1, "printed once:\n{err}");
    assert!(!dir.join("two").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
