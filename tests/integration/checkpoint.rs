//! Checkpoint and resume (issue 13, items 1–2): a run stopped midway and resumed from its
//! checkpoint writes every output file byte for byte as the uninterrupted run does, at 1 and 2
//! threads, under the updated- and the total-Lagrangian formulation; a changed scene, a
//! missing, corrupt or foreign checkpoint and a changed output folder are refused (exit 2);
//! SIGINT stops the binary cleanly (exit 130) and `--resume` finishes the run.
//!
//! The updated-Lagrangian scene has all three things that make a state hard to restart: plastic
//! flow (the plastic state per body), penalty contact between two bodies (contact lists), and
//! re-sorts (`sph.reorder = "always"`: the particle order and the model's indices change at
//! every neighbour rebuild), plus a symmetry plane (mirror ghosts), a velocity boundary (its
//! particle indices renumbered by each re-sort; reactions) and artificial viscosity. The
//! boundary is on the right block: the re-sort keys are cells counted from the lowest particle
//! (in the left block), so it is the right block whose order the re-sorts change.
//! The total-Lagrangian formulation allows neither contact nor re-sorts, so its scene is one
//! plastic block punched under a symmetry plane (deformation gradients, fixed reference lists).
//!
//! `summary.json` holds wall times, so it is compared with its timing fields removed, and the
//! checkpoint file (wall seconds so far) is not compared; every other file byte for byte.

use sphsolid::run::{run, RunOptions, RunResult};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const BLOCKS: &str = r#"
name = "ckpt_blocks"
dimension = 2
plane = "strain"
[run]
end_time = 2.0e-5
output_interval = 2.5e-6
cfl = 0.3
[sph]
support_ratio = 2.4
gradient_correction = true
reorder = "always"
[sph.artificial_viscosity]
alpha = 1.0
beta = 1.0
[contact]
model = "penalty"
stiffness = 1.0
[materials.aluminium]
density = 2700.0
youngs_modulus = 68.6e9
poisson_ratio = 0.3
[materials.aluminium.plasticity]
yield_stress = 100.0e6
hardening = "power"
hardening_c = 0.002
hardening_n = 10.0
[[bodies]]
name = "left"
material = "aluminium"
spacing = 1.0e-3
velocity = [100.0, 0.0]
[bodies.shape]
type = "box"
min = [0.0, 0.0]
max = [0.01, 0.006]
[[bodies]]
name = "right"
material = "aluminium"
spacing = 1.0e-3
velocity = [-100.0, 0.0]
[bodies.shape]
type = "box"
min = [0.0105, 0.0]
max = [0.0165, 0.006]
[[boundaries]]
type = "velocity"
body = "right"
region = { min = [0.016, -1.0], max = [1.0, 1.0] }
velocity = [-100.0, 0.0]
components = ["x"]
[[symmetry]]
axis = "y"
position = 0.0
[[probes]]
name = "contact_face"
point = [0.0095, 0.0005]
"#;

const PUNCH_TL: &str = r#"
name = "ckpt_punch_tl"
dimension = 2
plane = "strain"
[run]
end_time = 2.0e-5
output_interval = 2.5e-6
cfl = 0.3
[sph]
support_ratio = 2.4
gradient_correction = true
formulation = "total_lagrangian"
hourglass_control = 1.0
[sph.artificial_viscosity]
alpha = 0.5
beta = 0.0
[contact]
model = "none"
[materials.aluminium]
density = 2700.0
youngs_modulus = 68.6e9
poisson_ratio = 0.3
[materials.aluminium.plasticity]
yield_stress = 100.0e6
hardening = "power"
hardening_c = 0.002
hardening_n = 10.0
[[bodies]]
name = "block"
material = "aluminium"
spacing = 0.5e-3
[bodies.shape]
type = "box"
min = [0.0, 0.0]
max = [0.01, 0.005]
[[boundaries]]
type = "fixed"
body = "block"
region = { min = [-1.0, -1.0], max = [1.0, 0.0005] }
[[boundaries]]
type = "velocity"
body = "block"
region = { min = [-1.0, 0.0045], max = [0.002, 1.0] }
velocity = [0.0, -10.0]
[[symmetry]]
axis = "x"
position = 0.0
[[probes]]
name = "under_punch"
point = [0.00025, 0.004]
"#;

/// A fresh scratch folder for this test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-ckpt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes the scene text to `dir/<name>.toml` and loads it.
fn scene_file(dir: &Path, name: &str, text: &str) -> (PathBuf, sphsolid::scene::Scene) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let scene = sphsolid::scene::load(&path).unwrap();
    (path, scene)
}

