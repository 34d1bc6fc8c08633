//! Issue 14, item 5: symmetry found for the user (docs/theory.md §28).
//!
//! - Detection on every shipped scene against the planes each one has by construction (a scene
//!   added to `scenes/` without an entry here fails, so its planes get stated).
//! - Load signs: tractions and velocities must flip their normal component (28.2).
//! - `sphsolid reduce scenes/punch_centred.toml` gives the shipped quarter scene's lattice,
//!   boundary sets and, run, byte-identical reactions and energies.
//! - The reduced punch's reactions × 4 equal the full model's (28.7).
//! - The CLI: `check` prints the planes and the reduced count; `reduce` refuses bad requests
//!   with exit 2 and writes nothing.

use crate::common;

use sphsolid::output::Mode;
use sphsolid::run::{run, RunOptions};
use sphsolid::scene::symmetry::{self, reduce, Outcome};
use sphsolid::scene::{self, geometry, BoundaryKind, Scene};
use sphsolid::Simulation;
use std::path::{Path, PathBuf};
use std::process::Command;

fn shipped(name: &str) -> PathBuf {
    common::shipped_scene_path(name)
}

fn load(path: &Path) -> Scene {
    scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The expected outcome per axis: 'R' reducible, 'S' symmetric but not reducible, 'N' not
/// symmetric, 'E' an existing plane; with the plane's position (m) for R and S.
type Expect = &'static [(char, f64)];

/// Why each shipped scene has its planes (all positions from the scene files).
const EXPECTED: &[(&str, Expect)] = &[
    // 47 mm cube at 1 mm: symmetric about x, y = 23.5 mm, but 47 sites across put a row on each.
    ("bench_3d.toml", &[('S', 0.0235), ('S', 0.0235), ('N', 0.0)]),
    // Tube along x (30 sites) and striker box (10 × 6 cells) centred on x = y = 0.
    ("bench_paper_size.toml", &[('R', 0.0), ('R', 0.0), ('N', 0.0)]),
    // The block slides along +x, and the traction and wall act on y: no plane.
    ("block_on_wall_friction.toml", &[('N', 0.0), ('N', 0.0)]),
    // The bending mode v_y(x) has no mirror about x, and flips about y = 0.
    ("oscillating_plate.toml", &[('N', 0.0), ('N', 0.0)]),
    ("oscillating_plate_updated_lagrangian.toml", &[('N', 0.0), ('N', 0.0)]),
    // Punch A (x, y 3–7 mm) centred on block B: the quarter model's two planes.
    ("paper_headon_collision.toml", &[('R', 0.005), ('R', 0.005), ('N', 0.0)]),
    ("paper_headon_collision_5ms.toml", &[('R', 0.005), ('R', 0.005), ('N', 0.0)]),
    ("paper_headon_collision_quarter.toml", &[('E', 0.005), ('E', 0.005), ('N', 0.0)]),
    // Block centred over the clamped plate (clamps x ≤ 1 mm and x ≥ 29 mm mirror each other).
    ("paper_hypervelocity_2d.toml", &[('R', 0.015), ('N', 0.0)]),
    // The punch x 0.5–4.5 mm is off-centre in x, centred in y.
    ("paper_offset_collision.toml", &[('N', 0.0), ('R', 0.005), ('N', 0.0)]),
    ("paper_offset_collision_5ms.toml", &[('N', 0.0), ('R', 0.005), ('N', 0.0)]),
    // Pipe (32 sites along x, 11 across) and beam (3 × 25 cells at 1 mm): symmetric about x = 0
    // and y = 0, each with a row of the beam's (and across, the pipe's) sites on the plane.
    ("paper_pipe_penetration.toml", &[('S', 0.0), ('S', 0.0), ('N', 0.0)]),
    ("paper_pipe_penetration_fig12.toml", &[('S', 0.0), ('S', 0.0), ('N', 0.0)]),
    ("pipe_perforation.toml", &[('S', 0.0), ('S', 0.0), ('N', 0.0)]),
    ("pipe_perforation_paper_speed.toml", &[('S', 0.0), ('S', 0.0), ('N', 0.0)]),
    ("punch_centred.toml", &[('R', 0.005), ('R', 0.005), ('N', 0.0)]),
    ("punch_centred_quarter.toml", &[('E', 0.005), ('E', 0.005), ('N', 0.0)]),
    // Footprint x 0.5–4.5 mm, y 3–7 mm: one plane.
    ("punch_offset.toml", &[('N', 0.0), ('R', 0.005), ('N', 0.0)]),
    // Already the half model y ≥ 5 mm; the refined zones are off-centre in x.
    ("punch_offset_refined.toml", &[('N', 0.0), ('E', 0.005), ('N', 0.0)]),
    ("thick_cylinder_pressure_2d.toml", &[('E', 0.0), ('E', 0.0)]),
    // Different velocities and boxes: no plane.
    ("two_blocks_2d.toml", &[('N', 0.0), ('N', 0.0)]),
    // Already the octant of a cube with three symmetry planes.
    ("uniaxial_cube_linear.toml", &[('E', 0.0), ('E', 0.0), ('E', 0.0)]),
    ("uniaxial_cube_perfect.toml", &[('E', 0.0), ('E', 0.0), ('E', 0.0)]),
    ("uniaxial_cube_power.toml", &[('E', 0.0), ('E', 0.0), ('E', 0.0)]),
];

fn letter(o: &Outcome) -> char {
    match o {
        Outcome::Reducible => 'R',
        Outcome::SymmetricOnly(_) => 'S',
        Outcome::NotSymmetric(_) => 'N',
        Outcome::Existing => 'E',
    }
}

#[test]
fn detection_on_every_shipped_scene() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    for f in &files {
        let expect =
            EXPECTED.iter().find(|(n, _)| n == f).unwrap_or_else(|| panic!("{f}: no expected planes in tests/integration/symmetry.rs"));
        let s = load(&dir.join(f));
        let found = symmetry::detect(&s);
        for d in &found {
            eprintln!("{f}: {}", d.describe());
        }
        assert_eq!(found.len(), expect.1.len(), "{f}: one candidate per axis");
        for (d, &(want, at)) in found.iter().zip(expect.1) {
            assert_eq!(letter(&d.outcome), want, "{f}: {}", d.describe());
            if want != 'N' {
                // Positions are midpoints of written coordinates: equal to round-off.
                assert!((d.plane.position - at).abs() <= 1e-12, "{f}: {}", d.describe());
            }
        }
    }
}

