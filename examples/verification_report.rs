//! The shipped verification report: SPH at a ladder of spacings and the scikit-fem scripts at
//! their meshes for the FEM-referenced problems (offset and centred punch, uniaxial cube,
//! oscillating plate), both timed in this run, written to `results/verification/`
//! (`sphsolid::verification_report`).
//!
//! ```text
//! cargo run --release --example verification_report [-- --quick] [--out DIR] [--work DIR] [--python PATH] [--threads N] [--quiet] [--update-readme]
//! ```
//!
//! `--update-readme`: afterwards, the README's verification table is replaced by the new
//! `table.md` (between its markers). `--quick`: coarse ladders and the coarsest FEM meshes (CI; minutes). Without it: the full
//! ladders (82 min with 2 threads on the 2-core machine of the committed report). `--out` (default `results/verification`), `--work`
//! scratch for the level runs and FEM files (default `target/verification_report`), `--python`
//! the venv of `bash verification/setup.sh` (default `verification/.venv/bin/python`; without
//! it the FEM numbers come from `reference/` only, and the report says so). Exit 0 done, 2 a
//! refused flag (nothing written), 1 a failure.

use sphsolid::verification_report::{self, ReportOptions, Tier};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: cargo run --release --example verification_report [-- --quick] [--out DIR] [--work DIR] [--python PATH] [--threads N] [--quiet] [--update-readme]";

fn refuse(m: String) -> ExitCode {
    eprintln!("verification_report: {m}\n{USAGE}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut o = ReportOptions {
        tier: Tier::Full,
        out_dir: root.join("results/verification"),
        work_dir: root.join("target/verification_report"),
        python: root.join("verification/.venv/bin/python"),
        root,
        quiet: false,
    };
    let mut threads = None;
    let mut update_readme = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--quick" => o.tier = Tier::Quick,
            "--quiet" => o.quiet = true,
            "--update-readme" => update_readme = true,
            "--out" => match value("--out") {
                Ok(v) => o.out_dir = PathBuf::from(v),
                Err(m) => return refuse(m),
            },
            "--work" => match value("--work") {
                Ok(v) => o.work_dir = PathBuf::from(v),
                Err(m) => return refuse(m),
            },
            "--python" => match value("--python") {
                Ok(v) => o.python = PathBuf::from(v),
                Err(m) => return refuse(m),
            },
            "--threads" => {
                let max = 4 * std::thread::available_parallelism().map_or(1, |n| n.get());
                match value("--threads").map(|v| v.parse::<usize>()) {
                    Ok(Ok(n)) if (1..=max).contains(&n) => threads = Some(n),
                    Ok(_) => return refuse(format!("--threads: a whole number from 1 to {max} (4 × the available cores)")),
                    Err(m) => return refuse(m),
                }
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            other => return refuse(format!("unknown argument `{other}`")),
        }
    }
    if let Err(e) = verification_report::check(&o) {
        return refuse(e.to_string());
    }
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().expect("the thread pool is built once");
    }
    match verification_report::run(&o) {
        Ok(r) => {
            eprintln!("verification report ({:?}): {} in {:.0} s", r.tier, o.out_dir.display(), r.total_wall_s);
            if let Some(e) = &r.full_estimate {
                eprintln!(
                    "verification report: the full report, estimated from this run: SPH {:.0} CPU s ({:.0} s wall on free cores, {:.0} s at this load) + FEM {:.0} s",
                    e.sph_cpu_s, e.sph_wall_unloaded_s, e.sph_wall_at_this_load_s, e.fem_wall_s
                );
            }
            let table = std::fs::read_to_string(o.out_dir.join("table.md")).unwrap_or_default();
            print!("{table}");
            if update_readme {
                let readme = o.root.join("README.md");
                if let Err(e) = verification_report::page::update_readme(&readme, &table) {
                    eprintln!("verification_report: {e}");
                    return ExitCode::from(1);
                }
                eprintln!("verification report: {}: table replaced", readme.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("verification_report: {e}");
            ExitCode::from(1)
        }
    }
}
