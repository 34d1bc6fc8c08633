//! `sphsolid study` (issue 12), the fast part: the command's refusals (exit 2, nothing
//! written, the known names in the message) and the page's structure. The study of the shipped
//! punch against the verification order is `tests/integration/long/study_convergence.rs`; the analysis itself is
//! unit-tested against manufactured sequences in `src/study/analysis.rs`.

use sphsolid::study::analysis::Convergence;
use sphsolid::study::{execute, plan, StudyOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn punch() -> sphsolid::scene::Scene {
    sphsolid::scene::load(&root().join("scenes/punch_centred_quarter.toml")).unwrap()
}

fn options(out: &Path, spacings: &[f64], quantities: &[&str]) -> StudyOptions {
    StudyOptions {
        levels: 3,
        refine: 2.0,
        spacings: Some(spacings.to_vec()),
        quantities: quantities.iter().map(|s| s.to_string()).collect(),
        target: Some(0.02),
        reference: None,
        out_dir: out.to_path_buf(),
        quiet: true,
    }
}

fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sphsolid_study_test_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Tag balance of an XHTML-style page: every element closed in order, void elements
/// self-closed. Returns the first problem.
fn well_formed(s: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest.find('>').ok_or("unterminated tag")?;
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('!') || tag.starts_with('?') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack.pop().ok_or(format!("</{name}> closes nothing"))?;
            if open != name.trim() {
                return Err(format!("</{name}> closes <{open}>"));
            }
        } else if !tag.ends_with('/') {
            stack.push(tag.split_whitespace().next().unwrap_or("").to_string());
        }
    }
    if stack.is_empty() {
        Ok(())
    } else {
        Err(format!("unclosed: {stack:?}"))
    }
}

/// Two quantities, two levels (dx = 1, 0.5 mm: the two-level GCI): the page is well formed and
/// has per quantity one history chart, one error-against-particles chart and one
/// error-against-wall chart, each one inline SVG; no external resource is referenced.
#[test]
fn page_is_well_formed_with_one_chart_per_quantity() {
    let out = fresh("page");
    let p = plan(&punch(), &options(&out, &[1e-3, 0.5e-3], &["reaction:velocity:-z", "energy:plastic_dissipation_J"])).unwrap();
    let r = execute(&p).unwrap();
    assert_eq!(r.quantities[0].final_time.estimate.convergence, Convergence::TwoLevels);
    assert_eq!(r.quantities[0].final_time.estimate.safety_factor, 3.0);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    well_formed(&html).unwrap();
    for kind in ["history", "error-particles", "error-wall"] {
        for q in ["reaction:velocity:-z", "energy:plastic_dissipation_J"] {
            let tag = format!("<figure data-chart=\"{kind}\" data-quantity=\"{q}\">");
            assert_eq!(html.matches(&tag).count(), 1, "{tag}");
        }
    }
    let figures: Vec<&str> = html.split("<figure").skip(1).collect();
    assert_eq!(figures.len(), 6);
    for f in figures {
        let f = &f[..f.find("</figure>").unwrap()];
        assert_eq!(f.matches("<svg").count(), 1);
    }
    assert!(!html.contains("http://") || html.matches("http://").count() == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count());
    assert!(!html.contains("<script") && !html.contains("src="));
    // study.csv: one row per level, quantity and output time (11 output times).
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 11);
    let _ = std::fs::remove_dir_all(&out);
}

fn study(args: &[&str], out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_sphsolid"))
        .arg("study")
        .arg(root().join("scenes/punch_centred_quarter.toml"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Bad input: exit 2, a message naming the flag and the allowed names or limits, and no output
/// folder created.
#[test]
fn bad_input_is_refused_and_nothing_is_written() {
    let out = fresh("refused");
    let lv = root().join("reference/punch_centred_quarter_force_depth_levels.csv");
    let cube = root().join("reference/uniaxial_cube_power.csv");
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (vec!["--quantity".into(), "reaction:5:z".into()], vec!["--quantity", "0 (fixed, body `block`)", "1 (velocity, body `block`)"]),
        (vec!["--quantity".into(), "probe:P1:szz_Pa".into()], vec!["--quantity", "no probe `P1`"]),
        (vec!["--quantity".into(), "plastic_fraction:blok".into()], vec!["known bodies", "`block`"]),
        (vec!["--quantity".into(), "force".into()], vec!["reaction:BOUNDARY"]),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--levels".into(), "1".into()], vec!["--levels", "at least 2"]),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--spacings".into(), "1e-3".into()], vec!["--spacings", "at least 2"]),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--refine".into(), "1".into()], vec!["--refine", "> 1"]),
        // 5 mm / 1e-5 m = 500 per side: 1.25e8 particles.
        (vec!["--quantity".into(), "reaction:1:z".into(), "--spacings".into(), "1e-3,1e-5".into()], vec!["--spacings", "1.250e8", "1e8"]),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--spacings".into(), "1e-3,0.3e-3".into()], vec!["--spacings", "whole number"]),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--target".into(), "2".into()], vec!["--target", "(0, 1)"]),
        (
            vec!["--quantity".into(), "reaction:1:z".into(), "--reference".into(), cube.display().to_string()],
            vec!["--reference", "time_s", "depth_m"],
        ),
        (
            vec!["--quantity".into(), "reaction:1:z".into(), "--reference".into(), lv.display().to_string()],
            vec!["--reference", "force_richardson_N"],
        ),
        (vec!["--quantity".into(), "reaction:1:z".into(), "--threads".into(), "0".into()], vec!["--threads"]),
    ];
    for (args, want) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = study(&a, &out);
        assert_eq!(code, 2, "{args:?}: exit {code}, {err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: message lacks `{w}`: {err}");
        }
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // Above this machine's memory (checked only where 1.5 × MemAvailable at 1 KB per particle is
    // under the 1e8-particle limit, which would refuse first).
    if let Some(avail) = sphsolid::study::memory_available() {
        // A spacing whose particle count needs 1.5 × the available memory.
        let n = 1.5 * avail / sphsolid::study::BYTES_PER_PARTICLE;
        if n < 1e8 {
            let per_side = n.cbrt().ceil();
            let h = 5e-3 / per_side;
            let (code, err) = study(&["--quantity", "reaction:1:z", "--spacings", &format!("1e-3,{h:e}")], &out);
            assert_eq!(code, 2, "{err}");
            assert!(err.contains("MemAvailable") && err.contains("GB"), "{err}");
            assert!(!out.exists());
        }
    }
}

/// The study's values do not depend on the thread count: `study.csv` with 1 and 2 threads
/// agrees in every value (the timing columns aside).
#[test]
fn values_are_independent_of_the_thread_count() {
    let mut csvs = Vec::new();
    for threads in ["1", "2"] {
        let out = fresh(&format!("threads{threads}"));
        let (code, err) = study(
            &["--quantity", "reaction:1:z", "--quantity", "max_eqps", "--spacings", "1e-3,0.5e-3", "--threads", threads, "--quiet"],
            &out,
        );
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(out.join("study.csv")).unwrap();
        // Keep level, spacing, particles, steps, quantity, unit, time, value; drop wall and CPU.
        let rows: Vec<String> = text
            .lines()
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                [&c[..4], &c[6..]].concat().join(",")
            })
            .collect();
        csvs.push(rows);
        let _ = std::fs::remove_dir_all(&out);
    }
    assert_eq!(csvs[0], csvs[1]);
}
