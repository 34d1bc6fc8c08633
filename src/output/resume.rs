//! Where a run's outputs stand, and taking a folder back to that point: what a checkpoint
//! records of the outputs ([`OutputPositions`]: the snapshots the `.pvd` lists, and each CSV
//! file's length and hash), and [`OutputDir::rewind`], which checks that a folder taken for a
//! resume ([`super::Mode::Resume`]) still holds exactly that prefix, removes the snapshots
//! written after it and restores the `.pvd`; the CSV writers then continue each file after its
//! recorded length ([`OutputDir::energy_continued`] and its siblings, through
//! [`super::atomic::AppendFile::continue_after`], which cuts off the rows written after the
//! checkpoint), so that the resumed run appends to a folder that is byte for byte the one the
//! checkpoint saw.

use super::{EnergyWriter, OutputDir, ProbeWriter, ReactionWriter, ENERGY_FILE, PROBES_FILE, REACTIONS_FILE};
use crate::checkpoint::format::fnv1a64;
use crate::error::{Error, Result};
use std::path::Path;

/// The CSV files a run grows by rows, whose prefixes a checkpoint records.
pub const APPENDED_FILES: [&str; 3] = [ENERGY_FILE, PROBES_FILE, REACTIONS_FILE];

/// One appended file's written prefix.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FilePrefix {
    /// File name in the output folder.
    pub name: String,
    /// Bytes written (the files grow by whole rows, so this is whole rows).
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

impl OutputPositions {
    /// The recorded length of file `name` (bytes).
    fn len_of(&self, dir: &Path, name: &str) -> Result<u64> {
        self.files.iter().find(|p| p.name == name).map(|p| p.len).ok_or_else(|| Error::Checkpoint {
            path: dir.join(crate::checkpoint::FILE_NAME),
            message: format!("corrupt checkpoint: it records no length of {name}"),
        })
    }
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

    /// Takes the folder (already accepted for a resume by [`OutputDir::prepare`]) back to
    /// `positions`: checks, before changing anything, that every listed snapshot exists and each
    /// file starts with its recorded prefix, then removes the snapshots numbered after the
    /// listed ones and rewrites the `.pvd` with the listed ones. The CSV files are cut when
    /// continued ([`OutputDir::energy_continued`] …). Refusals name the file and say what
    /// differs.
    pub fn rewind(&mut self, positions: &OutputPositions) -> Result<()> {
        let dir = self.dir.clone();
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
        for name in APPENDED_FILES {
            positions.len_of(&dir, name)?;
        }
        let mut k = positions.snapshots.len();
        loop {
            let path = dir.join(format!("snapshot_{k:05}.vtu"));
            match std::fs::remove_file(&path) {
                Ok(()) => k += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => break,
                Err(e) => return Err(Error::write(&path, e)),
            }
        }
        self.pvd.restore(positions.snapshots.clone())
    }

    /// `energy.csv` continued after its recorded prefix (a resumed run).
    pub fn energy_continued(&self, positions: &OutputPositions) -> Result<EnergyWriter> {
        EnergyWriter::continue_after(self.dir.join(ENERGY_FILE), positions.len_of(&self.dir, ENERGY_FILE)?)
    }

    /// `probes.csv` continued after its recorded prefix (a resumed run).
    pub fn probe_continued(&self, positions: &OutputPositions) -> Result<ProbeWriter> {
        ProbeWriter::continue_after(self.dir.join(PROBES_FILE), positions.len_of(&self.dir, PROBES_FILE)?)
    }

    /// `reactions.csv` continued after its recorded prefix (a resumed run).
    pub fn reaction_continued(&self, positions: &OutputPositions) -> Result<ReactionWriter> {
        ReactionWriter::continue_after(self.dir.join(REACTIONS_FILE), positions.len_of(&self.dir, REACTIONS_FILE)?)
    }
}
