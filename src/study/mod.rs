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
pub mod quantity;
pub mod reference;
pub mod report;

use crate::run::{run, RunOptions};
use crate::scene::Scene;
use crate::{Error, Result};
use analysis::{Convergence, Estimate, Level};
use quantity::{History, Quantity, Source};
use reference::Reference;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Memory per particle (bytes) for the refusal of a ladder: the measured peak of a 3D
/// elastic-plastic step at 1 M particles, 978 B (BENCHMARKS.md), rounded up.
pub const BYTES_PER_PARTICLE: f64 = 1000.0;
/// Share of MemAvailable a level may take: the rest is headroom for the system and other jobs.
pub const MEMORY_SHARE: f64 = 0.8;
/// The largest level a study accepts (particles).
pub const MAX_PARTICLES: f64 = 1e8;
/// The order assumed for a two-level study (Roache's two-grid GCI needs one): first order,
/// what the shipped punch and plate measure (docs/theory.md §22).
pub const ASSUMED_ORDER: f64 = 1.0;

/// What the user asked for (`sphsolid study` flags).
#[derive(Clone, Debug)]
pub struct StudyOptions {
    pub levels: usize,
    pub refine: f64,
    /// Explicit spacings (m); overrides `levels` and `refine`.
    pub spacings: Option<Vec<f64>>,
    pub quantities: Vec<String>,
    pub target: Option<f64>,
    /// `FILE` or `FILE:COLUMN`, compared with the first quantity.
    pub reference: Option<String>,
    pub out_dir: PathBuf,
    pub quiet: bool,
}

/// A checked study, ready to run.
#[derive(Clone, Debug)]
pub struct Plan {
    pub scene: Scene,
    /// Coarsest first.
    pub spacings: Vec<f64>,
    pub scenes: Vec<Scene>,
    pub particles: Vec<usize>,
    pub layers: Vec<ladder::LayerBound>,
    pub quantities: Vec<Quantity>,
    pub reference: Option<Reference>,
    pub target: Option<f64>,
    pub out_dir: PathBuf,
    pub quiet: bool,
}

fn refuse(flag: &str, message: impl Into<String>) -> Error {
    Error::Study { flag: flag.into(), message: message.into() }
}

