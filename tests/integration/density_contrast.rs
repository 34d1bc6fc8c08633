//! Bodies of different reference densities that share the SPH sums (`contact.model = "sph"`):
//! the continuity sum (docs/theory.md (4.4b)) must give each particle the density of its own
//! volume change at the interface, as inside each body.
//!
//! A steel cap bonded on an aluminium base (2D plane strain, 0.5 mm lattice, bottom row fixed)
//! is pressed down by its top row. The independent measure is each particle's own volumetric
//! strain tr ε = ∫ tr ε̇ dt from the corrected velocity gradient the stress update uses: its
//! density must satisfy ρ/ρ₀ · (1 + tr ε) = 1 to first order. Inside each body the two
//! discretisations agree to 1.0 % of the largest |tr ε|; the tolerance at the interface rows is
//! 3 % (three times the interior's, well below the 59 % that the mass-weighted sum (4.4) leaves
//! there, where a neighbour's m_J = ρ_J V_J weighs it as if it had the particle's density).

use sphsolid::kinematics::ContinuityForm;
use sphsolid::Simulation;
use std::path::Path;

const SCENE: &str = r#"
name = "bimaterial_column"
dimension = 2
plane = "strain"

[run]
end_time = 2.0e-5
output_interval = 1.0e-5

[sph]
kernel = "cubic_spline"
support_ratio = 2.4
gradient_correction = true

[contact]
model = "sph"

[materials.aluminium]
density = 2700.0
youngs_modulus = 68.6e9
poisson_ratio = 0.3

[materials.steel]
density = 7850.0
youngs_modulus = 206.0e9
poisson_ratio = 0.3

[[bodies]]
name = "base"
material = "aluminium"
spacing = 0.5e-3
[bodies.shape]
type = "box"
min = [0.0, 0.0]
max = [0.005, 0.005]

[[bodies]]
name = "cap"
material = "steel"
spacing = 0.5e-3
[bodies.shape]
type = "box"
min = [0.0, 0.005]
max = [0.005, 0.01]

[[boundaries]]
type = "fixed"
body = "base"
region = { min = [-1.0, -1.0], max = [1.0, 0.0005] }

[[boundaries]]
type = "velocity"
body = "cap"
region = { min = [-1.0, 0.0095], max = [1.0, 1.0] }
velocity = [0.0, -0.5]
ramp = { shape = "smooth", duration = 1.0e-5 }

[[symmetry]]
axis = "x"
position = 0.0
"#;

/// Largest |ρ/ρ₀ (1 + tr ε) − 1| over the interface rows and over the interior rows (away
/// from the interface, the fixed and prescribed rows and the free side), each relative to the
/// largest |tr ε|, after the run with the given continuity sum.
fn mismatch(form: Option<ContinuityForm>) -> (f64, f64, ContinuityForm) {
    let scene = sphsolid::scene::parse(SCENE, Path::new("bimaterial_column.toml")).unwrap();
    let mut sim = Simulation::<2>::new(&scene).unwrap();
    if let Some(form) = form {
        sim.model.continuity = form;
    }
    let chosen = sim.model.continuity;
    while sim.time() < scene.run.end_time * (1.0 - 1e-12) {
        sim.step(scene.run.end_time - sim.time()).unwrap();
    }
    let p = sim.particles();
    let rho0 = |i: usize| scene.materials[scene.bodies[p.body[i] as usize].material].elastic().density;
    let trace = |i: usize| p.strain[i].trace();
    let largest = (0..sim.n_real()).map(|i| trace(i).abs()).fold(0.0, f64::max);
    assert!(largest > 1e-4, "the column was barely compressed: largest |tr ε| {largest:.2e}");
    let (mut interface, mut interior) = (0.0f64, 0.0f64);
    for i in 0..sim.n_real() {
        let [x, y] = [p.initial_position[i][0], p.initial_position[i][1]];
        if x > 3.5e-3 {
            continue;
        }
        let e = (p.density[i] / rho0(i) * (1.0 + trace(i)) - 1.0).abs() / largest;
        if (y - 5e-3).abs() < 0.5e-3 {
            interface = interface.max(e);
        } else if (y - 5e-3).abs() > 1e-3 && y > 1e-3 && y < 9e-3 {
            interior = interior.max(e);
        }
    }
    (interface, interior, chosen)
}

