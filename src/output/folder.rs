//! Who owns an output folder: the run manifest (`.sphsolid-run`), and the rules by which a run
//! takes a folder — so that two runs' files never mix.
//!
//! A run writes the manifest first, before any other file, naming its scene (name, file,
//! hash), its state (`running`, then `finished` or `interrupted`) and the files it writes; snapshots are
//! `snapshot_NNNNN.vtu` (any number), and a `.tmp` sibling of any of these is a file a killed
//! run left half-made. [`prepare`] looks at what the folder holds before a run starts:
//!
//! | the folder holds | [`Mode::Fresh`] | [`Mode::Force`] | [`Mode::Resume`] |
//! |---|---|---|---|
//! | nothing, or does not exist | used (created) | used | refused: nothing to resume |
//! | an earlier run of the same scene name (manifest), and only its files | its files removed first | cleared | kept, manifest returned |
//! | another scene's run, or any file this program did not write | refused, naming them | cleared | refused |
//!
//! "Same scene" is the scene's `name` (which also names the default folder and the `.pvd`), so
//! an edited scene reruns into its folder; the hash is recorded (a resume compares the checkpoint's
//! canonical scene text instead, which names the changed values and not the file's path). A folder
//! written before manifests existed counts as the same scene's run if it holds only this
//! program's file names with `<name>.pvd`. `render/` holding only `sphsolid render`'s pictures
//! (`*.png`) belongs to the run it was drawn from and goes with it. `--force` refuses to clear
//! a folder holding the scene file or the working directory.

use crate::error::{Error, Result};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The manifest's file name (hidden: `ls` shows the results, not the bookkeeping).
pub const MANIFEST_FILE: &str = ".sphsolid-run";

/// File names a run writes besides `<name>.pvd` and the snapshots.
pub const RUN_FILES: [&str; 4] = [super::ENERGY_FILE, super::PROBES_FILE, super::REACTIONS_FILE, super::SUMMARY_FILE];

/// Name prefixes of further files a run may write (checkpoints); extend here when a run writes
/// a new kind of file, so that a rerun removes it.
pub const OWNED_PREFIXES: [&str; 1] = ["checkpoint"];

/// At most this many foreign names are listed in a refusal.
const LISTED: usize = 5;

/// How a run takes its output folder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    #[default]
    /// A new run: an earlier run of the same scene is removed first; anything else is refused.
    Fresh,
    /// A new run in a folder cleared of everything (`--force`).
    Force,
    /// Continue the run in the folder (same scene name); nothing is removed.
    Resume,
}

/// The manifest's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// `sphsolid <version>`.
    pub program: String,
    /// The scene's name and file, and [`scene_hash`] of the validated scene.
    pub scene: String,
    pub scene_file: PathBuf,
    pub scene_hash: String,
    /// `running` while the run goes on (or if it was killed), `interrupted` when a signal stopped
    /// it with a checkpoint to resume from, `finished` when it ended otherwise (however).
    pub state: String,
    /// The files the run wrote (snapshots added when it ends).
    pub files: Vec<String>,
}

impl Manifest {
    /// The manifest of a run of `scene` that is starting.
    pub fn starting(scene: &Scene) -> Self {
        let mut files = vec![format!("{}.pvd", scene.name)];
        files.extend(RUN_FILES.iter().map(|f| f.to_string()));
        Manifest {
            program: format!("sphsolid {}", env!("CARGO_PKG_VERSION")),
            scene: scene.name.clone(),
            scene_file: scene.file.clone(),
            scene_hash: scene_hash(scene),
            state: "running".into(),
            files,
        }
    }

    /// Reads `<dir>/.sphsolid-run`; `None` if there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>> {
        let path = dir.join(MANIFEST_FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| Error::OutputFolder {
                dir: dir.to_path_buf(),
                message: format!("its run manifest {MANIFEST_FILE} cannot be read ({e}); remove the folder or pass --force"),
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(Error::io(path, e)),
        }
    }

    /// Writes `<dir>/.sphsolid-run` (temporary file + rename).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Output(e.to_string()))? + "\n";
        super::atomic::write_replace(&dir.join(MANIFEST_FILE), |w| std::io::Write::write_all(w, text.as_bytes()))
    }
}

/// FNV-1a (64 bit) of the validated scene's debug text, which holds every setting with its
/// numbers printed exactly: two scenes hash alike only if they simulate alike.
pub fn scene_hash(scene: &Scene) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in format!("{scene:?}").bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Whether `name` is a file a run of series `series` writes (or its half-made `.tmp`).
fn owned_name(name: &str, series: &str) -> bool {
    let name = name.strip_suffix(".tmp").unwrap_or(name);
    let snapshot = name
        .strip_prefix("snapshot_")
        .and_then(|r| r.strip_suffix(".vtu"))
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    snapshot
        || name == MANIFEST_FILE
        || name == format!("{series}.pvd")
        || RUN_FILES.contains(&name)
        || OWNED_PREFIXES.iter().any(|p| name.starts_with(p))
}

/// `render/` holding only pictures (`*.png`, or their `.tmp`).
fn pictures_only(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().all(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            e.file_type().is_ok_and(|t| t.is_file()) && (n.ends_with(".png") || n.ends_with(".png.tmp"))
        })
    })
}

/// The folder's entries, each marked owned (by a run of `series`) or not.
fn survey(dir: &Path, series: &str) -> Result<Vec<(String, bool)>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        let owned = if is_dir { name == "render" && pictures_only(&e.path()) } else { owned_name(&name, series) };
        out.push((name, owned));
    }
    out.sort();
    Ok(out)
}

