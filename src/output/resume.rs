//! Where a run's outputs stand, and taking a folder back to that point: what a checkpoint
//! records of the outputs ([`OutputPositions`]: the snapshots the `.pvd` lists, and each CSV
//! file's length and hash), and [`OutputDir::resume_named`], which checks that the folder
//! still holds exactly that prefix, cuts off what was written after it (the final snapshot
//! and rows of an interrupted run, or of the steps after the checkpoint), so that the resumed
//! run appends to a folder that is byte for byte the one the checkpoint saw.

use super::{OutputDir, PvdCollection, VtuFormat};
use crate::checkpoint::format::fnv1a64;
use crate::error::{Error, Result};
use std::path::Path;

/// One appended file's written prefix.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FilePrefix {
    /// File name in the output folder.
    pub name: String,
    /// Bytes written (the files are flushed row by row, so this is whole rows).
    pub len: u64,
    /// FNV-1a 64 of those bytes.
    pub hash: u64,
}

/// The outputs of a run at one moment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputPositions {
    /// (time, file) of every snapshot listed in the `.pvd`, in order.
    pub snapshots: Vec<(f64, String)>,
    pub files: Vec<FilePrefix>,
}

impl OutputDir {
    /// Where the outputs stand: the snapshots so far and the current content of `files`.
    pub fn positions(&self, files: &[&str]) -> Result<OutputPositions> {
        let files = files
            .iter()
            .map(|name| {
                let path = self.dir.join(name);
                let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
                Ok(FilePrefix { name: name.to_string(), len: bytes.len() as u64, hash: fnv1a64(&bytes) })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(OutputPositions { snapshots: self.pvd.entries().to_vec(), files })
    }

    /// Opens the folder of a run at `positions`: checks (before changing anything) that every
    /// listed snapshot exists and each file starts with its recorded prefix, then cuts each file
    /// to that prefix, removes the snapshots numbered after the listed ones, and rewrites the
    /// `.pvd` with the listed ones. Refusals name the file and say what differs.
    pub fn resume_named(dir: impl AsRef<Path>, name: &str, positions: &OutputPositions) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        let refuse = |path: &Path, message: String| Error::Checkpoint { path: path.to_path_buf(), message };
        for (_, file) in &positions.snapshots {
            let path = dir.join(file);
            if !path.is_file() {
                return Err(refuse(&path, "missing: the checkpoint lists this snapshot; the folder was changed since".into()));
            }
        }
        for p in &positions.files {
            let path = dir.join(&p.name);
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            if (bytes.len() as u64) < p.len || fnv1a64(&bytes[..p.len as usize]) != p.hash {
                return Err(refuse(
                    &path,
                    format!(
                        "its first {} bytes are not those the checkpoint recorded: the folder was changed since (resume refused)",
                        p.len
                    ),
                ));
            }
        }
        for p in &positions.files {
            let path = dir.join(&p.name);
            let f = std::fs::OpenOptions::new().write(true).open(&path).map_err(|e| Error::io(&path, e))?;
            f.set_len(p.len).and_then(|_| f.sync_all()).map_err(|e| Error::io(&path, e))?;
        }
        let mut k = positions.snapshots.len();
        loop {
            let path = dir.join(format!("snapshot_{k:05}.vtu"));
            match std::fs::remove_file(&path) {
                Ok(()) => k += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => break,
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        let pvd = PvdCollection::with_entries(dir.join(format!("{name}.pvd")), positions.snapshots.clone())?;
        Ok(OutputDir { dir, format: VtuFormat::Binary, pvd })
    }
}
