//! Issue 14, "Bad input": `[[bodies.refine]]` zones that would not tile their body are refused
//! with the file, the field and the allowed range named (docs/theory.md (27.3)–(27.4)); a valid
//! nested zone keeps the body's volume and mass exact. Edits of one valid base, as in
//! `tests/integration/scene_validation.rs`.

use sphsolid::error::Error;
use sphsolid::scene::{self, refine::MAX_REFINEMENT_RATIO};
use std::path::Path;

/// A 2D plate 10 × 6 mm at 1 mm with a zone at 0.5 mm and a nested one at 0.25 mm.
const BASE: &str = r#"
name = "refined"
dimension = 2

[run]
end_time = 1.0e-5
output_interval = 1.0e-6

[materials.aluminium]
density = 2700.0
youngs_modulus = 68.6e9
poisson_ratio = 0.3

[[bodies]]
name = "plate"
material = "aluminium"
spacing = 1.0e-3
[bodies.shape]
type = "box"                                              # shape.type
min = [0.0, 0.0]
max = [0.01, 0.006]                                       # shape.max
[[bodies.refine]]
region = { min = [0.002, 0.002], max = [0.006, 0.004] }   # zone0.region
spacing = 0.5e-3                                          # zone0.spacing
[[bodies.refine]]
region = { min = [0.003, 0.002], max = [0.004, 0.003] }   # zone1.region
spacing = 0.25e-3                                         # zone1.spacing
"#;

fn edit(from: &str, to: &str) -> String {
    assert_eq!(BASE.matches(from).count(), 1, "edit target {from:?} must occur exactly once");
    BASE.replacen(from, to, 1)
}

#[test]
fn the_base_tiles_its_body_exactly() {
    let s = scene::parse(BASE, Path::new("refined.toml")).unwrap();
    let (points, dx) = s.bodies[0].lattice(2);
    let volume: f64 = dx.iter().map(|d| d * d).sum();
    // 60 mm² of whole cells: exact to round-off (the uniform lattice's tolerance).
    assert!((volume - 60e-6).abs() < 1e-12 * 60e-6, "volume {volume}");
    // 60 − 8 coarse cells, 8·4 − 4 at 0.5 mm, 16 at 0.25 mm.
    assert_eq!(points.len(), 52 + 28 + 16);
}

