//! The stability map of issue 11 (items 5–6) into `results/stability_map/`: every method on
//! every case, classified from each run's summary, with thresholds, errors and the integrator
//! drift. Runs go to `out/stability_map/` and are deleted as they are read. With the default
//! output folder, README.md's copy of `map.md` (between its stability_map markers) is rewritten.
//!
//!     cargo run --release --example stability_map [-- --quick] [--out DIR] [--threads N]

use std::path::{Path, PathBuf};
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut quick = false;
    let mut out: Option<PathBuf> = None;
    let mut threads = 1usize;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--out" => out = it.next().map(PathBuf::from),
            "--threads" => match it.next().and_then(|t| t.parse().ok()).filter(|&t: &usize| (1..=64).contains(&t)) {
                Some(t) => threads = t,
                None => fail("--threads: give a whole number from 1 to 64"),
            },
            other => fail(&format!("unknown argument `{other}` (allowed: --quick, --out DIR, --threads N)")),
        }
    }
    let mut plan = sphsolid::stability_map::default_plan(root, quick);
    // Only the default output refreshes the README's copy of map.md.
    let into_readme = out.is_none();
    if let Some(dir) = out {
        plan.work_dir = dir.join("runs");
        plan.out_dir = dir;
    }
    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    let result = pool
        .install(|| sphsolid::stability_map::generate(&plan, &mut |line| println!("[{:6.1} s] {line}", started.elapsed().as_secs_f64())));
    match result {
        Ok(map) => {
            let _ = std::fs::remove_dir_all(&plan.work_dir);
            if into_readme {
                let readme = root.join("README.md");
                let md = std::fs::read_to_string(plan.out_dir.join("map.md")).unwrap_or_else(|e| fail(&format!("map.md: {e}")));
                let text = std::fs::read_to_string(&readme).unwrap_or_else(|e| fail(&format!("{}: {e}", readme.display())));
                match sphsolid::stability_map::splice_readme(&text, &md) {
                    Some(new) => std::fs::write(&readme, new).unwrap_or_else(|e| fail(&format!("{}: {e}", readme.display()))),
                    None => fail("README.md has no stability_map markers"),
                }
                println!("README.md: the map's table refreshed");
            }
            println!("{} cells; outputs in {}; total {:.1} s", map.cells.len(), plan.out_dir.display(), started.elapsed().as_secs_f64());
        }
        Err(e) => fail(&e.to_string()),
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("stability_map: {msg}");
    std::process::exit(2);
}