/// A 2D 10 × 4 mm plate pulled at both ends by tractions: symmetric about x = 5 mm only if the
/// two tractions are each other's mirror image, i.e. opposite in x (28.2).
fn pulled_plate(left: f64, right: f64) -> String {
    format!(
        r#"name = "pulled"
dimension = 2
[run]
end_time = 1e-6
output_interval = 1e-6
[materials.m]
density = 2700.0
youngs_modulus = 70e9
poisson_ratio = 0.3
[[bodies]]
name = "plate"
material = "m"
spacing = 0.5e-3
[bodies.shape]
type = "box"
min = [0.0, 0.0]
max = [0.01, 0.004]
[[boundaries]]
type = "traction"
body = "plate"
region = {{ min = [-1.0, -1.0], max = [0.0005, 1.0] }}
traction = [{left}, 0.0]
[[boundaries]]
type = "traction"
body = "plate"
region = {{ min = [0.0095, -1.0], max = [1.0, 1.0] }}
traction = [{right}, 0.0]
"#
    )
}

#[test]
fn traction_signs_decide_the_plane() {
    let opposite = scene::parse(&pulled_plate(-1e6, 1e6), Path::new("pulled.toml")).unwrap();
    let d = symmetry::detect(&opposite);
    assert_eq!(d[0].outcome, Outcome::Reducible, "{}", d[0].describe());
    assert!((d[0].plane.position - 0.005).abs() < 1e-15);
    assert_eq!(d[1].outcome, Outcome::Reducible, "{}", d[1].describe());
    // Same sign at both ends: a net force along x, no x plane (y stays).
    let same = scene::parse(&pulled_plate(1e6, 1e6), Path::new("pulled.toml")).unwrap();
    let d = symmetry::detect(&same);
    assert!(matches!(d[0].outcome, Outcome::NotSymmetric(_)), "{}", d[0].describe());
    assert_eq!(d[1].outcome, Outcome::Reducible);
    // The reduced opposite-traction plate: a quarter of 20 × 8 particles, the left traction
    // (no particle on the kept side x > 5 mm) removed.
    let text = pulled_plate(-1e6, 1e6);
    let planes = symmetry::reducible_planes(&symmetry::detect(&opposite));
    let r = reduce::reduce(&text, &opposite, &planes, Path::new("pulled_quarter.toml")).unwrap();
    assert_eq!((r.particles, r.full_particles), (40, 160));
    assert_eq!(r.scene.boundaries.len(), 1);
    assert!(matches!(r.scene.boundaries[0].kind, BoundaryKind::Traction { traction } if traction[0] == 1e6));
    assert_eq!(r.scene.symmetry.len(), 2);
    assert_eq!(r.scene.name, "pulled_quarter");
}

