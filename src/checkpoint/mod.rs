//! Checkpoints: a run's restartable state in one file, `checkpoint.bin` in its output folder,
//! written through a temporary file and a rename (so a reader always finds the previous
//! checkpoint or the new one, whole). `sphsolid run SCENE --resume DIR` reads it back and the
//! run goes on bit for bit as if never stopped.
//!
//! Content, in order (layout in [`format`]): the program version and the pair-loop backend
//! (a resume must run the same loops: the two agree only to round-off); the scene's canonical
//! text (the TOML file parsed and written back with sorted keys, so comments and layout do not
//! count) and its hash; the [`State`]; the workspace content that carries history
//! ([`Carried`]: neighbour lists in their partitioned order, ghost maps, step fields, force
//! by-products, reactions, detector record); the run loop's position (next output time,
//! progress tenth, wall and stepping seconds so far); where the outputs stood
//! ([`OutputPositions`]: the snapshots listed and each CSV file's length and hash, so a resume
//! can cut off what was written after the checkpoint and check that the rest is untouched);
//! the output-time diagnostics accumulated so far ([`OutputDiagnostics`]); and the last good state kept for an unstable stop, if one was held.
//!
//! A hand-written format rather than serde: the state is a dozen flat `f64`/`u32` arrays that
//! go out as they are in memory order, the solver's types need no serde derives, and the
//! layout is pinned by [`format::FORMAT_VERSION`] rather than by a crate's encoding.

mod cadence;
pub mod format;
mod scene_diff;

pub(crate) use cadence::Cadence;

use crate::error::{Error, Result};
use crate::forces::ForceWork;
use crate::material::PlasticPoint;
use crate::monitor::EnergyAccount;
use crate::neighbours::NeighbourList;
use crate::output::{FilePrefix, OutputPositions, StageTimes};
use crate::particles::Particles;
use crate::simulation::{Carried, ClumpingRecord, HealthRecord, Simulation};
use crate::state::{ParticleOrder, State};
use crate::workspace::StepFields;
use format::{ReadResult, Reader, Writer};
use std::path::{Path, PathBuf};

/// The checkpoint's file name in an output folder.
pub const FILE_NAME: &str = "checkpoint.bin";

/// The scene a checkpoint belongs to: its canonical text and that text's hash.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneIdentity {
    pub canonical: String,
    pub hash: u64,
}

impl SceneIdentity {
    /// Reads the scene file and canonicalises it (parsed as TOML, written back with sorted
    /// keys and normalised numbers): an edit that changes no value keeps the hash.
    pub fn of_file(file: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
        let table: toml::Table =
            toml::from_str(&text).map_err(|e| Error::Checkpoint { path: file.to_path_buf(), message: format!("not valid TOML: {e}") })?;
        let canonical = toml::to_string(&table).map_err(|e| Error::Checkpoint { path: file.to_path_buf(), message: e.to_string() })?;
        let hash = format::fnv1a64(canonical.as_bytes());
        Ok(SceneIdentity { canonical, hash })
    }
}

/// Where the run loop stood.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunProgress {
    /// The next output time (s), accumulated as the loop does (interval added each time).
    pub next_output: f64,
    /// The next tenth of the run the plain progress lines report.
    pub next_tenth: u64,
    /// Wall seconds of the run so far, and of its stepping.
    pub wall_s: f64,
    pub step_s: f64,
    pub outputs: OutputPositions,
    pub diagnostics: OutputDiagnostics,
}

/// What the run accumulates over its output times, per deformable body (in body order): the
/// stress roughness (docs/theory.md (23.1)) at the last output time, its largest, and the
/// volume error (15.10) of largest magnitude; a resumed run's summary reports them over the
/// whole run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputDiagnostics {
    pub roughness: Vec<(String, f64)>,
    pub largest_roughness: Vec<(String, f64)>,
    pub largest_volume_error: Vec<(String, f64)>,
}

fn write_pairs<W: std::io::Write>(w: &mut Writer<W>, pairs: &[(String, f64)]) {
    w.len(pairs.len());
    for (name, v) in pairs {
        w.str(name);
        w.f64(*v);
    }
}

fn read_pairs(r: &mut Reader) -> ReadResult<Vec<(String, f64)>> {
    let n = r.len(16)?;
    let mut pairs = Vec::with_capacity(n);
    for _ in 0..n {
        let name = r.str()?;
        pairs.push((name, r.f64()?));
    }
    Ok(pairs)
}

/// A checkpoint read back.
#[derive(Debug)]
pub struct Checkpoint<const D: usize> {
    pub version: String,
    pub backend: String,
    pub scene: SceneIdentity,
    pub state: State<D>,
    pub carried: Carried<D>,
    pub progress: RunProgress,
    pub last_good: Option<State<D>>,
}

