//! Scenes that used to be accepted and then hang, flood the disk or blow up are refused at
//! validation (issue 13, items 5 and 6): interpenetrating bodies in 3D, a fine body among
//! coarse ones (hundreds of neighbours per particle), absurd snapshot counts, a fixed `run.dt`
//! above the stable step. Each refusal names the file, the field and what is allowed.

use sphsolid::error::Error;
use sphsolid::scene;
use std::path::Path;

fn parse(text: &str, file: &str) -> sphsolid::Result<scene::Scene> {
    scene::parse(text, Path::new(file))
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

/// `text` with `from` (which must occur exactly once) replaced.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
    text.replacen(from, to, 1)
}

/// The scene error of `result`, checked to name `file` and `field`; its message.
fn refused(result: sphsolid::Result<scene::Scene>, file: &str, field: &str) -> String {
    match result {
        Ok(_) => panic!("{file}: accepted, expected a refusal on `{field}`"),
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with(&format!("{file}: field `{field}`: ")), "{shown}");
            shown
        }
    }
}

/// Two identical cubes (2D: squares) of 10 × 1 mm spacings, the second offset by `offset`
/// spacings on every axis (and `shift_x` more along x).
fn two_cubes(dim: usize, offset: f64, shift_x: f64) -> String {
    let dx = 1.0e-3;
    let v = |o: f64, x: f64| -> String {
        let mut c = vec![format!("{:e}", o * dx + x); 1];
        c.extend((1..dim).map(|_| format!("{:e}", o * dx)));
        format!("[{}]", c.join(", "))
    };
    let w = |o: f64, x: f64| -> String {
        let mut c = vec![format!("{:e}", 0.01 + o * dx + x); 1];
        c.extend((1..dim).map(|_| format!("{:e}", 0.01 + o * dx)));
        format!("[{}]", c.join(", "))
    };
    format!(
        "name = \"cubes\"\ndimension = {dim}\n[run]\nend_time = 1.0e-5\noutput_interval = 1.0e-5\n\
         [materials.al]\ndensity = 2700.0\nyoungs_modulus = 68.6e9\npoisson_ratio = 0.3\n\
         [[bodies]]\nname = \"a\"\nmaterial = \"al\"\nspacing = 1.0e-3\nshape = {{ type = \"box\", min = {}, max = {} }}\n\
         [[bodies]]\nname = \"b\"\nmaterial = \"al\"\nspacing = 1.0e-3\nshape = {{ type = \"box\", min = {}, max = {} }}\n",
        v(0.0, 0.0),
        w(0.0, 0.0),
        v(offset, shift_x),
        w(offset, shift_x)
    )
}

#[test]
fn interpenetrating_cubes_are_refused_in_3d_as_in_2d() {
    for dim in [2, 3] {
        for offset in [0.3, 0.4, 0.5] {
            let file = format!("cubes_{dim}d_{offset}.toml");
            let shown = refused(parse(&two_cubes(dim, offset, 0.0), &file), &file, "bodies[1].shape");
            assert!(shown.contains("body \"b\" overlaps body \"a\"") && shown.contains("touching is fine"), "{shown}");
        }
    }
}

#[test]
fn touching_cubes_are_accepted() {
    for dim in [2, 3] {
        // Face to face, then face to face and slid by half a spacing along the face.
        for offset in [0.0, 0.5] {
            let text = two_cubes(dim, offset, 0.01 - offset * 1.0e-3);
            let s = parse(&text, "touching.toml").unwrap_or_else(|e| panic!("{dim}D, offset {offset}: {e}"));
            assert_eq!(s.bodies.len(), 2);
        }
        // Pushed into each other by half a spacing, a particle of one sits on the cell face of
        // the other: an overlap; a shallower overlap of the lattices (0.49 spacing) is left
        // to the contact model, as before.
        let text = two_cubes(dim, 0.0, 0.01 - 0.5e-3);
        refused(parse(&text, "half.toml"), "half.toml", "bodies[1].shape");
        parse(&two_cubes(dim, 0.0, 0.01 - 0.49e-3), "shallow.toml").unwrap_or_else(|e| panic!("{dim}D: {e}"));
    }
}