/// MemAvailable of /proc/meminfo (bytes), if readable.
pub fn memory_available() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Checks a study before anything runs or is written.
pub fn plan(scene: &Scene, o: &StudyOptions) -> Result<Plan> {
    let h0 = ladder::scene_spacing(scene);
    let mut spacings = match &o.spacings {
        Some(s) => s.clone(),
        None => {
            if o.levels < 2 {
                return Err(refuse("--levels", format!("{}: a study needs at least 2 levels (default 3)", o.levels)));
            }
            if !(o.refine > 1.0) || !o.refine.is_finite() {
                return Err(refuse("--refine", format!("{}: the refinement ratio must be a number > 1 (default 2)", o.refine)));
            }
            ladder::geometric(h0, o.levels, o.refine)
        }
    };
    if spacings.len() < 2 {
        return Err(refuse("--spacings", format!("{} spacing(s): a study needs at least 2", spacings.len())));
    }
    if spacings.iter().any(|h| !(*h > 0.0) || !h.is_finite()) {
        return Err(refuse("--spacings", "every spacing must be a positive number of metres, e.g. 0.5e-3,0.25e-3,0.125e-3"));
    }
    spacings.sort_by(|a, b| b.partial_cmp(a).unwrap());
    if spacings.windows(2).any(|w| w[0] / w[1] < 1.0 + 1e-9) {
        return Err(refuse("--spacings", "a spacing appears twice"));
    }
    if o.quantities.is_empty() {
        return Err(refuse("--quantity", format!("none given; at least one of: {}", quantity::GRAMMAR)));
    }
    let quantities: Vec<Quantity> =
        o.quantities.iter().map(|q| quantity::parse(q, scene).map_err(|m| refuse("--quantity", m))).collect::<Result<_>>()?;
    if let Some(t) = o.target {
        if !(t > 0.0 && t < 1.0) {
            return Err(refuse("--target", format!("{t}: a relative tolerance in (0, 1), e.g. 0.02 for 2 %")));
        }
    }
    let reference = match &o.reference {
        None => None,
        Some(arg) => {
            let b = match quantities[0].source {
                Source::Reaction { boundary, .. } => Some(boundary),
                _ => None,
            };
            Some(Reference::load(arg, scene, b).map_err(|m| refuse("--reference", m))?)
        }
    };
    // Size before filling anything: the finest level's particles from the scene's count.
    let base = ladder::particles(scene);
    let finest = *spacings.last().unwrap();
    let estimate = ladder::estimated_particles(scene, base, finest);
    let flag = if o.spacings.is_some() { "--spacings" } else { "--levels/--refine" };
    if estimate > MAX_PARTICLES {
        return Err(refuse(
            flag,
            format!("the finest level (dx = {finest:.4e} m) would have ≈ {estimate:.3e} particles, above the limit 1e8"),
        ));
    }
    if let Some(avail) = memory_available() {
        let need = estimate * BYTES_PER_PARTICLE;
        if need > MEMORY_SHARE * avail {
            return Err(refuse(
                flag,
                format!(
                    "the finest level (dx = {finest:.4e} m, ≈ {estimate:.3e} particles) needs ≈ {:.2} GB at {BYTES_PER_PARTICLE} B/particle; a study takes at most {:.0} % of this machine's MemAvailable, {:.2} GB",
                    need / 1e9,
                    100.0 * MEMORY_SHARE,
                    avail / 1e9
                ),
            ));
        }
    }
    let layers = ladder::layer_bounds(scene);
    let scenes: Vec<Scene> =
        spacings.iter().map(|&h| ladder::scene_at_spacing(scene, h, &layers).map_err(|m| refuse(flag, m))).collect::<Result<_>>()?;
    let particles = scenes.iter().map(ladder::particles).collect();
    Ok(Plan {
        scene: scene.clone(),
        spacings,
        scenes,
        particles,
        layers,
        quantities,
        reference,
        target: o.target,
        out_dir: o.out_dir.clone(),
        quiet: o.quiet,
    })
}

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

