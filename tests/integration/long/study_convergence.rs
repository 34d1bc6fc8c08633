//! `sphsolid study` (issue 12) on a shipped scene: the centred quarter punch at three small
//! levels, its force–depth convergence order against the one `tests/integration/long/verification.rs` measures.
//! About 30 s of CPU (the finest level, 3375 particles × 5 900 steps, dominates).

use sphsolid::study::analysis::Convergence;
use sphsolid::study::{execute, plan, StudyOptions};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The centred quarter punch at dx = 1, 0.5 and 1/3 mm (125, 1000, 3375 particles; the third
/// ratio is 1.5, so the non-uniform-ratio order is exercised; 5 mm and the 2 mm footprint are
/// whole numbers of every spacing). `tests/integration/long/verification.rs` measures, at dx = 1, 0.5, 0.25 mm,
/// the force–depth relative L2 against the FEM Richardson curve falling 16.7, 7.3, 4.0 % with
/// least-squares order 1.03 (pairwise 1.19, 0.87). Band stated before the run: the study's
/// least-squares order of the same L2 errors within 1.03 ± 0.3, monotone; the extrapolated
/// force at 0.1 mm within 3 % of the FEM's Richardson value 1414 N (the FEM file's header),
/// and the FEM value inside the finest level's band widened by that 3 %.
#[test]
fn study_of_the_centred_quarter_punch_matches_the_verification_order() {
    let out = std::env::temp_dir().join(format!("sphsolid_study_test_punch_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut o = StudyOptions {
        levels: 3,
        refine: 2.0,
        spacings: Some(vec![1e-3, 0.5e-3, 1e-3 / 3.0]),
        quantities: vec!["reaction:1:-z".into()],
        target: Some(0.02),
        reference: None,
        out_dir: out.clone(),
        quiet: true,
    };
    o.reference = Some(format!("{}:force_richardson_N", root().join("reference/punch_centred_quarter_force_depth_levels.csv").display()));
    let scene = sphsolid::scene::load(&root().join("scenes/punch_centred_quarter.toml")).unwrap();
    let p = plan(&scene, &o).unwrap();
    assert_eq!(p.particles, vec![125, 1000, 3375]);
    let r = execute(&p).unwrap();
    let q = &r.quantities[0];
    let e = &q.final_time.estimate;
    let l2: Vec<f64> = q.errors.iter().map(|e| e.history_vs_reference.unwrap()).collect();
    let order = sphsolid::study::analysis::fitted_order(&p.spacings, &l2).unwrap();
    eprintln!(
        "study: L2 vs FEM Richardson {:?}, least-squares order {order:.3}; final-time observed order {:.3}, extrapolated {:.1} N, GCI {:.2} %, asymptotic ratio {:.3}",
        l2,
        e.order.unwrap(),
        e.extrapolated.unwrap(),
        100.0 * e.gci_fine.unwrap(),
        e.asymptotic_ratio.unwrap()
    );
    assert!(l2.windows(2).all(|w| w[1] < w[0]), "L2 errors not monotone: {l2:?}");
    assert!((order - 1.03).abs() <= 0.3, "least-squares order {order:.3} outside 1.03 ± 0.3");
    assert_eq!(e.convergence, Convergence::Monotone);
    let fem = 1414.157;
    let x = e.extrapolated.unwrap();
    assert!((x / fem - 1.0).abs() <= 0.03, "extrapolated {x:.1} N vs FEM Richardson {fem} N");
    let f1 = *q.final_time.values.last().unwrap();
    let g = e.gci_fine.unwrap();
    assert!(fem >= f1 * (1.0 - g) * 0.97 && fem <= f1 * (1.0 + g) * 1.03, "FEM {fem} outside the band {f1} ± {g}");
    // The target's prediction is coarser than or equal to the finest spacing exactly when the
    // finest error estimate is within the tolerance.
    let t = q.target.as_ref().unwrap();
    let e1 = q.errors.last().unwrap().final_vs_extrapolated.unwrap();
    assert_eq!(t.spacing_exact_m.unwrap() >= p.spacings[2], e1 <= 0.02);
    for f in ["study.csv", "study.json", "index.html"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&out);
}
