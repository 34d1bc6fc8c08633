//! A whole run: the time loop around [`Simulation::step`], snapshots, energy and probe
//! histories, boundary reactions, the progress bar and `summary.json`. A run that goes unstable
//! stops with a diagnosis (docs/theory.md (15.4)–(15.9)); everything written before stays, and
//! two more snapshots are written: the last state that passed every check (kept in memory
//! every [`LAST_GOOD_INTERVAL`] steps) and the state at detection.
//!
//! Checkpoints ([`crate::checkpoint`]): every `checkpoint_every` simulated seconds, and when
//! the `stop` flag is raised (SIGINT/SIGTERM in the CLI), the loop writes a checkpoint at the
//! end of the step, after that step's outputs; an interrupted run then writes a final output
//! row (snapshot and CSV rows) and `summary.json` with the status "interrupted". A resumed run
//! ([`Mode::Resume`]) takes its folder by the folder's rules ([`crate::output::folder`]: the
//! same scene's run only), then back to the checkpoint (cutting off that final row) and goes on.

use crate::checkpoint::{self, SceneIdentity};
use crate::math::Vector;
use crate::output::{EnergyRecord, Field, Mode, OutputDir, ProbeSample, ReactionSample, RunStatus, StabilityRecord, Summary};
use crate::scene::Scene;
use crate::simulation::Simulation;
use crate::state::State;
use crate::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Steps between two in-memory copies of a state that passed the checks (the "last good"
/// snapshot of an unstable run is at most this many steps before the detection). A copy costs
/// about a fifth of a step (a fresh allocation), so 0.2 % of a step at this interval.
pub const LAST_GOOD_INTERVAL: u64 = 100;

/// How to run a scene.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (created; an earlier run of the same scene in it is removed first, and a
    /// folder holding anything else refused: [`crate::output::folder`]).
    pub out_dir: PathBuf,
    /// How the run takes its folder: fresh (default), forced (cleared first), or resumed (the
    /// run in `out_dir` continued from its checkpoint, appending to its outputs).
    pub mode: Mode,
    /// No progress bar.
    pub quiet: bool,
    /// The pair loops (default: the fastest this CPU has; results agree to round-off).
    pub backend: crate::simd::Backend,
    /// Write a checkpoint each time the simulated time passes a multiple of this (s).
    pub checkpoint_every: Option<f64>,
    /// Raised from outside (a signal handler): the run stops at the end of the current step
    /// with a checkpoint, a final output row and the status "interrupted".
    pub stop: Option<Arc<AtomicBool>>,
    /// Stop as [`RunOptions::stop`] does once this many steps are taken (a run cut into
    /// sessions at a known step; the checkpoint tests).
    pub stop_at_step: Option<u64>,
    /// The ranks of a distributed run (`mpirun`; `crate::distributed`): the pair passes split
    /// over them; every rank runs this same call, and only rank 0's outputs are meant to be
    /// kept (the caller gives the other ranks a scratch folder, where they list their snapshots
    /// without writing them). Rank 0 alone writes checkpoints; a resume follows rank 0's `mode`.
    pub ranks: Option<Ranks>,
}

/// The communicator of a distributed run, as [`RunOptions`] carries it.
#[derive(Clone)]
pub struct Ranks(pub crate::distributed::SharedComm);

impl std::fmt::Debug for Ranks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Ranks(rank {} of {})", self.0.rank(), self.0.size())
    }
}

/// A distributed run's passes around the simulation's own (docs/theory.md §29).
fn distribute<const D: usize>(
    sim: &mut Simulation<D>,
    options: &RunOptions,
) -> Option<Arc<std::sync::Mutex<crate::distributed::RankLoad>>> {
    let Ranks(comm) = options.ranks.as_ref()?;
    let load = Arc::new(std::sync::Mutex::new(crate::distributed::RankLoad::default()));
    let (c, l) = (comm.clone(), load.clone());
    sim.wrap_formulation(|inner| Box::new(crate::distributed::DistributedPasses::new(inner, c, l)));
    Some(load)
}

/// What a finished (or stopped) run reports.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub summary: Summary,
    pub out_dir: PathBuf,
}