/// The analysis of finished levels (their outputs on disk).
pub fn analyse(p: &Plan, runs: Vec<LevelRun>) -> Result<StudyReport> {
    let mut quantities = Vec::new();
    let finest = runs.len() - 1;
    for (qi, q) in p.quantities.iter().enumerate() {
        let histories: Vec<History> =
            runs.iter().zip(&p.scenes).map(|(r, sc)| quantity::read(q, &r.out_dir, sc).map_err(Error::Output)).collect::<Result<_>>()?;
        let times = &histories[finest].time;
        let interval = p.scene.run.output_interval;
        for (h, r) in histories.iter().zip(&runs) {
            if h.time.len() != times.len() || h.time.iter().zip(times).any(|(a, b)| (a - b).abs() > 1e-6 * interval) {
                return Err(Error::Output(format!(
                    "{}: `{}` has {} output times, the finest level {}: the levels do not share output times",
                    r.out_dir.display(),
                    q.spec,
                    h.time.len(),
                    times.len()
                )));
            }
        }
        let per_time: Vec<AtTime> = (0..times.len())
            .map(|k| {
                let values: Vec<f64> = histories.iter().map(|h| h.value[k]).collect();
                let levels: Vec<Level> = p.spacings.iter().zip(&values).map(|(&spacing, &value)| Level { spacing, value }).collect();
                let estimate = analysis::analyse(&levels, ASSUMED_ORDER).map_err(Error::Output)?;
                Ok(AtTime { time_s: times[k], values, estimate })
            })
            .collect::<Result<_>>()?;
        let final_time = per_time.last().unwrap().clone();
        let reference = if qi == 0 { p.reference.clone() } else { None };
        let abscissa: Vec<f64> = times.iter().map(|&t| reference.as_ref().map_or(t, |r| r.abscissa_at(&p.scene, t))).collect();
        let abscissa_label = match reference.as_ref().map(|r| r.abscissa) {
            Some(reference::Abscissa::Depth { boundary }) => format!("depth of boundary {boundary} (m)"),
            _ => "time (s)".into(),
        };
        let reference_at_times: Vec<Option<f64>> = abscissa.iter().map(|&x| reference.as_ref().and_then(|r| r.at(x))).collect();
        let mut notes = Vec::new();
        let ext: Vec<Option<f64>> = per_time.iter().map(|a| a.estimate.extrapolated).collect();
        let errors: Vec<LevelError> = (0..runs.len())
            .map(|l| {
                let f = histories[l].value[times.len() - 1];
                let fe = final_time.estimate.extrapolated;
                let pairs: Vec<(f64, f64)> = (0..times.len()).filter_map(|k| ext[k].map(|e| (histories[l].value[k], e))).collect();
                let rpairs: Vec<(f64, f64)> =
                    (0..times.len()).filter_map(|k| reference_at_times[k].map(|r| (histories[l].value[k], r))).collect();
                let (a, b): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
                let (ra, rb): (Vec<f64>, Vec<f64>) = rpairs.into_iter().unzip();
                LevelError {
                    spacing_m: p.spacings[l],
                    final_vs_extrapolated: fe.filter(|e| *e != 0.0).map(|e| ((f - e) / e).abs()),
                    history_vs_extrapolated: relative_l2(&a, &b),
                    final_vs_reference: reference_at_times[times.len() - 1].filter(|r| *r != 0.0).map(|r| ((f - r) / r).abs()),
                    history_vs_reference: relative_l2(&ra, &rb),
                }
            })
            .collect();
        if !final_time.estimate.convergence.fitted() {
            notes.push(format!(
                "at the final time the levels show {:?} behaviour (difference ratio {}): no order, extrapolation or GCI is fitted",
                final_time.estimate.convergence,
                final_time.estimate.difference_ratio.map_or("–".into(), |r| format!("{r:.3}"))
            ));
        }
        let not_monotone = per_time.iter().filter(|a| !a.estimate.convergence.fitted()).count();
        if not_monotone > 0 {
            notes.push(format!("{not_monotone} of {} output times are not monotone (not fitted)", per_time.len()));
        }
        if let Some(r) = &reference {
            let f = histories[finest].value[times.len() - 1];
            if let Some(rv) = reference_at_times[times.len() - 1] {
                if f * rv < 0.0 {
                    notes.push(format!(
                        "the quantity ({f:.4e}) and the reference `{}` ({rv:.4e}) have opposite signs: a negated component (e.g. reaction:B:-z) compares like with like",
                        r.column
                    ));
                }
            } else {
                notes.push("the reference does not cover the final output time".into());
            }
        }
        let spac: Vec<f64> = p.spacings.clone();
        let ev: Vec<f64> = errors.iter().map(|e| e.final_vs_extrapolated.unwrap_or(0.0)).collect();
        let fitted_order_vs_extrapolated = analysis::fitted_order(&spac, &ev);
        let er: Vec<f64> = errors.iter().map(|e| e.final_vs_reference.unwrap_or(0.0)).collect();
        let fitted_order_vs_reference = analysis::fitted_order(&spac, &er);
        let target = p.target.map(|tol| predict(p, &runs, &final_time.estimate, &errors, tol));
        quantities.push(QuantityReport {
            quantity: q.clone(),
            histories,
            per_time,
            final_time,
            fitted_order_vs_extrapolated,
            fitted_order_vs_reference,
            errors,
            reference,
            reference_at_times,
            abscissa,
            abscissa_label,
            target,
            notes,
        });
    }
    let cost_exponent = if runs.len() >= 2 {
        let (a, b) = (&runs[finest - 1], &runs[finest]);
        let (wa, wb) = (a.particles as f64 * a.steps as f64, b.particles as f64 * b.steps as f64);
        (wb > wa && a.wall_s > 0.0).then(|| (b.wall_s / a.wall_s).ln() / (wb / wa).ln())
    } else {
        None
    };
    let layer_bounds = p
        .layers
        .iter()
        .map(|l| {
            format!(
                "boundaries[{}].region.{}[{}]: {} layer(s) at the body's {} face",
                l.boundary,
                if l.upper { "max" } else { "min" },
                ["x", "y", "z"][l.axis],
                l.layers,
                if l.upper { "min" } else { "max" }
            )
        })
        .collect();
    Ok(StudyReport {
        scene: p.scene.name.clone(),
        scene_file: p.scene.file.clone(),
        dimension: p.scene.dimension,
        version: env!("CARGO_PKG_VERSION").into(),
        threads: rayon::current_num_threads(),
        levels: runs,
        layer_bounds,
        quantities,
        cost_exponent,
        headline_time: "the final output time; per-time values and relative L2 norms over the history are in `per_time` and `errors`"
            .into(),
    })
}

