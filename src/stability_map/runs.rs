//! One run of a cell: the scene through [`crate::run::run`] (the same path as `sphsolid run`),
//! classified from its `summary.json` — status and the `stability` record the detectors wrote
//! (docs/theory.md (15.4)–(15.9)) — and the run folder's CSV files read for the case's
//! measure; the folder is deleted afterwards (the map keeps only its numbers).

use crate::error::{Error, Result};
use crate::run::{self, RunOptions};
use crate::scene::Scene;
use std::path::Path;

/// What a run's summary says.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// `status` was "completed".
    pub stable: bool,
    /// The detector that stopped it (`stability.cause`), if any.
    pub cause: Option<String>,
    /// Clumping warnings (checks that found a pair closer than the clump distance).
    pub clumping_warnings: u64,
    /// Smallest same-body pair distance over dx seen by the clumping checks.
    pub smallest_distance_over_dx: Option<f64>,
    /// Largest |energy-balance error| (16.8) over the run.
    pub largest_balance_error: f64,
    /// Volume error beyond elastic compression (15.10) of the first deformable body.
    pub volume_error: Option<f64>,
    /// Simulated time reached (s) and steps.
    pub time: f64,
    pub steps: u64,
    pub particles: u64,
    /// The case's measured error against its reference (None: none, or not measurable).
    pub error: Option<f64>,
}

impl Outcome {
    /// "clumping" counts as started at a warning or a clumping stop.
    pub fn clumped(&self) -> bool {
        self.clumping_warnings > 0 || self.cause.as_deref() == Some("clumping")
    }
}

/// A case's reading of a finished run's folder: its error against the reference.
pub type Measure = fn(&Path, &Scene) -> Option<f64>;

/// Runs `scene` into `dir` (created, then removed), on the current rayon pool, quietly.
/// A refusal at set-up (not an instability) is returned as the error.
pub fn run_scene(scene: &Scene, dir: &Path, measure: Option<Measure>) -> Result<Outcome> {
    let options = RunOptions { out_dir: dir.to_path_buf(), quiet: true, ..RunOptions::default() };
    match run::run(scene, &options) {
        Ok(_) | Err(Error::Unstable { .. }) => {}
        Err(e) => {
            let _ = std::fs::remove_dir_all(dir);
            return Err(e);
        }
    }
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
    let st = &v["stability"];
    let mut out = Outcome {
        stable: v["status"].as_str() == Some("completed"),
        cause: st["cause"].as_str().map(str::to_owned),
        clumping_warnings: st["clumping_warnings"].as_u64().unwrap_or(0),
        smallest_distance_over_dx: st["smallest_distance_over_dx"].as_f64(),
        largest_balance_error: st["largest_energy_balance_error"].as_f64().unwrap_or(f64::NAN),
        volume_error: v["volume_error"].as_object().and_then(|o| o.values().next()).and_then(|x| x.as_f64()),
        time: v["simulated_time_s"].as_f64().unwrap_or(0.0),
        steps: v["steps"].as_u64().unwrap_or(0),
        particles: v["particles"].as_u64().unwrap_or(0),
        error: None,
    };
    if out.stable {
        out.error = measure.and_then(|m| m(dir, scene));
    }
    std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    Ok(out)
}

/// The rows of a CSV file as (header, records) of numbers where they parse (NaN otherwise).
pub fn read_csv(path: &Path) -> Option<(Vec<String>, Vec<Vec<String>>)> {
    let mut r = csv::Reader::from_path(path).ok()?;
    let header = r.headers().ok()?.iter().map(str::to_owned).collect();
    let rows = r.records().filter_map(|x| x.ok()).map(|x| x.iter().map(str::to_owned).collect()).collect();
    Some((header, rows))
}

/// Column `name` of `probe` in a run's `probes.csv` with its times: (t, value) pairs.
pub fn probe_column(dir: &Path, probe: &str, name: &str) -> Option<Vec<(f64, f64)>> {
    let (h, rows) = read_csv(&dir.join("probes.csv"))?;
    let (ip, it, ic) = (h.iter().position(|c| c == "probe")?, h.iter().position(|c| c == "time_s")?, h.iter().position(|c| c == name)?);
    Some(rows.iter().filter(|r| r[ip] == probe).filter_map(|r| Some((r[it].parse().ok()?, r[ic].parse().ok()?))).collect())
}
