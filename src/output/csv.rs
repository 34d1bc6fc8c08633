//! Spreadsheet output: the energy history (`energy.csv`) and probe histories (`probes.csv`).
//!
//! All three (and `reactions.csv`) are plain comma-separated files with one header line, SI
//! units in the column names; each output time's rows go to the file in one write of whole
//! lines ([`AppendFile`]), so they can be plotted while the run goes on and always end with a
//! complete row, even after a kill or a full disk. Numbers are printed with the shortest
//! digits that read back to the same f64: plain decimals for 1e-4 ≤ |v| < 1e15 and zero,
//! scientific notation (`1.5e-7`) otherwise; non-finite values as `NaN`, `inf`, `-inf`.
//!
//! **2D runs:** energies and work are per metre of thickness (J/m), although the columns say `J`;
//! stresses and strains are the full 3D components (plane strain keeps σzz).

use super::atomic::AppendFile;
use crate::error::{Error, Result};
use crate::math::SymTensor;
use std::path::{Path, PathBuf};

/// Header of `energy.csv`.
pub const ENERGY_COLUMNS: [&str; 8] = [
    "time_s",
    "kinetic_J",
    "strain_energy_J",
    "plastic_dissipation_J",
    "viscous_dissipation_J",
    "contact_energy_J",
    "external_work_J",
    "balance_error",
];

/// Header of `probes.csv`.
pub const PROBE_COLUMNS: [&str; 28] = [
    "time_s",
    "probe",
    "particle",
    "x_m",
    "y_m",
    "z_m",
    "ux_m",
    "uy_m",
    "uz_m",
    "vx",
    "vy",
    "vz",
    "sxx_Pa",
    "syy_Pa",
    "szz_Pa",
    "syz_Pa",
    "szx_Pa",
    "sxy_Pa",
    "exx",
    "eyy",
    "ezz",
    "eyz",
    "ezx",
    "exy",
    "eqps",
    "von_mises_Pa",
    "plastic",
    "yielding",
];

/// One row of the energy history (J, or J/m in 2D).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyRecord {
    /// Simulated time (s).
    pub time: f64,
    pub kinetic: f64,
    /// Recoverable (elastic) strain energy.
    pub strain_energy: f64,
    /// Energy dissipated by plastic flow, ∫ σ : ε̇ᵖ.
    pub plastic_dissipation: f64,
    /// Energy taken by the numerical terms (artificial viscosity, artificial stress) and damping.
    pub viscous_dissipation: f64,
    /// Energy stored in contact penalty springs.
    pub contact_energy: f64,
    /// Work done on the system by loads and prescribed motions.
    pub external_work: f64,
    /// Energy balance error as computed by the solver (dimensionless, relative).
    pub balance_error: f64,
}

/// Header of `reactions.csv`.
pub const REACTION_COLUMNS: [&str; 6] = ["time_s", "boundary", "type", "fx_N", "fy_N", "fz_N"];

/// Rows formatted by the `csv` crate into memory, then appended to the file in one write.
#[derive(Debug)]
struct Rows {
    file: AppendFile,
    buf: csv::Writer<Vec<u8>>,
}

impl Rows {
    fn create(path: PathBuf, header: &[&str]) -> Result<Self> {
        let mut rows = Rows { file: AppendFile::create(path, b"")?, buf: csv::Writer::from_writer(Vec::new()) };
        rows.record(header.iter().copied())?;
        rows.commit()?;
        Ok(rows)
    }

    /// Continues `path` after its first `keep` bytes ([`AppendFile::continue_after`]).
    fn continue_after(path: PathBuf, keep: u64) -> Result<Self> {
        Ok(Rows { file: AppendFile::continue_after(path, keep)?, buf: csv::Writer::from_writer(Vec::new()) })
    }

    fn record<I: IntoIterator<Item = T>, T: AsRef<[u8]>>(&mut self, fields: I) -> Result<()> {
        self.buf.write_record(fields).map_err(|e| csv_error(self.file.path(), e))
    }

    /// Appends the rows recorded since the last commit.
    fn commit(&mut self) -> Result<()> {
        let buf = std::mem::replace(&mut self.buf, csv::Writer::from_writer(Vec::new()));
        let bytes = buf.into_inner().map_err(|e| Error::write(self.file.path(), e.into_error()))?;
        self.file.append(&bytes)
    }
}

/// Writes `energy.csv`, one row per call.
#[derive(Debug)]
pub struct EnergyWriter {
    path: PathBuf,
    w: Rows,
}