/// The coarsest spacing predicted to meet `tol` from the final-time estimate:
/// e(h) = e₁ (h/h₁)^p with e₁ = |f₁ − f_ext|/|f_ext| (docs/theory.md (22.5)).
fn predict(p: &Plan, runs: &[LevelRun], e: &Estimate, errors: &[LevelError], tol: f64) -> TargetPrediction {
    let fin = runs.last().unwrap();
    let h1 = fin.spacing_m;
    let finest_meets_reference = errors.last().unwrap().final_vs_reference.map(|r| r <= tol);
    let mut t = TargetPrediction {
        tolerance: tol,
        spacing_exact_m: None,
        spacing_m: None,
        particles: None,
        steps: None,
        predicted_wall_s: None,
        finest_meets_reference,
        note: String::new(),
    };
    let (Some(order), Some(e1)) = (e.order, errors.last().unwrap().final_vs_extrapolated) else {
        t.note = match e.convergence {
            Convergence::Identical => "the levels agree to round-off: every level meets the tolerance".into(),
            c => format!("no prediction: the levels are {c:?} at the final time (no fitted order)"),
        };
        return t;
    };
    if e1 == 0.0 || !(order > 0.0) {
        t.note = "no prediction: zero error or non-positive order".into();
        return t;
    }
    let h = h1 * (tol / e1).powf(1.0 / order);
    t.spacing_exact_m = Some(h);
    let h0 = ladder::scene_spacing(&p.scene);
    let k = (h0 / h).ceil().max(1.0);
    let hs = h0 / k;
    t.spacing_m = Some(hs);
    let particles = ladder::estimated_particles(&p.scene, ladder::particles(&p.scene), hs);
    let steps = fin.steps as f64 * h1 / hs;
    let rate = fin.particles as f64 * fin.steps as f64 / fin.wall_s.max(1e-9);
    t.particles = Some(particles.round());
    t.steps = Some(steps.round());
    t.predicted_wall_s = Some(particles * steps / rate);
    t.note = format!(
        "error model e(h) = {e1:.4} (h / {h1:.4e} m)^{order:.3}, the estimated discretisation error against the extrapolation (without the GCI safety factor); {}",
        if h >= h0 {
            "the scene's own spacing already meets it (the ladder does not go coarser than the scene)".to_string()
        } else {
            format!("dx rounded down to the scene's spacing / {k:.0}")
        }
    );
    if h >= h0 {
        t.spacing_m = Some(h0);
        let particles = ladder::particles(&p.scene) as f64;
        let steps = fin.steps as f64 * h1 / h0;
        t.particles = Some(particles);
        t.steps = Some(steps.round());
        t.predicted_wall_s = Some(particles * steps / rate);
    }
    t
}