fn options(out: &Path) -> RunOptions {
    RunOptions { out_dir: out.to_path_buf(), quiet: true, checkpoint_every: Some(5.0e-6), ..RunOptions::default() }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

/// Every file of a run folder (but the checkpoint), summary.json without its timing fields, the
/// run manifest without the checkpoint's entry.
fn folder(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    folder_with(dir, false)
}

/// [`folder`]; with `other_scene_file`, the manifest without the scene file's path and the hash
/// that includes it (two runs of one scene text from two scratch folders).
fn folder_with(dir: &Path, other_scene_file: bool) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name == sphsolid::checkpoint::FILE_NAME {
            continue;
        }
        let mut bytes = std::fs::read(&path).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            let o = v.as_object_mut().unwrap();
            for k in ["wall_time_s", "particle_steps_per_second", "stage_time_s", "threads"] {
                o.remove(k);
            }
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        if name == sphsolid::output::folder::MANIFEST_FILE {
            // The checkpoint is left out, so is its entry in the run manifest (an interrupted
            // run has one where the uninterrupted run may not).
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            v["files"].as_array_mut().unwrap().retain(|f| f != sphsolid::checkpoint::FILE_NAME);
            if other_scene_file {
                let o = v.as_object_mut().unwrap();
                o.remove("scene_file");
                o.remove("scene_hash");
            }
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        files.insert(name, bytes);
    }
    files
}

fn assert_same_folders(a: &Path, b: &Path, what: &str) {
    assert_same_folders_with(a, b, what, false)
}

fn assert_same_folders_with(a: &Path, b: &Path, what: &str, other_scene_file: bool) {
    let (fa, fb) = (folder_with(a, other_scene_file), folder_with(b, other_scene_file));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>(), "{what}: the same files");
    for (name, bytes) in &fa {
        assert!(bytes == &fb[name], "{what}: {name} differs");
    }
}

/// The CSV column of `file` named `column`, as numbers.
fn column(dir: &Path, file: &str, column: &str) -> Vec<f64> {
    let mut rd = csv::Reader::from_path(dir.join(file)).unwrap();
    let k = rd.headers().unwrap().iter().position(|h| h == column).unwrap();
    rd.records().map(|r| r.unwrap()[k].parse().unwrap()).collect()
}

/// The uninterrupted run, then the same run stopped after `stop` steps and resumed, at
/// `threads` threads; returns the uninterrupted run's folder and result.
fn stop_and_resume(tag: &str, text: &str, name: &str, stop: u64, threads: usize) -> (PathBuf, RunResult) {
    let dir = scratch(tag);
    let (_, scene) = scene_file(&dir, name, text);
    let full = dir.join("full");
    let whole = in_pool(threads, || run(&scene, &options(&full))).unwrap();
    let cut = dir.join("cut");
    let first = in_pool(threads, || run(&scene, &RunOptions { stop_at_step: Some(stop), ..options(&cut) })).unwrap();
    assert_eq!(first.summary.status, sphsolid::output::RunStatus::Interrupted);
    assert_eq!(first.summary.steps, stop, "stopped where asked");
    assert!(first.summary.steps < whole.summary.steps / 2 + whole.summary.steps / 4, "stopped midway");
    let resumed = in_pool(threads, || run(&scene, &RunOptions { mode: sphsolid::output::Mode::Resume, ..options(&cut) })).unwrap();
    assert_eq!(resumed.summary.status, sphsolid::output::RunStatus::Completed);
    assert_same_folders(&full, &cut, &format!("{name}, {threads} thread(s), stopped at step {stop}"));
    (full, whole)
}

#[test]
fn updated_lagrangian_plastic_contact_resorting_run_resumes_bit_for_bit() {
    // Step 137: between two rebuilds and between two outputs (lists partitioned by 7 or so
    // steps since the rebuild); step 41 lands elsewhere in the rebuild cycle.
    let (full1, whole) = stop_and_resume("ul1", BLOCKS, "ckpt_blocks", 137, 1);
    let s = &whole.summary;
    assert!(s.resorts >= 5, "the run re-sorts ({} re-sorts)", s.resorts);
    assert!(column(&full1, "energy.csv", "plastic_dissipation_J").last().unwrap() > &0.0, "plastic flow");
    assert!(column(&full1, "energy.csv", "contact_energy_J").iter().any(|&e| e > 0.0), "contact");
    let (full2, _) = stop_and_resume("ul2", BLOCKS, "ckpt_blocks", 41, 2);
    assert_same_folders_with(&full1, &full2, "1 vs 2 threads", true);
    for f in [full1, full2] {
        std::fs::remove_dir_all(f.parent().unwrap()).ok();
    }
}

