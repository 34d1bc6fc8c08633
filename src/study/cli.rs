//! The `sphsolid study` command line: its flags (clap) and the run from flags to exit code,
//! here so that the binary only names the subcommand.

use super::{execute, plan, quantity, StudyOptions};
use crate::Error;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

const AFTER_HELP: &str = "\
Quantities (--quantity, repeatable; each read at every output time):
  reaction:BOUNDARY:COMPONENT  force the boundary exerts on its body (reactions.csv), N (N/m in 2D);
                               BOUNDARY = index as in reactions.csv (0, 1, ...) or its type
                               (fixed, velocity, traction) when unique; COMPONENT = x, y, z,
                               -x, -y, -z (negated) or magnitude
  probe:NAME:COLUMN            any column of probes.csv for that probe, e.g. probe:P1:szz_Pa
  energy:COLUMN                any column of energy.csv, e.g. energy:plastic_dissipation_J
  plastic_fraction:BODY        volume fraction of the body with eqps > 0 (name or index)
  max_eqps[:BODY]              largest equivalent plastic strain, of one body or all

Analysis (docs/theory.md §22), per quantity and output time: observed order p from the finest
three levels, Richardson extrapolation, the GCI band of the finest level (safety factor 1.25; 3
with two levels and an assumed order 1), the asymptotic-range ratio; non-monotone levels are
reported, never fitted. Headline numbers are at the final output time; relative L2 norms over
the history are given too.

--reference FILE[:COLUMN]: a CSV with '#' header lines, a row of column names, then numbers;
abscissa `time_s` or `depth_m` (the travel of the quantity's velocity boundary), ordinate
COLUMN or the only other column. Compared with the first quantity. The files in reference/
work as they are, e.g. reference/punch_centred_quarter_force_depth.csv with reaction:1:-z.

--target TOL: the coarsest spacing whose estimated error against the extrapolation is TOL
(relative, e.g. 0.02), its particle count, steps and predicted wall time.

Writes DIR/study.csv, DIR/study.json, DIR/index.html and each level's run under DIR/levels/.
Exit codes: 0 done, 2 refused input (nothing written), 3 a level went unstable.";

/// `sphsolid study`: rerun a scene at a ladder of spacings and report its convergence.
#[derive(Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct StudyArgs {
    /// Scene file (TOML), e.g. scenes/punch_centred_quarter.toml.
    pub scene: PathBuf,
    /// Number of levels, from the scene's spacing down by --refine.
    #[arg(long, default_value_t = 3)]
    pub levels: usize,
    /// Refinement ratio between levels (> 1).
    #[arg(long, default_value_t = 2.0)]
    pub refine: f64,
    /// Explicit spacings in metres, comma-separated (e.g. 1e-3,0.5e-3,0.25e-3); overrides
    /// --levels and --refine.
    #[arg(long, value_delimiter = ',')]
    pub spacings: Option<Vec<f64>>,
    /// A quantity to follow (repeatable); see below for the grammar.
    #[arg(long = "quantity", required = true)]
    pub quantities: Vec<String>,
    /// Relative tolerance: predict the coarsest spacing that meets it.
    #[arg(long)]
    pub target: Option<f64>,
    /// Reference curve FILE[:COLUMN] for the first quantity.
    #[arg(long)]
    pub reference: Option<String>,
    /// Worker threads [default: all cores]. Results are identical for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output folder [default: out/<scene name>_study].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the command; refusals print `error: …` and return exit code 2 with nothing written.
pub fn main(a: StudyArgs) -> ExitCode {
    if let Some(n) = a.threads {
        if n == 0 {
            eprintln!("error: --threads: 0; must be at least 1");
            return ExitCode::from(2);
        }
        if rayon::ThreadPoolBuilder::new().num_threads(n).build_global().is_err() {
            eprintln!("error: --threads: the thread pool was already built");
            return ExitCode::from(2);
        }
    }
    let scene = match crate::scene::load(&a.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let out_dir = a.out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}_study", scene.name)));
    let opts = StudyOptions {
        levels: a.levels,
        refine: a.refine,
        spacings: a.spacings,
        quantities: a.quantities,
        target: a.target,
        reference: a.reference,
        out_dir,
        quiet: a.quiet,
    };
    let p = match plan(&scene, &opts) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(&e, Error::Study { flag, .. } if flag == "--quantity") {
                eprintln!("(the grammar: {})", quantity::GRAMMAR);
            }
            return ExitCode::from(2);
        }
    };
    match execute(&p) {
        Ok(r) => {
            if !p.quiet {
                for q in &r.quantities {
                    let e = &q.final_time.estimate;
                    let f1 = q.final_time.values.last().copied().unwrap_or(f64::NAN);
                    match (e.extrapolated, e.gci_fine, e.order) {
                        (Some(x), Some(g), Some(o)) => eprintln!(
                            "{} at t = {:.4e} s: finest {f1:.6e} {u}, extrapolated {x:.6e} {u}, GCI {:.2} % (band {:.6e} … {:.6e} {u}), order {o:.3}{}, {:?}",
                            q.quantity.spec,
                            q.final_time.time_s,
                            100.0 * g,
                            f1 - g * f1.abs(),
                            f1 + g * f1.abs(),
                            if e.order_assumed { " (assumed)" } else { "" },
                            e.convergence,
                            u = q.quantity.unit
                        ),
                        _ => eprintln!("{} at t = {:.4e} s: finest {f1:.6e}; not fitted: {:?}", q.quantity.spec, q.final_time.time_s, e.convergence),
                    }
                    if let Some(t) = &q.target {
                        match t.spacing_m {
                            Some(h) => eprintln!(
                                "target {:.2} %: dx = {h:.4e} m, {:.0} particles, {:.0} steps, predicted {:.1} s wall",
                                100.0 * t.tolerance,
                                t.particles.unwrap_or(f64::NAN),
                                t.steps.unwrap_or(f64::NAN),
                                t.predicted_wall_s.unwrap_or(f64::NAN)
                            ),
                            None => eprintln!("target {:.2} %: {}", 100.0 * t.tolerance, t.note),
                        }
                    }
                    for n in &q.notes {
                        eprintln!("note: {n}");
                    }
                }
                eprintln!("report: {}", p.out_dir.join("index.html").display());
            }
            ExitCode::SUCCESS
        }
        Err(e @ Error::Unstable { .. }) => {
            eprintln!("error: {e}\n(the study stopped; the levels run so far are under {})", p.out_dir.join("levels").display());
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