/// Runs a validated scene to its end time, writing results to `options.out_dir`.
/// Nothing is written if the scene is refused at set-up. Returns `Error::Unstable` (after
/// writing the summary) if the run goes unstable.
pub fn run(scene: &Scene, options: &RunOptions) -> Result<RunResult> {
    // The whole run executes on a worker of the current rayon pool, so that each parallel
    // loop of a step starts from a worker: no hand-over from the main thread and back, which
    // costs a sleep and a wake-up per loop (7–8 % of the paper-size run on one thread).
    let done = AtomicBool::new(false);
    rayon::scope(|s| {
        for _ in 1..rayon::current_num_threads() {
            s.spawn(|_| keep_awake(&done));
        }
        let _stop = SetOnDrop(&done);
        match scene.dimension {
            2 => run_in::<2>(scene, options),
            3 => run_in::<3>(scene, options),
            d => Err(Error::scene(&scene.file, "dimension", format!("{d}: must be 2 or 3"))),
        }
    })
}

/// Keeps a worker of the pool busy-waiting for the step's parallel work until `done`.
/// Between two parallel loops of a step an idle rayon worker goes to sleep after a few
/// microseconds, and waking it costs about 100 µs on this machine's virtual CPUs — per loop,
/// while a loop of a small scene lasts 100–300 µs: with 2 threads the paper-size run was
/// only 1.2× faster than with one. A worker in this loop takes each new piece of work at once
/// (`rayon::yield_now` runs pending jobs of the pool). It spins on its core for the whole
/// run, as an OpenMP team with an active wait policy does. Results do not depend on which
/// worker runs a piece (gather loops).
fn keep_awake(done: &AtomicBool) {
    while !done.load(Ordering::Acquire) {
        if rayon::yield_now() != Some(rayon::Yield::Executed) {
            std::hint::spin_loop();
        }
    }
}

/// Sets the flag when dropped: the keep-awake workers stop however the run ends (an error
/// return or a panic), so the scope can finish.
struct SetOnDrop<'a>(&'a AtomicBool);
impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

fn pad<const D: usize>(v: &Vector<D>) -> [f64; 3] {
    let mut a = [0.0; 3];
    for k in 0..D {
        a[k] = v[k];
    }
    a
}

struct Histories {
    energy: crate::output::EnergyWriter,
    probes: crate::output::ProbeWriter,
    /// Each probe's particle, by id: re-sorts move it, the id follows it.
    probe_particles: Vec<(String, u32)>,
    reactions: crate::output::ReactionWriter,
    /// Per deformable body, the stress roughness (23.1) at the last output time and the
    /// largest over the output times, and the largest |volume error| (15.10) over them.
    roughness: indexmap::IndexMap<String, f64>,
    largest_roughness: indexmap::IndexMap<String, f64>,
    largest_volume_error: indexmap::IndexMap<String, f64>,
}

/// Where the time loop starts: a new run's first output time, or a checkpoint's position.
struct LoopStart<const D: usize> {
    /// From a checkpoint: the output row of the start time is already written.
    resumed: bool,
    next_output: f64,
    next_tenth: u64,
    last_good: Option<State<D>>,
}

/// How the time loop ended: the status, the error to return, the snapshots of a stop.
struct LoopEnd {
    status: RunStatus,
    failure: Option<Error>,
    snapshots: Snapshots,
}