#[test]
fn density_follows_the_volume_change_across_a_density_contrast() {
    let (interface, interior, chosen) = mismatch(None);
    eprintln!(
        "steel on aluminium, {chosen:?} sum: interface rows {:.2} %, interior {:.2} % of the largest |tr ε|",
        100.0 * interface,
        100.0 * interior
    );
    assert_eq!(chosen, ContinuityForm::Volume, "bodies of two densities share the sums: (4.4b) is chosen");
    assert!(interior < 0.015, "interior mismatch {interior:.3e}: the two volume measures disagree inside a body");
    assert!(interface < 0.03, "interface mismatch {interface:.3e} (interior {interior:.3e})");

    // The paper's mass-weighted sum on the same column: what (4.4b) mends.
    let (mass_interface, mass_interior, _) = mismatch(Some(ContinuityForm::Mass));
    eprintln!(
        "the same with the mass-weighted sum (4.4): interface {:.1} %, interior {:.2} %",
        100.0 * mass_interface,
        100.0 * mass_interior
    );
    assert!(mass_interface > 10.0 * interface, "the mass-weighted sum should miss the interface: {mass_interface:.3e}");
}

#[test]
fn the_sum_is_chosen_by_the_densities_that_share_it() {
    let parse = |text: &str| sphsolid::scene::parse(text, Path::new("bimaterial_column.toml")).unwrap();
    let form = |scene| Simulation::<2>::new(&scene).unwrap().model.continuity;
    // One reference density: the paper's (4.4), as before.
    assert_eq!(form(parse(&SCENE.replace("material = \"steel\"", "material = \"aluminium\""))), ContinuityForm::Mass);
    // Two densities that do not share the sums (penalty contact): (4.4) within each body.
    assert_eq!(form(parse(&SCENE.replace("model = \"sph\"", "model = \"penalty\""))), ContinuityForm::Mass);
    // `sph.density_rate = "strain_rate"` is the user's choice, kept.
    let strain_rate = SCENE.replace("gradient_correction = true", "gradient_correction = true\ndensity_rate = \"strain_rate\"");
    assert_eq!(form(parse(&strain_rate)), ContinuityForm::StrainRate);
    // summary.json names it.
    let dir = std::env::temp_dir().join(format!("sphsolid-density-contrast-{}", std::process::id()));
    let options = sphsolid::run::RunOptions { out_dir: dir.clone(), quiet: true, ..Default::default() };
    let result = sphsolid::run::run(&parse(SCENE), &options).unwrap();
    assert_eq!(result.summary.density_rate, "volume_weighted_continuity");
    let written = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(written.contains("\"density_rate\": \"volume_weighted_continuity\""), "{written}");
    let _ = std::fs::remove_dir_all(&dir);
    // The paper's collision: a steel block on aluminium, through the SPH sums.
    let scene = sphsolid::scene::load(&crate::common::shipped_scene_path("paper_offset_collision.toml")).unwrap();
    assert_eq!(Simulation::<3>::new(&scene).unwrap().model.continuity, ContinuityForm::Volume);
}

/// `sphsolid check` names the density rate a run will take, before it runs: (4.4b) for the
/// paper's collision, (4.4) for one density or penalty contact, the reference density for a
/// total-Lagrangian scene.
#[test]
fn check_names_the_density_rate() {
    let check = |name: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sphsolid"))
            .arg("check")
            .arg(crate::common::shipped_scene_path(name))
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        text.lines()
            .find(|l| l.starts_with("density rate: "))
            .unwrap_or_else(|| panic!("{name}: no density-rate line in\n{text}"))
            .to_string()
    };
    assert!(check("paper_offset_collision.toml").starts_with("density rate: volume_weighted_continuity — (4.4b)"));
    assert!(check("two_blocks_2d.toml").starts_with("density rate: continuity — the paper's sum (4.4)"));
    assert!(check("oscillating_plate.toml").starts_with("density rate: reference — total-Lagrangian"));
}