#[test]
fn bad_zones_are_refused_naming_the_field_and_the_allowed_range() {
    let max = MAX_REFINEMENT_RATIO.to_string();
    let cases: Vec<(String, &str, Vec<&str>)> = vec![
        (
            edit("max = [0.006, 0.004] }   # zone0.region", "max = [0.012, 0.004] }"),
            "bodies[0].refine[0].region",
            vec!["x ∈ [0.002, 0.012]", "outside body \"plate\"", "x ∈ [0, 0.01]"],
        ),
        (edit("spacing = 0.5e-3                                          # zone0.spacing", "spacing = 0.4e-3"), "bodies[0].refine[0].spacing", vec!["got 4e-4 m", "divided by a whole number from 2 to", "one of 5e-4, "]),
        (edit("spacing = 0.25e-3                                         # zone1.spacing", "spacing = 0.05e-3"), "bodies[0].refine[1].spacing", vec!["maximum refinement ratio", &max]),
        (
            edit("region = { min = [0.003, 0.002], max = [0.004, 0.003] }   # zone1.region", "region = { min = [0.005, 0.002], max = [0.007, 0.003] }"),
            "bodies[0].refine[0].region",
            vec!["overlaps bodies[0].refine[1]", "neither holds the other", "disjoint or nested"],
        ),
        (
            edit("spacing = 0.25e-3                                         # zone1.spacing", "spacing = 1.0e-3"),
            "bodies[0].refine[0].region",
            vec!["which is coarser (a nested region must be finer"],
        ),
        (
            edit("region = { min = [0.002, 0.002], max = [0.006, 0.004] }   # zone0.region", "region = { min = [0.0025, 0.002], max = [0.006, 0.004] }"),
            "bodies[0].refine[0].region.min",
            vec!["not on a cell face", "0 + k·0.001 m"],
        ),
        (
            // A round body's zones lie in its lattice's cells (here x ∈ [0.002, 0.008] m).
            edit(
                "type = \"box\"                                              # shape.type\nmin = [0.0, 0.0]\nmax = [0.01, 0.006]                                       # shape.max",
                "type = \"sphere\"\ncentre = [0.005, 0.003]\nradius = 0.003",
            )
            .replace("region = { min = [0.002, 0.002], max = [0.006, 0.004] }", "region = { min = [0.001, 0.002], max = [0.006, 0.004] }"),
            "bodies[0].refine[0].region",
            vec!["lies outside body \"plate\"", "x ∈ [0.002, 0.008]"],
        ),
    ];
    let mut failures = Vec::new();
    for (k, (text, field, parts)) in cases.iter().enumerate() {
        let file = format!("refine_bad_{k}.toml");
        match scene::parse(text, Path::new(&file)) {
            Err(e @ Error::Scene { .. }) => {
                let shown = e.to_string();
                let Error::Scene { field: f, message, .. } = &e else { unreachable!() };
                if f != field || !shown.contains(&file) || parts.iter().any(|p| !message.contains(p)) {
                    failures.push(format!("case {k}: expected `{field}` with {parts:?}\n    got: {shown}"));
                }
            }
            other => failures.push(format!("case {k}: expected a scene error on `{field}`, got {other:?}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_bad_fixture_names_its_path() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes_bad/refine_outside.toml");
    match scene::load(&path) {
        Err(Error::Scene { file, field, message }) => {
            assert_eq!(file, path);
            assert_eq!(field, "bodies[0].refine[0].region");
            assert!(message.contains("outside body \"plate\""), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

/// A body touching a refined zone is judged at the zone's spacing (docs/theory.md §27,
/// `src/scene/validate/overlap.rs`): a 0.5 mm block resting on the base's 0.5 mm zone, pulled to
/// the plate's top face, touches (accepted; the 1 mm spacing of the plate would have called
/// the 0.5 mm gap between the two layers' centres an overlap), and pushed a quarter spacing into it,
/// overlaps (refused, naming the pair's spacing).
#[test]
fn a_body_touching_a_refined_zone_is_judged_at_the_zone_spacing() {
    let zone_at_top = edit(
        "region = { min = [0.002, 0.002], max = [0.006, 0.004] }   # zone0.region",
        "region = { min = [0.002, 0.002], max = [0.006, 0.006] }",
    );
    let block = |y0: f64| {
        format!(
            "{zone_at_top}\n[[bodies]]\nname = \"block\"\nmaterial = \"aluminium\"\nspacing = 0.5e-3\n[bodies.shape]\ntype = \"box\"\nmin = [0.003, {y0}]\nmax = [0.005, {}]\n",
            y0 + 0.002
        )
    };
    let touching = scene::parse(&block(0.006), Path::new("touching.toml"));
    assert!(touching.is_ok(), "touching refused: {:?}", touching.err());
    match scene::parse(&block(0.00575), Path::new("overlapping.toml")) {
        Err(Error::Scene { field, message, .. }) => {
            assert_eq!(field, "bodies[1].shape");
            assert!(message.contains("overlaps body \"plate\"") && message.contains("the spacing 5e-4 m"), "{message}");
        }
        other => panic!("an overlap of a quarter spacing was not refused: {other:?}"),
    }
}

/// Refined zones in a round body (docs/theory.md (27.3)): the plate replaced by a ring (tube in
/// 2D) with a 0.5 mm zone over its top, its faces on the ring's 1 mm cell faces: accepted, the
/// fine particles kept inside the ring.
#[test]
fn a_ring_takes_a_refined_zone_on_its_cell_faces() {
    let text = BASE.replace(
        "type = \"box\"                                              # shape.type\nmin = [0.0, 0.0]\nmax = [0.01, 0.006]                                       # shape.max",
        "type = \"tube\"\ncentre = [0.0, 0.0]\ninner_radius = 0.0035\nouter_radius = 0.0055",
    );
    let start = text.find("[[bodies.refine]]").unwrap();
    let text =
        format!("{}[[bodies.refine]]\nregion = {{ min = [-0.0025, 0.0015], max = [0.0025, 0.0055] }}\nspacing = 0.5e-3\n", &text[..start]);
    let s = scene::parse(&text, Path::new("ring.toml")).unwrap();
    let (points, dx) = s.bodies[0].lattice(2);
    let fine: Vec<&[f64; 3]> = points.iter().zip(&dx).filter(|(_, d)| **d == 0.5e-3).map(|(p, _)| p).collect();
    assert!(!fine.is_empty());
    for p in fine {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        assert!((0.0035..=0.0055).contains(&r) && p[1] > 0.0015 && p[0].abs() < 0.0025, "fine particle at {p:?}");
    }
}
