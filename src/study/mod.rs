//! Convergence studies (`sphsolid study`): a scene rerun at a ladder of spacings
//! (`ladder`), quantities read from each level's outputs (`quantity`), Richardson
//! extrapolation and the grid convergence index per quantity and output time (`analysis`,
//! docs/theory.md §22), an optional reference curve (`reference`), and the report:
//! `study.csv`, `study.json`, `index.html` (`report`).
//!
//! [`plan`] checks everything a study needs — quantities, reference, ladder, memory — and
//! writes nothing; [`execute`] runs the levels through [`crate::run::run`] (each level's full
//! outputs under `DIR/levels/`) and writes the report.

pub mod analysis;
pub mod cli;
pub mod ladder;
mod outcome;
mod plan;
pub mod quantity;
pub mod reference;
pub mod report;

pub use outcome::analyse;
pub use plan::{memory_available, plan, Plan, StudyOptions, ASSUMED_ORDER, BYTES_PER_PARTICLE, MAX_PARTICLES, MEMORY_SHARE};

use crate::run::{run, RunOptions};
use crate::{Error, Result};
use analysis::Estimate;
use quantity::{History, Quantity};
use reference::Reference;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// One level as run.
#[derive(Clone, Debug, Serialize)]
pub struct LevelRun {
    pub spacing_m: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// Process CPU seconds (all threads) while the level ran; `None` where /proc is unreadable.
    pub cpu_s: Option<f64>,
    /// The wall time predicted before the level started (from the previous level's rate).
    pub predicted_wall_s: Option<f64>,
    pub out_dir: PathBuf,
}

/// The analysis of one quantity at one output time.
#[derive(Clone, Debug, Serialize)]
pub struct AtTime {
    pub time_s: f64,
    /// Per level, coarsest first.
    pub values: Vec<f64>,
    pub estimate: Estimate,
}

/// Each level's error, against the extrapolation and the reference.
#[derive(Clone, Debug, Serialize)]
pub struct LevelError {
    pub spacing_m: f64,
    /// |f − f_ext| / |f_ext| at the final time.
    pub final_vs_extrapolated: Option<f64>,
    /// Relative L2 over the output times where the extrapolation exists.
    pub history_vs_extrapolated: Option<f64>,
    pub final_vs_reference: Option<f64>,
    /// Relative L2 over the output times inside the reference's range.
    pub history_vs_reference: Option<f64>,
}

/// `--target`: the coarsest spacing predicted to meet the tolerance.
#[derive(Clone, Debug, Serialize)]
pub struct TargetPrediction {
    pub tolerance: f64,
    /// dx where e(h) = e₁ (h/h₁)^p reaches the tolerance (m).
    pub spacing_exact_m: Option<f64>,
    /// The scene's spacing divided by the smallest integer that reaches it (keeps every body's
    /// sides whole numbers of spacings) (m).
    pub spacing_m: Option<f64>,
    pub particles: Option<f64>,
    pub steps: Option<f64>,
    pub predicted_wall_s: Option<f64>,
    /// Whether the finest level already meets the tolerance against the reference.
    pub finest_meets_reference: Option<bool>,
    pub note: String,
}

/// The analysis of one quantity.
#[derive(Clone, Debug, Serialize)]
pub struct QuantityReport {
    pub quantity: Quantity,
    pub histories: Vec<History>,
    pub per_time: Vec<AtTime>,
    /// The headline: the analysis at the final output time.
    pub final_time: AtTime,
    /// Least-squares order of the final-time errors against the extrapolation (levels with an
    /// error > 0).
    pub fitted_order_vs_extrapolated: Option<f64>,
    pub fitted_order_vs_reference: Option<f64>,
    pub errors: Vec<LevelError>,
    pub reference: Option<Reference>,
    /// The reference at each output time (finest level's times), where it covers them.
    pub reference_at_times: Vec<Option<f64>>,
    /// The reference's abscissa at each output time (s or m).
    pub abscissa: Vec<f64>,
    pub abscissa_label: String,
    pub target: Option<TargetPrediction>,
    pub notes: Vec<String>,
}