fn run_in<const D: usize>(scene: &Scene, options: &RunOptions) -> Result<RunResult> {
    let wall = Instant::now();
    let mut sim = Simulation::<D>::with_options(
        scene,
        crate::simulation::SimulationOptions { backend: options.backend, ..crate::simulation::SimulationOptions::default() },
    )?;
    let rank_load = distribute(&mut sim, options);
    let ranks = options.ranks.as_ref().map(|Ranks(c)| c);
    // Rank 0 says whether the run resumes: the other ranks write into scratch folders of
    // their own, taken afresh, and restore from rank 0's checkpoint.
    let resume = match ranks {
        Some(c) => c.broadcast(&[if options.mode == Mode::Resume { 1.0 } else { 0.0 }])[0] != 0.0,
        None => options.mode == Mode::Resume,
    };
    // The scene's identity for checkpoints; needed (and so refused if unreadable) only when
    // checkpointing or resuming.
    let identity = match SceneIdentity::of_file(&scene.file) {
        Ok(i) => Some(i),
        Err(e) if options.checkpoint_every.is_some() || resume => return Err(e),
        Err(_) => None,
    };
    // Only rank 0 writes checkpoints (every rank holds the same state).
    let identity = identity.filter(|_| ranks.is_none_or(|c| c.rank() == 0));
    let mut ckpt = checkpoint::Cadence { identity, every: options.checkpoint_every, next: 0.0, wall_before: 0.0, step_before: 0.0 };
    let probe_particles: Vec<(String, u32)> =
        scene.probes.iter().map(|p| (p.name.clone(), sim.particles().id[sim.nearest_particle(&p.point)])).collect();
    // The folder's rules first: a resume takes only a folder holding this scene's run and
    // nothing foreign (and writes nothing yet).
    let prepared = OutputDir::prepare(&options.out_dir, scene, options.mode);
    // A folder refused on one rank (rank 0 writes the real one) stops every rank here.
    if let Some(Ranks(comm)) = &options.ranks {
        if comm.any(prepared.is_err()) && prepared.is_ok() {
            return Err(Error::Output("another rank could not take its output folder".into()));
        }
    }
    let (mut out, _previous) = prepared?;
    if ranks.is_some_and(|c| c.rank() > 0) {
        out.list_snapshots_only();
    }
    let (mut hist, start) = if resume {
        resume_from_checkpoint(&mut sim, &mut out, scene, &mut ckpt, probe_particles, ranks)?
    } else {
        let hist = fresh_histories(&mut out, probe_particles)?;
        (hist, LoopStart { resumed: false, next_output: scene.run.output_interval, next_tenth: 1, last_good: None })
    };

    let progress = if options.quiet {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr_with_hz(4));
        pb.set_style(ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% t = {msg} ETA {eta}").unwrap().progress_chars("=> "));
        pb.set_prefix(scene.name.clone());
        pb
    };
    if !options.quiet {
        eprintln!(
            "{}: {}D, {} particles ({} with ghosts), h = {:.3e} m, {} neighbours on average, stable Δt = {:.3e} s",
            scene.name,
            D,
            sim.n_real(),
            sim.particles().len(),
            sim.kernel().support_radius,
            sim.mean_neighbours().round(),
            sim.stable_time_step()
        );
    }

    let mut step_start = Instant::now();
    // A write error (disk full, permission) ends the run where it happened: the files completed
    // before it stay, and the summary below records the failure if it can still be written.
    let LoopEnd { mut status, mut failure, mut snapshots } =
        match time_loop(&mut sim, &mut out, &mut hist, scene, options, &progress, (&mut ckpt, start, &wall, &mut step_start)) {
            Ok(e) => e,
            Err(e @ Error::Write { .. }) => {
                LoopEnd { status: RunStatus::WriteFailed(e.to_string()), failure: Some(e), snapshots: Snapshots::default() }
            }
            Err(e) => return Err(e),
        };
    progress.finish_and_clear();
    // A resumed run counts the seconds of its earlier sessions too.
    let wall_s = ckpt.wall_before + wall.elapsed().as_secs_f64();
    let step_s = ckpt.step_before + step_start.elapsed().as_secs_f64();
    let report = sim.energy_report();
    let balance_bound = sim.health().balance_bound(sim.steps()).unwrap_or(f64::INFINITY);
    let interrupted = status == RunStatus::Interrupted;
    if failure.is_none() && !interrupted && !(report.balance_error.abs() <= balance_bound) {
        // (15.7) on the reported error: a run that ends out of balance is not "completed".
        let d = format!(
            "unstable (energy balance): the final energy-balance error (16.8) is {:.4e}, beyond ±{balance_bound:.4e} (stability.energy_balance plus the start-up allowance)",
            report.balance_error
        );
        status = RunStatus::Unstable(format!("run stopped at step {}, t = {:.6e} s: {d}", sim.steps(), sim.time()));
        failure = Some(Error::Unstable { step: sim.steps(), time: sim.time(), diagnosis: d });
        snapshots.cause = Some("energy balance".into());
    }
    let mut summary = Summary::new(scene.name.clone(), D, sim.n_real(), sim.steps(), wall_s);
    summary.particle_steps_per_second = if step_s > 0.0 { sim.n_real() as f64 * sim.steps() as f64 / step_s } else { 0.0 };
    summary.simulated_time_s = sim.time();
    summary.final_energy_balance_error = report.balance_error;
    summary.neighbour_mean_count = sim.mean_neighbours();
    summary.neighbour_rebuilds = sim.rebuilds();
    summary.resorts = sim.resorts();
    summary.density_rate =
        if scene.sph.formulation == crate::scene::Formulation::TotalLagrangian { "reference" } else { sim.model.continuity.name() };
    summary.stage_time_s = sim.stage_times;
    summary.distributed = rank_load.map(|l| l.lock().expect("rank load").clone());
    if let RunStatus::WriteFailed(message) = &status {
        summary.error = Some(message.clone());
    }
    summary.status = status;
    let health = sim.health();
    let diagnosis = sim.diagnosis();
    summary.volume_error = sim.volume_errors().into_iter().collect();
    summary.largest_volume_error = hist.largest_volume_error.clone();
    summary.stress_roughness = hist.roughness.clone();
    summary.largest_stress_roughness = hist.largest_roughness.clone();
    summary.failed_particles = sim.failed_counts().into_iter().collect();
    summary.stability = StabilityRecord {
        largest_energy_balance_error: health.largest_balance_error.max(report.balance_error.abs()),
        largest_energy_balance_to_bound: health.largest_balance_to_bound,
        energy_balance_bound: balance_bound,
        cause: diagnosis.map(|d| d.cause.name().to_string()).or(snapshots.cause),
        particle: diagnosis.and_then(|d| d.particle),
        body: diagnosis.and_then(|d| d.body.clone()),
        clumping_checks: health.clumping.checks,
        clumping_warnings: health.clumping.warnings,
        max_clumped_particles: health.clumping.max_clumped_particles,
        smallest_distance_over_dx: health.clumping.smallest_distance_over_dx,
        last_good_snapshot: snapshots.last_good,
        detection_snapshot: snapshots.detection,
    };
    let manifest_state = if interrupted { "interrupted" } else { "finished" };
    match (out.write_summary(&summary).and_then(|()| out.finish(manifest_state)), &failure) {
        // The run already failed to write: report that first error (the summary may be missing).
        (Err(_), Some(Error::Write { .. })) => {}
        (Err(e), _) => return Err(e),
        (Ok(()), _) => {}
    }
    if !options.quiet && interrupted {
        eprintln!(
            "{}: interrupted at step {}, t = {:.6e} s; final snapshot and checkpoint in {} (continue with `sphsolid run {} --resume {}`)",
            scene.name,
            sim.steps(),
            sim.time(),
            out.path().display(),
            scene.file.display(),
            out.path().display()
        );
    } else if !options.quiet {
        eprintln!(
            "{}: {} steps to t = {:.4e} s in {:.2} s ({:.3e} particle-steps/s), energy balance error {:.3e}; results in {}",
            scene.name,
            sim.steps(),
            sim.time(),
            wall_s,
            summary.particle_steps_per_second,
            report.balance_error,
            out.path().display()
        );
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(RunResult { summary, out_dir: out.path().to_path_buf() }),
    }
}

