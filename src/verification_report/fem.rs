//! The FEM side of the report: the reference tables (CSV with `# key: value` header lines, as
//! `verification/vonmises_fem.py` writes them), and the scripts rerun through the venv into a
//! scratch folder (`SPHSOLID_FEM_OUT`), timed. Meshes the tier does not rerun, and all of them
//! without the venv, are read from the committed `reference/` files (`timed_here = false`).

use super::problems::{Kind, Problem};
use super::{FemLevel, ReportOptions, Tier};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A reference CSV: its header lines and its rows.
#[derive(Clone, Debug)]
pub struct Table {
    pub path: PathBuf,
    pub header: Vec<(String, String)>,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let (mut header, mut columns, mut rows) = (Vec::new(), Vec::new(), Vec::new());
        for line in text.lines() {
            if let Some(c) = line.strip_prefix('#') {
                if let Some((k, v)) = c.split_once(':') {
                    header.push((k.trim().to_string(), v.trim().to_string()));
                }
            } else if line.trim().is_empty() {
                continue;
            } else if columns.is_empty() {
                columns = line.split(',').map(|s| s.trim().to_string()).collect();
            } else {
                rows.push(line.split(',').map(|s| s.trim().to_string()).collect());
            }
        }
        if columns.is_empty() {
            return Err(Error::Output(format!("{}: no row of column names", path.display())));
        }
        Ok(Table { path: path.to_path_buf(), header, columns, rows })
    }

    fn bad(&self, m: impl std::fmt::Display) -> Error {
        Error::Output(format!("{}: {m} (regenerate with bash verification/regenerate.sh)", self.path.display()))
    }

    /// The header value of `key`.
    pub fn header(&self, key: &str) -> Result<&str> {
        self.header.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str()).ok_or_else(|| self.bad(format!("no header line `{key}`")))
    }

    /// The first number of a header value.
    pub fn header_number(&self, key: &str) -> Result<f64> {
        let v = self.header(key)?;
        v.split_whitespace().next().and_then(|s| s.parse().ok()).ok_or_else(|| self.bad(format!("header `{key}` is not a number: `{v}`")))
    }

    pub fn column(&self, name: &str) -> Result<usize> {
        self.columns.iter().position(|c| c == name).ok_or_else(|| self.bad(format!("no column `{name}`")))
    }

    /// A numeric cell.
    pub fn number(&self, row: usize, col: usize) -> Result<f64> {
        let s = self.rows[row].get(col).ok_or_else(|| self.bad(format!("row {} is short", row + 1)))?;
        s.parse().map_err(|_| self.bad(format!("row {}: `{s}` is not a number", row + 1)))
    }

    /// A numeric column, every row.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>> {
        let c = self.column(name)?;
        (0..self.rows.len()).map(|r| self.number(r, c)).collect()
    }
}

/// The FEM meshes of one problem.
pub struct FemRun {
    pub levels: Vec<FemLevel>,
    pub process_wall_s: Option<f64>,
    pub notes: Vec<String>,
}

/// The script and its arguments for a problem and tier; the file it writes.
fn script(kind: Kind, tier: Tier) -> (Vec<String>, &'static str) {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let quick = tier == Tier::Quick;
    match kind {
        Kind::PunchOffset => (
            s(&["verification/punch.py", "punch_offset", "--quiet", "--levels"])
                .into_iter()
                .chain(s(if quick { &["1"] } else { &["1", "2"] }))
                .collect(),
            "punch_offset_convergence.csv",
        ),
        Kind::PunchCentredQuarter => (
            s(&["verification/punch.py", "punch_centred", "--quiet", "--full-levels", "--levels"])
                .into_iter()
                .chain(s(if quick { &["1"] } else { &["1", "2"] }))
                .collect(),
            "punch_centred_quarter_convergence.csv",
        ),
        Kind::Cube => (s(&["verification/uniaxial_cube.py", "power"]), "uniaxial_cube_power.csv"),
        Kind::Plate => (
            s(&["verification/cantilever_modal.py", "--meshes"])
                .into_iter()
                .chain(s(if quick { &["2", "4", "8", "16"] } else { &["2", "4", "8", "16", "32"] }))
                .collect(),
            "cantilever_modal.csv",
        ),
    }
}

