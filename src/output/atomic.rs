//! The two ways an output file is written so that it is never seen half-written:
//!
//! - **Replaced whole** ([`write_replace`]): snapshots, the `.pvd`, `summary.json`, the run
//!   manifest. The content goes to `<file>.tmp` in the same folder, then a rename puts it in
//!   place (atomic on one file system), so a reader, a kill or a full disk sees the old file or
//!   the new one. On an error the `.tmp` is removed and the old file is untouched.
//! - **Appended in whole rows** ([`AppendFile`]): the CSV histories, which grow by a few rows per
//!   output time. Rewriting them through a rename at every output time would cost time
//!   quadratic in the run's length (a 10 000-snapshot run with 100 probes rewrites ~10⁶ rows
//!   10⁴ times); instead each output time's rows are formatted in memory and handed to the file
//!   in one write, and a write that fails part-way (disk full) is cut back to the last complete
//!   row, so the file always ends with a whole line. The `.pvd` gets a snapshot's entry only
//!   after every row of that output time is written, so it never lists a time whose rows are
//!   missing (the CSVs may hold the rows of one time more than the `.pvd` after a kill).
//!
//! No `fsync`: the guarantees are against a killed process and a full disk, not a power cut.
//! Errors are [`Error::Write`] naming the final file (not its `.tmp`) and the OS error.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// `<path>.tmp`: the temporary sibling a replaced file is written to.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Writes `path` through `<path>.tmp` and a rename; `body` writes the content (buffered).
pub fn write_replace(path: &Path, body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 16, File::create(&tmp)?);
        body(&mut w)?;
        w.flush()?;
        drop(w.into_inner().map_err(|e| e.into_error())?);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        // Leave no partial temporary file behind; the previous version of `path` stays.
        let _ = std::fs::remove_file(&tmp);
        Error::write(path, e)
    })
}

/// A file that grows by whole records (see the module docs).
#[derive(Debug)]
pub struct AppendFile {
    path: PathBuf,
    file: File,
    /// Length of the file up to its last complete record (bytes).
    committed: u64,
}

impl AppendFile {
    /// Creates (truncates) `path` and writes `head` (a header line).
    pub fn create(path: impl Into<PathBuf>, head: &[u8]) -> Result<Self> {
        let path = path.into();
        let file = File::create(&path).map_err(|e| Error::write(&path, e))?;
        let mut f = AppendFile { path, file, committed: 0 };
        f.append(head)?;
        Ok(f)
    }

    /// Opens an existing file to continue it after its first `keep` bytes (the rest, rows
    /// written after the state being continued from, is cut off): the hook for a resumed run.
    pub fn continue_after(path: impl Into<PathBuf>, keep: u64) -> Result<Self> {
        let path = path.into();
        let file = std::fs::OpenOptions::new().write(true).open(&path).map_err(|e| Error::write(&path, e))?;
        let mut f = AppendFile { path, file, committed: keep };
        f.cut_back().map_err(|e| Error::write(&f.path, e))?;
        Ok(f)
    }

    /// Appends `bytes` (whole records) in one write; on failure the file is cut back to its last
    /// complete record and the error names the file.
    pub fn append(&mut self, bytes: &[u8]) -> Result<()> {
        match self.file.write_all(bytes) {
            Ok(()) => {
                self.committed += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = self.cut_back();
                Err(Error::write(&self.path, e))
            }
        }
    }

    fn cut_back(&mut self) -> std::io::Result<()> {
        self.file.set_len(self.committed)?;
        self.file.seek(SeekFrom::Start(self.committed)).map(|_| ())
    }

    /// Bytes of complete records so far (what a checkpoint records to continue the file).
    pub fn len(&self) -> u64 {
        self.committed
    }

    pub fn is_empty(&self) -> bool {
        self.committed == 0
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_replace_keeps_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("sphsolid-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.json");
        write_replace(&p, |w| w.write_all(b"old")).unwrap();
        let e = write_replace(&p, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("a.json") && e.to_string().contains("disk full"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert!(!temp_path(&p).exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn continue_after_cuts_the_rows_past_the_kept_length() {
        let dir = std::env::temp_dir().join(format!("sphsolid-append-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("e.csv");
        let mut f = AppendFile::create(&p, b"t\n").unwrap();
        f.append(b"1\n").unwrap();
        let keep = f.len();
        f.append(b"2\n").unwrap();
        drop(f);
        let mut f = AppendFile::continue_after(&p, keep).unwrap();
        f.append(b"3\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "t\n1\n3\n");
        std::fs::remove_dir_all(&dir).ok();
    }
}