/// The time loop, from the first output (or the checkpoint resumed from) to the end time or a
/// stop; `step_start` is set when the first step starts. `clock`: the checkpoint cadence, where
/// the loop starts, the run's wall clock and the stepping clock.
fn time_loop<const D: usize>(
    sim: &mut Simulation<D>,
    out: &mut OutputDir,
    hist: &mut Histories,
    scene: &Scene,
    options: &RunOptions,
    progress: &ProgressBar,
    clock: (&mut checkpoint::Cadence, LoopStart<D>, &Instant, &mut Instant),
) -> Result<LoopEnd> {
    let (ckpt, start, wall, step_start) = clock;
    let end = scene.run.end_time;
    let interval = scene.run.output_interval;
    // Without a terminal (CI logs, pipes) the bar is hidden; print a line per tenth instead.
    let plain_progress = !options.quiet && !std::io::IsTerminal::is_terminal(&std::io::stderr());
    // `last_good`: a state that passed the checks, newer than the last snapshot written (none
    // right after one is written).
    let LoopStart { resumed, mut next_output, mut next_tenth, mut last_good } = start;
    if !resumed {
        write_output(sim, out, hist)?;
    }
    ckpt.next = ckpt.next_after(sim.time());
    let steps_before = sim.steps();
    *step_start = Instant::now();
    let eps = 1e-12 * end;
    while sim.time() < end - eps {
        if sim.steps() >= scene.run.max_steps {
            let d = format!("reached run.max_steps = {} before the end time", scene.run.max_steps);
            let failure = Some(Error::Unstable { step: sim.steps(), time: sim.time(), diagnosis: d.clone() });
            return Ok(LoopEnd { status: RunStatus::Unstable(d), failure, snapshots: Snapshots::default() });
        }
        let target = next_output.min(end);
        let mut output_now = false;
        if let Err(e) = sim.step(target - sim.time()) {
            let snapshots = write_unstable(sim, out, hist, last_good.take())?;
            return Ok(LoopEnd { status: RunStatus::Unstable(e.to_string()), failure: Some(e), snapshots });
        }
        if sim.time() >= target - eps {
            if let Err(e) = sim.check_health() {
                let snapshots = write_unstable(sim, out, hist, last_good.take())?;
                return Ok(LoopEnd { status: RunStatus::Unstable(e.to_string()), failure: Some(e), snapshots });
            }
            let t0 = Instant::now();
            write_output(sim, out, hist)?;
            sim.stage_times.output += t0.elapsed().as_secs_f64();
            next_output += interval;
            last_good = None;
            output_now = true;
        } else if sim.steps().is_multiple_of(LAST_GOOD_INTERVAL) {
            match &mut last_good {
                Some(g) => g.clone_from(&sim.state),
                None => last_good = Some(sim.state.clone()),
            }
        }
        if plain_progress && sim.time() >= 0.1 * next_tenth as f64 * end - eps {
            let rate = sim.n_real() as f64 * (sim.steps() - steps_before) as f64 / step_start.elapsed().as_secs_f64().max(1e-9);
            let elapsed = step_start.elapsed().as_secs_f64();
            let eta = elapsed * (end - sim.time()) / sim.time().max(1e-300);
            eprintln!(
                "{}: {:>3}% t = {:.3e} s, step {}, {:.2e} particle-steps/s, ETA {:.1} s",
                scene.name,
                10 * next_tenth,
                sim.time(),
                sim.steps(),
                rate,
                eta
            );
            next_tenth += 1;
        }
        if sim.steps().is_multiple_of(16) {
            let rate = sim.n_real() as f64 * (sim.steps() - steps_before) as f64 / step_start.elapsed().as_secs_f64().max(1e-9);
            progress.set_position(((sim.time() / end) * 1000.0) as u64);
            progress.set_message(format!("{:.3e} s, step {}, {:.2e} particle-steps/s", sim.time(), sim.steps(), rate));
        }
        // After everything this step wrote and kept, so a resume starts at the next step.
        if sim.time() >= ckpt.next - eps {
            write_checkpoint(sim, out, hist, ckpt, (last_good.as_ref(), next_output, next_tenth), (wall, step_start))?;
            ckpt.next = ckpt.next_after(sim.time());
        }
        let mut stop_asked =
            options.stop.as_ref().is_some_and(|f| f.load(Ordering::Relaxed)) || options.stop_at_step.is_some_and(|n| sim.steps() >= n);
        // A signal reaches the ranks at different steps: all stop at the first that saw one.
        if let Some(Ranks(c)) = &options.ranks {
            stop_asked = c.any(stop_asked);
        }
        // A request during the last step changes nothing: the run has completed.
        if stop_asked && sim.time() < end - eps {
            // The checkpoint before the final output row: that row's energy report would enter
            // the state (the energy scale), which an uninterrupted run never sees.
            write_checkpoint(sim, out, hist, ckpt, (last_good.as_ref(), next_output, next_tenth), (wall, step_start))?;
            if !output_now {
                write_output(sim, out, hist)?;
            }
            return Ok(LoopEnd { status: RunStatus::Interrupted, failure: None, snapshots: Snapshots::default() });
        }
    }
    Ok(LoopEnd { status: RunStatus::Completed, failure: None, snapshots: Snapshots::default() })
}