/// The checkpoint path of an output folder.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

/// Writes `dir/checkpoint.bin` atomically (temporary file, sync, rename) from the simulation,
/// the kept last good state and the run's progress.
pub fn write<const D: usize>(
    dir: &Path,
    sim: &Simulation<D>,
    last_good: Option<&State<D>>,
    progress: &RunProgress,
    scene: &SceneIdentity,
) -> Result<PathBuf> {
    write_with_lists(dir, sim, &sim.workspace.sph_neighbours, last_good, progress, scene)
}

/// [`write`] with the SPH lists `sph` in place of the workspace's: a distributed run's, in the
/// order its passes left them (`Simulation::pass_order_lists`).
pub(crate) fn write_with_lists<const D: usize>(
    dir: &Path,
    sim: &Simulation<D>,
    sph: &NeighbourList,
    last_good: Option<&State<D>>,
    progress: &RunProgress,
    scene: &SceneIdentity,
) -> Result<PathBuf> {
    let path = path_in(dir);
    let tmp = dir.join(format!("{FILE_NAME}.tmp"));
    let file = std::fs::File::create(&tmp).map_err(|e| Error::write(&path, e))?;
    let mut w = Writer::with_header(std::io::BufWriter::with_capacity(1 << 20, file), D);
    w.str(env!("CARGO_PKG_VERSION"));
    w.str(sim.backend().name());
    w.u64(scene.hash);
    w.str(&scene.canonical);
    write_state(&mut w, &sim.state);
    let ws = &sim.workspace;
    write_list(&mut w, sph);
    write_list(&mut w, &ws.contact_neighbours);
    w.u32s(&ws.ghosts.source);
    w.vectors(&ws.ghosts.sign);
    w.vectors(&ws.ghosts.offset);
    let f = &ws.fields;
    w.matrices(&f.velocity_gradient);
    w.f64s(&f.density_rate);
    w.matrices(&f.correction);
    w.matrices(&f.momentum_factor);
    w.f64s(&f.pair_weight);
    w.matrices(&f.artificial_stress);
    w.f64s(&ws.force_work.numerical_power);
    w.f64s(&ws.force_work.contact_energy);
    let reactions: Vec<_> = sim.boundary_groups.iter().map(|g| g.reaction).collect();
    w.vectors(&reactions);
    let h = sim.health().record();
    w.f64s(&[h.scale, h.largest_balance_error, h.largest_balance_to_bound]);
    w.u64(h.clumping.checks);
    w.u64(h.clumping.warnings);
    w.u64(h.clumping.max_clumped_particles);
    w.bool(h.clumping.smallest_distance_over_dx.is_some());
    w.f64(h.clumping.smallest_distance_over_dx.unwrap_or(0.0));
    let s = &sim.stage_times;
    w.f64s(&[s.neighbour_search, s.velocity_gradient, s.constitutive_update, s.forces, s.integration, s.output]);
    w.f64(progress.next_output);
    w.u64(progress.next_tenth);
    w.f64(progress.wall_s);
    w.f64(progress.step_s);
    let o = &progress.outputs;
    w.len(o.snapshots.len());
    for (t, file) in &o.snapshots {
        w.f64(*t);
        w.str(file);
    }
    w.len(o.files.len());
    for p in &o.files {
        w.str(&p.name);
        w.u64(p.len);
        w.u64(p.hash);
    }
    let d = &progress.diagnostics;
    for pairs in [&d.roughness, &d.largest_roughness, &d.largest_volume_error] {
        write_pairs(&mut w, pairs);
    }
    w.bool(last_good.is_some());
    if let Some(g) = last_good {
        write_state(&mut w, g);
    }
    let written = w.finish().and_then(|b| b.into_inner().map_err(|e| e.into_error())).and_then(|f| f.sync_all());
    if let Err(e) = written {
        // A failed write (disk full) leaves the previous checkpoint, and no partial file.
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::write(&path, e));
    }
    std::fs::rename(&tmp, &path).map_err(|e| Error::write(&path, e))?;
    Ok(path)
}

/// Reads `dir/checkpoint.bin`. A missing, cut, corrupt or foreign file, another format
/// version or another dimension is an [`Error::Checkpoint`] naming the file and the fault.
pub fn read<const D: usize>(dir: &Path) -> Result<Checkpoint<D>> {
    decode(&path_in(dir), &read_bytes(dir)?)
}

