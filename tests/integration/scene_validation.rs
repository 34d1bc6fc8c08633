//! Scene files: every shipped scene loads and validates, and each kind of bad input is refused
//! with an [`Error::Scene`] that names the file, the field (dotted path) and what is allowed.
//!
//! The bad inputs are edits of two valid base scenes (3D and 2D) written below; each edit
//! replaces a string that occurs exactly once in its base (checked), so a case can never
//! silently test the unedited base.

use sphsolid::error::Error;
use sphsolid::kernel::KernelKind;
use sphsolid::material::{Hardening, Material, PlasticIntegrator};
use sphsolid::scene::{self, geometry, BoundaryKind, ContactModel, InitialVelocity, PlaneMode, Ramp, Shape};
use std::path::{Path, PathBuf};

/// A valid 3D scene using most of the format. Trailing comments make edit targets unique.
const BASE_3D: &str = r#"
name = "base3d"
dimension = 3

[run]
end_time = 1.0e-4
output_interval = 1.0e-5
cfl = 0.3          # run.cfl
max_steps = 1000000

[sph]
kernel = "cubic_spline"
support_ratio = 2.4
skin = 0.1
[sph.artificial_viscosity]
alpha = 0.5
beta = 0.0
[sph.artificial_stress]
epsilon = 0.3
exponent = 4.0

[contact]
model = "penalty"
stiffness = 1.0

[materials.aluminium]
density = 2700.0
youngs_modulus = 68.6e9
poisson_ratio = 0.3   # al.nu
[materials.aluminium.plasticity]
yield_stress = 100.0e6
hardening = "power"
hardening_c = 0.002
hardening_n = 10.0
integrator = "radial-return"

[materials.steel]
density = 7850.0
youngs_modulus = 206.0e9
poisson_ratio = 0.3   # steel.nu
[materials.steel.plasticity]
yield_stress = 250.0e6
hardening = "linear"
hardening_modulus = 1.0e9
integrator = "dp-matrix"

[[bodies]]
name = "block"
material = "aluminium"
spacing = 1.0e-3      # block.spacing
[bodies.shape]
type = "box"          # block.type
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.005]

[[bodies]]
name = "punch"        # punch.name
material = "steel"
spacing = 1.0e-3      # punch.spacing
velocity = [0.0, 0.0, -0.1]
[bodies.shape]
type = "box"
min = [0.003, 0.003, 0.005]
max = [0.007, 0.007, 0.010]

[[bodies]]
name = "pipe"
material = "aluminium"
spacing = 1.0e-3      # pipe.spacing
[bodies.shape]
type = "tube"
centre = [0.05, 0.005, 0.005]   # pipe.centre
axis = "y"
inner_radius = 0.003
outer_radius = 0.005
length = 0.01

[[bodies]]
name = "ball"
material = "steel"
spacing = 1.0e-3      # ball.spacing
rigid = true
[bodies.shape]
type = "sphere"
centre = [0.1, 0.005, 0.005]    # ball.centre
radius = 0.004

[[boundaries]]
type = "fixed"
body = "block"        # bc0.body
region = { min = [-1.0, -1.0, -1.0], max = [1.0, 1.0, 0.0005] }   # bc0.region

[[boundaries]]
type = "velocity"     # bc1.type
body = "pipe"
region = { min = [0.04, 0.0, 0.009], max = [0.06, 0.01, 0.01] }
velocity = [0.0, 0.0, -1.0]   # bc1.velocity
components = ["z"]            # bc1.components
ramp = { shape = "smooth", duration = 1.0e-5 }   # bc1.ramp

[[boundaries]]
type = "traction"
body = "block"        # bc2.body
region = { min = [0.0, 0.0, 0.0045], max = [0.002, 0.002, 0.005] }
traction = [0.0, 0.0, -1.0e6]
ramp = { shape = "linear", duration = 1.0e-5 }

[[symmetry]]
axis = "x"            # sym0.axis
position = 0.0        # sym0.position

[[probes]]
name = "P"            # probe0.name
point = [0.0045, 0.007, 0.0045]   # probe0.point

[[probes]]
name = "Q"            # probe1.name
point = [0.05, 0.005, 0.0095]
"#;

/// A valid 2D scene: a plate with a cantilever-mode initial velocity, a disc and a ring.
const BASE_2D: &str = r#"
name = "base2d"
dimension = 2
plane = "stress"      # plane

[run]
end_time = 0.1
output_interval = 0.01

[materials.rubber]
density = 1000.0
youngs_modulus = 2.0e6
poisson_ratio = 0.45

[[bodies]]
name = "plate"
material = "rubber"
spacing = 0.002
[bodies.shape]
type = "box"
min = [0.0, 0.0]
max = [0.2, 0.02, 0.0]      # plate.max: a third component is accepted and ignored in 2D
[bodies.initial_velocity]
type = "cantilever_mode"    # iv.type
amplitude = 0.001
clamp_x = 0.04
length = 0.16

[[bodies]]
name = "disc"
material = "rubber"
spacing = 0.002
velocity = [0.0, -1.0]      # disc.velocity
[bodies.shape]
type = "cylinder"
centre = [0.1, 0.05]
radius = 0.01               # disc.radius

[[bodies]]
name = "ring"
material = "rubber"
spacing = 0.001
[bodies.shape]
type = "tube"
centre = [0.3, 0.05]
inner_radius = 0.005        # ring.inner
outer_radius = 0.01         # ring.outer

[[boundaries]]
type = "fixed"
body = "plate"
region = { min = [-1.0, -1.0], max = [0.04, 1.0] }

[[boundaries]]
type = "velocity"
body = "ring"
region = { min = [0.28, 0.0], max = [0.32, 0.05] }
velocity = [0.0, 0.5]
components = ["y"]          # bc1.components

[[symmetry]]
axis = "y"                  # sym0.axis
position = 0.0

[[probes]]
name = "tip"
point = [0.199, 0.01]
"#;

/// `base` with the single occurrence of `from` replaced by `to`.
fn edit(base: &str, from: &str, to: &str) -> String {
    assert_eq!(base.matches(from).count(), 1, "edit target {from:?} must occur exactly once");
    base.replacen(from, to, 1)
}

