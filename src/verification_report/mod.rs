//! The shipped verification report (`cargo run --release --example verification_report`):
//! the FEM-referenced problems — offset punch, centred punch (quarter model), uniaxial cube,
//! oscillating plate — with SPH at a ladder of spacings and the scikit-fem scripts at their
//! meshes, both timed in the same run, written to `results/verification/`.
//!
//! The SPH side is the study machinery (`crate::study`: the ladder, the quantities read back
//! from each level's run outputs, the analysis); the plate, whose measure is a period, steps a
//! [`crate::Simulation`] on the ladder's scenes. The FEM side runs `verification/*.py` through
//! the venv of `verification/setup.sh` with `SPHSOLID_FEM_OUT` pointing at a scratch folder
//! (never `reference/`); meshes not rerun, and every mesh when the venv is absent, come from
//! the committed `reference/` files, labelled so.
//!
//! Parts: `problems` (the four problems and their SPH runs), `fem` (the scripts and the
//! reference tables), `table` (the tolerance table), `charts` (SVG), `zones` (plastic-zone PNGs),
//! `page` (CSV files, `table.md`, `index.html`).

pub mod charts;
pub mod fem;
pub mod page;
pub mod period;
pub mod problems;
pub mod refined;
pub mod table;
pub mod zones;

use crate::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Which report: `Quick` (CI, minutes) or `Full` (the shipped ladders, under an hour).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Tier {
    Quick,
    Full,
}

/// What the command was asked for.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    pub tier: Tier,
    /// Where the report goes (`results/verification/` by default).
    pub out_dir: PathBuf,
    /// Scratch: each SPH level's run outputs and the FEM scripts' files.
    pub work_dir: PathBuf,
    /// The repository root (scenes/, reference/, verification/).
    pub root: PathBuf,
    /// The venv's python (`verification/.venv/bin/python` by default).
    pub python: PathBuf,
    pub quiet: bool,
}

/// One SPH level as run.
#[derive(Clone, Debug, Serialize)]
pub struct SphLevel {
    pub spacing_m: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub cpu_s: Option<f64>,
    /// The measured value (unit of the problem), and its relative error against the reference.
    pub value: f64,
    pub error: f64,
}

/// One FEM mesh.
#[derive(Clone, Debug, Serialize)]
pub struct FemLevel {
    pub mesh: String,
    pub dofs: usize,
    /// The script's own timer for this mesh (s).
    pub wall_s: f64,
    pub value: f64,
    pub error: f64,
    /// True when solved in this run; false when read from the committed `reference/` file.
    pub timed_here: bool,
}

/// A curve of the stress–strain charts.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    pub label: String,
    /// (strain, stress in Pa).
    pub points: Vec<(f64, f64)>,
    pub fem: bool,
}

/// Everything measured for one problem.
#[derive(Clone, Debug, Serialize)]
pub struct ProblemResult {
    pub key: String,
    pub title: String,
    /// What the error measures and against what.
    pub measure: String,
    pub unit: String,
    pub reference_value: Option<f64>,
    pub sph_method: String,
    pub dimension: usize,
    pub sph: Vec<SphLevel>,
    /// Variable-resolution runs (docs/theory.md §27; the offset punch's refined scene): their
    /// own series in the accuracy charts.
    pub refined: Vec<SphLevel>,
    pub fem: Vec<FemLevel>,
    /// Least-squares order of the SPH errors against the spacing.
    pub sph_order: Option<f64>,
    /// The study's measured cost growth b, wall ∝ (particles × steps)^b, two finest levels.
    pub cost_exponent: Option<f64>,
    /// Wall seconds of the FEM script processes run for this problem (start-up included).
    pub fem_process_wall_s: Option<f64>,
    pub stress_strain: Vec<Curve>,
    pub stress_strain_axes: (String, String),
    /// File name of the plastic-zone picture, if the problem has one.
    pub zones_png: Option<String>,
    pub notes: Vec<String>,
}

/// The whole report (`report.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub tier: Tier,
    pub version: String,
    pub threads: usize,
    pub fem_available: bool,
    pub fem_note: String,
    pub machine: String,
    pub date_utc: String,
    pub total_wall_s: f64,
    pub problems: Vec<ProblemResult>,
    /// A quick report's estimate of the full report's time.
    pub full_estimate: Option<FullEstimate>,
}