/// The bytes of `dir/checkpoint.bin` (a distributed resume: rank 0 reads, every rank decodes).
pub fn read_bytes(dir: &Path) -> Result<Vec<u8>> {
    let path = path_in(dir);
    match std::fs::read(&path) {
        Ok(b) => Ok(b),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::Checkpoint {
            path,
            message: "no checkpoint here: --resume DIR needs the output folder of a run made with --checkpoint-every T, or of one stopped by Ctrl-C/SIGTERM".into(),
        }),
        Err(e) => Err(Error::io(&path, e)),
    }
}

/// A checkpoint from the bytes of the file at `path` (named in the errors), as [`read`].
pub fn decode<const D: usize>(path: &Path, bytes: &[u8]) -> Result<Checkpoint<D>> {
    let fail = |message: String| Error::Checkpoint { path: path.to_path_buf(), message };
    let (mut r, d) = Reader::open(bytes).map_err(fail)?;
    if d != D {
        return Err(fail(format!("the checkpoint is of a {d}D run, the scene is {D}D")));
    }
    read_body(&mut r).map_err(fail)
}

fn read_body<const D: usize>(r: &mut Reader) -> ReadResult<Checkpoint<D>> {
    let version = r.str()?;
    let backend = r.str()?;
    let hash = r.u64()?;
    let canonical = r.str()?;
    let state = read_state(r)?;
    let sph_neighbours = read_list(r)?;
    let contact_neighbours = read_list(r)?;
    let ghosts = crate::boundary::Ghosts { source: r.u32s()?, sign: r.vectors()?, offset: r.vectors()? };
    let fields = StepFields {
        velocity_gradient: r.matrices()?,
        density_rate: r.f64s()?,
        correction: r.matrices()?,
        momentum_factor: r.matrices()?,
        pair_weight: r.f64s()?,
        artificial_stress: r.matrices()?,
    };
    let force_work = ForceWork { numerical_power: r.f64s()?, contact_energy: r.f64s()? };
    let reactions = r.vectors()?;
    let h = r.f64s()?;
    if h.len() != 3 {
        return Err("corrupt checkpoint: the detector record".into());
    }
    let clumping = ClumpingRecord {
        checks: r.u64()?,
        warnings: r.u64()?,
        max_clumped_particles: r.u64()?,
        smallest_distance_over_dx: {
            let some = r.bool()?;
            let v = r.f64()?;
            some.then_some(v)
        },
    };
    let health = HealthRecord { scale: h[0], largest_balance_error: h[1], largest_balance_to_bound: h[2], clumping };
    let s = r.f64s()?;
    if s.len() != 6 {
        return Err("corrupt checkpoint: the stage times".into());
    }
    let stage_times = StageTimes {
        neighbour_search: s[0],
        velocity_gradient: s[1],
        constitutive_update: s[2],
        forces: s[3],
        integration: s[4],
        output: s[5],
    };
    let next_output = r.f64()?;
    let next_tenth = r.u64()?;
    let wall_s = r.f64()?;
    let step_s = r.f64()?;
    let n = r.len(16)?;
    let mut snapshots = Vec::with_capacity(n);
    for _ in 0..n {
        let t = r.f64()?;
        snapshots.push((t, r.str()?));
    }
    let n = r.len(24)?;
    let mut files = Vec::with_capacity(n);
    for _ in 0..n {
        files.push(FilePrefix { name: r.str()?, len: r.u64()?, hash: r.u64()? });
    }
    let diagnostics =
        OutputDiagnostics { roughness: read_pairs(r)?, largest_roughness: read_pairs(r)?, largest_volume_error: read_pairs(r)? };
    let last_good = if r.bool()? { Some(read_state(r)?) } else { None };
    if !r.at_end() {
        return Err("corrupt checkpoint: bytes after the last field".into());
    }
    Ok(Checkpoint {
        version,
        backend,
        scene: SceneIdentity { canonical, hash },
        state,
        carried: Carried { sph_neighbours, contact_neighbours, ghosts, fields, force_work, reactions, health, stage_times },
        progress: RunProgress { next_output, next_tenth, wall_s, step_s, outputs: OutputPositions { snapshots, files }, diagnostics },
        last_good,
    })
}

/// Refuses a resume whose scene, program or backend differs from the checkpoint's; the scene
/// message names the fields that changed.
pub fn check_compatible<const D: usize>(
    ck: &Checkpoint<D>,
    dir: &Path,
    scene_file: &Path,
    now: &SceneIdentity,
    backend: &str,
) -> Result<()> {
    let path = path_in(dir);
    if ck.scene.hash != now.hash || ck.scene.canonical != now.canonical {
        let changes = scene_diff::differences(&ck.scene.canonical, &now.canonical);
        return Err(Error::Checkpoint {
            path,
            message: format!(
                "written for another version of the scene: {} differs from it in {}; resume refused (restore the scene, or rerun from the start)",
                scene_file.display(),
                changes.join(", ")
            ),
        });
    }
    if ck.version != env!("CARGO_PKG_VERSION") {
        return Err(Error::Checkpoint {
            path,
            message: format!("written by sphsolid {}, this is {}: resume it with that version", ck.version, env!("CARGO_PKG_VERSION")),
        });
    }
    if ck.backend != backend {
        return Err(Error::Checkpoint {
            path,
            message: format!(
                "written by a run with the `{}` pair loops, this one would run `{backend}` (the two agree only to round-off): pass --backend {}",
                ck.backend, ck.backend
            ),
        });
    }
    Ok(())
}