#[test]
fn a_fine_body_among_coarse_ones_is_refused_before_it_hangs() {
    // The case: two_blocks_2d with one body at 1e-5 m (~1563 neighbours at 1e-4 m).
    let text =
        edit(&shipped("two_blocks_2d.toml"), "spacing = 1.0e-3\nvelocity = [-20.0, 3.0]", "spacing = 1.0e-5\nvelocity = [-20.0, 3.0]");
    let t0 = std::time::Instant::now();
    let shown = refused(parse(&text, "two_blocks_fine.toml"), "two_blocks_fine.toml", "bodies[1].spacing");
    assert!(t0.elapsed().as_secs_f64() < 1.0, "the estimate is O(bodies), before the lattices are filled");
    for part in ["body \"right\" (spacing 1e-5 m)", "\"left\" (bodies[0], spacing 0.001 m)", "`sph.max_neighbours` = 50000"] {
        assert!(shown.contains(part), "{shown} lacks {part:?}");
    }
    // At 1e-4 m the fine body has its own lattice's neighbours (per-particle h, docs/theory.md
    // §27); the grid tests π (2.64 mm)² / (0.1 mm)² ≈ 2190 candidates: accepted.
    let text =
        edit(&shipped("two_blocks_2d.toml"), "spacing = 1.0e-3\nvelocity = [-20.0, 3.0]", "spacing = 1.0e-4\nvelocity = [-20.0, 3.0]");
    parse(&text, "two_blocks_fine.toml").unwrap_or_else(|e| panic!("{e}"));
    // A uniform scene past the bound names the support ratio.
    let text = edit(&two_cubes(3, 0.0, 0.02), "[materials.al]", "[sph]\nsupport_ratio = 4.0\nskin = 1.0\n[materials.al]");
    let shown = refused(parse(&text, "wide.toml"), "wide.toml", "sph.support_ratio");
    assert!(shown.contains("lower sph.support_ratio or sph.skin"), "{shown}");
    let text = edit(&text, "skin = 1.0", "skin = 1.0\nmax_neighbours = 0");
    refused(parse(&text, "wide.toml"), "wide.toml", "sph.max_neighbours");
}

#[test]
fn absurd_snapshot_counts_are_refused() {
    let text = edit(&shipped("two_blocks_2d.toml"), "output_interval = 1.0e-5", "output_interval = 1e-300");
    let shown = refused(parse(&text, "tiny_interval.toml"), "tiny_interval.toml", "run.output_interval");
    assert!(shown.contains("`run.max_snapshots` = 10000") && shown.contains("6.000e295 snapshots"), "{shown}");
    // 10 001 snapshots: just over; the limit is overridable.
    let text = edit(&shipped("two_blocks_2d.toml"), "output_interval = 1.0e-5", "output_interval = 6.0e-9");
    refused(parse(&text, "many.toml"), "many.toml", "run.output_interval");
    let text = edit(&text, "cfl = 0.3", "cfl = 0.3\nmax_snapshots = 10001");
    parse(&text, "many.toml").unwrap_or_else(|e| panic!("{e}"));
    let text = edit(&text, "max_snapshots = 10001", "max_snapshots = 0");
    refused(parse(&text, "many.toml"), "many.toml", "run.max_snapshots");
}

#[test]
fn check_refuses_a_fixed_step_above_the_stable_one_as_run_does() {
    // The paper's Δt in the hypervelocity scene: ~70× the stable step.
    let text = edit(&shipped("paper_hypervelocity_2d.toml"), "[run]\n", "[run]\ndt = 1.0e-6\n");
    let err = parse(&text, "hyper_dt.toml").expect_err("unstable dt accepted");
    let shown = err.to_string();
    assert!(shown.starts_with("hyper_dt.toml: field `run.dt`: "), "{shown}");
    let Error::UnstableTimeStep { dt, limit, .. } = err else { panic!("{shown}") };
    // The same limit as the solver's set-up computes.
    let scene = parse(&edit(&text, "[run]\ndt = 1.0e-6", "[run]\ndt = 1.0e-6\nallow_unstable_dt = true"), "hyper_dt.toml").unwrap();
    let sim = sphsolid::simulation::Simulation::<2>::new(&scene).unwrap();
    assert_eq!(limit, sim.stable_time_step(), "validation and set-up agree bit for bit");
    assert!((50.0..100.0).contains(&(dt / limit)), "Δt / limit = {}", dt / limit);
    // Just below the limit is accepted; allow_unstable_dt accepts any.
    let below = edit(&text, "[run]\ndt = 1.0e-6", &format!("[run]\ndt = {:e}", limit * 0.999));
    parse(&below, "hyper_dt.toml").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn the_stable_step_counts_prescribed_velocities() {
    // A velocity boundary without ramp holds its velocity from t = 0, so it is in the limit:
    // the same scene with and without the boundary gives the set-up's limit each time.
    for scene_name in ["punch_offset.toml", "oscillating_plate.toml", "two_blocks_2d.toml", "uniaxial_cube_linear.toml"] {
        let text = shipped(scene_name);
        let text = edit(&text, "[run]\n", "[run]\ndt = 1.0e-3\n");
        let err = parse(&text, scene_name).expect_err(scene_name);
        let Error::UnstableTimeStep { limit, .. } = err else { panic!("{err}") };
        let allowed = parse(&edit(&text, "[run]\ndt = 1.0e-3", "[run]\ndt = 1.0e-3\nallow_unstable_dt = true"), scene_name).unwrap();
        let expected = match allowed.dimension {
            2 => sphsolid::simulation::Simulation::<2>::new(&allowed).unwrap().stable_time_step(),
            _ => sphsolid::simulation::Simulation::<3>::new(&allowed).unwrap().stable_time_step(),
        };
        assert_eq!(limit, expected, "{scene_name}");
    }
}