/// The same run with a refined zone in the left block (0.5 mm in the 1 mm lattice, docs/theory.md
/// §27): the resumed simulation takes the checkpoint's lists, in the order of its last re-sort,
/// and must take its per-particle kernel constants for those lists, not for the set-up's.
#[test]
fn variable_resolution_resorting_run_resumes_bit_for_bit() {
    let refined = BLOCKS.replace(
        "max = [0.01, 0.006]\n",
        "max = [0.01, 0.006]\n[[bodies.refine]]\nregion = { min = [0.006, 0.0], max = [0.01, 0.004] }\nspacing = 0.5e-3\n",
    );
    let (_, whole) = stop_and_resume("vr", &refined, "ckpt_blocks_refined", 137, 1);
    assert!(whole.summary.resorts >= 5, "the run re-sorts ({} re-sorts)", whole.summary.resorts);
}

#[test]
fn total_lagrangian_plastic_run_resumes_bit_for_bit() {
    let (full1, _) = stop_and_resume("tl1", PUNCH_TL, "ckpt_punch_tl", 250, 1);
    assert!(column(&full1, "energy.csv", "plastic_dissipation_J").last().unwrap() > &0.0, "plastic flow");
    let (full2, _) = stop_and_resume("tl2", PUNCH_TL, "ckpt_punch_tl", 111, 2);
    assert_same_folders_with(&full1, &full2, "1 vs 2 threads", true);
    for f in [full1, full2] {
        std::fs::remove_dir_all(f.parent().unwrap()).ok();
    }
}

fn sphsolid_bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

/// A run with a checkpoint in `dir/cut`, and its scene file.
fn interrupted_run(dir: &Path) -> (PathBuf, PathBuf) {
    let (path, scene) = scene_file(dir, "ckpt_blocks", BLOCKS);
    let cut = dir.join("cut");
    run(&scene, &RunOptions { stop_at_step: Some(60), ..options(&cut) }).unwrap();
    (path, cut)
}