/// The full report's time, estimated from a quick run: each problem's full ladder in
/// particle-steps (particles ∝ h^−D, steps ∝ 1/h from its finest quick level) at that level's
/// measured particle-steps per CPU second; the FEM as the full tier's meshes' wall times (this
/// run's where solved here, else the committed files').
#[derive(Clone, Debug, Serialize)]
pub struct FullEstimate {
    pub sph_particle_steps: f64,
    pub sph_cpu_s: f64,
    /// CPU seconds over the threads: the wall time with every thread on a core of its own.
    pub sph_wall_unloaded_s: f64,
    /// CPU seconds × this run's SPH wall/CPU ratio: the wall time at this run's load.
    pub sph_wall_at_this_load_s: f64,
    pub fem_wall_s: f64,
}

fn estimate_full(problems: &[ProblemResult], threads: usize) -> Option<FullEstimate> {
    let (mut ps, mut cpu, mut wall, mut cpu_here, mut fem) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, r) in problems::all().iter().zip(problems) {
        let f = r.sph.last()?;
        let f_cpu = f.cpu_s.filter(|c| *c > 0.0)?;
        let rate = f.particles as f64 * f.steps as f64 / f_cpu;
        let d = r.dimension as i32;
        let full: f64 = p.spacings(Tier::Full).iter().map(|h| f.particles as f64 * (f.spacing_m / h).powi(d + 1) * f.steps as f64).sum();
        ps += full;
        cpu += full / rate;
        wall += r.sph.iter().map(|l| l.wall_s).sum::<f64>();
        cpu_here += r.sph.iter().filter_map(|l| l.cpu_s).sum::<f64>();
        let punch = matches!(p.kind, problems::Kind::PunchOffset | problems::Kind::PunchCentredQuarter);
        fem += r.fem.iter().filter(|l| !punch || l.mesh == "level1" || l.mesh == "level2").map(|l| l.wall_s).sum::<f64>();
    }
    Some(FullEstimate {
        sph_particle_steps: ps,
        sph_cpu_s: cpu,
        sph_wall_unloaded_s: cpu / threads.max(1) as f64,
        sph_wall_at_this_load_s: cpu * wall / cpu_here.max(1e-9),
        fem_wall_s: fem,
    })
}

fn refuse(flag: &str, message: impl Into<String>) -> Error {
    Error::Study { flag: flag.into(), message: message.into() }
}

fn inside(path: &Path, dir: &Path) -> bool {
    let canon = |p: &Path| -> PathBuf {
        // The deepest existing ancestor canonicalised, the rest appended: the folder may not exist yet.
        let mut base = p.to_path_buf();
        let mut rest = Vec::new();
        while !base.exists() {
            match (base.file_name().map(|s| s.to_os_string()), base.parent()) {
                (Some(n), Some(par)) => {
                    rest.push(n);
                    base = par.to_path_buf();
                }
                _ => break,
            }
        }
        let mut c = base.canonicalize().unwrap_or(base);
        for n in rest.into_iter().rev() {
            c.push(n);
        }
        c
    };
    canon(path).starts_with(canon(dir))
}

/// Checks the options before anything runs or is written.
pub fn check(o: &ReportOptions) -> Result<()> {
    let reference = o.root.join("reference");
    for (flag, dir) in [("--out", &o.out_dir), ("--work", &o.work_dir)] {
        if inside(dir, &reference) || inside(&reference, dir) {
            return Err(refuse(
                flag,
                format!(
                    "{}: inside or above reference/, which only the scripts in verification/ write; choose another folder",
                    dir.display()
                ),
            ));
        }
        if dir.exists() && !dir.is_dir() {
            return Err(refuse(flag, format!("{}: exists and is not a folder", dir.display())));
        }
    }
    for f in ["scenes/punch_offset.toml", "reference/punch_offset_convergence.csv", "verification/punch.py"] {
        if !o.root.join(f).is_file() {
            return Err(refuse("--root", format!("{}: no {f}; run from the repository (or pass its root)", o.root.display())));
        }
    }
    Ok(())
}

