//! `sphsolid`: run a scene file, check it without running, or study its convergence.

use clap::{Parser, Subcommand};
use sphsolid::run::{run, RunOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "sphsolid", version, about = "SPH for 2D and 3D elastic-plastic solids")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: VTU snapshots + .pvd, energy.csv, probes.csv, reactions.csv, summary.json.
    Run {
        /// Scene file (TOML), e.g. scenes/punch_offset.toml.
        scene: PathBuf,
        /// Output folder [default: out/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores]. Results are identical for any count.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar or messages.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a scene file and print what it would simulate.
    Check { scene: PathBuf },
    /// Rerun a scene at a ladder of spacings: observed order, extrapolated value with its GCI
    /// band, cost, and the spacing a target accuracy needs (study.csv, study.json, index.html).
    Study(sphsolid::study::cli::StudyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Study(args) => sphsolid::study::cli::main(args),
        Command::Run { scene, out, threads, quiet } => {
            if let Some(n) = threads {
                if n == 0 {
                    eprintln!("error: --threads must be at least 1");
                    return ExitCode::from(2);
                }
                rayon::ThreadPoolBuilder::new().num_threads(n).build_global().expect("thread pool");
            }
            let scene = match sphsolid::scene::load(&scene) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            match run(&scene, &RunOptions { out_dir, quiet }) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e @ sphsolid::Error::Unstable { .. }) => {
                    eprintln!("error: {e}\n(the snapshots written before this point are kept; summary.json records the stop)");
                    ExitCode::from(3)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Check { scene } => match sphsolid::scene::load(&scene) {
            Ok(s) => {
                let n: usize = s.bodies.iter().map(|b| sphsolid::scene::geometry::fill(&b.shape, b.spacing, s.dimension).len()).sum();
                println!(
                    "{}: valid, {}D, {} bodies, {} particles, end time {:e} s",
                    scene.display(),
                    s.dimension,
                    s.bodies.len(),
                    n,
                    s.run.end_time
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
    }
}
