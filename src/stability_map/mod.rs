//! The stability map (issue 11, items 5–6): every method of [`methods::METHODS`] run on every
//! case of [`cases::cases`], each cell classified stable or unstable from its run's
//! `summary.json` (status and the detectors' `stability` record, docs/theory.md (15.4)–(15.9)),
//! with the case's error against its reference and its threshold (largest stable Δt/Δt_stable,
//! smallest viscosity α that holds, amplitude at which clumping starts) found by bisection on a
//! coarse grid; and the plastic integrators' drift ([`drift`]). Written by [`report`] as
//! `map.csv`, `runs.csv`, `map.md`, `map.svg`, `drift.csv`, `drift.svg`.
//! `cargo run --release --example stability_map [-- --quick]` calls [`generate`].
//!
//! Every number in the outputs is a deterministic function of the scenes (no wall times in the
//! files; the runs use the current rayon pool, and results do not depend on its size).

pub mod cases;
pub mod drift;
pub mod methods;
pub mod report;
pub mod runs;

use crate::error::Result;
use cases::{Case, Knob, Search};
use methods::Method;
use runs::Outcome;
use std::path::{Path, PathBuf};

/// What to generate and where.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The repository root (scenes are read from `root/scenes`).
    pub root: PathBuf,
    /// Where the map's files go.
    pub out_dir: PathBuf,
    /// Scratch folder for the runs (each deleted after it is read).
    pub work_dir: PathBuf,
    /// The CI variant: shorter runs and coarser grids.
    pub quick: bool,
}

/// One run of a cell: the knob's value (None: the case's nominal scene) and its outcome.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub value: Option<f64>,
    pub outcome: Outcome,
}

/// A threshold found by bisection: the last grid value on the nominal side and the first beyond
/// (None when the whole grid is on one side), with the outcome there.
#[derive(Clone, Debug)]
pub struct Threshold {
    pub knob: Knob,
    /// Largest value that holds (time step), smallest that holds (viscosity), largest without
    /// clumping (amplitude); None if no grid value holds.
    pub holds: Option<f64>,
    /// The neighbouring grid value on the other side and its outcome (None: the whole grid holds).
    pub fails: Option<(f64, Outcome)>,
}

/// One cell of the map.
#[derive(Clone, Debug)]
pub struct Cell {
    pub case: String,
    pub method: String,
    /// Why the method does not apply here (then nothing ran).
    pub not_applicable: Option<String>,
    /// The run at the case's nominal settings.
    pub nominal: Option<Outcome>,
    pub threshold: Option<Threshold>,
    pub runs: Vec<RunRecord>,
}

/// The whole map.
#[derive(Clone, Debug)]
pub struct Map {
    pub quick: bool,
    pub methods: Vec<Method>,
    pub cases: Vec<Case>,
    /// Row-major: `cells[m * cases.len() + c]`.
    pub cells: Vec<Cell>,
    pub drift: drift::Drift,
}

impl Map {
    pub fn cell(&self, method: usize, case: usize) -> &Cell {
        &self.cells[method * self.cases.len() + case]
    }
}

/// Runs every cell and the drift study and writes the outputs; `progress` gets a line per cell.
pub fn generate(plan: &Plan, progress: &mut dyn FnMut(&str)) -> Result<Map> {
    let cases = cases::cases(&plan.root, plan.quick)?;
    let methods: Vec<Method> = methods::METHODS.to_vec();
    std::fs::create_dir_all(&plan.work_dir).map_err(|e| crate::Error::io(&plan.work_dir, e))?;
    let mut cells = Vec::new();
    for m in &methods {
        for c in &cases {
            let cell = run_cell(plan, m, c)?;
            progress(&format!("{} / {}: {}", c.key, m.key, report::cell_text(&cell, c)));
            cells.push(cell);
        }
    }
    let drift = drift::measure(plan, progress)?;
    let map = Map { quick: plan.quick, methods, cases, cells, drift };
    report::write(&map, &plan.out_dir)?;
    Ok(map)
}

fn run_cell(plan: &Plan, method: &Method, case: &Case) -> Result<Cell> {
    let mut cell =
        Cell { case: case.key.into(), method: method.key.into(), not_applicable: None, nominal: None, threshold: None, runs: Vec::new() };
    let mut scene = case.scene.clone();
    if let Err(why) = (method.apply)(&mut scene) {
        cell.not_applicable = Some(why);
        return Ok(cell);
    }
    scene.name = format!("{}_{}", case.key, method.key);
    let dir = plan.work_dir.join(&scene.name);
    let run_at = |value: Option<f64>, cell: &mut Cell| -> Result<Outcome> {
        if let Some(r) = cell.runs.iter().find(|r| r.value == value) {
            return Ok(r.outcome.clone());
        }
        let mut s = scene.clone();
        if let (Some(v), Some(search)) = (value, &case.search) {
            search.knob.set(&mut s, v)?;
        }
        let o = runs::run_scene(&s, &dir, case.measure)?;
        cell.runs.push(RunRecord { value, outcome: o.clone() });
        Ok(o)
    };
    let nominal_value = case.search.as_ref().map(|s| s.nominal);
    let nominal = match run_at(nominal_value, &mut cell) {
        Ok(o) => o,
        Err(e) => {
            cell.not_applicable = Some(format!("refused: {e}"));
            return Ok(cell);
        }
    };
    cell.nominal = Some(nominal);
    if let Some(search) = &case.search {
        cell.threshold = Some(bisect(search, |v| run_at(Some(v), &mut cell))?);
    }
    Ok(cell)
}

