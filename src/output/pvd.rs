//! ParaView data collection (`.pvd`): the time series of snapshots.
//!
//! The whole file is rewritten (temporary file + rename) after every snapshot, so at any moment
//! — including after a crash or Ctrl-C — it is a complete, valid XML document listing every
//! snapshot written so far. Files are referenced relative to the `.pvd` (same folder), so the
//! output folder can be moved or copied as a whole.
//!
//! ```text
//! <VTKFile type="Collection" version="0.1" byte_order="LittleEndian">
//!   <Collection>
//!     <DataSet timestep="0e0" group="" part="0" file="snapshot_00000.vtu"/>
//!     …
//! ```
//!
//! Times are written in shortest round-trip scientific notation (`{:e}`), in seconds.

use super::vtu::xml_escape;
use crate::error::Result;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A `.pvd` file and the (time, file) entries it lists.
#[derive(Clone, Debug)]
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdCollection {
    /// Creates (or truncates) the collection at `path` and writes it, empty.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self> {
        let pvd = PvdCollection { path: path.into(), entries: Vec::new() };
        pvd.write()?;
        Ok(pvd)
    }

    /// The collection at `path` with no entries, not written yet (a resumed run fills in the
    /// earlier run's entries with [`PvdCollection::restore`]).
    pub fn unwritten(path: impl Into<PathBuf>) -> Self {
        PvdCollection { path: path.into(), entries: Vec::new() }
    }

    /// Sets the entries (time, file) and rewrites the collection.
    pub fn restore(&mut self, entries: Vec<(f64, String)>) -> Result<()> {
        self.entries = entries;
        self.write()
    }

    /// Appends `file` (relative to the `.pvd`'s folder) at `time` and rewrites the collection.
    pub fn push(&mut self, time: f64, file: &str) -> Result<()> {
        self.entries.push((time, file.to_owned()));
        self.write()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// (time, file) entries in the order written.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    fn write(&self) -> Result<()> {
        let mut text = String::with_capacity(160 + 80 * self.entries.len());
        text.push_str("<?xml version=\"1.0\"?>\n");
        text.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
        text.push_str("  <Collection>\n");
        for (t, f) in &self.entries {
            text.push_str(&format!("    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n", xml_escape(f)));
        }
        text.push_str("  </Collection>\n");
        text.push_str("</VTKFile>\n");
        super::atomic::write_replace(&self.path, |w| w.write_all(text.as_bytes()))
    }
}