fn refused(args: &[&std::ffi::OsStr]) -> String {
    let out = sphsolid_bin().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "refused with exit 2: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn resume_refuses_a_changed_scene_and_bad_checkpoints() {
    let dir = scratch("refuse");
    let (scene, cut) = interrupted_run(&dir);
    let ckpt = cut.join(sphsolid::checkpoint::FILE_NAME);
    let before = folder(&cut);
    let run_arg = std::ffi::OsStr::new("run");
    let resume = |scene: &Path| refused(&[run_arg, scene.as_os_str(), "--resume".as_ref(), cut.as_os_str(), "--quiet".as_ref()]);

    // A changed scene: the end time and a body's (and its boundary's) velocity.
    let changed = dir.join("changed.toml");
    std::fs::write(
        &changed,
        BLOCKS.replace("end_time = 2.0e-5", "end_time = 3.0e-5").replace("velocity = [-100.0, 0.0]", "velocity = [-90.0, 0.0]"),
    )
    .unwrap();
    let msg = resume(&changed);
    assert!(msg.contains("run.end_time (0.00002 → 0.00003)"), "{msg}");
    assert!(msg.contains("bodies[1].velocity ([-100.0, 0.0] → [-90.0, 0.0])"), "{msg}");
    assert!(msg.contains("checkpoint.bin"), "{msg}");
    assert_eq!(folder(&cut), before, "a refusal writes nothing");

    // Missing, corrupt (one flipped byte), cut short, another format version.
    let good = std::fs::read(&ckpt).unwrap();
    std::fs::remove_file(&ckpt).unwrap();
    assert!(resume(&scene).contains("no checkpoint here"));
    let mut bad = good.clone();
    bad[good.len() / 2] ^= 0x10;
    std::fs::write(&ckpt, &bad).unwrap();
    assert!(resume(&scene).contains("corrupt checkpoint"));
    std::fs::write(&ckpt, &good[..good.len() - 100]).unwrap();
    assert!(resume(&scene).contains("corrupt checkpoint"));
    let mut other = good.clone();
    other[sphsolid::checkpoint::format::MAGIC.len()] = 99;
    std::fs::write(&ckpt, &other).unwrap();
    assert!(resume(&scene).contains("format version 99"));
    std::fs::write(&ckpt, b"something else entirely").unwrap();
    assert!(resume(&scene).contains("not a sphsolid checkpoint"));
    assert_eq!(folder(&cut), before, "refusals write nothing");

    // The output folder's rules: a foreign file, another scene's run, no folder at all.
    std::fs::write(&ckpt, &good).unwrap();
    std::fs::write(cut.join("notes.txt"), "mine").unwrap();
    let msg = resume(&scene);
    assert!(msg.contains("notes.txt") && msg.contains("not outputs of a run"), "{msg}");
    std::fs::remove_file(cut.join("notes.txt")).unwrap();
    let other = dir.join("other.toml");
    std::fs::write(&other, BLOCKS.replace("name = \"ckpt_blocks\"", "name = \"other\"")).unwrap();
    let msg = resume(&other);
    assert!(msg.contains("another scene") && msg.contains("ckpt_blocks"), "{msg}");
    let none = dir.join("none");
    let msg = refused(&[run_arg, scene.as_os_str(), "--resume".as_ref(), none.as_os_str(), "--quiet".as_ref()]);
    assert!(msg.contains("no run to resume"), "{msg}");
    assert!(!none.exists(), "a refused resume creates no folder");
    assert_eq!(folder(&cut), before, "refusals write nothing");

    // An output file changed since the checkpoint.
    std::fs::write(&ckpt, &good).unwrap();
    let energy = cut.join("energy.csv");
    let good_energy = std::fs::read(&energy).unwrap();
    let mut text = good_energy.clone();
    text[40] = if text[40] == b'1' { b'2' } else { b'1' };
    std::fs::write(&energy, &text).unwrap();
    let msg = resume(&scene);
    assert!(msg.contains("energy.csv") && msg.contains("changed since"), "{msg}");
    // --checkpoint-every must be a positive time.
    let msg = refused(&[run_arg, scene.as_os_str(), "--checkpoint-every".as_ref(), "-1".as_ref()]);
    assert!(msg.contains("--checkpoint-every") && msg.contains("positive"), "{msg}");

    // Comments, blank lines and key order are not the scene: that resume goes through.
    std::fs::write(&energy, &good_energy).unwrap();
    let relaid = dir.join("relaid.toml");
    let text = BLOCKS
        .replace("cfl = 0.3\n", "# a comment\n\ncfl   =   0.3 # the Courant number\n")
        .replace("end_time = 2.0e-5\noutput_interval = 2.5e-6", "output_interval = 2.5e-6\nend_time = 2.0e-5");
    assert_ne!(text, BLOCKS);
    std::fs::write(&relaid, text).unwrap();
    let out = sphsolid_bin().arg("run").arg(&relaid).arg("--resume").arg(&cut).arg("--quiet").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(cut.join(".sphsolid-run")).unwrap()).unwrap();
    assert_eq!(manifest["state"], "finished");
    assert!(manifest["files"].as_array().unwrap().iter().any(|f| f == sphsolid::checkpoint::FILE_NAME), "the checkpoint is listed");
    // A fresh rerun of the scene removes the checkpoint (and a half-written one) with the rest.
    std::fs::write(cut.join("checkpoint.bin.tmp"), "half").unwrap();
    let scene_now = sphsolid::scene::load(&scene).unwrap();
    run(&scene_now, &RunOptions { out_dir: cut.clone(), quiet: true, ..RunOptions::default() }).unwrap();
    assert!(!ckpt.exists() && !cut.join("checkpoint.bin.tmp").exists(), "a rerun without checkpoints leaves none");
    std::fs::remove_dir_all(&dir).ok();
}

/// Every line of a CSV file is complete: ends with a newline and has the header's field count.
fn assert_whole_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{}: last line complete", path.display());
    let mut lines = text.lines();
    let fields = lines.next().unwrap().split(',').count();
    let mut rows = 0;
    for l in lines {
        assert_eq!(l.split(',').count(), fields, "{}: a whole row: {l}", path.display());
        rows += 1;
    }
    rows
}