/// Writes the checkpoint (nothing if the scene file could not be read: a scene built in code;
/// nothing on a distributed run's ranks but 0, which take part in gathering the lists) with the
/// loop's position `at` (last good state, next output time, next progress tenth), and lists it
/// in the folder's manifest.
fn write_checkpoint<const D: usize>(
    sim: &Simulation<D>,
    out: &mut OutputDir,
    hist: &Histories,
    ckpt: &checkpoint::Cadence,
    at: (Option<&State<D>>, f64, u64),
    clocks: (&Instant, &Instant),
) -> Result<()> {
    let (last_good, next_output, next_tenth) = at;
    let pairs = |m: &indexmap::IndexMap<String, f64>| m.iter().map(|(k, v)| (k.clone(), *v)).collect();
    let diagnostics = checkpoint::OutputDiagnostics {
        roughness: pairs(&hist.roughness),
        largest_roughness: pairs(&hist.largest_roughness),
        largest_volume_error: pairs(&hist.largest_volume_error),
    };
    let lists = sim.pass_order_lists();
    if ckpt.write(sim, lists.as_ref(), out, last_good, (next_output, next_tenth, diagnostics), clocks)?.is_some() {
        out.note_file(checkpoint::FILE_NAME)?;
    }
    Ok(())
}