fn listing(names: &[&str]) -> String {
    let shown: Vec<String> = names.iter().take(LISTED).map(|n| format!("\"{n}\"")).collect();
    let more = names.len().saturating_sub(LISTED);
    if more > 0 {
        format!("{} and {more} more", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

fn remove(dir: &Path, name: &str) -> Result<()> {
    let p = dir.join(name);
    let r = if p.is_dir() && !p.is_symlink() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
    r.map_err(|e| Error::write(&p, e))
}

/// Makes `dir` ready for a run of `scene` (see the module docs). Returns the manifest of the
/// run found there when resuming. Nothing is removed if the folder is refused.
pub fn prepare(dir: &Path, scene: &Scene, mode: Mode) -> Result<Option<Manifest>> {
    let refuse = |message: String| Error::OutputFolder { dir: dir.to_path_buf(), message };
    if dir.exists() && !dir.is_dir() {
        return Err(refuse("exists and is not a folder; choose another --out".into()));
    }
    if !dir.exists() {
        if mode == Mode::Resume {
            return Err(refuse("does not exist, so there is no run to resume".into()));
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
        return Ok(None);
    }
    let entries = survey(dir, &scene.name)?;
    if mode == Mode::Force {
        guard_force(dir, scene).map_err(refuse)?;
        for (name, _) in &entries {
            remove(dir, name)?;
        }
        return Ok(None);
    }
    // (after --force, which clears a folder whose manifest is unreadable too)
    let manifest = Manifest::read(dir)?;
    let foreign: Vec<&str> = entries.iter().filter(|(_, owned)| !owned).map(|(n, _)| n.as_str()).collect();
    let other_scene = manifest.as_ref().filter(|m| m.scene != scene.name);
    if let Some(m) = other_scene {
        return Err(refuse(format!(
            "holds the run of another scene, \"{}\" (from {}), not of \"{}\"; choose another --out, or pass --force to clear the folder",
            m.scene,
            m.scene_file.display(),
            scene.name
        )));
    }
    if !foreign.is_empty() {
        return Err(refuse(format!(
            "holds files that are not outputs of a run of \"{}\": {}; choose another --out, remove them, or pass --force to clear the folder",
            scene.name,
            listing(&foreign)
        )));
    }
    match mode {
        Mode::Resume => {
            if manifest.is_none() {
                return Err(refuse(format!("has no run manifest ({MANIFEST_FILE}), so there is no run of \"{}\" to resume", scene.name)));
            }
            Ok(manifest)
        }
        _ => {
            for (name, _) in &entries {
                remove(dir, name)?;
            }
            Ok(None)
        }
    }
}

/// `--force` clears the folder: not one holding the scene file or the working directory.
fn guard_force(dir: &Path, scene: &Scene) -> std::result::Result<(), String> {
    let dir = dir.canonicalize().map_err(|e| format!("cannot be resolved ({e})"))?;
    if let Ok(cwd) = std::env::current_dir().and_then(|c| c.canonicalize()) {
        if cwd.starts_with(&dir) {
            return Err("holds the working directory; --force will not clear it (choose another --out)".into());
        }
    }
    if let Ok(file) = scene.file.canonicalize() {
        if file.starts_with(&dir) {
            return Err(format!("holds the scene file {}; --force will not clear it (choose another --out)", scene.file.display()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owned_names() {
        for n in [
            "snapshot_00000.vtu",
            "snapshot_123456.vtu.tmp",
            "cube.pvd",
            "cube.pvd.tmp",
            "energy.csv",
            ".sphsolid-run",
            "summary.json.tmp",
            "checkpoint.bin",
            "checkpoint.bin.tmp",
        ] {
            assert!(owned_name(n, "cube"), "{n}");
        }
        for n in ["snapshot_.vtu", "snapshot_0a.vtu", "other.pvd", "notes.txt", "energy.csv.bak", "snapshot_00000.vtk"] {
            assert!(!owned_name(n, "cube"), "{n}");
        }
    }

    #[test]
    fn resume_keeps_the_same_scene_and_refuses_others() {
        let text = include_str!("../../scenes/two_blocks_2d.toml");
        let scene = crate::scene::parse(text, Path::new("two_blocks_2d.toml")).unwrap();
        let other = crate::scene::parse(&text.replacen("name = \"two_blocks_2d\"", "name = \"other\"", 1), Path::new("o.toml")).unwrap();
        let dir = std::env::temp_dir().join(format!("sphsolid-folder-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(prepare(&dir, &scene, Mode::Resume).unwrap_err().to_string().contains("no run to resume"));
        std::fs::create_dir_all(&dir).unwrap();
        Manifest::starting(&scene).write(&dir).unwrap();
        std::fs::write(dir.join("snapshot_00000.vtu"), "x").unwrap();
        let m = prepare(&dir, &scene, Mode::Resume).unwrap().expect("the earlier manifest");
        assert_eq!(m.scene_hash, scene_hash(&scene));
        assert!(dir.join("snapshot_00000.vtu").exists(), "a resume removes nothing");
        assert!(prepare(&dir, &other, Mode::Resume).unwrap_err().to_string().contains("another scene"));
        // A manifest that cannot be read is refused, and cleared by Force.
        std::fs::write(dir.join(MANIFEST_FILE), "{").unwrap();
        assert!(prepare(&dir, &scene, Mode::Fresh).unwrap_err().to_string().contains("cannot be read"));
        assert!(prepare(&dir, &scene, Mode::Force).unwrap().is_none());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        assert_ne!(scene_hash(&scene), scene_hash(&other));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn listing_cuts_after_five() {
        let names = ["a", "b", "c", "d", "e", "f", "g"];
        assert_eq!(listing(&names), "\"a\", \"b\", \"c\", \"d\", \"e\" and 2 more");
    }
}