#[test]
fn sigint_stops_cleanly_with_exit_130_and_resume_finishes_the_run() {
    let dir = scratch("sigint");
    // Long enough to be caught midway: about 20 000 steps, 1–2 s of stepping; the signal goes at
    // t = 4e-5 s, 4 % of the run.
    // Without the pushing boundary, which would drive the right block 0.2 m in that time.
    let push = BLOCKS.find("[[boundaries]]").unwrap()..BLOCKS.find("[[symmetry]]").unwrap();
    let mut text = BLOCKS.to_string();
    text.replace_range(push, "");
    let text = text.replace("end_time = 2.0e-5", "end_time = 1.0e-3").replace("output_interval = 2.5e-6", "output_interval = 2.0e-5");
    let (scene, _) = scene_file(&dir, "ckpt_blocks", &text);
    let cut = dir.join("cut");
    let mut child = sphsolid_bin().arg("run").arg(&scene).arg("--out").arg(&cut).arg("--quiet").arg("--threads").arg("1").spawn().unwrap();
    // After the first output past t = 0.
    let started = std::time::Instant::now();
    while !cut.join("snapshot_00002.vtu").exists() {
        assert!(started.elapsed().as_secs() < 120, "the run writes its outputs");
        assert!(child.try_wait().unwrap().is_none(), "still running when the signal is sent");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "exit code of an interrupted run");

    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(cut.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let reached = summary["simulated_time_s"].as_f64().unwrap();
    assert!(reached > 2.0e-5 && reached < 1.0e-3, "stopped midway: t = {reached}");
    // Consistent folder: whole CSV rows, one energy row per listed snapshot, every listed
    // snapshot present and no other, no temporary files.
    let energy_rows = assert_whole_rows(&cut.join("energy.csv"));
    assert_whole_rows(&cut.join("probes.csv"));
    assert_whole_rows(&cut.join("reactions.csv"));
    let pvd = std::fs::read_to_string(cut.join("ckpt_blocks.pvd")).unwrap();
    let listed: Vec<&str> = pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|f| f.trim_end_matches("\"/>")).collect();
    assert_eq!(listed.len(), energy_rows, "one energy row per snapshot");
    let times = column(&cut, "energy.csv", "time_s");
    assert_eq!(*times.last().unwrap(), reached, "the final row is at the time reached");
    for f in &listed {
        assert!(cut.join(f).is_file(), "{f} listed and present");
    }
    let on_disk = std::fs::read_dir(&cut).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".vtu")).count();
    assert_eq!(on_disk, listed.len(), "only listed snapshots");
    assert!(std::fs::read_dir(&cut).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")), "no temporary file");

    let resumed = sphsolid_bin().arg("run").arg(&scene).arg("--resume").arg(&cut).arg("--quiet").status().unwrap();
    assert_eq!(resumed.code(), Some(0));
    let full = dir.join("full");
    let whole = sphsolid_bin().arg("run").arg(&scene).arg("--out").arg(&full).arg("--quiet").status().unwrap();
    assert_eq!(whole.code(), Some(0));
    assert_same_folders(&full, &cut, "interrupted by SIGINT and resumed");
    std::fs::remove_dir_all(&dir).ok();
}

/// The restart itself, below the run loop: a simulation set up afresh and restored from the
/// checkpoint of one that has re-sorted holds every model index at the same particle (by id)
/// and steps on bit for bit.
#[test]
fn restored_simulation_matches_the_original_index_by_index_and_steps_on_identically() {
    use sphsolid::simulation::Simulation;
    let dir = scratch("restore");
    let (path, scene) = scene_file(&dir, "ckpt_blocks", BLOCKS);
    let mut a = Simulation::<2>::new(&scene).unwrap();
    for _ in 0..150 {
        a.step(f64::INFINITY).unwrap();
    }
    assert!(a.resorts() >= 3, "re-sorted since set-up");
    let identity = sphsolid::checkpoint::SceneIdentity::of_file(&path).unwrap();
    let progress = sphsolid::checkpoint::RunProgress::default();
    sphsolid::checkpoint::write(&dir, &a, None, &progress, &identity).unwrap();
    let ck = sphsolid::checkpoint::read::<2>(&dir).unwrap();
    let mut b = Simulation::<2>::new(&scene).unwrap();
    b.restore(ck.state, ck.carried).unwrap();
    let ids = |s: &Simulation<2>| -> Vec<u32> { s.model.constraints.iter().map(|c| s.particles().id[c.particle]).collect() };
    assert_eq!(ids(&a), ids(&b), "each constraint at the same particle");
    assert!(!ids(&a).is_empty());
    let damped = |s: &Simulation<2>| -> Vec<(u32, bool)> {
        let mut v: Vec<_> = (0..s.n_real()).map(|i| (s.particles().id[i], s.model.damped[i])).collect();
        v.sort();
        v
    };
    assert_eq!(damped(&a), damped(&b), "the damping mask by particle");
    for _ in 0..100 {
        a.step(f64::INFINITY).unwrap();
        b.step(f64::INFINITY).unwrap();
    }
    let bits = |s: &Simulation<2>| -> Vec<u64> {
        let p = s.particles();
        p.position
            .iter()
            .chain(&p.velocity)
            .flat_map(|v| v.iter().map(|x| x.to_bits()))
            .chain(p.stress.iter().flat_map(|t| t.0.map(f64::to_bits)))
            .collect()
    };
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    assert!(bits(&a) == bits(&b), "the same state after 100 more steps");
    std::fs::remove_dir_all(&dir).ok();
}