/// `r` on this rank, and an error on every rank where it is one on any: the ranks go on
/// together or stop together, the failing rank reporting its own error (a plain run: `r`).
fn on_all_ranks<T>(ranks: Option<&crate::distributed::SharedComm>, r: Result<T>) -> Result<T> {
    match ranks {
        Some(c) if c.any(r.is_err()) => r.and(Err(Error::Output("another rank could not resume the run".into()))),
        _ => r,
    }
}

/// A resumed run's set-up, once the folder is accepted: reads the checkpoint and checks it
/// against the scene (program, backend, the fit of the state) and the folder against the
/// checkpoint's record of it, all before anything is changed; then restores the simulation,
/// takes the folder back to the checkpoint, marks the run as going on in the manifest and opens
/// the CSV files after their recorded rows.
///
/// On several ranks rank 0 reads and checks the checkpoint and sends its bytes to the others
/// (no shared file system needed), which restore the same state and write afresh into their
/// scratch folders; the rank count may differ from the run's that wrote it, since the
/// checkpoint holds the lists as one rank's ([`Simulation::pass_order_lists`]).
fn resume_from_checkpoint<const D: usize>(
    sim: &mut Simulation<D>,
    out: &mut OutputDir,
    scene: &Scene,
    ckpt: &mut checkpoint::Cadence,
    probe_particles: Vec<(String, u32)>,
    ranks: Option<&crate::distributed::SharedComm>,
) -> Result<(Histories, LoopStart<D>)> {
    let dir = out.path().to_path_buf();
    let writer = ranks.is_none_or(|c| c.rank() == 0);
    let path = checkpoint::path_in(&dir);
    let bytes = on_all_ranks(ranks, if writer { checkpoint::read_bytes(&dir) } else { Ok(Vec::new()) })?;
    let bytes = match ranks {
        Some(c) => c.broadcast_bytes(&bytes),
        None => bytes,
    };
    // The same bytes everywhere: the same checkpoint, or the same refusal, on every rank.
    let ck = checkpoint::decode::<D>(&path, &bytes)?;
    drop(bytes);
    // The checkpoint's scene text is the test of "the same scene" (it names the changed
    // fields); the manifest's hash, of the scene file's path too, is not compared.
    let compatible = if writer {
        checkpoint::check_compatible(&ck, &dir, &scene.file, ckpt.identity.as_ref().expect("read for a resume"), sim.backend().name())
    } else {
        Ok(())
    };
    on_all_ranks(ranks, compatible)?;
    let misfit = |m: String| Error::Checkpoint { path: path.clone(), message: format!("does not fit the scene: {m}") };
    if let Some(g) = &ck.last_good {
        if g.n_real != ck.state.n_real
            || g.particles.len() < g.n_real
            || g.plastic.iter().map(Vec::len).ne(ck.state.plastic.iter().map(Vec::len))
        {
            return Err(misfit("its last good state does not fit its state".into()));
        }
    }
    let progress = ck.progress;
    sim.restore(ck.state, ck.carried).map_err(misfit)?;
    (ckpt.wall_before, ckpt.step_before) = (progress.wall_s, progress.step_s);
    let start = LoopStart { resumed: true, next_output: progress.next_output, next_tenth: progress.next_tenth, last_good: ck.last_good };
    let mut hist = on_all_ranks(
        ranks,
        if writer { resumed_folder(out, scene, &progress.outputs, probe_particles) } else { fresh_histories(out, probe_particles) },
    )?;
    let d = progress.diagnostics;
    (hist.roughness, hist.largest_roughness, hist.largest_volume_error) =
        (d.roughness.into_iter().collect(), d.largest_roughness.into_iter().collect(), d.largest_volume_error.into_iter().collect());
    Ok((hist, start))
}

