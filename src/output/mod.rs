//! Output of a run, in files ParaView and a spreadsheet open directly.
//!
//! One run writes one folder:
//!
//! | file | written by | content |
//! |---|---|---|
//! | `snapshot_00000.vtu`, … | [`OutputDir::write_snapshot`] | particles as VTK_VERTEX cells with point data ([`vtu`]) |
//! | `<name>.pvd` | [`OutputDir::write_snapshot`] | time series of the snapshots, rewritten after each one ([`pvd`]) |
//! | `energy.csv` | [`EnergyWriter`] | energy history, a row per call ([`csv`](self::csv)) |
//! | `probes.csv` | [`ProbeWriter`] | one row per probe per output time |
//! | `reactions.csv` | [`ReactionWriter`] | one row per boundary per output time |
//! | `summary.json` | [`Summary::write`] | run metadata, timings, status ([`summary`]) |
//! | `.sphsolid-run` | [`OutputDir::prepare`] | the run manifest: scene, hash, files ([`folder`]) |
//!
//! Every file is either replaced whole through a temporary file and a rename (`.vtu`, `.pvd`,
//! `.json`, the manifest) or grown by whole rows (`.csv`) ([`atomic`]), so a run that is killed,
//! goes unstable or meets a full disk leaves a consistent, readable folder; [`folder`] decides
//! whether a run may take a folder (an earlier run of the same scene is removed first, anything
//! else refused), so two runs' files never mix. A resumed run ([`OutputDir::rewind`], [`resume`])
//! takes the folder back to where its checkpoint saw it and appends from there.
//!
//! ```no_run
//! use sphsolid::output::{Field, OutputDir};
//! use sphsolid::math::SymTensor;
//! # fn main() -> sphsolid::Result<()> {
//! let points = vec![[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0]];        // 2D: z = 0
//! let velocity = vec![[0.0; 3]; 2];
//! let stress = vec![SymTensor::ZERO; 2];
//! let eqps = vec![0.0; 2];
//! let mut out = OutputDir::create("out/cube")?;              // writes out/cube/cube.pvd (empty)
//! out.write_snapshot(0.0, &points, &[
//!     Field::vector("velocity", &velocity),
//!     Field::sym_tensor("stress", &stress),
//!     Field::scalar("eqps", &eqps),
//! ])?;                                                       // snapshot_00000.vtu, cube.pvd updated
//! let mut energy = out.energy_writer()?;                     // out/cube/energy.csv
//! # Ok(()) }
//! ```
//!
//! **Borrowing, not copying.** [`Field`] and [`FieldData`] borrow the solver's arrays; values are
//! streamed straight into the (buffered, base64-encoded) file with no intermediate copy. Only
//! D-dimensional vectors must be presented as `[f64; 3]` (2D padded with z = 0), which is the
//! caller's one conversion.
//!
//! **Units.** SI throughout (m, s, Pa, J). In 2D the energies are per metre of thickness (J/m).
//! Tensors go to `.vtu` as 9-component row-major arrays (see [`vtu`] for why), and to CSV as the
//! six Voigt components (xx, yy, zz, yz, zx, xy) with tensor (not engineering) shears.

pub mod atomic;
pub mod csv;
pub mod folder;
pub mod pvd;
pub mod resume;
pub mod summary;
pub mod vtu;

pub use self::csv::{EnergyRecord, EnergyWriter, ProbeSample, ProbeWriter, ReactionSample, ReactionWriter};
pub use folder::{Manifest, Mode};
pub use pvd::PvdCollection;
pub use resume::{FilePrefix, OutputPositions};
pub use summary::{RunStatus, StabilityRecord, Stage, StageTimes, Summary};
pub use vtu::{write_vtu, VtuFormat};

use crate::error::{Error, Result};
use crate::math::SymTensor;
use std::path::{Path, PathBuf};