/// Two equal blocks flying at each other along x are each other's mirror image about x = 11 mm:
/// symmetric, but a reduced model would glue the kept block to its mirror particles.
#[test]
fn mirror_twin_bodies_are_symmetric_but_not_reducible() {
    let s = common::edited_shipped_scene(
        "two_blocks_2d.toml",
        &[
            ("velocity = [-20.0, 3.0]", "velocity = [-20.0, 0.0]"),
            ("min = [0.012, 0.002]", "min = [0.012, 0.0]"),
            ("max = [0.018, 0.008]", "max = [0.022, 0.006]"),
        ],
    );
    let d = symmetry::detect(&s);
    assert!(matches!(&d[0].outcome, Outcome::SymmetricOnly(why) if why.contains("mirror images of each other")), "{}", d[0].describe());
    assert!((d[0].plane.position - 0.011).abs() < 1e-15);
    assert_eq!(d[1].outcome, Outcome::Reducible, "{}", d[1].describe());
}

/// The punch scenes with a short run (10 µs, outputs every 2 µs: ~400 steps).
fn short(text: &str) -> String {
    let t = text.replacen("end_time = 1.0e-4", "end_time = 1.0e-5", 1).replacen("output_interval = 1.0e-5", "output_interval = 2.0e-6", 1);
    assert_ne!(t, text);
    t
}

fn reduced_punch(text: &str) -> reduce::Reduced {
    let full = scene::parse(text, &shipped("punch_centred.toml")).unwrap();
    let planes = symmetry::reducible_planes(&symmetry::detect(&full));
    assert_eq!(planes.len(), 2);
    reduce::reduce(text, &full, &planes, Path::new("punch_centred_quarter.toml")).unwrap()
}

#[test]
fn reduced_centred_punch_is_the_shipped_quarter() {
    let full_text = std::fs::read_to_string(shipped("punch_centred.toml")).unwrap();
    let quarter_text = std::fs::read_to_string(shipped("punch_centred_quarter.toml")).unwrap();
    let reduced = reduced_punch(&short(&full_text));
    let quarter = scene::parse(&short(&quarter_text), &shipped("punch_centred_quarter.toml")).unwrap();
    assert_eq!(reduced.scene.name, quarter.name);
    assert_eq!((reduced.particles, reduced.full_particles), (1000, 4000));
    // The same scene but for the fixed region's x, y minimum (clipped to 5 mm, the shipped file
    // keeps −1 m): the same particles.
    assert_eq!(reduced.scene.bodies, quarter.bodies);
    assert_eq!(reduced.scene.symmetry, quarter.symmetry);
    assert_eq!(reduced.scene.materials, quarter.materials);
    let lattice = quarter.bodies[0].particles(3);
    assert_eq!(reduced.scene.boundaries.len(), quarter.boundaries.len());
    for (r, q) in reduced.scene.boundaries.iter().zip(&quarter.boundaries) {
        assert_eq!(r.kind, q.kind);
        assert_eq!(geometry::select(&lattice, &r.region, 3), geometry::select(&lattice, &q.region, 3));
    }
    // Run both: the same particles, loads and order, so the same floating-point operations.
    let tmp = std::env::temp_dir().join(format!("sphsolid_symmetry_{}", std::process::id()));
    let runs: Vec<_> = [(&reduced.scene, "reduced"), (&quarter, "shipped")]
        .iter()
        .map(|(s, tag)| {
            let options = RunOptions {
                out_dir: tmp.join(tag),
                mode: Mode::Force,
                quiet: true,
                backend: Default::default(),
                checkpoint_every: None,
                stop: None,
                stop_at_step: None,
                ranks: None,
            };
            run(s, &options).unwrap()
        })
        .collect();
    for file in ["reactions.csv", "energy.csv", "probes.csv"] {
        let a = std::fs::read(tmp.join("reduced").join(file)).unwrap();
        let b = std::fs::read(tmp.join("shipped").join(file)).unwrap();
        assert!(a == b, "{file} differs between the reduced and the shipped quarter");
    }
    let (a, b) = (&runs[0].summary, &runs[1].summary);
    assert_eq!((a.particles, a.steps), (b.particles, b.steps));
    assert_eq!(a.final_energy_balance_error.to_bits(), b.final_energy_balance_error.to_bits());
    assert_eq!(a.neighbour_mean_count.to_bits(), b.neighbour_mean_count.to_bits());
    assert_eq!(a.volume_error, b.volume_error);
    eprintln!("reduced and shipped quarter: {} steps, energy balance {:e}: identical", a.steps, a.final_energy_balance_error);
    std::fs::remove_dir_all(&tmp).ok();
}