/// Bisection on the grid for a monotone "holds" (docs/theory.md (25.1)): the time step and amplitude hold below their
/// threshold, the viscosity above. Both ends are run first; if they agree, the whole grid is on
/// one side.
fn bisect(search: &Search, mut run: impl FnMut(f64) -> Result<Outcome>) -> Result<Threshold> {
    let g = &search.grid;
    let holds_low = !matches!(search.knob, Knob::Viscosity { .. });
    let (mut lo, mut hi) = (0, g.len() - 1);
    let o_lo = run(g[lo])?;
    let o_hi = run(g[hi])?;
    let (h_lo, h_hi) = (search.knob.holds(&o_lo), search.knob.holds(&o_hi));
    let threshold = |holds: Option<f64>, fails: Option<(f64, Outcome)>| Ok(Threshold { knob: search.knob, holds, fails });
    // Outside the grid: the nominal side fails already, or the far end still holds.
    if holds_low && !h_lo {
        return threshold(None, Some((g[lo], o_lo)));
    }
    if !holds_low && !h_hi {
        return threshold(None, Some((g[hi], o_hi)));
    }
    if h_lo == h_hi {
        return threshold(Some(if holds_low { g[hi] } else { g[lo] }), None);
    }
    let mut side_out = if holds_low { o_hi } else { o_lo };
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        let o = run(g[mid])?;
        if search.knob.holds(&o) == h_lo {
            lo = mid;
            if !holds_low {
                side_out = o;
            }
        } else {
            hi = mid;
            if holds_low {
                side_out = o;
            }
        }
    }
    if holds_low {
        threshold(Some(g[lo]), Some((g[hi], side_out)))
    } else {
        threshold(Some(g[hi]), Some((g[lo], side_out)))
    }
}

/// The README's markers around the included `map.md`.
pub const README_BEGIN: &str = "<!-- stability_map:begin (generated: cargo run --release --example stability_map) -->";
pub const README_END: &str = "<!-- stability_map:end -->";

/// `readme` with the text between [`README_BEGIN`] and [`README_END`] replaced by `map_md`
/// (None if the markers are missing).
pub fn splice_readme(readme: &str, map_md: &str) -> Option<String> {
    let a = readme.find(README_BEGIN)? + README_BEGIN.len();
    let b = a + readme[a..].find(README_END)?;
    Some(format!("{}\n{}{}", &readme[..a], map_md, &readme[b..]))
}

/// The text between the README's markers (what [`splice_readme`] put there, without the
/// leading newline).
pub fn readme_section(readme: &str) -> Option<&str> {
    let a = readme.find(README_BEGIN)? + README_BEGIN.len();
    let b = a + readme[a..].find(README_END)?;
    Some(readme[a..b].strip_prefix('\n').unwrap_or(&readme[a..b]))
}

/// The default plan: outputs in `root/results/stability_map`, runs in `root/out/stability_map`.
pub fn default_plan(root: &Path, quick: bool) -> Plan {
    Plan { root: root.to_path_buf(), out_dir: root.join("results/stability_map"), work_dir: root.join("out/stability_map"), quick }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(stable: bool) -> Outcome {
        Outcome {
            stable,
            cause: (!stable).then(|| "energy balance".to_string()),
            clumping_warnings: 0,
            smallest_distance_over_dx: None,
            largest_balance_error: 0.0,
            volume_error: None,
            time: 0.0,
            steps: 0,
            particles: 0,
            error: None,
        }
    }

    /// The bisection finds the grid neighbours of a step threshold with both ends plus
    /// ⌈log2(n − 1)⌉ runs, for a knob that holds below it and one that holds above it.
    #[test]
    fn bisection_finds_the_threshold_on_the_grid() {
        let grid: Vec<f64> = (1..=8).map(f64::from).collect();
        for cut in 1..8 {
            let mut n = 0;
            let s = Search { knob: Knob::TimeStep, grid: grid.clone(), nominal: 1.0 };
            let t = bisect(&s, |v| {
                n += 1;
                Ok(outcome(v <= cut as f64))
            })
            .unwrap();
            assert_eq!(t.holds, Some(cut as f64));
            assert_eq!(t.fails.as_ref().map(|f| f.0), Some(cut as f64 + 1.0));
            assert!(!t.fails.unwrap().1.stable);
            assert!(n <= 2 + 3, "{n} runs");
            let s = Search { knob: Knob::Viscosity { beta_per_alpha: 2.0 }, grid: grid.clone(), nominal: 1.0 };
            let t = bisect(&s, |v| Ok(outcome(v > cut as f64))).unwrap();
            assert_eq!((t.holds, t.fails.map(|f| f.0)), (Some(cut as f64 + 1.0), Some(cut as f64)));
        }
        let s = Search { knob: Knob::TimeStep, grid: grid.clone(), nominal: 1.0 };
        let t = bisect(&s, |_| Ok(outcome(true))).unwrap();
        assert_eq!((t.holds, t.fails.is_none()), (Some(8.0), true));
        let t = bisect(&s, |_| Ok(outcome(false))).unwrap();
        assert_eq!((t.holds, t.fails.map(|f| f.0)), (None, Some(1.0)));
    }

    #[test]
    fn readme_splice_round_trips() {
        let r = format!("a\n{README_BEGIN}\nold\n{README_END}\nb\n");
        let new = splice_readme(&r, "| x |\n").unwrap();
        assert_eq!(readme_section(&new), Some("| x |\n"));
        assert!(new.starts_with("a\n") && new.ends_with(&format!("{README_END}\nb\n")));
        assert!(splice_readme("no markers", "x").is_none());
    }
}
