//! Output folders that never mix two runs, and write errors with their own exit code (issue 13,
//! item 3): a rerun of the same scene replaces the earlier run (no stale snapshot), a folder
//! holding anything else is refused naming it and the foreign files, `--force` clears it; a
//! full disk or a read-only folder exits 4 naming the file and the OS error, leaving complete
//! files only and `summary.json` saying `write_failed`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sphsolid"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid-cli-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// two_blocks_2d (96 particles) with `end_time` and, if given, another name, written into
/// `dir`. Its output interval is 1e-5 s, so end_time = k·1e-5 gives k + 1 snapshots.
fn scene(dir: &Path, file: &str, end_time: f64, name: Option<&str>) -> PathBuf {
    let mut text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_blocks_2d.toml")).unwrap();
    assert_eq!(text.matches("end_time = 6.0e-5").count(), 1);
    text = text.replace("end_time = 6.0e-5", &format!("end_time = {end_time:e}"));
    if let Some(n) = name {
        text = text.replacen("name = \"two_blocks_2d\"", &format!("name = \"{n}\""), 1);
    }
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(scene: &Path, out: &Path, args: &[&str]) -> Output {
    bin().arg("run").arg(scene).args(["--quiet", "--threads", "1", "--out"]).arg(out).args(args).output().unwrap()
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// The files the `.pvd` lists.
fn pvd_files(pvd: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(pvd).unwrap();
    text.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|r| r[..r.find('"').unwrap()].to_string()).collect()
}

fn snapshots(dir: &Path) -> Vec<String> {
    listing(dir).into_iter().filter(|n| n.starts_with("snapshot_")).collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_rerun_of_the_same_scene_replaces_the_earlier_run() {
    let d = temp_dir("rerun");
    let out = d.join("out");
    let long = scene(&d, "long.toml", 6.0e-5, None);
    let o = run(&long, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(snapshots(&out).len(), 7);
    // The same command again, then the scene edited to end sooner (same name: same scene).
    let o = run(&long, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(snapshots(&out).len(), 7);
    let short = scene(&d, "short.toml", 2.0e-5, None);
    let o = run(&short, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // No stale snapshot 3..6 of the longer run: exactly what the new .pvd lists.
    let listed = pvd_files(&out.join("two_blocks_2d.pvd"));
    assert_eq!(listed, ["snapshot_00000.vtu", "snapshot_00001.vtu", "snapshot_00002.vtu"]);
    assert_eq!(snapshots(&out), listed);
    let energy_rows = std::fs::read_to_string(out.join("energy.csv")).unwrap().lines().count() - 1;
    assert_eq!(energy_rows, 3);
    // The manifest names this run's scene file and every file in the folder.
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join(".sphsolid-run")).unwrap()).unwrap();
    assert_eq!(m["scene"], "two_blocks_2d");
    assert_eq!(m["state"], "finished");
    assert!(m["scene_file"].as_str().unwrap().ends_with("short.toml"));
    let mut files: Vec<String> = m["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap().to_string()).collect();
    files.push(".sphsolid-run".into());
    files.sort();
    assert_eq!(files, listing(&out));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn what_a_killed_run_left_is_removed_by_the_rerun() {
    let d = temp_dir("killed");
    let out = d.join("out");
    let s = scene(&d, "s.toml", 2.0e-5, None);
    assert_eq!(run(&s, &out, &[]).status.code(), Some(0));
    // As a kill leaves it: a half-written snapshot, a later snapshot, the manifest "running".
    std::fs::write(out.join("snapshot_00003.vtu.tmp"), "<?xml").unwrap();
    // And pictures of the earlier run drawn by `sphsolid render` into its default render/.
    std::fs::create_dir_all(out.join("render")).unwrap();
    std::fs::write(out.join("render/snapshot_00000_eqps.png"), "png").unwrap();
    std::fs::copy(out.join("snapshot_00002.vtu"), out.join("snapshot_00017.vtu")).unwrap();
    let m = std::fs::read_to_string(out.join(".sphsolid-run")).unwrap().replace("\"finished\"", "\"running\"");
    std::fs::write(out.join(".sphsolid-run"), m).unwrap();
    let o = run(&s, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(snapshots(&out), ["snapshot_00000.vtu", "snapshot_00001.vtu", "snapshot_00002.vtu"]);
    assert!(!out.join("render").exists(), "the earlier run's pictures go with it");
    // A render/ holding something else than pictures is not the program's.
    std::fs::create_dir_all(out.join("render")).unwrap();
    std::fs::write(out.join("render/notes.txt"), "mine").unwrap();
    let o = run(&s, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("\"render\""), "{}", stderr(&o));
    std::fs::remove_dir_all(out.join("render")).unwrap();
    // A folder from before manifests (the same file names, this scene's .pvd) counts as this
    // scene's earlier run.
    std::fs::remove_file(out.join(".sphsolid-run")).unwrap();
    std::fs::copy(out.join("snapshot_00002.vtu"), out.join("snapshot_00009.vtu")).unwrap();
    let o = run(&s, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(snapshots(&out).len(), 3);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_folder_holding_anything_else_is_refused_and_force_clears_it() {
    let d = temp_dir("foreign");
    let out = d.join("out");
    let s = scene(&d, "s.toml", 1.0e-5, None);
    assert_eq!(run(&s, &out, &[]).status.code(), Some(0));
    for k in 0..7 {
        std::fs::write(out.join(format!("notes_{k}.txt")), "mine").unwrap();
    }
    let before = listing(&out);
    let o = run(&s, &out, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains(&format!("output folder {}", out.display())), "{e}");
    assert!(e.contains("\"notes_0.txt\", \"notes_1.txt\", \"notes_2.txt\", \"notes_3.txt\", \"notes_4.txt\" and 2 more"), "{e}");
    assert!(e.contains("--force"), "{e}");
    assert_eq!(listing(&out), before, "a refused run touches nothing");

    // Another scene's run.
    let other = scene(&d, "other.toml", 1.0e-5, Some("other_blocks"));
    let out2 = d.join("out2");
    assert_eq!(run(&s, &out2, &[]).status.code(), Some(0));
    let before = listing(&out2);
    let o = run(&other, &out2, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("holds the run of another scene, \"two_blocks_2d\"") && e.contains("not of \"other_blocks\""), "{e}");
    assert_eq!(listing(&out2), before);

    // --force clears both.
    for (scene, dir, series) in [(&s, &out, "two_blocks_2d"), (&other, &out2, "other_blocks")] {
        let o = run(scene, dir, &["--force"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let mut expected =
            vec![".sphsolid-run", "energy.csv", "probes.csv", "reactions.csv", "snapshot_00000.vtu", "snapshot_00001.vtu", "summary.json"]
                .into_iter()
                .map(String::from)
                .collect::<Vec<_>>();
        expected.push(format!("{series}.pvd"));
        expected.sort();
        assert_eq!(listing(dir), expected);
    }

    // --force does not clear the folder it is run from.
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    let o = bin().current_dir(&out).arg("run").arg(&s).args(["--quiet", "--out", ".", "--force"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds the working directory"), "{}", stderr(&o));
    assert!(out.join("keep.txt").exists());
    std::fs::remove_dir_all(&d).ok();
}

/// A tmpfs mounted at a fresh folder (root only); unmounted when dropped. `None` with the reason
/// where mounting is not possible.
struct Mount(PathBuf);

impl Mount {
    fn tmpfs(dir: &Path, options: &str) -> Result<Mount, String> {
        std::fs::create_dir_all(dir).unwrap();
        let o = Command::new("mount").args(["-t", "tmpfs", "-o", options, "tmpfs"]).arg(dir).output().map_err(|e| format!("mount: {e}"))?;
        if !o.status.success() {
            return Err(format!("mount -t tmpfs -o {options} failed: {}", String::from_utf8_lossy(&o.stderr).trim()));
        }
        Ok(Mount(dir.to_path_buf()))
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_exits_4_leaving_complete_files_and_the_summary() {
    let d = temp_dir("full");
    // 96 particles: a snapshot is ~40 kB, 600 kB hold about 14 of the run's 21.
    let m = match Mount::tmpfs(&d.join("disk"), "size=600k") {
        Ok(m) => m,
        Err(why) => {
            eprintln!("SKIPPED a_full_disk_exits_4_leaving_complete_files_and_the_summary: {why} (needs root to mount a small tmpfs)");
            return;
        }
    };
    let out = m.0.join("out");
    let s = scene(&d, "s.toml", 2.0e-4, None);
    let o = run(&s, &out, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(e.contains("cannot write") && e.contains(&out.display().to_string()) && e.contains("No space left on device"), "{e}");
    // No half-made file; every listed snapshot whole; the CSVs end with a whole row and hold at
    // least the listed times.
    let files = listing(&out);
    assert!(files.iter().all(|f| !f.ends_with(".tmp")), "{files:?}");
    let listed = pvd_files(&out.join("two_blocks_2d.pvd"));
    assert!(!listed.is_empty() && listed.len() < 21, "{listed:?}");
    assert_eq!(snapshots(&out), listed);
    for f in &listed {
        assert!(std::fs::read_to_string(out.join(f)).unwrap().trim_end().ends_with("</VTKFile>"), "{f}");
    }
    for csv in ["energy.csv", "probes.csv", "reactions.csv"] {
        let text = std::fs::read_to_string(out.join(csv)).unwrap();
        assert!(text.ends_with('\n'), "{csv} ends mid-row");
        if csv != "reactions.csv" {
            // (two_blocks_2d has no boundary: reactions.csv is its header alone)
            assert!(text.lines().count() > listed.len(), "{csv}: {} lines for {} snapshots", text.lines().count(), listed.len());
        }
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "write_failed");
    assert!(summary["error"].as_str().unwrap().contains("No space left on device"), "{summary}");
    drop(m);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_folder_that_cannot_be_written_exits_4_naming_it() {
    let d = temp_dir("readonly");
    let s = scene(&d, "s.toml", 1.0e-5, None);
    // Root may write anywhere whatever the permission bits: a read-only mount then; others get a
    // folder without write permission.
    let ro = d.join("ro");
    let _mount = if is_root() {
        match Mount::tmpfs(&ro, "size=64k,ro") {
            Ok(m) => Some(m),
            Err(why) => {
                eprintln!("SKIPPED a_folder_that_cannot_be_written_exits_4_naming_it: {why}");
                return;
            }
        }
    } else {
        std::fs::create_dir_all(&ro).unwrap();
        let _ = Command::new("chmod").arg("555").arg(&ro).status();
        None
    };
    let out = ro.join("out");
    let o = run(&s, &out, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(e.contains(&format!("cannot write {}", out.display())), "{e}");
    assert!(e.contains("Read-only file system") || e.contains("Permission denied"), "{e}");
    drop(_mount);
    let _ = Command::new("chmod").arg("755").arg(&ro).status();
    std::fs::remove_dir_all(&d).ok();
}

/// Whether this process runs as root (`id -u` is 0).
fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}