/// The whole study (`study.json`).
#[derive(Clone, Debug, Serialize)]
pub struct StudyReport {
    pub scene: String,
    pub scene_file: PathBuf,
    pub dimension: usize,
    pub version: String,
    pub threads: usize,
    pub levels: Vec<LevelRun>,
    /// Bounds moved by the layer rule (boundary, axis, which, layers).
    pub layer_bounds: Vec<String>,
    pub quantities: Vec<QuantityReport>,
    /// Measured cost exponent b in wall ∝ (particles × steps)^b between the two finest levels.
    pub cost_exponent: Option<f64>,
    pub headline_time: String,
}

/// CPU seconds (user + system, all threads) of this process so far; `None` where /proc is unreadable.
pub fn cpu_seconds() -> Option<f64> {
    // Fields 14 and 15 of /proc/self/stat: user and system time of all threads, in clock ticks
    // of USER_HZ = 100 (fixed by the Linux ABI).
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
}

fn relative_l2(a: &[f64], b: &[f64]) -> Option<f64> {
    let den: f64 = b.iter().map(|v| v * v).sum();
    if a.is_empty() || den == 0.0 {
        return None;
    }
    Some((a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / den).sqrt())
}

/// Runs the levels and writes the report. Progress lines go to stderr unless `quiet`.
pub fn execute(p: &Plan) -> Result<StudyReport> {
    let levels_dir = p.out_dir.join("levels");
    std::fs::create_dir_all(&levels_dir).map_err(|e| Error::io(&levels_dir, e))?;
    let n = p.spacings.len();
    let mut runs: Vec<LevelRun> = Vec::new();
    for (i, sc) in p.scenes.iter().enumerate() {
        // Predicted from the last level's measured rate (particle-steps per wall second) and
        // steps ∝ 1/dx (the CFL step is ∝ dx).
        let (pred_steps, pred_wall) = match runs.last() {
            Some(l) => {
                let steps = l.steps as f64 * l.spacing_m / p.spacings[i];
                let rate = l.particles as f64 * l.steps as f64 / l.wall_s.max(1e-9);
                (Some(steps), Some(p.particles[i] as f64 * steps / rate))
            }
            None => (None, None),
        };
        if !p.quiet {
            let est = match (pred_steps, pred_wall) {
                (Some(s), Some(w)) => format!(", ≈ {s:.0} steps, estimated {w:.1} s"),
                _ => String::new(),
            };
            eprintln!("study {}: level {}/{n}: dx = {:.4e} m, {} particles{est}", p.scene.name, i + 1, p.spacings[i], p.particles[i]);
        }
        let dir = levels_dir.join(ladder::spacing_label(p.spacings[i]));
        let (cpu0, t0) = (cpu_seconds(), Instant::now());
        let r = run(sc, &RunOptions { out_dir: dir.clone(), quiet: true, ..RunOptions::default() })?;
        let wall = t0.elapsed().as_secs_f64();
        let cpu = cpu0.and_then(|c0| cpu_seconds().map(|c1| c1 - c0));
        if !p.quiet {
            eprintln!(
                "study {}: level {}/{n} done: {} particles × {} steps in {wall:.1} s wall{}",
                p.scene.name,
                i + 1,
                r.summary.particles,
                r.summary.steps,
                cpu.map(|c| format!(", {c:.1} s CPU")).unwrap_or_default()
            );
        }
        runs.push(LevelRun {
            spacing_m: p.spacings[i],
            particles: r.summary.particles,
            steps: r.summary.steps,
            wall_s: wall,
            cpu_s: cpu,
            predicted_wall_s: pred_wall,
            out_dir: r.out_dir,
        });
    }
    let report = analyse(p, runs)?;
    report::write(&p.out_dir, &report)?;
    Ok(report)
}
