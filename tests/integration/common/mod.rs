//! Helpers shared by the integration tests: scenes built in code, relative errors.
#![allow(dead_code)]

use sphsolid::kernel::KernelKind;
use sphsolid::material::{Elastic, Material};
use sphsolid::scene::*;
use std::path::{Path, PathBuf};

pub fn elastic(density: f64, youngs_modulus: f64, poisson_ratio: f64) -> Material {
    Material::Elastic(Elastic { density, youngs_modulus, poisson_ratio })
}

/// A one-body box scene with no boundaries, for tests to adjust.
pub fn box_scene(dimension: usize, min: [f64; 3], max: [f64; 3], spacing: f64, material: Material) -> Scene {
    Scene {
        file: PathBuf::from("<test>"),
        name: "test".into(),
        dimension,
        plane: PlaneMode::Strain,
        run: RunControl {
            end_time: 1.0,
            output_interval: 1.0,
            cfl: 0.3,
            dt: None,
            allow_unstable_dt: false,
            damping: 0.0,
            max_steps: u64::MAX,
        },
        sph: SphSettings {
            kernel: KernelKind::CubicSpline,
            support_ratio: 2.4,
            gradient_correction: true,
            skin: 0.1,
            artificial_viscosity: None,
            artificial_stress: None,
            formulation: Formulation::UpdatedLagrangian,
            hourglass_control: 0.0,
            reorder: Reorder::Auto,
            hourglass_scaling: HourglassScaling::Elastic,
            density_rate: DensityRate::Continuity,
            stress_smoothing: None,
            ul_hourglass: None,
            graded_support: false,
            nonlocal_plasticity: None,
        },
        contact: Contact { model: ContactModel::None, stiffness: 1.0, friction: None },
        material_names: vec!["m".into()],
        materials: vec![material],
        bodies: vec![Body {
            name: "b".into(),
            material: 0,
            spacing,
            shape: Shape::Box { min, max },
            rigid: false,
            initial_velocity: InitialVelocity::Uniform([0.0; 3]),
            refine: vec![],
        }],
        boundaries: vec![],
        symmetry: vec![],
        probes: vec![],
        stability: Default::default(),
        walls: vec![],
    }
}

/// The affine velocity field v = A x + b of the gradient tests: a full, non-symmetric A (1/s).
pub fn affine_field<const D: usize>() -> (sphsolid::math::Matrix<D>, sphsolid::math::Vector<D>) {
    let a = sphsolid::math::Matrix::<D>::from_fn(|i, j| 10.0 * (1.0 + i as f64) - 7.0 * j as f64 + 3.0 * (i * j) as f64);
    let b = sphsolid::math::Vector::<D>::from_fn(|i, _| 0.3 - i as f64);
    (a, b)
}

pub fn relative_error(measured: f64, expected: f64) -> f64 {
    (measured - expected).abs() / expected.abs()
}
pub mod big_scenes;
pub mod impact;
pub mod reference;
pub mod vessel;

/// Path of the shipped scene `scenes/<name>`.
pub fn shipped_scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// A shipped scene with text edits, each replacing a string that occurs exactly once.
pub fn edited_shipped_scene(name: &str, edits: &[(&str, &str)]) -> Scene {
    let mut text = std::fs::read_to_string(shipped_scene_path(name)).unwrap();
    for (from, to) in edits {
        assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once in {name}");
        text = text.replacen(from, to, 1);
    }
    parse(&text, &shipped_scene_path(name)).unwrap_or_else(|e| panic!("edited {name} refused: {e}"))
}
