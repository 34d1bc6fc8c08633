//! `sphsolid`: run a scene file, check it without running (with its symmetry planes), reduce it
//! to its symmetric part, render a run, or study its convergence.

use clap::{Parser, Subcommand};
use sphsolid::output::Mode;
use sphsolid::run::{run, RunOptions};
use sphsolid::simd::Backend;
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` that survives a closed pipe: `sphsolid check SCENE | head` ends quietly with the
/// shell's code for a broken pipe (128 + SIGPIPE) instead of a panic; another write error of
/// stdout exits 4, as an output file that could not be written does.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            eprintln!("error: standard output: {e}");
            std::process::exit(4);
        }
    }};
}

/// The exit codes, for `--help` (the README has the same table).
const EXIT_CODES: &str =
    "Exit codes: 0 done; 2 refused input (scene, flag, output folder, checkpoint or resources: nothing is run or written); \
3 the run went unstable; 4 an output file could not be written (disk full, permission denied); \
130 interrupted by SIGINT/SIGTERM (final snapshot and checkpoint written: continue with `run SCENE --resume DIR`); 141 standard output closed by its reader (`sphsolid check SCENE | head`).";

#[derive(Parser)]
#[command(
    name = "sphsolid",
    version,
    about = "SPH for 2D and 3D elastic-plastic solids",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: VTU snapshots + .pvd, energy.csv, probes.csv, reactions.csv, summary.json.
    /// SIGINT/SIGTERM (Ctrl-C) stop it at the end of the step with a final snapshot, a
    /// checkpoint and the status "interrupted" (exit 130); a second signal exits at once.
    #[command(after_help = EXIT_CODES)]
    Run {
        /// Scene file (TOML), e.g. scenes/punch_offset.toml.
        scene: PathBuf,
        /// Output folder [default: out/<scene name>].
        #[arg(long, conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Write a checkpoint (DIR/checkpoint.bin, replaced each time) whenever the simulated
        /// time passes a multiple of T seconds.
        #[arg(long, value_name = "T", allow_hyphen_values = true, value_parser = parse_checkpoint_every)]
        checkpoint_every: Option<f64>,
        /// Continue the run whose output folder is DIR from its checkpoint, appending to its
        /// outputs (the scene must be the one it was run with).
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Worker threads, 1 to 4 × the available cores [default: all cores]. Results are
        /// identical for any count.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_threads)]
        threads: Option<usize>,
        /// No progress bar or messages.
        #[arg(long)]
        quiet: bool,
        /// Clear the output folder first, whatever it holds (without it, only an earlier run of
        /// the same scene is replaced, and a folder holding anything else is refused).
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Run even if the memory estimate exceeds this machine's available memory.
        #[arg(long)]
        ignore_memory_limit: bool,
        /// Pair loops: auto (AVX-512 where the CPU has it, else AVX2 with FMA, else plain), plain
        /// (the reference loops), avx512 (refused on a CPU without it), avx2 (the updated- and
        /// total-Lagrangian pair passes in AVX2 blocks; refused on a CPU without AVX2 and FMA).
        /// Results agree to round-off.
        #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
        backend: BackendArg,
    },
    /// Validate a scene file and print what it would simulate and what it would cost (memory,
    /// wall time, snapshots, output bytes; estimates), and its mirror-symmetry planes with the
    /// particle count of the reduced model (`sphsolid reduce` writes it).
    Check {
        scene: PathBuf,
        /// Accept a scene whose memory estimate exceeds this machine's available memory.
        #[arg(long)]
        ignore_memory_limit: bool,
    },
    /// Write the reduced (half, quarter or eighth) model of a scene that is mirror-symmetric
    /// about planes normal to x, y or z (`sphsolid check` lists them): the positive side of
    /// each plane, with [[symmetry]] planes and a header saying how to scale reactions and
    /// energies back (× 2 per plane).
    #[command(after_help = EXIT_CODES)]
    Reduce {
        /// Scene file (TOML), e.g. scenes/punch_centred.toml.
        scene: PathBuf,
        /// The reduced scene file to write.
        #[arg(short = 'o', long = "out", value_name = "REDUCED.toml")]
        out: PathBuf,
        /// The planes to cut, by their normal axes, e.g. x,y [default: every reducible plane].
        #[arg(long, value_name = "AXES")]
        planes: Option<String>,
        /// Replace an existing output file.
        #[arg(long)]
        force: bool,
    },
    /// Render a run's snapshots as PNG pictures: shaded particles coloured by a field, with a
    /// colour bar; written to <OUT_DIR>/render/snapshot_NNNNN_<field>.png.
    Render {
        /// The run's output folder (holds <name>.pvd and snapshot_NNNNN.vtu).
        out_dir: PathBuf,
        /// Render only the snapshot nearest this time (s) [default: every snapshot].
        #[arg(long)]
        time: Option<f64>,
        /// iso, x, y or z (looking along that axis) [default: the slice axis with --slice, else
        /// iso in 3D, z in 2D].
        #[arg(long)]
        view: Option<String>,
        /// Field to colour by: eqps, von_mises, pressure, plastic, body, displacement (magnitude),
        /// displacement_x, stress_xy, … (any point field of the snapshots).
        #[arg(long, default_value = "eqps")]
        color: String,
        /// Only the particles in a cut: axis=position[,thickness] in metres, e.g. y=0.005
        /// [thickness default: one particle spacing].
        #[arg(long)]
        slice: Option<String>,
        /// Draw particles that have yielded black, as in the paper's figures.
        #[arg(long)]
        plastic_black: bool,
        /// Picture size in pixels, WIDTHxHEIGHT.
        #[arg(long, default_value = "1200x900")]
        size: String,
        /// Folder for the pictures [default: <OUT_DIR>/render].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Rerun a scene at a ladder of spacings: observed order, extrapolated value with its GCI
    /// band, cost, and the spacing a target accuracy needs (study.csv, study.json, index.html).
    Study(sphsolid::study::cli::StudyArgs),
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum BackendArg {
    Auto,
    Plain,
    Avx512,
    Avx2,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Auto => Backend::Auto,
            BackendArg::Plain => Backend::Plain,
            BackendArg::Avx512 => Backend::Avx512,
            BackendArg::Avx2 => Backend::Avx2,
        }
    }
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

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The machine's available memory, or no limit with `--ignore-memory-limit`.
fn memory_budget(ignore: bool) -> sphsolid::resources::Budget {
    if ignore {
        sphsolid::resources::Budget { memory_bytes: None, source: "not checked: --ignore-memory-limit".into() }
    } else {
        sphsolid::resources::Budget::machine()
    }
}

/// `--checkpoint-every`: a positive, finite number of simulated seconds.
fn parse_checkpoint_every(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t > 0.0 && t.is_finite() => Ok(t),
        _ => Err("must be a positive number of simulated seconds, e.g. 1e-4".into()),
    }
}

/// Exit code of a run stopped by SIGINT/SIGTERM (128 + SIGINT, the shell's convention), also
/// the code of the immediate exit on a second signal.
const EXIT_INTERRUPTED: u8 = 130;

/// SIGINT and SIGTERM raise the returned flag, which the run polls after every step; a
/// second signal, once the flag is up, exits at once with [`EXIT_INTERRUPTED`]. (The shutdown
/// action is registered first, so on the first signal it sees the flag still down.)
fn stop_on_signals() -> std::io::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, EXIT_INTERRUPTED as i32, flag.clone())?;
        signal_hook::flag::register(sig, flag.clone())?;
    }
    Ok(flag)
}

/// The ranks of a run started by an MPI launcher.
mod ranks {
    use std::process::ExitCode;

    /// A distributed run's communicator (MPI finalised when it is dropped).
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    pub struct Started(pub sphsolid::distributed::SharedComm);

    /// The communicator when `launched` (the launcher's rank count) asks for one: `None` for a
    /// plain run; exit 2 with how to build it when this binary has no MPI.
    #[cfg(not(feature = "mpi"))]
    pub fn start(launched: Option<usize>) -> Result<Option<Started>, ExitCode> {
        match launched {
            Some(n) if n > 1 => {
                if sphsolid::distributed::launcher_rank().unwrap_or(0) == 0 {
                    eprintln!("error: started on {n} MPI ranks, but {}", sphsolid::distributed::BUILD_WITH_MPI);
                }
                Err(ExitCode::from(2))
            }
            _ => Ok(None),
        }
    }

    #[cfg(feature = "mpi")]
    pub fn start(launched: Option<usize>) -> Result<Option<Started>, ExitCode> {
        if launched.is_none() {
            return Ok(None);
        }
        match sphsolid::distributed::mpi_comm::MpiComm::init() {
            Ok(c) => Ok(Some(Started(std::sync::Arc::new(c)))),
            Err(e) => {
                eprintln!("error: {e}");
                Err(ExitCode::from(2))
            }
        }
    }

    /// Ends the other ranks (they wait in a collective for this one).
    pub fn abort_others(ranks: &Option<Started>, code: i32) {
        #[cfg(feature = "mpi")]
        if ranks.as_ref().is_some_and(|r| r.0.size() > 1) {
            sphsolid::distributed::mpi_comm::abort(code);
        }
        let _ = (ranks, code);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Study(args) => sphsolid::study::cli::main(args),
        Command::Run { scene, out, threads, quiet, force, ignore_memory_limit, backend, checkpoint_every, resume } => {
            // Started by `mpirun` on several ranks: the distributed run, or how to build it.
            let launched = sphsolid::distributed::launcher_ranks();
            let ranks = match ranks::start(launched) {
                Ok(r) => r,
                Err(code) => return code,
            };
            let rank = ranks.as_ref().map_or(0, |r| r.0.rank());
            // Only rank 0 speaks: one message for a refusal, one progress line.
            let quiet = quiet || rank > 0;
            let say = |m: &str| {
                if rank == 0 {
                    eprintln!("{m}")
                }
            };
            // `--threads` was checked by `parse_threads` before anything else ran.
            if let Some(n) = threads {
                if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
                    eprintln!("error: --threads {n}: the thread pool could not be built: {e}");
                    return ExitCode::from(2);
                }
            }
            let budget = memory_budget(ignore_memory_limit);
            let (scene, estimate) = match sphsolid::scene::load_checked(&scene, &budget) {
                Ok(s) => s,
                Err(e) => {
                    say(&format!("error: {e}"));
                    return ExitCode::from(2);
                }
            };
            if !quiet {
                eprintln!("{}", estimate.describe(&budget, rayon::current_num_threads(), cores()));
            }
            let stop = match stop_on_signals() {
                Ok(f) => Some(f),
                Err(e) => {
                    eprintln!("warning: SIGINT/SIGTERM handlers could not be installed ({e}): a signal kills the run without a checkpoint");
                    None
                }
            };
            let mode = match (&resume, force) {
                (Some(_), _) => Mode::Resume,
                (None, true) => Mode::Force,
                (None, false) => Mode::Fresh,
            };
            let mut out_dir = resume.or(out).unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            // Every rank holds the whole result; rank 0 writes it, the others their CSVs into a
            // scratch folder removed at the end (snapshots listed, not written). A resume is
            // rank 0's: it sends the others the checkpoint.
            let scratch = (rank > 0).then(|| std::env::temp_dir().join(format!("sphsolid-rank{rank}-{}", std::process::id())));
            let mode = if let Some(dir) = &scratch {
                out_dir = dir.clone();
                Mode::Force
            } else {
                mode
            };
            let options = RunOptions {
                out_dir,
                mode,
                quiet,
                backend: backend.into(),
                checkpoint_every,
                stop,
                stop_at_step: None,
                ranks: ranks.as_ref().map(|r| sphsolid::run::Ranks(r.0.clone())),
            };
            let result = run(&scene, &options);
            if let Some(dir) = &scratch {
                let _ = std::fs::remove_dir_all(dir);
            }
            match result {
                Ok(r) if r.summary.status == sphsolid::output::RunStatus::Interrupted => ExitCode::from(EXIT_INTERRUPTED),
                Ok(_) => ExitCode::SUCCESS,
                Err(e @ sphsolid::Error::Unstable { .. }) => {
                    say(&format!("error: {e}\n(the snapshots written before this point are kept; summary.json records the stop)"));
                    ExitCode::from(3)
                }
                Err(e @ sphsolid::Error::Write { .. }) => {
                    say(&format!("error: {e}\n(the snapshots completed before this point are kept; summary.json says \"write_failed\" if it could be written)"));
                    // Only this rank writes: the others would wait for it in the next step.
                    ranks::abort_others(&ranks, 4);
                    ExitCode::from(4)
                }
                Err(e) => {
                    say(&format!("error: {e}"));
                    ExitCode::from(2)
                }
            }
        }
        Command::Check { scene, ignore_memory_limit } => match sphsolid::scene::load_checked(&scene, &memory_budget(ignore_memory_limit)) {
            Ok((s, estimate)) => {
                out!(
                    "{}: valid, {}D, {} bodies, {} particles, end time {:e} s",
                    scene.display(),
                    s.dimension,
                    s.bodies.len(),
                    estimate.particles,
                    s.run.end_time
                );
                out!("{}", estimate.describe(&memory_budget(ignore_memory_limit), cores(), cores()));
                if s.sph.formulation == sphsolid::scene::Formulation::UpdatedLagrangian {
                    out!("{}", sphsolid::kinematics::ContinuityForm::for_scene(&s).describe());
                } else {
                    out!("density rate: reference — total-Lagrangian, ρ = ρ₀/det F (docs/theory.md (12.4))");
                }
                match std::fs::read_to_string(&scene) {
                    Ok(text) => sphsolid::scene::symmetry::check_lines(&s, &text).iter().for_each(|l| out!("{l}")),
                    Err(e) => out!("symmetry: not checked ({}: {e})", scene.display()),
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Reduce { scene, out, planes, force } => {
            match sphsolid::scene::symmetry::reduce::write(&scene, &out, planes.as_deref(), force) {
                Ok(r) => {
                    let list: Vec<String> = r.planes.iter().map(sphsolid::scene::symmetry::plane_name).collect();
                    out!(
                        "{}: the {} model of {} (planes {}): {} particles of {}; scale its reactions and energies by {} (see its header)",
                        out.display(),
                        sphsolid::scene::symmetry::reduce::fraction_name(r.planes.len()),
                        scene.display(),
                        list.join(", "),
                        r.particles,
                        r.full_particles,
                        1u32 << r.planes.len()
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Render { out_dir, time, view, color, slice, plastic_black, size, out } => {
            match render_command(&out_dir, time, view.as_deref(), color, slice.as_deref(), plastic_black, &size, out) {
                Ok(written) => {
                    for r in &written {
                        out!("{} (snapshot {}, t = {:e} s)", r.path.display(), r.index, r.time);
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
    }
}

/// Parses the render flags (each refusal names its flag) and renders.
#[allow(clippy::too_many_arguments)]
fn render_command(
    run_dir: &std::path::Path,
    time: Option<f64>,
    view: Option<&str>,
    color: String,
    slice: Option<&str>,
    plastic_black: bool,
    size: &str,
    out: Option<PathBuf>,
) -> sphsolid::Result<Vec<sphsolid::render::Rendered>> {
    let options = sphsolid::render::RenderOptions {
        time,
        view: view.map(str::parse).transpose()?,
        color,
        slice: slice.map(str::parse).transpose()?,
        plastic_black,
        size: size.parse()?,
        out,
    };
    sphsolid::render::render(run_dir, &options)
}