/// Per-particle values of one field, borrowed from the solver (one entry per particle).
#[derive(Clone, Copy, Debug)]
pub enum FieldData<'a> {
    /// Written as a 1-component Float64 array.
    Scalar(&'a [f64]),
    /// Written as a 3-component Float64 array (2D: z = 0).
    Vector(&'a [[f64; 3]]),
    /// Written as a 9-component Float64 array, row-major (xx, xy, xz, yx, …, zz).
    SymTensor(&'a [SymTensor]),
    /// Written as a 1-component UInt32 array (exact integers: particle ids).
    UInt32(&'a [u32]),
}

impl FieldData<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
            FieldData::SymTensor(v) => v.len(),
            FieldData::UInt32(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Components per particle in the `.vtu` file.
    pub fn components(&self) -> usize {
        match self {
            FieldData::Scalar(_) | FieldData::UInt32(_) => 1,
            FieldData::Vector(_) => 3,
            FieldData::SymTensor(_) => 9,
        }
    }
}

/// A named per-particle field for a snapshot. Name it with its unit where it has one
/// (`"pressure_Pa"`), since ParaView shows only the name.
#[derive(Clone, Copy, Debug)]
pub struct Field<'a> {
    pub name: &'a str,
    pub data: FieldData<'a>,
}

impl<'a> Field<'a> {
    pub fn scalar(name: &'a str, v: &'a [f64]) -> Self {
        Field { name, data: FieldData::Scalar(v) }
    }
    pub fn vector(name: &'a str, v: &'a [[f64; 3]]) -> Self {
        Field { name, data: FieldData::Vector(v) }
    }
    pub fn sym_tensor(name: &'a str, v: &'a [SymTensor]) -> Self {
        Field { name, data: FieldData::SymTensor(v) }
    }
    pub fn uint32(name: &'a str, v: &'a [u32]) -> Self {
        Field { name, data: FieldData::UInt32(v) }
    }
}

/// File names inside an output folder.
pub const ENERGY_FILE: &str = "energy.csv";
pub const PROBES_FILE: &str = "probes.csv";
pub const REACTIONS_FILE: &str = "reactions.csv";
pub const SUMMARY_FILE: &str = "summary.json";

/// An output folder: numbered `.vtu` snapshots, their `.pvd` series, and the paths of the
/// CSV and JSON files.
///
/// A run takes its folder with [`OutputDir::prepare`] (earlier run removed, foreign files
/// refused, manifest written). [`OutputDir::create`] and [`OutputDir::create_named`] only create
/// the folder and an empty `.pvd`, deleting nothing (for writing snapshots outside a run).
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    format: VtuFormat,
    pvd: PvdCollection,
    /// The run manifest, when the folder was taken by [`OutputDir::prepare`].
    manifest: Option<Manifest>,
    /// A distributed run's rank other than 0: snapshots are listed, not written (rank 0
    /// writes the same ones; at 1 M particles a snapshot is ~390 MB).
    listed_only: bool,
}

impl OutputDir {
    /// Takes `dir` for a run of `scene` by the rules of [`folder`] (`mode`: a fresh run, a
    /// forced one that clears the folder, or a resume), then writes the manifest (before any
    /// other file) and, unless resuming, an empty `<name>.pvd`. A refused folder is an
    /// [`Error::OutputFolder`] and nothing in it is touched. Resuming returns the earlier run's
    /// manifest beside the folder and writes nothing (the resuming run checks that manifest, then
    /// calls [`OutputDir::mark_running`] and restores the `.pvd` through [`OutputDir::pvd_mut`]).
    pub fn prepare(dir: impl AsRef<Path>, scene: &crate::scene::Scene, mode: Mode) -> Result<(Self, Option<Manifest>)> {
        let dir = dir.as_ref().to_path_buf();
        let previous = folder::prepare(&dir, scene, mode)?;
        let pvd_path = dir.join(format!("{}.pvd", scene.name));
        let mut out =
            OutputDir { dir, format: VtuFormat::Binary, pvd: PvdCollection::unwritten(pvd_path), manifest: None, listed_only: false };
        if mode != Mode::Resume {
            out.mark_running(scene)?;
            out.pvd.restore(Vec::new())?;
        }
        Ok((out, previous))
    }

    /// Writes the manifest of a run of `scene` that is going on (done by [`OutputDir::prepare`]
    /// for a new run; a resumed run calls it once it has checked the earlier run's manifest).
    pub fn mark_running(&mut self, scene: &crate::scene::Scene) -> Result<()> {
        let manifest = Manifest::starting(scene);
        manifest.write(&self.dir)?;
        self.manifest = Some(manifest);
        Ok(())
    }

    /// Lists `name` (a file of the run besides the usual ones: the checkpoint) in the manifest,
    /// rewritten if it was not listed yet.
    pub fn note_file(&mut self, name: &str) -> Result<()> {
        let Some(m) = &mut self.manifest else { return Ok(()) };
        if m.files.iter().any(|f| f == name) {
            return Ok(());
        }
        m.files.push(name.to_owned());
        m.write(&self.dir)
    }

    /// Rewrites the manifest with `state` (`finished`, or `interrupted` for a run stopped with a
    /// checkpoint to resume from), listing every file written (the snapshots too).
    pub fn finish(&mut self, state: &str) -> Result<()> {
        let Some(m) = &mut self.manifest else { return Ok(()) };
        m.state = state.into();
        for (_, f) in self.pvd.entries() {
            if !m.files.contains(f) {
                m.files.push(f.clone());
            }
        }
        m.write(&self.dir)
    }

    /// Creates `dir` (and parents) with the series named after the folder: `out/cube` gives
    /// `out/cube/cube.pvd`.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self> {
        let dir = dir.as_ref();
        let name =
            dir.file_name().and_then(|n| n.to_str()).filter(|n| !n.is_empty() && *n != "." && *n != "..").unwrap_or("particles").to_owned();
        Self::create_named(dir, &name)
    }

    /// Creates `dir` (and parents) with the series file `<dir>/<name>.pvd`.
    pub fn create_named(dir: impl AsRef<Path>, name: &str) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(Error::Output(format!("output series name `{name}` must be a plain, non-empty file name")));
        }
        std::fs::create_dir_all(&dir).map_err(|e| Error::write(&dir, e))?;
        let pvd = PvdCollection::create(dir.join(format!("{name}.pvd")))?;
        Ok(OutputDir { dir, format: VtuFormat::Binary, pvd, manifest: None, listed_only: false })
    }

    /// Chooses the `.vtu` encoding (default [`VtuFormat::Binary`]).
    pub fn with_format(mut self, format: VtuFormat) -> Self {
        self.format = format;
        self
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The `.pvd` series file.
    pub fn pvd_path(&self) -> &Path {
        self.pvd.path()
    }

    /// Number of snapshots written so far.
    pub fn snapshot_count(&self) -> usize {
        self.pvd.entries().len()
    }

    /// Writes `snapshot_NNNNN.vtu` (numbered from 0) for simulated time `time` (s) and adds it to
    /// the `.pvd`. Returns the path of the `.vtu`.
    pub fn write_snapshot(&mut self, time: f64, points: &[[f64; 3]], fields: &[Field<'_>]) -> Result<PathBuf> {
        let file = format!("snapshot_{:05}.vtu", self.snapshot_count());
        let path = self.dir.join(&file);
        if !self.listed_only {
            write_vtu(&path, points, fields, self.format)?;
        }
        self.pvd.push(time, &file)?;
        Ok(path)
    }

    /// From now on snapshots are listed in the `.pvd` but not written (a distributed run's
    /// scratch folders of ranks other than 0).
    pub fn list_snapshots_only(&mut self) {
        self.listed_only = true;
    }

    /// Whether snapshots are only listed ([`OutputDir::list_snapshots_only`]).
    pub fn lists_snapshots_only(&self) -> bool {
        self.listed_only
    }

    /// Creates `energy.csv` with its header.
    pub fn energy_writer(&self) -> Result<EnergyWriter> {
        EnergyWriter::create(self.dir.join(ENERGY_FILE))
    }

    /// Creates `probes.csv` with its header.
    pub fn probe_writer(&self) -> Result<ProbeWriter> {
        ProbeWriter::create(self.dir.join(PROBES_FILE))
    }

    /// Creates `reactions.csv` with its header.
    pub fn reaction_writer(&self) -> Result<ReactionWriter> {
        ReactionWriter::create(self.dir.join(REACTIONS_FILE))
    }

    /// The `.pvd` series, e.g. for a resumed run to restore its entries.
    pub fn pvd_mut(&mut self) -> &mut PvdCollection {
        &mut self.pvd
    }

    /// Writes `summary.json`.
    pub fn write_summary(&self, summary: &Summary) -> Result<()> {
        summary.write(&self.dir.join(SUMMARY_FILE))
    }
}

#[cfg(test)]
mod tests {
    use super::vtu::decode_base64;
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sphsolid-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// The text between `<DataArray … Name="name" …>` and `</DataArray>`, and the opening tag.
    fn data_array<'t>(xml: &'t str, name: &str) -> (&'t str, &'t str) {
        let key = format!("Name=\"{name}\"");
        let at = xml.find(&key).unwrap_or_else(|| panic!("no DataArray {name}"));
        let open = xml[..at].rfind("<DataArray").unwrap();
        let gt = at + xml[at..].find('>').unwrap();
        let end = gt + xml[gt..].find("</DataArray>").unwrap();
        (&xml[open..=gt], xml[gt + 1..end].trim())
    }

    /// Decodes a binary array: checks the UInt64 byte-count header and returns the payload.
    fn payload(text: &str) -> Vec<u8> {
        let bytes = decode_base64(text);
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(n, bytes.len() - 8, "header byte count");
        bytes[8..].to_vec()
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
    }

    #[test]
    fn vtu_round_trip_structure_and_values() {
        let dir = temp_dir("vtu");
        let mut out = OutputDir::create(&dir).unwrap();
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [-2.0, 1e-9, 0.0]];
        let p = [1.0, -2.0, f64::NAN];
        let v = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]];
        let s = [SymTensor::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), SymTensor::ZERO, SymTensor::IDENTITY];
        let path = out
            .write_snapshot(
                0.0,
                &pts,
                &[Field::scalar("pressure <Pa>", &p), Field::vector("velocity", &v), Field::sym_tensor("stress", &s)],
            )
            .unwrap();
        assert_eq!(path, dir.join("snapshot_00000.vtu"));
        let xml = std::fs::read_to_string(&path).unwrap();

        assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
        assert!(xml.contains("byte_order=\"LittleEndian\" header_type=\"UInt64\""));
        assert!(xml.contains("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"));
        assert!(xml.trim_end().ends_with("</VTKFile>"));
        for tag in ["UnstructuredGrid", "Piece", "PointData", "Points", "Cells", "VTKFile"] {
            assert_eq!(xml.matches(&format!("<{tag}")).count(), 1, "{tag} opened once");
            assert_eq!(xml.matches(&format!("</{tag}>")).count(), 1, "{tag} closed once");
        }
        assert_eq!(xml.matches("<DataArray").count(), xml.matches("</DataArray>").count());
        assert!(xml.contains("Scalars=\"pressure &lt;Pa&gt;\" Vectors=\"velocity\" Tensors=\"stress\""));

        let (tag, body) = data_array(&xml, "pressure &lt;Pa&gt;");
        assert!(tag.contains("type=\"Float64\"") && tag.contains("NumberOfComponents=\"1\"") && tag.contains("format=\"binary\""));
        let got = f64s(&payload(body));
        assert_eq!(&got[..2], &p[..2]);
        assert!(got[2].is_nan());

        let (_, body) = data_array(&xml, "Points");
        assert_eq!(f64s(&payload(body)), pts.iter().flatten().copied().collect::<Vec<_>>());

        let (tag, body) = data_array(&xml, "stress");
        assert!(tag.contains("NumberOfComponents=\"9\""));
        assert_eq!(&f64s(&payload(body))[..9], &[1.0, 6.0, 5.0, 6.0, 2.0, 4.0, 5.0, 4.0, 3.0]);

        let (_, body) = data_array(&xml, "connectivity");
        let conn: Vec<i64> = payload(body).chunks(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(conn, [0, 1, 2]);
        let (_, body) = data_array(&xml, "offsets");
        let offs: Vec<i64> = payload(body).chunks(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect();
        assert_eq!(offs, [1, 2, 3]);
        let (tag, body) = data_array(&xml, "types");
        assert!(tag.contains("type=\"UInt8\""));
        assert_eq!(payload(body), [1, 1, 1]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn empty_snapshot_is_valid() {
        let dir = temp_dir("empty");
        let mut out = OutputDir::create(&dir).unwrap();
        let xml = std::fs::read_to_string(out.write_snapshot(0.0, &[], &[Field::scalar("p", &[])]).unwrap()).unwrap();
        assert!(xml.contains("NumberOfPoints=\"0\""));
        let (_, body) = data_array(&xml, "p");
        assert!(payload(body).is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn pvd_lists_every_snapshot_after_each_write() {
        let dir = temp_dir("pvd");
        let mut out = OutputDir::create(dir.join("beam")).unwrap();
        let pvd = dir.join("beam").join("beam.pvd");
        assert_eq!(out.pvd_path(), pvd);
        assert!(std::fs::read_to_string(&pvd).unwrap().contains("<Collection>\n  </Collection>"));
        let pts = [[0.0; 3]; 4];
        let times = [0.0, 2.5e-6, 5e-6, 1.0 / 3.0];
        for (k, &t) in times.iter().enumerate() {
            out.write_snapshot(t, &pts, &[]).unwrap();
            let text = std::fs::read_to_string(&pvd).unwrap();
            assert!(text.trim_end().ends_with("</VTKFile>"), "valid after snapshot {k}");
            let listed: Vec<(f64, String)> = text
                .lines()
                .filter(|l| l.contains("<DataSet"))
                .map(|l| {
                    let attr = |a: &str| {
                        let s = l.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
                        l[s..s + l[s..].find('"').unwrap()].to_owned()
                    };
                    (attr("timestep").parse().unwrap(), attr("file"))
                })
                .collect();
            assert_eq!(listed.len(), k + 1);
            for (j, (t, f)) in listed.iter().enumerate() {
                assert_eq!(*t, times[j], "time round-trips");
                assert_eq!(f, &format!("snapshot_{j:05}.vtu"));
                assert!(dir.join("beam").join(f).exists());
            }
        }
        assert!(!dir.join("beam").join("beam.pvd.tmp").exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn energy_csv_reads_back_with_the_csv_crate() {
        let dir = temp_dir("energy");
        let out = OutputDir::create(&dir).unwrap();
        let mut w = out.energy_writer().unwrap();
        let rows = [
            EnergyRecord { time: 0.0, ..Default::default() },
            EnergyRecord {
                time: 1e-6,
                kinetic: 0.5,
                strain_energy: 1.0 / 3.0,
                plastic_dissipation: 2.5e-9,
                viscous_dissipation: 1e-12,
                contact_energy: 0.0,
                external_work: 0.8333333333333334,
                balance_error: -1.2e-5,
            },
        ];
        for r in &rows {
            w.write(r).unwrap();
        }
        // No drop / explicit flush: each row is already on disk.
        let mut rd = ::csv::Reader::from_path(dir.join(ENERGY_FILE)).unwrap();
        assert_eq!(rd.headers().unwrap().iter().collect::<Vec<_>>(), csv::ENERGY_COLUMNS);
        let got: Vec<Vec<f64>> = rd.records().map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect()).collect();
        assert_eq!(got.len(), 2);
        let r = &rows[1];
        assert_eq!(
            got[1],
            [
                r.time,
                r.kinetic,
                r.strain_energy,
                r.plastic_dissipation,
                r.viscous_dissipation,
                r.contact_energy,
                r.external_work,
                r.balance_error
            ]
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn probe_csv_has_one_row_per_probe_and_von_mises() {
        let dir = temp_dir("probe");
        let out = OutputDir::create(&dir).unwrap();
        let mut w = out.probe_writer().unwrap();
        let sample = |name, particle| ProbeSample {
            probe: name,
            particle,
            position: [1.0, 2.0, 0.0],
            displacement: [1e-6, 0.0, 0.0],
            velocity: [0.1, 0.0, 0.0],
            stress: SymTensor::new(-3.0e6, 0.0, 0.0, 0.0, 0.0, 0.0),
            strain: SymTensor::new(1e-3, -3e-4, -3e-4, 0.0, 0.0, 0.0),
            eqps: 0.0,
            yielding: false,
        };
        w.write(0.0, &[sample("top", 3), sample("centre, mid", 9)]).unwrap();
        w.write(1e-5, &[sample("top", 3), sample("centre, mid", 9)]).unwrap();
        let mut rd = ::csv::Reader::from_path(dir.join(PROBES_FILE)).unwrap();
        assert_eq!(rd.headers().unwrap().len(), 28);
        let recs: Vec<_> = rd.records().map(|r| r.unwrap()).collect();
        assert_eq!(recs.len(), 4);
        assert_eq!(&recs[1][1], "centre, mid");
        assert_eq!(&recs[1][2], "9");
        assert_eq!(recs[2][0].parse::<f64>().unwrap(), 1e-5);
        assert_eq!(recs[0][25].parse::<f64>().unwrap(), 3.0e6);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn create_names_series_after_folder_and_rejects_bad_names() {
        let dir = temp_dir("names");
        let out = OutputDir::create(dir.join("punch")).unwrap();
        assert!(out.pvd_path().ends_with("punch/punch.pvd"));
        assert!(OutputDir::create_named(&dir, "a/b").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
