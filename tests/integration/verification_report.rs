//! The verification report's outputs (`cargo run --release --example verification_report`):
//! the README's verification table is the generated `table.md`, character for character, and
//! the report folder is well formed — every file named, the page self-contained with one
//! overview chart and two accuracy charts per problem inline, the PNGs real PNGs, the CSVs
//! rectangular, every problem with ≥ 4 SPH levels and ≥ 1 FEM mesh, every error finite.
//!
//! It checks the committed `results/verification/` by default; `.ci/run` points
//! `SPHSOLID_REPORT_DIR` at a fresh `--quick` run to check that one.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn report_dir() -> PathBuf {
    std::env::var_os("SPHSOLID_REPORT_DIR").map(PathBuf::from).unwrap_or_else(|| root().join("results/verification"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}; regenerate with cargo run --release --example verification_report -- --quick", path.display()))
}

const BEGIN: &str = "<!-- verification table: results/verification/table.md, generated -->\n";
const END: &str = "<!-- end of the generated table -->";

#[test]
fn readme_table_is_the_generated_table() {
    let readme = read(&root().join("README.md"));
    let table = read(&root().join("results/verification/table.md"));
    let start = readme.find(BEGIN).expect("README has the begin marker of the verification table") + BEGIN.len();
    let end = start + readme[start..].find(END).expect("README has the end marker of the verification table");
    assert_eq!(&readme[start..end], table, "README's verification table differs from results/verification/table.md: copy the file in");
    assert!(readme.contains("](results/verification/accuracy_cost.svg)"), "README shows the generated speed–accuracy chart");
}

/// Rows of a CSV, each split at commas; all as long as the header.
fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let text = read(path);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{} row {}: {} cells for {} columns", path.display(), i + 1, r.len(), header.len());
    }
    rows
}

#[test]
fn report_folder_is_well_formed() {
    let dir = report_dir();
    let problems = ["punch_offset", "punch_centred_quarter", "uniaxial_cube_power", "oscillating_plate"];
    let html = read(&dir.join("index.html"));
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    // Nothing to fetch: no scripts, style sheets or remote sources (the SVG namespace URI is a name, not a load).
    for bad in ["<script", "<link", "src=\"http", "href=\"http", "@import"] {
        assert!(!html.contains(bad), "the page would load something: `{bad}`");
    }
    let svgs = html.matches("<svg").count();
    assert!(svgs > 2 * problems.len(), "{svgs} inline charts: the overview and two per problem");
    assert_eq!(html.matches("<svg").count(), html.matches("</svg>").count());
    for p in problems {
        assert!(html.contains(&format!("id=\"{p}\"")), "section of {p}");
        for s in ["error_wall", "error_size"] {
            assert!(read(&dir.join(format!("{p}_{s}.svg"))).contains("</svg>"));
        }
    }
    for p in ["punch_offset", "punch_centred_quarter"] {
        let png = std::fs::read(dir.join(format!("{p}_plastic_zones.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{p}: plastic zones PNG");
        assert!(html.contains(&format!("src=\"{p}_plastic_zones.png\"")));
    }
    assert!(read(&dir.join("accuracy_cost.svg")).contains("</svg>"));
    let sph = csv_rows(&dir.join("sph_levels.csv"));
    let fem = csv_rows(&dir.join("fem_levels.csv"));
    for p in problems {
        let levels: Vec<&Vec<String>> = sph.iter().filter(|r| r[0] == p).collect();
        assert!(levels.len() >= 4, "{p}: {} SPH levels", levels.len());
        for r in &levels {
            let e: f64 = r[9].parse().unwrap();
            assert!(e.is_finite() && e >= 0.0, "{p}: SPH error {e}");
        }
        assert!(fem.iter().any(|r| r[0] == p), "{p}: no FEM mesh");
    }
    let table = read(&dir.join("table.md"));
    assert_eq!(
        table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| problem") && !l.starts_with("| ---")).count(),
        3 * problems.len()
    );
    assert_eq!(csv_rows(&dir.join("table.csv")).len(), 3 * problems.len());
    let json: serde_json::Value = serde_json::from_str(&read(&dir.join("report.json"))).unwrap();
    assert_eq!(json["problems"].as_array().unwrap().len(), problems.len());
}