fn parse(text: &str, file: &str) -> sphsolid::Result<scene::Scene> {
    scene::parse(text, Path::new(file))
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

#[test]
fn every_shipped_scene_loads() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .expect("scenes/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "expected the shipped scenes, found {files:?}");
    let mut names = std::collections::HashMap::new();
    for f in &files {
        let s = scene::load(f).unwrap_or_else(|e| panic!("{} does not validate: {e}", f.display()));
        assert_eq!(s.file, *f);
        // Output goes to out/<name>/: two shipped scenes must not share a name.
        if let Some(other) = names.insert(s.name.clone(), f.clone()) {
            panic!("{} and {} share the name {:?}", other.display(), f.display(), s.name);
        }
        for b in &s.bodies {
            assert!(!geometry::fill(&b.shape, b.spacing, s.dimension).is_empty());
        }
    }
}

#[test]
fn shipped_scenes_have_the_documented_content() {
    let punch = scene::load(&scenes_dir().join("punch_offset.toml")).unwrap();
    assert_eq!(punch.dimension, 3);
    assert_eq!(punch.material_names, vec!["aluminium".to_string()]);
    match &punch.materials[0] {
        Material::VonMises(v) => {
            assert_eq!(v.yield_stress, 100.0e6);
            assert_eq!(v.hardening, Hardening::Power { c: 0.002, n: 10.0 });
            assert_eq!(v.integrator, PlasticIntegrator::RadialReturn);
            assert_eq!(v.elastic.youngs_modulus, 68.6e9);
        }
        m => panic!("aluminium should be plastic: {m:?}"),
    }
    let block = &punch.bodies[0];
    let particles = geometry::fill(&block.shape, block.spacing, 3);
    assert_eq!(particles.len(), 20 * 20 * 10);
    assert_eq!(punch.boundaries.len(), 2);
    assert_eq!(punch.boundaries[0].kind, BoundaryKind::Fixed);
    // Bottom layer fixed; the 4 × 4 mm footprint is 8 × 8 particles of the top layer.
    assert_eq!(geometry::select(&particles, &punch.boundaries[0].region, 3).len(), 400);
    assert_eq!(geometry::select(&particles, &punch.boundaries[1].region, 3).len(), 64);
    assert_eq!(punch.boundaries[1].ramp, Ramp::None);
    assert_eq!(punch.contact.model, ContactModel::None);
    assert_eq!(punch.sph.artificial_viscosity.unwrap().alpha, 0.5);
    // Defaults.
    assert_eq!(punch.sph.skin, 0.1);
    assert_eq!(punch.run.max_steps, 100_000_000);
    assert_eq!(punch.run.dt, None);
    assert!(!punch.run.allow_unstable_dt);
    assert_eq!(punch.run.damping, 0.0);

    let cube = scene::load(&scenes_dir().join("uniaxial_cube_linear.toml")).unwrap();
    assert_eq!(cube.boundaries[0].kind, BoundaryKind::Velocity { velocity: [0.0, 0.0, -0.8], components: [false, false, true] });
    assert_eq!(cube.boundaries[0].ramp, Ramp::Smooth { duration: 5.0e-5 });
    assert_eq!(cube.symmetry.len(), 3);
    assert_eq!(cube.run.damping, 2.0e4);
    match &cube.materials[0] {
        Material::VonMises(v) => assert_eq!(v.hardening, Hardening::Linear { modulus: 6.86e9 }),
        m => panic!("{m:?}"),
    }
    let cube_particles = geometry::fill(&cube.bodies[0].shape, cube.bodies[0].spacing, 3);
    assert_eq!(geometry::select(&cube_particles, &cube.boundaries[0].region, 3).len(), 100);

    let plate = scene::load(&scenes_dir().join("oscillating_plate.toml")).unwrap();
    assert_eq!(plate.dimension, 2);
    assert_eq!(plate.plane, PlaneMode::Strain);
    assert!(matches!(plate.materials[0], Material::Elastic(_)));
    assert_eq!(plate.bodies[0].initial_velocity, InitialVelocity::CantileverMode { amplitude: 0.001, clamp_x: 0.0, length: 0.2 });
    assert_eq!(plate.contact.model, ContactModel::None);
    assert_eq!(plate.sph.kernel, KernelKind::CubicSpline);
    let plate_particles = geometry::fill(&plate.bodies[0].shape, plate.bodies[0].spacing, 2);
    assert_eq!(plate_particles.len(), 120 * 10);
    // The clamp x ∈ [−0.04, 0]: 20 columns of 10.
    assert_eq!(geometry::select(&plate_particles, &plate.boundaries[0].region, 2).len(), 200);
}

#[test]
fn the_bases_are_valid() {
    let s = parse(BASE_3D, "base3d.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.bodies.len(), 4);
    assert_eq!(s.material_names, vec!["aluminium".to_string(), "steel".to_string()]);
    assert_eq!(s.bodies[1].material, 1);
    assert_eq!(s.bodies[1].initial_velocity, InitialVelocity::Uniform([0.0, 0.0, -0.1]));
    assert!(s.bodies[3].rigid);
    assert!(matches!(s.bodies[2].shape, Shape::Tube { axis: 1, .. }));
    assert_eq!(s.boundaries[2].kind, BoundaryKind::Traction { traction: [0.0, 0.0, -1.0e6] });
    assert_eq!(s.boundaries[2].ramp, Ramp::Linear { duration: 1.0e-5 });
    assert_eq!(s.contact.model, ContactModel::Penalty);
    assert_eq!(s.plane, PlaneMode::Strain);
    match &s.materials[1] {
        Material::VonMises(v) => assert_eq!(v.integrator, PlasticIntegrator::DpMatrix),
        m => panic!("{m:?}"),
    }

    let s = parse(BASE_2D, "base2d.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.dimension, 2);
    assert_eq!(s.plane, PlaneMode::Stress);
    assert_eq!(s.bodies[0].shape, Shape::Box { min: [0.0; 3], max: [0.2, 0.02, 0.0] });
    assert_eq!(s.bodies[1].shape, Shape::Cylinder { centre: [0.1, 0.05, 0.0], axis: 2, radius: 0.01, length: 0.0 });
    assert_eq!(s.bodies[1].initial_velocity, InitialVelocity::Uniform([0.0, -1.0, 0.0]));
    assert_eq!(s.boundaries[1].kind, BoundaryKind::Velocity { velocity: [0.0, 0.5, 0.0], components: [false, true, false] });
    // Defaults of the omitted tables.
    assert_eq!(s.sph.kernel, KernelKind::CubicSpline);
    assert_eq!(s.sph.support_ratio, 2.4);
    assert!(s.sph.gradient_correction);
    assert_eq!(s.sph.artificial_viscosity, None);
    assert_eq!(s.contact.model, ContactModel::Penalty);
    assert_eq!(s.contact.stiffness, 1.0);
    assert_eq!(s.run.cfl, 0.3);
}

#[test]
fn defaults_and_lenient_forms() {
    // Integers where numbers are expected; a velocity boundary without `components` prescribes
    // all; an omitted ramp is none; an omitted integrator is radial return; aliases accepted.
    let text = edit(BASE_3D, "youngs_modulus = 68.6e9", "youngs_modulus = 68600000000");
    let text = edit(&text, "components = [\"z\"]            # bc1.components", "");
    let text = edit(&text, "ramp = { shape = \"smooth\", duration = 1.0e-5 }   # bc1.ramp", "");
    let text = edit(&text, "integrator = \"radial-return\"", "");
    let text = edit(&text, "integrator = \"dp-matrix\"", "integrator = \"dp_matrix\"");
    let s = parse(&text, "lenient.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.materials[0].elastic().youngs_modulus, 68.6e9);
    assert_eq!(s.boundaries[1].kind, BoundaryKind::Velocity { velocity: [0.0, 0.0, -1.0], components: [true, true, true] });
    assert_eq!(s.boundaries[1].ramp, Ramp::None);
    match (&s.materials[0], &s.materials[1]) {
        (Material::VonMises(a), Material::VonMises(b)) => {
            assert_eq!(a.integrator, PlasticIntegrator::RadialReturn);
            assert_eq!(b.integrator, PlasticIntegrator::DpMatrix);
        }
        m => panic!("{m:?}"),
    }
    // Rigid bodies may overlap each other.
    let text = edit(BASE_3D, "rigid = true", "rigid = true\nvelocity = [1.0, 0.0, 0.0]");
    let text = edit(&text, "[[boundaries]]\ntype = \"fixed\"", "[[bodies]]\nname = \"ball2\"\nmaterial = \"steel\"\nspacing = 1.0e-3\nrigid = true\nshape = { type = \"sphere\", centre = [0.101, 0.005, 0.005], radius = 0.004 }\n\n[[boundaries]]\ntype = \"fixed\"");
    parse(&text, "rigid_overlap.toml").unwrap_or_else(|e| panic!("{e}"));
    // A shape's `type` may come after its other keys.
    let text = edit(BASE_3D, BALL_SHAPE, "shape = { centre = [0.1, 0.005, 0.005], radius = 0.004, type = \"sphere\" }");
    let s = parse(&text, "type_last.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s, parse(BASE_3D, "type_last.toml").unwrap());
}

/// The ball's shape table in [`BASE_3D`] (for edits that rewrite it whole).
const BALL_SHAPE: &str = "[bodies.shape]\ntype = \"sphere\"\ncentre = [0.1, 0.005, 0.005]    # ball.centre\nradius = 0.004\n";

#[test]
fn unreadable_file_is_an_io_error_naming_the_path() {
    let path = Path::new("/nonexistent/dir/scene.toml");
    match scene::load(path) {
        Err(Error::Io { path: p, .. }) => assert_eq!(p, path),
        other => panic!("expected Error::Io, got {other:?}"),
    }
}

/// One bad input: a file name, the scene text, and substrings the message must contain
/// (besides the file name, which is always checked).
struct Case {
    file: &'static str,
    text: String,
    field: &'static str,
    expect: &'static [&'static str],
}

fn case(file: &'static str, text: String, field: &'static str, expect: &'static [&'static str]) -> Case {
    Case { file, text, field, expect }
}

fn cases() -> Vec<Case> {
    let b3 = BASE_3D;
    let b2 = BASE_2D;
    vec![
        // TOML and schema errors.
        case("syntax.toml", edit(b3, "name = \"base3d\"", "name = \"base3d"), "(TOML syntax)", &["not valid TOML", "line 2"]),
        case(
            "duplicate_material.toml",
            edit(b3, "[materials.steel]\n", "[materials.aluminium]\n"),
            "(TOML syntax)",
            &["duplicate", "aluminium"],
        ),
        case(
            "missing_spacing.toml",
            edit(b3, "spacing = 1.0e-3      # block.spacing", ""),
            "bodies[0].spacing",
            &["required key is missing", "in the table at line 47"],
        ),
        case(
            "missing_run.toml",
            edit(b3, "[run]\nend_time = 1.0e-4\noutput_interval = 1.0e-5\ncfl = 0.3          # run.cfl\nmax_steps = 1000000\n", ""),
            "run",
            &["required key is missing"],
        ),
        case(
            "missing_yield.toml",
            edit(b3, "yield_stress = 250.0e6", ""),
            "materials.steel.plasticity.yield_stress",
            &["required key is missing"],
        ),
        case(
            "unknown_body_key.toml",
            edit(b3, "spacing = 1.0e-3      # pipe.spacing", "spacing = 1.0e-3\nspacng = 1.0e-3"),
            "bodies[2].spacng",
            &["unknown key `spacng`", "allowed keys", "`spacing`", "`material`", "line"],
        ),
        case(
            "unknown_top_key.toml",
            edit(b3, "dimension = 3", "dimension = 3\ndimensions = 3"),
            "dimensions",
            &["unknown key", "`dimension`"],
        ),
        case(
            "unknown_material_key.toml",
            edit(b3, "poisson_ratio = 0.3   # al.nu", "poison_ratio = 0.3"),
            "materials.aluminium.poison_ratio",
            &["unknown key", "`poisson_ratio`"],
        ),
        case(
            "unknown_plasticity_key.toml",
            edit(b3, "hardening_modulus = 1.0e9", "hardening_modulus = 1.0e9\nhardening_k = 1.0"),
            "materials.steel.plasticity.hardening_k",
            &["unknown key", "`hardening_modulus`"],
        ),
        case(
            "unknown_region_key.toml",
            edit(b3, "max = [1.0, 1.0, 0.0005] }   # bc0.region", "max = [1.0, 1.0, 0.0005], mid = 1.0 }"),
            "boundaries[0].region.mid",
            &["unknown key", "`min`", "`max`"],
        ),
        case(
            "unknown_shape_key.toml",
            edit(b3, "radius = 0.004", "radius = 0.004\ndiameter = 0.008"),
            "bodies[3].shape.diameter",
            &["unknown key `diameter`", "type = \"sphere\"", "allowed keys: `type`, `centre`, `radius`"],
        ),
        case("dimension_type.toml", edit(b3, "dimension = 3", "dimension = \"3\""), "dimension", &["invalid type", "integer"]),
        case(
            "spacing_type.toml",
            edit(b3, "spacing = 1.0e-3      # ball.spacing", "spacing = \"1 mm\""),
            "bodies[3].spacing",
            &["invalid type", "number"],
        ),
        case(
            "vector_element_type.toml",
            edit(b3, "min = [0.003, 0.003, 0.005]", "min = [0.003, \"a\", 0.005]"),
            "bodies[1].shape.min[1]",
            &["invalid type", "number"],
        ),
        case("bool_type.toml", edit(b3, "rigid = true", "rigid = 1"), "bodies[3].rigid", &["invalid type", "boolean"]),
        // Top level.
        case("dimension.toml", edit(b3, "dimension = 3", "dimension = 4"), "dimension", &["got 4", "must be 2 or 3"]),
        case("name_empty.toml", edit(b3, "name = \"base3d\"", "name = \"\""), "name", &["non-empty"]),
        case("plane_3d.toml", edit(b3, "dimension = 3", "dimension = 3\nplane = \"strain\""), "plane", &["2D scenes only"]),
        case(
            "plane_name.toml",
            edit(b2, "plane = \"stress\"      # plane", "plane = \"stres\""),
            "plane",
            &["`stres`", "allowed values: `strain` or `stress`"],
        ),
        // Run control.
        case("end_time.toml", edit(b3, "end_time = 1.0e-4", "end_time = 0.0"), "run.end_time", &["got 0", "> 0"]),
        case(
            "output_interval.toml",
            edit(b3, "output_interval = 1.0e-5", "output_interval = -1.0e-5"),
            "run.output_interval",
            &["got -1e-5", "> 0"],
        ),
        case("cfl_high.toml", edit(b3, "cfl = 0.3          # run.cfl", "cfl = 1.5"), "run.cfl", &["got 1.5", "(0, 1]"]),
        case("cfl_zero.toml", edit(b3, "cfl = 0.3          # run.cfl", "cfl = 0.0"), "run.cfl", &["got 0", "(0, 1]"]),
        case("cfl_nan.toml", edit(b3, "cfl = 0.3          # run.cfl", "cfl = nan"), "run.cfl", &["got NaN", "(0, 1]"]),
        case("dt.toml", edit(b3, "cfl = 0.3          # run.cfl", "dt = 0.0"), "run.dt", &["got 0", "> 0"]),
        case("damping.toml", edit(b3, "cfl = 0.3          # run.cfl", "damping = -1.0"), "run.damping", &["got -1", ">= 0"]),
        case("max_steps.toml", edit(b3, "max_steps = 1000000", "max_steps = 0"), "run.max_steps", &["got 0", ">= 1"]),
        // Stability bounds (docs/theory.md (15.4)–(15.9)): zero, negative, NaN, beyond 1.
        case(
            "stab_balance_zero.toml",
            format!("{b3}\n[stability]\nenergy_balance = 0.0\n"),
            "stability.energy_balance",
            &["got 0", "(0, 1]"],
        ),
        case(
            "stab_balance_nan.toml",
            format!("{b3}\n[stability]\nenergy_balance = nan\n"),
            "stability.energy_balance",
            &["got NaN", "(0, 1]"],
        ),
        case(
            "stab_negative.toml",
            format!("{b3}\n[stability]\nnegative_energy = -0.1\n"),
            "stability.negative_energy",
            &["got -0.1", "(0, 1]"],
        ),
        case("stab_speed.toml", format!("{b3}\n[stability]\nspeed_factor = 0.0\n"), "stability.speed_factor", &["got 0", "> 0"]),
        case(
            "stab_rho_min.toml",
            format!("{b2}\n[stability]\nmin_density_ratio = 1.0\n"),
            "stability.min_density_ratio",
            &["got 1", "(0, 1)"],
        ),
        case(
            "stab_rho_max.toml",
            format!("{b3}\n[stability]\nmax_density_ratio = 0.9\n"),
            "stability.max_density_ratio",
            &["got 0.9", "(1, inf)"],
        ),
        case(
            "stab_clump_distance.toml",
            format!("{b3}\n[stability]\nclump_distance = 1.5\n"),
            "stability.clump_distance",
            &["got 1.5", "(0, 1]"],
        ),
        case(
            "stab_clump_fraction.toml",
            format!("{b2}\n[stability]\nclump_fraction = 2.0\n"),
            "stability.clump_fraction",
            &["got 2", "(0, 1]"],
        ),
        case(
            "stab_unknown.toml",
            format!("{b3}\n[stability]\nenergy_balanse = 0.1\n"),
            "stability.energy_balanse",
            &["unknown key", "energy_balance"],
        ),
        // SPH settings.
        case("support_low.toml", edit(b3, "support_ratio = 2.4", "support_ratio = 1.0"), "sph.support_ratio", &["got 1", "[1.2, 4]"]),
        case("support_high.toml", edit(b3, "support_ratio = 2.4", "support_ratio = 4.5"), "sph.support_ratio", &["got 4.5", "[1.2, 4]"]),
        case("skin.toml", edit(b3, "skin = 0.1", "skin = 1.5"), "sph.skin", &["got 1.5", "[0, 1]"]),
        case("av_alpha.toml", edit(b3, "alpha = 0.5", "alpha = -0.5"), "sph.artificial_viscosity.alpha", &["got -0.5", ">= 0"]),
        case("av_beta.toml", edit(b3, "beta = 0.0", "beta = -2.0"), "sph.artificial_viscosity.beta", &["got -2", ">= 0"]),
        case("as_epsilon.toml", edit(b3, "epsilon = 0.3", "epsilon = 1.5"), "sph.artificial_stress.epsilon", &["got 1.5", "[0, 1]"]),
        case("as_exponent.toml", edit(b3, "exponent = 4.0", "exponent = 0.0"), "sph.artificial_stress.exponent", &["got 0", "> 0"]),
        case(
            "kernel.toml",
            edit(b3, "kernel = \"cubic_spline\"", "kernel = \"gaussian\""),
            "sph.kernel",
            &["`gaussian`", "allowed values: `cubic_spline` or `wendland_c2`"],
        ),
        case(
            "formulation.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nformulation = \"eulerian\""),
            "sph.formulation",
            &["`eulerian`", "allowed values: `updated_lagrangian` or `total_lagrangian`"],
        ),
        case(
            "hourglass_without_tl.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nhourglass_control = 1.0"),
            "sph.hourglass_control",
            &["got 1", "total_lagrangian"],
        ),
        case(
            "hourglass_tangent_without_tl.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nhourglass_scaling = \"tangent\""),
            "sph.hourglass_scaling",
            &["tangent", "total_lagrangian"],
        ),
        case(
            "hourglass_scaling_value.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nhourglass_scaling = \"plastic\""),
            "sph.hourglass_scaling",
            &["`plastic`", "`elastic` or `tangent`"],
        ),
        case(
            "density_rate_value.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\ndensity_rate = \"summation\""),
            "sph.density_rate",
            &["`summation`", "`continuity` or `strain_rate`"],
        ),
        case(
            "smoothing_weight.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nstress_smoothing = { weight = 0.0 }"),
            "sph.stress_smoothing.weight",
            &["got 0", "(0, 1]"],
        ),
        case(
            "smoothing_interval.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nstress_smoothing = { weight = 0.5, interval = 0 }"),
            "sph.stress_smoothing.interval",
            &["got 0", ">= 1"],
        ),
        case(
            "ul_hourglass_alpha.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nul_hourglass = { alpha = 0.0 }"),
            "sph.ul_hourglass.alpha",
            &["got 0", "(0, 100]"],
        ),
        case(
            "ul_hourglass_with_tl.toml",
            edit(
                &edit(b3, "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4.0\n", ""),
                "skin = 0.1",
                "skin = 0.1\nformulation = \"total_lagrangian\"\nul_hourglass = { alpha = 1.0 }",
            ),
            "sph.ul_hourglass",
            &["updated-Lagrangian", "remove it"],
        ),
        case(
            "nonlocal_weight_zero.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nnonlocal_plasticity = { weight = 0.0 }"),
            "sph.nonlocal_plasticity.weight",
            &["got 0", "(0, 1]"],
        ),
        case(
            "nonlocal_weight_high.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nnonlocal_plasticity = { weight = 1.5 }"),
            "sph.nonlocal_plasticity.weight",
            &["got 1.5", "(0, 1]"],
        ),
        case(
            "nonlocal_dp_matrix.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nnonlocal_plasticity = { weight = 1.0 }"),
            "materials.steel.plasticity.integrator",
            &["radial-return", "nonlocal_plasticity"],
        ),
        case(
            "nonlocal_with_tl.toml",
            edit(
                &edit(b3, "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4.0\n", ""),
                "skin = 0.1",
                "skin = 0.1\nformulation = \"total_lagrangian\"\nnonlocal_plasticity = { weight = 1.0 }",
            ),
            "sph.nonlocal_plasticity",
            &["updated-Lagrangian", "remove it"],
        ),
        case(
            "hourglass_range.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nhourglass_control = -1.0"),
            "sph.hourglass_control",
            &["got -1", "[0, 100]"],
        ),
        case(
            "tl_artificial_stress.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nformulation = \"total_lagrangian\""),
            "sph.artificial_stress",
            &["tensile", "remove it"],
        ),
        case(
            "tl_uncorrected.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nformulation = \"total_lagrangian\"\ngradient_correction = false"),
            "sph.gradient_correction",
            &["must be true", "total_lagrangian"],
        ),
        case(
            "tl_rigid.toml",
            edit(
                &edit(b3, "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4.0\n", ""),
                "skin = 0.1",
                "skin = 0.1\nformulation = \"total_lagrangian\"",
            ),
            "bodies[3].rigid",
            &["rigid body", "updated_lagrangian"],
        ),
        case(
            "reorder_value.toml",
            edit(b3, "skin = 0.1", "skin = 0.1\nreorder = \"sometimes\""),
            "sph.reorder",
            &["unknown value `sometimes`", "allowed values: `auto`, `off`, `always`"],
        ),
        case(
            "tl_reorder_always.toml",
            edit(
                &edit(b3, "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4.0\n", ""),
                "skin = 0.1",
                "skin = 0.1\nformulation = \"total_lagrangian\"\nreorder = \"always\"",
            ),
            "sph.reorder",
            &["got \"always\"", "never re-sorts", "\"auto\" or \"off\""],
        ),
        case(
            "tl_contact.toml",
            edit(b2, "[materials.rubber]", "[sph]\nformulation = \"total_lagrangian\"\n\n[materials.rubber]"),
            "contact.model",
            &["must be \"none\"", "total_lagrangian"],
        ),
        // Contact.
        case(
            "contact_model.toml",
            edit(b3, "model = \"penalty\"", "model = \"glue\""),
            "contact.model",
            &["`glue`", "allowed values: `penalty`, `sph`, `none`"],
        ),
        case("contact_stiffness.toml", edit(b3, "stiffness = 1.0", "stiffness = 0.0"), "contact.stiffness", &["got 0", "> 0"]),
        // Materials.
        case(
            "nu_half.toml",
            edit(b3, "poisson_ratio = 0.3   # al.nu", "poisson_ratio = 0.5"),
            "materials.aluminium.poisson_ratio",
            &["got 0.5", "(-1, 0.5)"],
        ),
        case(
            "nu_minus_one.toml",
            edit(b3, "poisson_ratio = 0.3   # steel.nu", "poisson_ratio = -1.0"),
            "materials.steel.poisson_ratio",
            &["got -1", "(-1, 0.5)"],
        ),
        case(
            "youngs.toml",
            edit(b3, "youngs_modulus = 68.6e9", "youngs_modulus = 0.0"),
            "materials.aluminium.youngs_modulus",
            &["got 0", "> 0"],
        ),
        case("density.toml", edit(b3, "density = 7850.0", "density = -7850.0"), "materials.steel.density", &["got -7850", "> 0"]),
        case(
            "yield.toml",
            edit(b3, "yield_stress = 100.0e6", "yield_stress = 0.0"),
            "materials.aluminium.plasticity.yield_stress",
            &["got 0", "> 0"],
        ),
        case(
            "hardening_c.toml",
            edit(b3, "hardening_c = 0.002", "hardening_c = 0.0"),
            "materials.aluminium.plasticity.hardening_c",
            &["got 0", "> 0"],
        ),
        case(
            "hardening_n.toml",
            edit(b3, "hardening_n = 10.0", "hardening_n = 0.5"),
            "materials.aluminium.plasticity.hardening_n",
            &["got 0.5", ">= 1"],
        ),
        case(
            "softening.toml",
            edit(b3, "hardening_modulus = 1.0e9", "hardening_modulus = -1.0e9"),
            "materials.steel.plasticity.hardening_modulus",
            &["got -1e9", ">= 0", "softening is not supported"],
        ),
        case(
            "hardening_law.toml",
            edit(b3, "hardening = \"linear\"", "hardening = \"kinematic\""),
            "materials.steel.plasticity.hardening",
            &["`kinematic`", "allowed values: `power`, `linear`, `perfect`"],
        ),
        case(
            "integrator.toml",
            edit(b3, "integrator = \"dp-matrix\"", "integrator = \"euler\""),
            "materials.steel.plasticity.integrator",
            &["`euler`", "allowed values: `radial-return`, `radial_return`, `dp-matrix`, `dp_matrix`"],
        ),
        case(
            "failure_zero.toml",
            edit(b3, "integrator = \"radial-return\"", "integrator = \"radial-return\"\nfailure_strain = 0.0"),
            "materials.aluminium.plasticity.failure_strain",
            &["got 0", "> 0"],
        ),
        case(
            "failure_nan.toml",
            edit(b3, "integrator = \"radial-return\"", "integrator = \"radial-return\"\nfailure_strain = nan"),
            "materials.aluminium.plasticity.failure_strain",
            &["got NaN", "> 0"],
        ),
        case(
            "power_needs_n.toml",
            edit(b3, "hardening_n = 10.0", ""),
            "materials.aluminium.plasticity.hardening_n",
            &["required key is missing", "hardening = \"power\" needs hardening_c and hardening_n"],
        ),
        case(
            "linear_needs_modulus.toml",
            edit(b3, "hardening_modulus = 1.0e9", ""),
            "materials.steel.plasticity.hardening_modulus",
            &["required key is missing", "hardening = \"linear\" needs hardening_modulus"],
        ),
        case(
            "power_with_modulus.toml",
            edit(b3, "hardening_n = 10.0", "hardening_n = 10.0\nhardening_modulus = 1.0e9"),
            "materials.aluminium.plasticity.hardening_modulus",
            &["not allowed", "\"linear\""],
        ),
        case(
            "perfect_with_c.toml",
            edit(b3, "hardening = \"linear\"\nhardening_modulus = 1.0e9", "hardening = \"perfect\"\nhardening_c = 0.002"),
            "materials.steel.plasticity.hardening_c",
            &["not allowed", "\"perfect\" takes no hardening parameters"],
        ),
        // Bodies.
        case(
            "unknown_material.toml",
            edit(b3, "material = \"steel\"\nspacing = 1.0e-3      # punch.spacing", "material = \"stel\"\nspacing = 1.0e-3"),
            "bodies[1].material",
            &["no material named \"stel\"", "known materials: \"aluminium\", \"steel\""],
        ),
        case(
            "duplicate_body.toml",
            edit(b3, "name = \"punch\"        # punch.name", "name = \"block\""),
            "bodies[1].name",
            &["duplicate body name \"block\"", "bodies[0]"],
        ),
        case("no_bodies.toml", no_bodies(), "bodies", &["no body"]),
        case(
            "spacing_zero.toml",
            edit(b3, "spacing = 1.0e-3      # block.spacing", "spacing = 0.0"),
            "bodies[0].spacing",
            &["got 0", "> 0"],
        ),
        case(
            "spacing_tiny.toml",
            edit(b3, "spacing = 1.0e-3      # block.spacing", "spacing = 1.0e-7"),
            "bodies[0].spacing",
            &["particles", "limit", "unit"],
        ),
        case(
            "shape_type.toml",
            edit(b3, "type = \"box\"          # block.type", "type = \"cone\""),
            "bodies[0].shape.type",
            &["`cone`", "allowed values: `box`, `cylinder`, `tube`, `sphere`"],
        ),
        case(
            "box_min_max.toml",
            edit(b3, "max = [0.01, 0.01, 0.005]", "max = [0.01, 0.01, -0.005]"),
            "bodies[0].shape.max",
            &["max[2]", "min < max"],
        ),
        case(
            "box_not_whole.toml",
            edit(b3, "max = [0.01, 0.01, 0.005]", "max = [0.0105, 0.01, 0.005]"),
            "bodies[0].shape.max",
            &["along x", "10.5 spacings", "whole number of spacings"],
        ),
        case(
            "box_2_components_3d.toml",
            edit(b3, "max = [0.01, 0.01, 0.005]", "max = [0.01, 0.01]"),
            "bodies[0].shape.max",
            &["2 components", "3D", "3 components"],
        ),
        case(
            "box_missing_max.toml",
            edit(b3, "max = [0.01, 0.01, 0.005]", ""),
            "bodies[0].shape.max",
            &["required key is missing", "type = \"box\""],
        ),
        case(
            "box_with_radius.toml",
            edit(b3, "max = [0.01, 0.01, 0.005]", "max = [0.01, 0.01, 0.005]\nradius = 0.01"),
            "bodies[0].shape.radius",
            &["unknown key `radius`", "type = \"box\"", "allowed keys: `type`, `min`, `max`"],
        ),
        case("sphere_radius.toml", edit(b3, "radius = 0.004", "radius = 0.0"), "bodies[3].shape.radius", &["got 0", "> 0"]),
        case(
            "tube_inner_outer.toml",
            edit(b3, "inner_radius = 0.003", "inner_radius = 0.006"),
            "bodies[2].shape.outer_radius",
            &["inner < outer", "0.006"],
        ),
        case("tube_axis.toml", edit(b3, "axis = \"y\"", "axis = \"w\""), "bodies[2].shape.axis", &["`w`", "allowed values: `x`, `y`, `z`"]),
        case("tube_length.toml", edit(b3, "length = 0.01", "length = 0.0105"), "bodies[2].shape.length", &["whole number of spacings"]),
        case(
            "tube_empty.toml",
            edit(b3, "inner_radius = 0.003\nouter_radius = 0.005", "inner_radius = 0.00105\nouter_radius = 0.0011"),
            "bodies[2].shape",
            &["\"pipe\" is empty", "no particle"],
        ),
        case(
            "sphere_too_coarse.toml",
            edit(b3, "radius = 0.004", "radius = 0.0004"),
            "bodies[3].spacing",
            &["\"ball\"", "volume", "smaller spacing"],
        ),
        case(
            "velocity_and_initial.toml",
            edit(
                b2,
                "velocity = [0.0, -1.0]      # disc.velocity",
                "velocity = [0.0, -1.0]\ninitial_velocity = { type = \"cantilever_mode\", amplitude = 1.0, clamp_x = 0.0, length = 0.1 }",
            ),
            "bodies[1].initial_velocity",
            &["not both"],
        ),
        case(
            "initial_velocity_type.toml",
            edit(b2, "type = \"cantilever_mode\"    # iv.type", "type = \"mode1\""),
            "bodies[0].initial_velocity.type",
            &["`mode1`", "allowed values: `cantilever_mode`"],
        ),
        case(
            "initial_velocity_length.toml",
            edit(b2, "length = 0.16", "length = -0.16"),
            "bodies[0].initial_velocity.length",
            &["got -0.16", "> 0"],
        ),
        case(
            "velocity_z_2d.toml",
            edit(b2, "velocity = [0.0, -1.0]      # disc.velocity", "velocity = [0.0, -1.0, 3.0]"),
            "bodies[1].velocity",
            &["z component", "2D", "must be 0"],
        ),
        case(
            "vector_4_2d.toml",
            edit(b2, "max = [0.2, 0.02, 0.0]", "max = [0.2, 0.02, 0.0, 1.0]"),
            "bodies[0].shape.max",
            &["4 components", "2D", "2 components"],
        ),
        case(
            "cylinder_axis_2d.toml",
            edit(b2, "radius = 0.01               # disc.radius", "radius = 0.01\naxis = \"z\""),
            "bodies[1].shape.axis",
            &["not used", "2D", "disc", "allowed keys: type, centre, radius"],
        ),
        // Shape tables whatever the key order, and a shape that is not a table.
        case(
            "shape_type_last.toml",
            edit(b3, BALL_SHAPE, "shape = { centre = [0.1, \"a\", 0.005], radius = 0.004, type = \"sphere\" }\n"),
            "bodies[3].shape.centre[1]",
            &["invalid type", "expected a number", "type = \"sphere\"", "in the table at line 83"],
        ),
        case("shape_no_type.toml", edit(b3, "type = \"sphere\"\n", ""), "bodies[3].shape.type", &["required key is missing"]),
        case("shape_not_table.toml", edit(b3, BALL_SHAPE, "shape = 5\n"), "bodies[3].shape", &["invalid type", "expected a table"]),
        // Overlaps.
        case(
            "overlap_2d.toml",
            edit(b2, "centre = [0.1, 0.05]", "centre = [0.1, 0.02]"),
            "bodies[1].shape",
            &["\"disc\" overlaps body \"plate\"", "inside the other's cell"],
        ),
        case(
            "overlap_buried_2d.toml",
            edit(b2, "centre = [0.3, 0.05]", "centre = [0.1009, 0.0109]"),
            "bodies[2].shape",
            &["\"ring\" overlaps body \"plate\"", "within half the coarser spacing", "inside the other's cell"],
        ),
        case(
            "overlap_deformable.toml",
            edit(b3, "centre = [0.05, 0.005, 0.005]   # pipe.centre", "centre = [0.008, 0.005, 0.005]"),
            "bodies[2].shape",
            &["\"pipe\" overlaps body \"block\"", "inside the other's cell"],
        ),
        case(
            "overlap_rigid.toml",
            edit(b3, "centre = [0.1, 0.005, 0.005]    # ball.centre", "centre = [0.005, 0.005, 0.003]"),
            "bodies[3].shape",
            &["\"ball\" overlaps body \"block\"", "touching is fine"],
        ),
        case(
            "overlap_buried.toml",
            edit(b3, "spacing = 1.0e-3      # ball.spacing\nrigid = true", "spacing = 1.0e-4")
                .replace("centre = [0.1, 0.005, 0.005]    # ball.centre", "centre = [0.0045, 0.0045, 0.0025]")
                .replace("radius = 0.004", "radius = 0.001")
                // Past the neighbour bound (a body 10× finer than h's), to reach the overlap.
                .replace("skin = 0.1\n", "skin = 0.1\nmax_neighbours = 100000\n"),
            "bodies[3].shape",
            &["\"ball\" overlaps body \"block\"", "within half the coarser spacing", "inside the other's cell"],
        ),
        // Boundaries.
        case(
            "boundary_body.toml",
            edit(b3, "body = \"block\"        # bc0.body", "body = \"blok\""),
            "boundaries[0].body",
            &["no body named \"blok\"", "known bodies: \"block\", \"punch\", \"pipe\", \"ball\""],
        ),
        case("boundary_rigid.toml", edit(b3, "body = \"block\"        # bc2.body", "body = \"ball\""), "boundaries[2].body", &["rigid"]),
        case(
            "boundary_type.toml",
            edit(b3, "type = \"velocity\"     # bc1.type", "type = \"suction\""),
            "boundaries[1].type",
            &["`suction`", "allowed values: `fixed`, `velocity`, `traction`, `pressure`"],
        ),
        case(
            "ramp_shape.toml",
            edit(b3, "ramp = { shape = \"smooth\", duration = 1.0e-5 }   # bc1.ramp", "ramp = { shape = \"cubic\", duration = 1.0e-5 }"),
            "boundaries[1].ramp.shape",
            &["`cubic`", "allowed values: `none`, `linear`, `smooth`"],
        ),
        case(
            "ramp_duration.toml",
            edit(b3, "ramp = { shape = \"smooth\", duration = 1.0e-5 }   # bc1.ramp", "ramp = { shape = \"smooth\", duration = 0.0 }"),
            "boundaries[1].ramp.duration",
            &["got 0", "> 0"],
        ),
        case(
            "ramp_no_duration.toml",
            edit(b3, "ramp = { shape = \"smooth\", duration = 1.0e-5 }   # bc1.ramp", "ramp = { shape = \"linear\" }"),
            "boundaries[1].ramp.duration",
            &["required key is missing"],
        ),
        case(
            "velocity_missing.toml",
            edit(b3, "velocity = [0.0, 0.0, -1.0]   # bc1.velocity", ""),
            "boundaries[1].velocity",
            &["required key is missing"],
        ),
        case(
            "fixed_with_velocity.toml",
            edit(b3, "body = \"block\"        # bc0.body", "body = \"block\"\nvelocity = [0.0, 0.0, 1.0]"),
            "boundaries[0].velocity",
            &["not allowed", "\"fixed\""],
        ),
        case(
            "components_empty.toml",
            edit(b3, "components = [\"z\"]            # bc1.components", "components = []"),
            "boundaries[1].components",
            &["empty", "\"x\", \"y\", \"z\""],
        ),
        case(
            "components_twice.toml",
            edit(b3, "components = [\"z\"]            # bc1.components", "components = [\"z\", \"z\"]"),
            "boundaries[1].components[1]",
            &["twice"],
        ),
        case(
            "components_z_2d.toml",
            edit(b2, "components = [\"y\"]          # bc1.components", "components = [\"z\"]"),
            "boundaries[1].components[0]",
            &["\"z\"", "must be one of \"x\", \"y\""],
        ),
        case(
            "components_unprescribed_value.toml",
            edit(b3, "velocity = [0.0, 0.0, -1.0]   # bc1.velocity", "velocity = [0.5, 0.0, -1.0]"),
            "boundaries[1].velocity",
            &["velocity[0] = 0.5", "not prescribed", "components = [\"z\"]"],
        ),
        case(
            "quoted_material_name.toml",
            edit(b3, "[materials.steel]\n", "[materials.\"mild steel\"]\n")
                .replace("[materials.steel.plasticity]", "[materials.\"mild steel\".plasticity]")
                .replace("poisson_ratio = 0.3   # steel.nu", "poisson_ratio = 0.7")
                .replace("material = \"steel\"", "material = \"mild steel\""),
            "materials.\"mild steel\".poisson_ratio",
            &["got 0.7", "(-1, 0.5)"],
        ),
        case(
            "quoted_material_key.toml",
            edit(b3, "[materials.steel]\n", "[materials.\"mild steel\"]\n")
                .replace("[materials.steel.plasticity]", "[materials.\"mild steel\".plasticity]")
                .replace("poisson_ratio = 0.3   # steel.nu", "poisson = 0.3"),
            "materials.\"mild steel\".poisson",
            &["unknown key `poisson`"],
        ),
        case(
            "region_empty.toml",
            edit(b3, "max = [1.0, 1.0, 0.0005] }   # bc0.region", "max = [1.0, 1.0, 0.0004] }"),
            "boundaries[0].region",
            &["selects no particle of body \"block\"", "span"],
        ),
        case(
            "region_min_max.toml",
            edit(b3, "max = [1.0, 1.0, 0.0005] }   # bc0.region", "max = [1.0, -2.0, 0.0005] }"),
            "boundaries[0].region.max",
            &["max[1]", "min < max"],
        ),
        case(
            "boundary_conflict.toml",
            edit(b3, "type = \"velocity\"     # bc1.type\nbody = \"pipe\"", "type = \"fixed\"\nbody = \"block\"")
                .replace("velocity = [0.0, 0.0, -1.0]   # bc1.velocity\n", "")
                .replace("components = [\"z\"]            # bc1.components\n", "")
                .replace("ramp = { shape = \"smooth\", duration = 1.0e-5 }   # bc1.ramp\n", "")
                .replace(
                    "region = { min = [0.04, 0.0, 0.009], max = [0.06, 0.01, 0.01] }",
                    "region = { min = [0.0, 0.0, 0.0], max = [0.002, 0.002, 0.002] }",
                ),
            "boundaries[1].region",
            &["boundaries[0] prescribes already"],
        ),
        // Symmetry.
        case(
            "symmetry_axis.toml",
            edit(b3, "axis = \"x\"            # sym0.axis", "axis = \"r\""),
            "symmetry[0].axis",
            &["`r`", "allowed values: `x`, `y`, `z`"],
        ),
        case(
            "symmetry_z_2d.toml",
            edit(b2, "axis = \"y\"                  # sym0.axis", "axis = \"z\""),
            "symmetry[0].axis",
            &["\"z\"", "must be one of \"x\", \"y\""],
        ),
        case(
            "symmetry_cuts.toml",
            edit(b3, "position = 0.0        # sym0.position", "position = 0.005"),
            "symmetry[0].position",
            &["cuts the model", "\"block\""],
        ),
        case(
            "symmetry_far.toml",
            edit(b3, "position = 0.0        # sym0.position", "position = -0.5"),
            "symmetry[0].position",
            &["no effect", "kernel support"],
        ),
        case(
            "symmetry_duplicate.toml",
            edit(b3, "[[probes]]\nname = \"P\"", "[[symmetry]]\naxis = \"x\"\nposition = 0.0\n\n[[probes]]\nname = \"P\""),
            "symmetry[1]",
            &["same plane", "symmetry[0]"],
        ),
        // Probes.
        case(
            "probe_outside.toml",
            edit(b3, "point = [0.0045, 0.007, 0.0045]   # probe0.point", "point = [1.0, 1.0, 1.0]"),
            "probes[0].point",
            &["outside every body", "\"block\""],
        ),
        case(
            "probe_duplicate.toml",
            edit(b3, "name = \"Q\"            # probe1.name", "name = \"P\""),
            "probes[1].name",
            &["duplicate probe name \"P\"", "probes[0]"],
        ),
        case(
            "probe_2_components_3d.toml",
            edit(b3, "point = [0.0045, 0.007, 0.0045]   # probe0.point", "point = [0.0045, 0.007]"),
            "probes[0].point",
            &["3 components"],
        ),
    ]
}