impl EnergyWriter {
    /// Creates (truncates) the file and writes the header.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self> {
        let path = path.into();
        Ok(EnergyWriter { w: Rows::create(path.clone(), &ENERGY_COLUMNS)?, path })
    }

    /// Continues an existing file after its first `keep` bytes (whole rows; the rest is cut
    /// off): a resumed run.
    pub fn continue_after(path: impl Into<PathBuf>, keep: u64) -> Result<Self> {
        let path = path.into();
        Ok(EnergyWriter { w: Rows::continue_after(path.clone(), keep)?, path })
    }

    pub fn write(&mut self, r: &EnergyRecord) -> Result<()> {
        let row = [
            r.time,
            r.kinetic,
            r.strain_energy,
            r.plastic_dissipation,
            r.viscous_dissipation,
            r.contact_energy,
            r.external_work,
            r.balance_error,
        ];
        self.w.record(row.iter().map(|&v| number(v)))?;
        self.w.commit()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The state of one probed particle at one output time.
#[derive(Clone, Copy, Debug)]
pub struct ProbeSample<'a> {
    /// Probe name from the scene.
    pub probe: &'a str,
    /// Id (`Particles::id`, the set-up index) of the particle nearest the probe point at t = 0:
    /// the same material particle at every output time, whatever re-sorts happen.
    pub particle: usize,
    /// Current position (m), z = 0 in 2D.
    pub position: [f64; 3],
    /// Displacement from the initial position (m).
    pub displacement: [f64; 3],
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Cauchy stress (Pa).
    pub stress: SymTensor,
    /// Strain, tensor components (shears are ε_ij, not engineering γ_ij = 2ε_ij).
    pub strain: SymTensor,
    /// Equivalent plastic strain ε̄ᵖ.
    pub eqps: f64,
    /// Plastic flow in the last step (plastic loading now); `plastic` (ε̄ᵖ > 0) is derived.
    pub yielding: bool,
}

/// Writes `probes.csv`: one row per probe per output time, the rows of one time in one write.
/// The von Mises column is computed here from the stress.
#[derive(Debug)]
pub struct ProbeWriter {
    path: PathBuf,
    w: Rows,
}

impl ProbeWriter {
    /// Creates (truncates) the file and writes the header.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self> {
        let path = path.into();
        Ok(ProbeWriter { w: Rows::create(path.clone(), &PROBE_COLUMNS)?, path })
    }

    /// Continues an existing file after its first `keep` bytes (whole rows; the rest is cut
    /// off): a resumed run.
    pub fn continue_after(path: impl Into<PathBuf>, keep: u64) -> Result<Self> {
        let path = path.into();
        Ok(ProbeWriter { w: Rows::continue_after(path.clone(), keep)?, path })
    }

    /// Writes one row per sample at `time` (s), then flushes.
    pub fn write(&mut self, time: f64, samples: &[ProbeSample<'_>]) -> Result<()> {
        for s in samples {
            let mut row: Vec<String> = Vec::with_capacity(PROBE_COLUMNS.len());
            row.push(number(time));
            row.push(s.probe.to_owned());
            row.push(s.particle.to_string());
            for v in s.position.iter().chain(&s.displacement).chain(&s.velocity).chain(&s.stress.0).chain(&s.strain.0) {
                row.push(number(*v));
            }
            row.push(number(s.eqps));
            row.push(number(s.stress.von_mises()));
            row.push(u8::from(s.eqps > 0.0).to_string());
            row.push(u8::from(s.yielding).to_string());
            self.w.record(&row)?;
        }
        self.w.commit()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// One boundary's reaction at one output time: the force it exerts on its body (N; N/m in 2D).
#[derive(Clone, Copy, Debug)]
pub struct ReactionSample<'a> {
    /// Index of the boundary in the scene.
    pub boundary: usize,
    /// `fixed`, `velocity` or `traction`.
    pub kind: &'a str,
    pub force: [f64; 3],
}

/// Writes `reactions.csv`: one row per boundary per output time, the rows of one time in one
/// write.
#[derive(Debug)]
pub struct ReactionWriter {
    w: Rows,
}

impl ReactionWriter {
    /// Creates (truncates) the file and writes the header.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self> {
        Ok(ReactionWriter { w: Rows::create(path.into(), &REACTION_COLUMNS)? })
    }

    /// Continues an existing file after its first `keep` bytes (whole rows; the rest is cut
    /// off): a resumed run.
    pub fn continue_after(path: impl Into<PathBuf>, keep: u64) -> Result<Self> {
        Ok(ReactionWriter { w: Rows::continue_after(path.into(), keep)? })
    }

    /// Writes one row per sample at `time` (s).
    pub fn write(&mut self, time: f64, samples: &[ReactionSample<'_>]) -> Result<()> {
        for s in samples {
            let f = s.force;
            self.w.record([
                format!("{time:.9e}"),
                s.boundary.to_string(),
                s.kind.to_string(),
                format!("{:.9e}", f[0]),
                format!("{:.9e}", f[1]),
                format!("{:.9e}", f[2]),
            ])?;
        }
        self.w.commit()
    }
}

/// Shortest round-trip text of `v`: plain decimal in a readable range, scientific outside it.
fn number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    match e.into_kind() {
        csv::ErrorKind::Io(io) => Error::write(path, io),
        other => Error::Output(format!("{}: {:?}", path.display(), other)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 2.5e-7, -7.1e20, 1e-4, 123456.789, f64::MIN_POSITIVE] {
            let s = number(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(number(2.5e-7), "2.5e-7");
        assert_eq!(number(0.5), "0.5");
        assert_eq!(number(f64::NAN), "NaN");
    }
}