/// The meshes of a table: (label, dofs, wall, value).
fn meshes(kind: Kind, t: &Table) -> Result<Vec<(String, usize, f64, f64)>> {
    let mut out = Vec::new();
    match kind {
        Kind::PunchOffset | Kind::PunchCentredQuarter => {
            let (m, d, w, f, model) =
                (t.column("mesh")?, t.column("dofs")?, t.column("wall_s")?, t.column("force_at_final_depth_N")?, t.column("model")?);
            for r in 0..t.rows.len() {
                if t.rows[r][model] == "full" {
                    continue; // the full-model check of the centred punch, not a mesh of the ladder
                }
                out.push((t.rows[r][m].clone(), t.number(r, d)? as usize, t.number(r, w)?, t.number(r, f)?));
            }
        }
        Kind::Plate => {
            let (h, d, p, w) = (t.column("mesh_h")?, t.column("dofs")?, t.column("period_s")?, t.column("wall_s")?);
            for r in 0..t.rows.len() {
                out.push((
                    format!("h = {}", super::problems::mm(t.number(r, h)?)),
                    t.number(r, d)? as usize,
                    t.number(r, w)?,
                    t.number(r, p)?,
                ));
            }
        }
        Kind::Cube => {
            // One 2 × 2 × 2 mesh of 27-node hexahedra: 5 × 5 × 5 nodes, 3 dofs each.
            let err = t.header_number("max_relative_error_fem_vs_closed_form")?;
            out.push(("2x2x2 Hex2".into(), 375, t.header_number("wall_time_s")?, err));
        }
    }
    Ok(out)
}

/// The committed reference table of a problem.
pub fn reference_table(o: &ReportOptions, kind: Kind) -> Result<Table> {
    Table::read(&o.root.join("reference").join(script(kind, Tier::Full).1))
}

/// Solves a problem's meshes (if the venv is there) and merges them with the committed ones.
pub fn run_problem(o: &ReportOptions, p: &Problem, available: bool) -> Result<FemRun> {
    let kind = p.kind;
    let committed = reference_table(o, kind)?;
    let reference = p.reference_value(o)?;
    let error = |v: f64| match (kind, reference) {
        (Kind::Cube, _) => v, // the cube's "value" is its error against the closed form
        (_, Some(r)) => ((v - r) / r).abs(),
        (_, None) => f64::NAN,
    };
    let mut levels: Vec<FemLevel> = Vec::new();
    let mut notes = Vec::new();
    let mut process_wall_s = None;
    if available {
        let (args, file) = script(kind, o.tier);
        let dir = o.work_dir.join("fem").join(p.key());
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        }
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        if !o.quiet {
            eprintln!("verification report: FEM {} {}", o.python.display(), args.join(" "));
        }
        let t0 = Instant::now();
        let out = std::process::Command::new(&o.python)
            .args(&args)
            .current_dir(&o.root)
            .env("SPHSOLID_FEM_OUT", &dir)
            .env("OMP_NUM_THREADS", "1")
            .env("OPENBLAS_NUM_THREADS", "1")
            .env("MKL_NUM_THREADS", "1")
            .output()
            .map_err(|e| Error::io(&o.python, e))?;
        let wall = t0.elapsed().as_secs_f64();
        if !out.status.success() {
            return Err(Error::Output(format!(
                "FEM `{} {}` failed ({}): {}",
                o.python.display(),
                args.join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr).lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            )));
        }
        process_wall_s = Some(wall);
        let t = Table::read(&dir.join(file))?;
        for (mesh, dofs, wall_s, value) in meshes(kind, &t)? {
            levels.push(FemLevel { mesh, dofs, wall_s, value, error: error(value), timed_here: true });
        }
    }
    for (mesh, dofs, wall_s, value) in meshes(kind, &committed)? {
        if let Some(l) = levels.iter().find(|l| l.mesh == mesh) {
            let rel = ((l.value - value) / value).abs();
            if kind != Kind::Cube && rel > 1e-6 {
                notes.push(format!("FEM {mesh}: this run's value {:.9e} differs from reference/ ({value:.9e}) by {rel:.1e}", l.value));
            }
            continue;
        }
        levels.push(FemLevel { mesh, dofs, wall_s, value, error: error(value), timed_here: false });
    }
    levels.sort_by_key(|l| l.dofs);
    Ok(FemRun { levels, process_wall_s, notes })
}