/// Whether the FEM venv is there (its python runs).
pub fn fem_available(o: &ReportOptions) -> bool {
    o.python.is_file()
        && std::process::Command::new(&o.python)
            .args(["-c", "import skfem"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|s| s.trim().to_string()))
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg").ok().and_then(|t| t.split_whitespace().next().map(str::to_string));
    format!("{cpu}, {cores} core(s){}", load.map(|l| format!(", load average {l} at the start")).unwrap_or_default())
}

/// Days since 1970-01-01 → (y, m, d) (the civil calendar, proleptic Gregorian).
fn civil(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn now_utc() -> String {
    let s = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (y, m, d) = civil(s.div_euclid(86_400));
    let r = s.rem_euclid(86_400);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", r / 3600, (r / 60) % 60)
}

/// Runs the report and writes it. Progress lines go to stderr unless `quiet`.
pub fn run(o: &ReportOptions) -> Result<Report> {
    check(o)?;
    let t0 = std::time::Instant::now();
    let machine = machine();
    let fem_available = fem_available(o);
    let python = o.python.strip_prefix(&o.root).unwrap_or(&o.python).display().to_string();
    let fem_note = if fem_available {
        format!("FEM solved in this run with {python} (meshes not rerun are read from reference/, marked †)")
    } else {
        let m = format!(
            "the FEM venv ({python}) is absent: no FEM was timed in this run; every FEM number and cost is read from the committed reference/ files (their recorded wall times, marked †). Make it with `bash verification/setup.sh`"
        );
        eprintln!("verification report: WARNING: {m}");
        m
    };
    std::fs::create_dir_all(&o.work_dir).map_err(|e| Error::io(&o.work_dir, e))?;
    let mut problems = Vec::new();
    for p in problems::all() {
        if !o.quiet {
            eprintln!("verification report: {} ({:?})", p.title(), o.tier);
        }
        let fem = fem::run_problem(o, &p, fem_available)?;
        let mut r = problems::run_sph(o, &p)?;
        r.fem_process_wall_s = fem.process_wall_s;
        r.fem = fem.levels;
        r.notes.extend(fem.notes);
        if p.has_zones() {
            r.zones_png = Some(zones::draw(o, &p, &r)?);
        }
        problems.push(r);
    }
    let threads = rayon::current_num_threads();
    let full_estimate = if o.tier == Tier::Quick { estimate_full(&problems, threads) } else { None };
    let report = Report {
        tier: o.tier,
        version: env!("CARGO_PKG_VERSION").into(),
        threads,
        fem_available,
        fem_note,
        machine,
        date_utc: now_utc(),
        total_wall_s: t0.elapsed().as_secs_f64(),
        problems,
        full_estimate,
    };
    page::write_all(&o.out_dir, &report)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(out: PathBuf) -> ReportOptions {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        ReportOptions {
            tier: Tier::Quick,
            out_dir: out,
            work_dir: std::env::temp_dir().join("sphsolid_report_check_work"),
            python: root.join("verification/.venv/bin/python"),
            root,
            quiet: true,
        }
    }

    #[test]
    fn refuses_reference_and_its_parents_and_files() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        for bad in [root.join("reference"), root.join("reference/new/sub"), root.clone(), root.join("reference/../reference/x")] {
            let e = check(&options(bad.clone())).unwrap_err().to_string();
            assert!(e.starts_with("--out:") && e.contains("reference/"), "{}: {e}", bad.display());
        }
        let e = check(&options(root.join("Cargo.toml"))).unwrap_err().to_string();
        assert!(e.contains("not a folder"), "{e}");
        let mut o = options(std::env::temp_dir().join("sphsolid_report_check_out"));
        check(&o).unwrap();
        o.root = std::env::temp_dir();
        assert!(check(&o).unwrap_err().to_string().starts_with("--root:"));
    }

    #[test]
    fn calendar() {
        assert_eq!(civil(0), (1970, 1, 1));
        assert_eq!(civil(20_437), (2025, 12, 15));
        assert_eq!(civil(11_016), (2000, 2, 29));
    }
}
