//! The paper's figures (Figs. 6, 7, 9, 10, 12) into `results/figures/`: runs the scenes, renders
//! the pictures at the paper's times, writes Fig. 7 (CSV and chart), the large-deformation numbers
//! (`large_deformation.csv`) and `GALLERY.md`. Run outputs go to `out/paper_figures/`.
//!
//!     cargo run --release --example paper_figures

use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plan = sphsolid::figures::paper_plan(root);
    let started = Instant::now();
    match sphsolid::figures::generate(&plan) {
        Ok(report) => {
            for (scene, t) in &report.run_wall_times {
                println!("run {scene}: {t:.1} s");
            }
            for r in &report.large_deformation {
                println!(
                    "{} at {:.1} ms: V/V0 = {:.4}, smallest distance / dx = {:.3}, energy balance error = {:.2e}",
                    r.scene,
                    r.time * 1e3,
                    r.volume_ratio,
                    r.min_distance_over_dx,
                    r.balance_error
                );
            }
            println!("{} files in {}; total {:.1} s", report.files.len(), plan.out_dir.display(), started.elapsed().as_secs_f64());
        }
        Err(e) => {
            eprintln!("paper_figures: {e}");
            std::process::exit(1);
        }
    }
}