fn write_list<W: std::io::Write>(w: &mut Writer<W>, l: &NeighbourList) {
    w.usizes(&l.offsets);
    w.u32s(&l.indices);
}

fn read_list(r: &mut Reader) -> ReadResult<NeighbourList> {
    Ok(NeighbourList::new(r.usizes()?, r.u32s()?))
}

fn write_state<const D: usize, W: std::io::Write>(w: &mut Writer<W>, s: &State<D>) {
    let p = &s.particles;
    w.vectors(&p.position);
    w.vectors(&p.initial_position);
    w.vectors(&p.velocity);
    w.vectors(&p.acceleration);
    w.f64s(&p.mass);
    w.f64s(&p.density);
    w.tensors(&p.stress);
    w.tensors(&p.strain);
    w.f64s(&p.internal_energy);
    w.f64s(&p.spacing);
    w.u32s(&p.body);
    w.u32s(&p.id);
    w.len(s.n_real);
    w.len(s.plastic.len());
    for body in &s.plastic {
        let eq: Vec<f64> = body.iter().map(|q| q.plastic_strain_eq).collect();
        // Bit 0: yielding now; bit 1: failed (docs/theory.md §26).
        let yielding: Vec<u32> = body.iter().map(|q| u32::from(q.yielding) | (u32::from(q.failed) << 1)).collect();
        w.f64s(&eq);
        w.u32s(&yielding);
    }
    w.matrices(&s.deformation_gradient);
    w.f64s(&[s.time, s.dt, s.initial_stable_dt]);
    w.u64(s.steps);
    w.f64s(&s.energy.to_parts());
    w.vectors(&s.rebuild_position);
    let o = &s.order;
    w.u32s(&o.index_of_id);
    w.f64(o.index_spread);
    w.f64(o.spread_reference);
    w.bool(o.resorted_since_measure);
    w.u64(o.rebuilds);
    w.u64(o.resorts);
}

fn read_state<const D: usize>(r: &mut Reader) -> ReadResult<State<D>> {
    let particles = Particles {
        position: r.vectors()?,
        initial_position: r.vectors()?,
        velocity: r.vectors()?,
        acceleration: r.vectors()?,
        mass: r.f64s()?,
        density: r.f64s()?,
        stress: r.tensors()?,
        strain: r.tensors()?,
        internal_energy: r.f64s()?,
        spacing: r.f64s()?,
        // Not stored: set-up derives it from the scene; `Simulation::restore` fills it by id.
        support: Vec::new(),
        body: r.u32s()?,
        id: r.u32s()?,
    };
    let n_real = r.u64()? as usize;
    let bodies = r.len(16)?;
    let mut plastic = Vec::with_capacity(bodies);
    for _ in 0..bodies {
        let eq = r.f64s()?;
        let yielding = r.u32s()?;
        if eq.len() != yielding.len() {
            return Err("corrupt checkpoint: a plastic state".into());
        }
        plastic.push(
            eq.iter()
                .zip(&yielding)
                .map(|(&e, &y)| PlasticPoint { plastic_strain_eq: e, yielding: y & 1 != 0, failed: y & 2 != 0 })
                .collect(),
        );
    }
    let deformation_gradient = r.matrices()?;
    let t = r.f64s()?;
    if t.len() != 3 {
        return Err("corrupt checkpoint: the time record".into());
    }
    let steps = r.u64()?;
    let e = r.f64s()?;
    let energy = EnergyAccount::from_parts(e.try_into().map_err(|_| "corrupt checkpoint: the energy account".to_string())?);
    let rebuild_position = r.vectors()?;
    let order = ParticleOrder {
        index_of_id: r.u32s()?,
        index_spread: r.f64()?,
        spread_reference: r.f64()?,
        resorted_since_measure: r.bool()?,
        rebuilds: r.u64()?,
        resorts: r.u64()?,
    };
    Ok(State {
        particles,
        n_real,
        plastic,
        deformation_gradient,
        time: t[0],
        steps,
        dt: t[1],
        initial_stable_dt: t[2],
        energy,
        rebuild_position,
        order,
    })
}