/// A scene with an empty `bodies` array.
fn no_bodies() -> String {
    r#"
name = "empty"
dimension = 3
bodies = []
[run]
end_time = 1.0
output_interval = 0.1
[materials.steel]
density = 7850.0
youngs_modulus = 206.0e9
poisson_ratio = 0.3
"#
    .to_string()
}

#[test]
fn bad_inputs_are_refused_with_field_named_messages() {
    let mut failures = Vec::new();
    let cases = cases();
    for c in &cases {
        let dir = "scenes_bad";
        let path = format!("{dir}/{}", c.file);
        match parse(&c.text, &path) {
            Ok(_) => failures.push(format!("{}: accepted, expected an error on `{}`", c.file, c.field)),
            Err(e @ Error::Scene { .. }) => {
                let Error::Scene { file, field, message } = &e else { unreachable!() };
                let shown = e.to_string();
                let mut problems = Vec::new();
                if file != Path::new(&path) {
                    problems.push(format!("file {file:?}"));
                }
                if !shown.contains(c.file) {
                    problems.push("message lacks the file name".to_string());
                }
                if field != c.field {
                    problems.push(format!("field `{field}`, expected `{}`", c.field));
                }
                if !shown.contains(&format!("`{}`", c.field)) {
                    problems.push("message lacks the field".to_string());
                }
                for s in c.expect {
                    if !message.contains(s) {
                        problems.push(format!("message lacks {s:?}"));
                    }
                }
                if !problems.is_empty() {
                    failures.push(format!("{}: {}\n    got: {shown}", c.file, problems.join("; ")));
                }
            }
            Err(e) => failures.push(format!("{}: not a scene error: {e:?}", c.file)),
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

/// Prints every bad-input message (run with `--nocapture` to review the wording).
#[test]
fn print_messages() {
    for c in cases() {
        if let Err(e) = parse(&c.text, &format!("scenes_bad/{}", c.file)) {
            println!("{e}");
        }
    }
}

/// The annotated example at the top of `scenes/README.md` is itself a valid scene.
#[test]
fn readme_example_validates() {
    let readme = std::fs::read_to_string(scenes_dir().join("README.md")).unwrap();
    let start = readme.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let end = start + readme[start..].find("```").unwrap();
    let s = parse(&readme[start..end], "README.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "punch_offset");
    assert_eq!(s.contact.model, ContactModel::Penalty);
    assert_eq!(s.bodies[0].shape, Shape::Box { min: [0.0; 3], max: [0.01, 0.01, 0.005] });
}

/// Bad fixtures on disk: `load` names the path it was given.
#[test]
fn bad_fixture_files_name_their_path() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("scenes_bad");
    let expect: [(&str, &str, &[&str]); 3] = [
        ("poisson_half.toml", "materials.steel.poisson_ratio", &["got 0.5", "(-1, 0.5)"]),
        ("reorder_value.toml", "sph.reorder", &["unknown value `sometimes`", "allowed values: `auto`, `off`, `always`"]),
        ("unknown_key.toml", "bodies[1].shape.raduis", &["unknown key `raduis`", "`radius`", "line 24"]),
    ];
    for (name, field, parts) in expect {
        let path = dir.join(name);
        let err = scene::load(&path).expect_err(name);
        let shown = err.to_string();
        match &err {
            Error::Scene { file, field: f, message } => {
                assert_eq!(file, &path);
                assert_eq!(f, field, "{shown}");
                assert!(shown.contains(&path.display().to_string()), "{shown}");
                for p in parts {
                    assert!(message.contains(p), "{shown} lacks {p:?}");
                }
            }
            other => panic!("{name}: {other:?}"),
        }
    }
}