/// The folder of a resumed run taken back to the checkpoint's `outputs`, marked running, the
/// CSV writers continued after their recorded rows.
fn resumed_folder(
    out: &mut OutputDir,
    scene: &Scene,
    outputs: &crate::output::OutputPositions,
    probe_particles: Vec<(String, u32)>,
) -> Result<Histories> {
    out.rewind(outputs)?;
    out.mark_running(scene)?;
    out.note_file(checkpoint::FILE_NAME)?;
    Ok(Histories {
        energy: out.energy_continued(outputs)?,
        probes: out.probe_continued(outputs)?,
        probe_particles,
        reactions: out.reaction_continued(outputs)?,
        roughness: indexmap::IndexMap::new(),
        largest_roughness: indexmap::IndexMap::new(),
        largest_volume_error: indexmap::IndexMap::new(),
    })
}

/// The history writers of a new folder, nothing accumulated yet.
fn fresh_histories(out: &mut OutputDir, probe_particles: Vec<(String, u32)>) -> Result<Histories> {
    Ok(Histories {
        energy: out.energy_writer()?,
        probes: out.probe_writer()?,
        probe_particles,
        reactions: out.reaction_writer()?,
        roughness: indexmap::IndexMap::new(),
        largest_roughness: indexmap::IndexMap::new(),
        largest_volume_error: indexmap::IndexMap::new(),
    })
}

/// The snapshots written when a run stops unstable (file names), and the cause of a stop that
/// no detector recorded (the final balance check).
#[derive(Default)]
struct Snapshots {
    last_good: Option<String>,
    detection: Option<String>,
    cause: Option<String>,
}

fn file_name(p: &std::path::Path) -> Option<String> {
    p.file_name().map(|f| f.to_string_lossy().into_owned())
}

/// After a detection: the snapshot of the last good state (the kept copy if newer than the last
/// snapshot written, else that snapshot), then a full output row of the state at detection.
fn write_unstable<const D: usize>(
    sim: &mut Simulation<D>,
    out: &mut OutputDir,
    hist: &mut Histories,
    last_good: Option<State<D>>,
) -> Result<Snapshots> {
    let last_good = match last_good {
        Some(mut good) => {
            std::mem::swap(&mut sim.state, &mut good);
            let written = write_snapshot(sim, out);
            std::mem::swap(&mut sim.state, &mut good);
            file_name(&written?)
        }
        None => out.snapshot_count().checked_sub(1).map(|k| format!("snapshot_{k:05}.vtu")),
    };
    write_output(sim, out, hist)?;
    let detection = out.snapshot_count().checked_sub(1).map(|k| format!("snapshot_{k:05}.vtu"));
    Ok(Snapshots { last_good, detection, cause: None })
}