/// The head-on collision reduced by its two planes is the shipped quarter model: the same
/// bodies (the rigid punch A cut too), boundary sets, planes and probe.
#[test]
fn reduced_headon_collision_is_the_shipped_quarter() {
    let path = shipped("paper_headon_collision.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let full = scene::parse(&text, &path).unwrap();
    let planes = symmetry::reducible_planes(&symmetry::detect(&full));
    let r = reduce::reduce(&text, &full, &planes, Path::new("paper_headon_collision_quarter.toml")).unwrap();
    let quarter = load(&shipped("paper_headon_collision_quarter.toml"));
    assert_eq!(r.scene.name, quarter.name);
    assert_eq!(r.scene.bodies, quarter.bodies);
    assert_eq!(r.scene.symmetry, quarter.symmetry);
    assert_eq!(r.scene.probes, quarter.probes);
    assert_eq!((r.particles, r.full_particles), (145, 580));
    for (a, b) in r.scene.boundaries.iter().zip(&quarter.boundaries) {
        let lattice = quarter.bodies[b.body].particles(3);
        assert_eq!(geometry::select(&lattice, &a.region, 3), geometry::select(&lattice, &b.region, 3));
    }
}

/// Steps to each output time as `sphsolid run` does (a step never passes the next output
/// time), recording every boundary's reaction (N) there.
fn reactions(scene: &Scene) -> (usize, Vec<Vec<[f64; 3]>>) {
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let (end, interval) = (scene.run.end_time, scene.run.output_interval);
    let eps = 1e-12 * end;
    let mut out = Vec::new();
    let mut next = interval;
    while sim.time() < end - eps {
        let target = next.min(end);
        sim.step(target - sim.time()).unwrap();
        if sim.time() >= target - eps {
            out.push(sim.boundary_groups.iter().map(|g| [g.reaction[0], g.reaction[1], g.reaction[2]]).collect());
            next += interval;
        }
    }
    (sim.n_real(), out)
}

#[test]
fn reduced_punch_reactions_times_four_are_the_full_models() {
    let full_text = short(&std::fs::read_to_string(shipped("punch_centred.toml")).unwrap());
    let full = scene::parse(&full_text, &shipped("punch_centred.toml")).unwrap();
    let reduced = reduced_punch(&full_text);
    let (n_full, rf) = reactions(&full);
    let (n_red, rr) = reactions(&reduced.scene);
    assert_eq!((n_full, n_red), (4000, 1000));
    assert_eq!(rf.len(), rr.len());
    assert!(rf.len() >= 4, "{} outputs", rf.len());
    // (28.7): the z components × 4; the x, y components of the full model vanish by symmetry
    // (to round-off against the z load), those of the quarter balance the symmetry planes.
    // Both models add the same pair forces in different orders, so they agree to round-off
    // carried through the ~400 steps: measured worst 2.9e-15 relative; the bound 1e-10 leaves
    // room for other summation orders (backend, thread count) while any modelling difference
    // (a missing ghost layer, a wrong sign in (28.2)) is of order 1e-3 or more.
    let mut worst = 0.0f64;
    for (f, r) in rf.iter().zip(&rr) {
        for (g, (fg, rg)) in f.iter().zip(r).enumerate() {
            let rel = (4.0 * rg[2] - fg[2]).abs() / fg[2].abs();
            eprintln!(
                "boundary group {g}: full Fz {:.9e} N, 4 × quarter {:.9e} N, relative {rel:.2e}; full Fx, Fy {:.1e}, {:.1e} N",
                fg[2],
                4.0 * rg[2],
                fg[0],
                fg[1]
            );
            worst = worst.max(rel);
            assert!(fg[0].abs().max(fg[1].abs()) <= 1e-6 * fg[2].abs(), "full model's in-plane reaction {fg:?}");
        }
    }
    let peak = rf.iter().flatten().map(|f| f[2].abs()).fold(0.0, f64::max);
    assert!(peak > 10.0, "no load: peak |Fz| = {peak:e} N");
    eprintln!("worst relative difference {worst:.2e}");
    assert!(worst <= 1e-10, "quarter × 4 vs full: {worst:.3e}");
}

fn sphsolid(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sphsolid")).args(args).output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn check_prints_the_planes_and_the_reduced_count() {
    let o = sphsolid(&["check", shipped("punch_centred.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("x = 0.005 m: symmetric (reducible)"), "{out}");
    assert!(out.contains("y = 0.005 m: symmetric (reducible)"), "{out}");
    assert!(out.contains("z = 0.0025 m: not symmetric"), "{out}");
    assert!(out.contains("reduced model (quarter, planes x, y): 1000 particles of 4000"), "{out}");
    let o = sphsolid(&["check", shipped("two_blocks_2d.toml").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("no reduced model"));
}

#[test]
fn reduce_writes_the_file_and_refuses_bad_requests() {
    let dir = std::env::temp_dir().join(format!("sphsolid_reduce_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("quarter.toml");
    let outs = out.to_str().unwrap();
    let punch = shipped("punch_centred.toml");
    let punch = punch.to_str().unwrap();
    let o = sphsolid(&["reduce", punch, "-o", outs]);
    assert!(o.status.success(), "{}", stderr(&o));
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.starts_with("# Reduced model: the quarter"), "{written}");
    assert!(written.contains("4 × this"), "{written}");
    let s = scene::load(&out).unwrap();
    assert_eq!(s.symmetry.len(), 2);
    // The half model by one named plane, and the refusals: exit 2, the flag named, nothing
    // written (the file from before is unchanged).
    let half = dir.join("half.toml");
    let o = sphsolid(&["reduce", punch, "-o", half.to_str().unwrap(), "--planes", "y"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let h = scene::load(&half).unwrap();
    assert_eq!((h.name.as_str(), h.symmetry.len(), h.symmetry[0].axis), ("punch_centred_half", 1, 1));
    let cases: &[(&[&str], &str)] = &[
        (&["--planes", "z"], "--planes: \"z\" cannot be reduced"),
        (&["--planes", "w"], "must be a comma-separated list of axes from x, y, z"),
        (&["--planes", "x,x"], "listed twice"),
        (&[], "exists; choose another file or pass --force"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["reduce", punch, "-o", outs];
        args.extend_from_slice(extra);
        let before = std::fs::read(&out).unwrap();
        let o = sphsolid(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        assert_eq!(std::fs::read(&out).unwrap(), before, "{args:?} changed the file");
    }
    // Planes that are no symmetry, or symmetric with a row of particles on the plane.
    let fresh = dir.join("never.toml");
    for (scene_name, planes, want) in [
        ("two_blocks_2d.toml", None, "has no plane to reduce"),
        ("punch_offset.toml", Some("x"), "not symmetric"),
        ("paper_pipe_penetration.toml", Some("y"), "particles on the plane"),
    ] {
        let path = shipped(scene_name);
        let mut args = vec!["reduce", path.to_str().unwrap(), "-o", fresh.to_str().unwrap()];
        if let Some(p) = planes {
            args.extend_from_slice(&["--planes", p]);
        }
        let o = sphsolid(&args);
        assert_eq!(o.status.code(), Some(2), "{scene_name}");
        assert!(stderr(&o).contains(want), "{scene_name}: {}", stderr(&o));
        assert!(!fresh.exists(), "{scene_name}: wrote a file on an error");
    }
    // --force replaces.
    let o = sphsolid(&["reduce", punch, "-o", outs, "--planes", "x", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(scene::load(&out).unwrap().symmetry.len(), 1);
    std::fs::remove_dir_all(&dir).ok();
}

/// Refined zones (docs/theory.md (27.3)) keep a symmetric scene symmetric: the centred punch
/// with a 0.25 mm zone centred under the footprint (x, y 2–8 mm, z ≥ 3 mm) is mirror-symmetric
/// about x = y = 5 mm, its fine and coarse sites mapping onto each other. (Before the site
/// index took half the finest spacing as its grid, the 0.5 mm grid merged the fine sites and
/// the planes were reported "not symmetric".)
#[test]
fn a_centred_refined_zone_keeps_the_planes() {
    // The centred punch with a 0.25 mm zone over x ∈ [2 mm, x_max], y, z as below.
    let with_zone = |x_max: &str| {
        let zone = format!(
            "max = [0.01, 0.01, 0.005]\n[[bodies.refine]]\nregion = {{ min = [0.002, 0.002, 0.003], max = [{x_max}, 0.008, 0.005] }}\nspacing = 0.25e-3"
        );
        symmetry::detect(&common::edited_shipped_scene("punch_centred.toml", &[("max = [0.01, 0.01, 0.005]", &zone)]))
    };
    let d = with_zone("0.008");
    for (axis, at) in [(0, 0.005), (1, 0.005)] {
        assert!(d[axis].is_symmetric(), "{}", d[axis].describe());
        assert!((d[axis].plane.position - at).abs() < 1e-12, "{}", d[axis].describe());
    }
    // An off-centre zone breaks the plane about x.
    let d = with_zone("0.007");
    assert!(!d[0].is_symmetric(), "{}", d[0].describe());
    assert!(d[1].is_symmetric(), "{}", d[1].describe());
}
