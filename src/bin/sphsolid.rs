//! `sphsolid`: run a scene file, or check it without running.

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
        /// Worker threads, 1 to 4 × the available cores [default: all cores]. Results are
        /// identical for any count.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_threads)]
        threads: Option<usize>,
        /// No progress bar or messages.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a scene file and print what it would simulate.
    Check { scene: PathBuf },
}

/// The most worker threads `--threads` accepts, as a multiple of the available cores: more
/// only adds switching between threads (results are the same for any count), and a typo such
/// as 10000 would spend a minute creating threads before the scene is even read.
const MAX_THREADS_PER_CORE: usize = 4;

/// `--threads`: a whole number from 1 to [`MAX_THREADS_PER_CORE`] × the available cores,
/// checked by the argument parser, so before the thread pool is built or the scene read.
fn parse_threads(s: &str) -> Result<usize, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    let allowed = format!("must be a whole number from 1 to {max} ({MAX_THREADS_PER_CORE} × the {cores} available cores)");
    match s.trim().parse::<i64>() {
        Ok(n) if n >= 1 && n as u64 <= max as u64 => Ok(n as usize),
        Ok(n) if n > 1 => Err(format!("{n} threads is more than the maximum; {allowed}")),
        _ => Err(allowed),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scene, out, threads, quiet } => {
            // `--threads` was checked by `parse_threads` before anything else ran.
            if let Some(n) = threads {
                if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
                    eprintln!("error: --threads {n}: the thread pool could not be built: {e}");
                    return ExitCode::from(2);
                }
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