/// The VTU snapshot of the current state; returns its path.
fn write_snapshot<const D: usize>(sim: &Simulation<D>, out: &mut OutputDir) -> Result<PathBuf> {
    if out.lists_snapshots_only() {
        return out.write_snapshot(sim.time(), &[], &[]);
    }
    let n = sim.n_real();
    let p = &sim.particles();
    let points: Vec<[f64; 3]> = p.position[..n].iter().map(pad).collect();
    let velocity: Vec<[f64; 3]> = p.velocity[..n].iter().map(pad).collect();
    let displacement: Vec<[f64; 3]> = (0..n).map(|i| pad(&(p.position[i] - p.initial_position[i]))).collect();
    let von_mises: Vec<f64> = p.stress[..n].iter().map(|s| s.von_mises()).collect();
    let pressure: Vec<f64> = p.stress[..n].iter().map(|s| -s.mean()).collect();
    let points_plastic: Vec<_> = (0..n).map(|i| sim.plastic_point(i)).collect();
    let eqps: Vec<f64> = points_plastic.iter().map(|q| q.plastic_strain_eq).collect();
    let plastic: Vec<f64> = points_plastic.iter().map(|q| if q.plastic_strain_eq > 0.0 { 1.0 } else { 0.0 }).collect();
    let yielding: Vec<f64> = points_plastic.iter().map(|q| if q.yielding { 1.0 } else { 0.0 }).collect();
    let body: Vec<f64> = p.body[..n].iter().map(|&b| b as f64).collect();
    // Written only when a material can fail, so scenes without failure keep their files.
    let failed: Vec<f64> = points_plastic.iter().map(|q| if q.failed { 1.0 } else { 0.0 }).collect();
    let failure_field = sim.scene().materials.iter().any(|m| m.can_fail()).then(|| Field::scalar("failed", &failed));
    let fields = [
        Field::vector("velocity", &velocity),
        Field::vector("displacement", &displacement),
        Field::sym_tensor("stress", &p.stress[..n]),
        Field::sym_tensor("strain", &p.strain[..n]),
        Field::scalar("von_mises", &von_mises),
        Field::scalar("pressure", &pressure),
        Field::scalar("eqps", &eqps),
        Field::scalar("plastic", &plastic),
        Field::scalar("yielding", &yielding),
        Field::scalar("density", &p.density[..n]),
        Field::scalar("body", &body),
        Field::uint32("particle_id", &p.id[..n]),
    ];
    let fields: Vec<Field<'_>> = fields.into_iter().chain(failure_field).collect();
    out.write_snapshot(sim.time(), &points, &fields)
}

/// An energy row, the probes and the boundary reactions at the current time, then the snapshot:
/// the `.pvd` lists a time only once all its rows are written.
fn write_output<const D: usize>(sim: &mut Simulation<D>, out: &mut OutputDir, hist: &mut Histories) -> Result<()> {
    let r = sim.energy_report();
    let p = &sim.particles();
    let points_plastic: Vec<_> = (0..sim.n_real()).map(|i| sim.plastic_point(i)).collect();
    let eqps: Vec<f64> = points_plastic.iter().map(|q| q.plastic_strain_eq).collect();
    hist.energy.write(&EnergyRecord {
        time: r.time,
        kinetic: r.kinetic,
        strain_energy: r.strain_energy,
        plastic_dissipation: r.plastic_dissipation,
        viscous_dissipation: r.numerical_dissipation + r.damping_dissipation,
        contact_energy: r.contact_energy,
        external_work: r.external_work,
        balance_error: r.balance_error,
    })?;
    let samples: Vec<ProbeSample> = hist
        .probe_particles
        .iter()
        .map(|(name, id)| {
            let i = sim.index_of_id(*id);
            ProbeSample {
                probe: name,
                particle: *id as usize,
                position: pad(&p.position[i]),
                displacement: pad(&(p.position[i] - p.initial_position[i])),
                velocity: pad(&p.velocity[i]),
                stress: p.stress[i],
                strain: p.strain[i],
                eqps: eqps[i],
                yielding: points_plastic[i].yielding,
            }
        })
        .collect();
    hist.probes.write(sim.time(), &samples)?;
    // Output-time diagnostics (23.1), (15.10): the step never computes them.
    for (body, r) in sim.stress_roughness() {
        let largest = hist.largest_roughness.entry(body.clone()).or_insert(0.0);
        *largest = largest.max(r);
        hist.roughness.insert(body, r);
    }
    for (body, v) in sim.volume_errors() {
        let largest = hist.largest_volume_error.entry(body).or_insert(0.0);
        if v.abs() > largest.abs() {
            *largest = v;
        }
    }
    let reactions: Vec<ReactionSample> = sim
        .boundary_groups
        .iter()
        .map(|g| ReactionSample {
            boundary: g.boundary,
            kind: match sim.scene().boundaries[g.boundary].kind {
                crate::scene::BoundaryKind::Fixed => "fixed",
                crate::scene::BoundaryKind::Velocity { .. } => "velocity",
                crate::scene::BoundaryKind::Traction { .. } => "traction",
                crate::scene::BoundaryKind::Pressure { .. } => "pressure",
            },
            force: pad(&g.reaction),
        })
        .collect();
    hist.reactions.write(sim.time(), &reactions)?;
    write_snapshot(sim, out)?;
    Ok(())
}
