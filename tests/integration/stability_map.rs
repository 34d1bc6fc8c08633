//! Issue 11, items 5–6: the stability map's outputs. The committed `results/stability_map/` (or
//! the folder in `SPHSOLID_STABILITY_MAP`, where `.ci/run` writes a fresh `--quick` map) must be
//! well formed — a line per method and case, every unstable cell naming its detector —, the
//! known cells must be classified as the physics says (far beyond the leapfrog limit, 10× the
//! stable step, unstable; at the stable step, stable), the drift must be what the two integrators
//! are (radial return on the yield surface to round-off, the Dp matrix drifting in proportion to
//! the step), and the README's table must be the generated `map.md`. One sweep cell is also run
//! here, so the classification is checked without the committed files.

use sphsolid::stability_map::{self, cases, methods, runs};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn map_dir() -> (PathBuf, bool) {
    match std::env::var_os("SPHSOLID_STABILITY_MAP") {
        Some(d) => (PathBuf::from(d), false),
        None => (root().join("results/stability_map"), true),
    }
}

/// Rows of a CSV as maps from column name to text.
fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    r.records().map(|x| h.iter().cloned().zip(x.unwrap().iter().map(str::to_owned)).collect()).collect()
}

fn num(row: &HashMap<String, String>, k: &str) -> f64 {
    row[k].parse().unwrap_or_else(|_| panic!("{k} = `{}` is not a number", row[k]))
}

#[test]
fn map_files_are_well_formed_and_classify_the_known_cells() {
    let (dir, committed) = map_dir();
    let md = std::fs::read_to_string(dir.join("map.md")).expect("map.md");
    let quick = md.lines().next().unwrap_or("").contains("--quick");
    let case_list = cases::cases(root(), quick).unwrap();
    let map = rows(&dir.join("map.csv"));
    assert_eq!(map.len(), methods::METHODS.len() * case_list.len(), "a line per method and case");
    for m in methods::METHODS {
        for c in &case_list {
            let line: Vec<_> = map.iter().filter(|r| r["case"] == c.key && r["method"] == m.key).collect();
            assert_eq!(line.len(), 1, "{} / {}", c.key, m.key);
            let r = line[0];
            match r["status"].as_str() {
                "stable" => assert!(r["cause"].is_empty(), "{r:?}"),
                "unstable" => assert!(!r["cause"].is_empty(), "an unstable cell names its detector: {r:?}"),
                "n/a" => assert!(!r["not_applicable"].is_empty(), "{r:?}"),
                s => panic!("status `{s}`"),
            }
            // Every cell of the case list's header is in the Markdown table.
            assert!(md.contains(&c.label) && md.contains(m.label));
        }
    }
    // Δt sweep: at the stable step every applicable method holds; at 10× (Courant 3 on dx,
    // beyond the leapfrog limit for any h/dx used here) the highest mode grows by a factor each
    // step, and the energy balance (15.7) is what sees it first (measured: within 10 steps).
    let sweep = rows(&dir.join("runs.csv"));
    let mut checked = 0;
    for m in methods::METHODS {
        let at = |v: f64| sweep.iter().find(|r| r["case"] == "dt_sweep" && r["method"] == m.key && (num(r, "value") - v).abs() < 1e-9);
        let (Some(one), Some(ten)) = (at(1.0), at(10.0)) else { continue };
        assert_eq!(one["status"], "stable", "{}: 1× the stable step", m.key);
        assert_eq!(ten["status"], "unstable", "{}: 10× the stable step", m.key);
        assert_eq!(ten["cause"], "energy balance", "{}", m.key);
        checked += 1;
    }
    assert!(checked >= 5, "the sweep ran for the methods that apply to the bar ({checked})");
    for svg in ["map.svg", "drift.svg"] {
        let t = std::fs::read_to_string(dir.join(svg)).unwrap();
        assert!(t.trim_start().starts_with("<svg") && t.trim_end().ends_with("</svg>"), "{svg}");
    }
    if committed {
        let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
        let section = stability_map::readme_section(&readme).expect("README has the stability_map markers");
        assert_eq!(section, md, "README's table is not the generated map.md: rerun `cargo run --release --example stability_map`");
    }
}

/// Radial return ends every plastic step on the surface (its Newton tolerance is 1e-13 of σ_Y),
/// so its drift is round-off; the Dp matrix's forward tangent drifts off by a first-order error,
/// |f|/σy ∝ Δε: at a material point the ratio drift/Δε is the same to 25 % over a decade and a
/// half of increments (the second-order part is below that there), and in the SPH runs doubling
/// Δt doubles the drift (ratio 1.6–2.4).
#[test]
fn drift_is_round_off_for_radial_return_and_first_order_for_the_dp_matrix() {
    let (dir, _) = map_dir();
    let drift = rows(&dir.join("drift.csv"));
    assert!(!drift.is_empty());
    for r in drift.iter().filter(|r| r["integrator"] == "radial_return") {
        assert!(num(r, "drift_max_over_sy") < 1e-10, "{r:?}");
    }
    let point: Vec<_> = drift
        .iter()
        .filter(|r| r["source"] == "material_point" && r["integrator"] == "dp_matrix" && num(r, "strain_increment_per_step") <= 3.1e-4)
        .map(|r| num(r, "drift_max_over_sy") / num(r, "strain_increment_per_step"))
        .collect();
    assert!(point.len() >= 3);
    let (lo, hi) = (point.iter().copied().fold(f64::INFINITY, f64::min), point.iter().copied().fold(0.0, f64::max));
    assert!(hi / lo < 1.25, "drift/Δε from {lo:.3e} to {hi:.3e}");
    for source in ["sph_cube", "sph_punch"] {
        let at = |f: f64| {
            drift
                .iter()
                .find(|r| r["source"] == source && r["integrator"] == "dp_matrix" && r["dt_factor"].parse::<f64>().ok() == Some(f))
                .map(|r| num(r, "drift_max_over_sy"))
        };
        let (one, two) = (at(1.0).expect("Δt factor 1"), at(2.0).expect("Δt factor 2"));
        assert!(one > 1e-8 && (1.6..2.4).contains(&(two / one)), "{source}: {one:.3e} → {two:.3e}");
    }
}

/// One cell run here: the sweep case's bar at 1× and 10× the stable step with the case's own
/// settings, through the same runner as the map (classification from summary.json).
#[test]
fn sweep_cell_is_classified_from_the_run_summary() {
    let case = cases::cases(root(), true).unwrap().into_iter().find(|c| c.key == "dt_sweep").unwrap();
    let search = case.search.clone().unwrap();
    let dir = std::env::temp_dir().join(format!("sphsolid_stability_map_{}", std::process::id()));
    let at = |f: f64| {
        let mut s = case.scene.clone();
        search.knob.set(&mut s, f).unwrap();
        runs::run_scene(&s, &dir, None).unwrap()
    };
    let one = at(1.0);
    assert!(one.stable && one.cause.is_none(), "{one:?}");
    let ten = at(10.0);
    eprintln!("10× the stable step: stopped at step {} ({:?})", ten.steps, ten.cause);
    assert!(!ten.stable && ten.cause.as_deref() == Some("energy balance"), "{ten:?}");
    assert!(ten.steps < 50, "stopped at step {}", ten.steps);
    assert!(!dir.exists(), "the run folder is removed");
}
