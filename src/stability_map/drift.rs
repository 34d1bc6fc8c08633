//! Integrator drift (issue 11, item 6): the Dp matrix (docs/theory.md (10.8)–(10.9), forward
//! tangent, no return) against radial return ((10.10)–(10.11)), measured two ways.
//!
//! - **In SPH runs** — the uniaxial cube (`scenes/uniaxial_cube_power.toml`) and the offset punch
//!   coarsened to dx = 1 mm (`scenes/punch_offset.toml` through the study ladder), each at a few
//!   fixed Δt = f·Δt_stable: the yield-surface drift |f|/σy (docs/theory.md (25.2)), f = σ̄ − σ_Y(ε̄p) (10.3), over the
//!   particles loading plastically in the step (the `yielding` flag), sampled every
//!   [`SAMPLE_EVERY`] steps — its largest value and its mean over every (sample, particle) —,
//!   the mean equivalent strain increment per step of those particles, Δε = √(2/3 ε̇′:ε̇′)·Δt,
//!   and for the cube the centre particle's σzz against the closed-form uniaxial stress at its
//!   accumulated strain.
//! - **At a material point** (`material::point_driver`, no SPH): a non-proportional strain path
//!   (isochoric tension to ε_xx = 1 %, then shear ε_xy to 1 % at fixed tension) in steps of a
//!   given increment; the stress error at the end against radial return at [`REFERENCE_INCREMENT`]
//!   (both integrators converge to the same solution as the steps shrink), and the drift along
//!   the path. This isolates the integrator from the SPH error.

use super::Plan;
use crate::analytical::uniaxial;
use crate::error::Result;
use crate::material::point_driver::{drive, StrainPath};
use crate::material::{Material, PlasticIntegrator};
use crate::math::{embed_matrix, SymTensor};
use crate::scene::{self, Scene};
use crate::simulation::Simulation;
use crate::study::ladder;

/// Steps between two drift samples in the SPH runs.
pub const SAMPLE_EVERY: u64 = 10;

/// The material-point reference step (a strain increment 100× below the smallest driven one).
pub const REFERENCE_INCREMENT: f64 = 1e-7;

/// One line of `drift.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct DriftRow {
    /// `material_point`, `sph_cube` or `sph_punch`.
    pub source: &'static str,
    /// `dp_matrix` or `radial_return`.
    pub integrator: &'static str,
    /// Δt/Δt_stable of the SPH run (None at a material point).
    pub dt_factor: Option<f64>,
    /// Strain increment per step: the driven increment, or the SPH runs' mean over yielding
    /// particles.
    pub strain_increment: f64,
    /// Stress error over σy (None where there is no reference: the punch).
    pub stress_error: Option<f64>,
    /// Largest and mean |f|/σy over the yielding particles (SPH) or the plastic steps (point).
    pub drift_max: f64,
    pub drift_mean: f64,
    /// Particle samples (SPH) or plastic steps (point) behind the mean.
    pub samples: u64,
}

/// The drift study's rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drift {
    pub rows: Vec<DriftRow>,
}

const INTEGRATORS: [(PlasticIntegrator, &str); 2] =
    [(PlasticIntegrator::DpMatrix, "dp_matrix"), (PlasticIntegrator::RadialReturn, "radial_return")];

fn with_integrator(scene: &Scene, which: PlasticIntegrator) -> Scene {
    let mut s = scene.clone();
    for m in &mut s.materials {
        if let Material::VonMises(v) = m {
            v.integrator = which;
        }
    }
    s
}

/// Runs both parts; `progress` gets a line per SPH run.
pub fn measure(plan: &Plan, progress: &mut dyn FnMut(&str)) -> Result<Drift> {
    let mut rows = material_point_rows();
    let cube = scene::load(&plan.root.join("scenes/uniaxial_cube_power.toml"))?;
    let punch = {
        let s = scene::load(&plan.root.join("scenes/punch_offset.toml"))?;
        let layers = ladder::layer_bounds(&s);
        ladder::scene_at_spacing(&s, 1e-3, &layers).map_err(|e| crate::Error::scene(&s.file, "bodies[0].spacing", e))?
    };
    let mut cube = cube;
    if plan.quick {
        cube.run.end_time = 2e-4;
    }
    let factors: &[f64] = if plan.quick { &[1.0, 2.0] } else { &[0.5, 1.0, 2.0] };
    for (source, base) in [("sph_cube", &cube), ("sph_punch", &punch)] {
        for &(which, name) in &INTEGRATORS {
            for &f in factors {
                let row = sph_row(source, name, &with_integrator(base, which), f)?;
                progress(&format!(
                    "drift {source} {name} Δt = {f}·Δt_stable: |f|/σy max {:.3e}, mean {:.3e}; Δε/step {:.2e}",
                    row.drift_max, row.drift_mean, row.strain_increment
                ));
                rows.push(row);
            }
        }
    }
    Ok(Drift { rows })
}

fn sph_row(source: &'static str, integrator: &'static str, scene: &Scene, factor: f64) -> Result<DriftRow> {
    match scene.dimension {
        2 => sph_row_in::<2>(source, integrator, scene, factor),
        _ => sph_row_in::<3>(source, integrator, scene, factor),
    }
}

fn sph_row_in<const D: usize>(source: &'static str, integrator: &'static str, scene: &Scene, factor: f64) -> Result<DriftRow> {
    let stable = Simulation::<D>::new(scene)?.stable_time_step();
    let mut s = scene.clone();
    s.run.dt = Some(factor * stable);
    s.run.allow_unstable_dt = true;
    let mut sim = Simulation::<D>::new(&s)?;
    let centre = s.probes.first().map(|p| sim.particles().id[sim.nearest_particle(&p.point)]);
    let (mut max, mut sum, mut n, mut de_sum) = (0.0f64, 0.0, 0u64, 0.0);
    while sim.time() < s.run.end_time * (1.0 - 1e-12) {
        sim.step(s.run.end_time - sim.time())?;
        if !sim.steps().is_multiple_of(SAMPLE_EVERY) {
            continue;
        }
        let dt = sim.state.dt;
        for i in 0..sim.n_real() {
            let p = sim.plastic_point(i);
            if !p.yielding {
                continue;
            }
            let Material::VonMises(m) = sim.material_of(sim.particles().body[i] as usize) else { continue };
            // (theory 25.2) and (25.3).
            let f = m.yield_function(&sim.particles().stress[i], &p).abs() / m.yield_stress;
            let rate = SymTensor::sym_part(&embed_matrix(&sim.velocity_gradient()[i])).deviator();
            de_sum += (2.0 / 3.0 * rate.ddot(&rate)).sqrt() * dt;
            max = max.max(f);
            sum += f;
            n += 1;
        }
    }
    let stress_error = match (source, centre, &s.materials[0]) {
        ("sph_cube", Some(id), Material::VonMises(m)) => {
            let i = sim.index_of_id(id);
            let (szz, ezz) = (sim.particles().stress[i].0[2], sim.particles().strain[i].0[2]);
            Some((szz - uniaxial::uniaxial_stress(m, ezz).stress).abs() / m.yield_stress)
        }
        _ => None,
    };
    let mean = |x: f64| if n > 0 { x / n as f64 } else { 0.0 };
    Ok(DriftRow {
        source,
        integrator,
        dt_factor: Some(factor),
        strain_increment: mean(de_sum),
        stress_error,
        drift_max: max,
        drift_mean: mean(sum),
        samples: n,
    })
}

/// The material-point path: isochoric tension to 1 %, then shear ε_xy to 1 % at that tension.
fn point_path() -> StrainPath {
    let t = SymTensor::new(0.01, -0.005, -0.005, 0.0, 0.0, 0.0);
    StrainPath::Strain(vec![t, t + SymTensor::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.01)])
}

/// The shipped aluminium (docs/theory.md §18) with `which`.
fn aluminium(which: PlasticIntegrator) -> Material {
    use crate::material::{Elastic, Hardening, VonMises};
    Material::VonMises(VonMises {
        elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
        yield_stress: 100e6,
        hardening: Hardening::Power { c: 0.002, n: 10.0 },
        integrator: which,
        failure_strain: f64::INFINITY,
    })
}

/// Strain increments of the material-point part.
pub const POINT_INCREMENTS: [f64; 6] = [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3];

fn material_point_rows() -> Vec<DriftRow> {
    let path = point_path();
    let reference = drive(&aluminium(PlasticIntegrator::RadialReturn), &path, REFERENCE_INCREMENT);
    let reference = reference.last().map(|p| p.stress).unwrap_or_default();
    let mut rows = Vec::new();
    for &(which, name) in &INTEGRATORS {
        let m = aluminium(which);
        let Material::VonMises(vm) = &m else { unreachable!() };
        for &inc in &POINT_INCREMENTS {
            let points = drive(&m, &path, inc);
            let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0u64);
            for p in points.iter().filter(|p| p.yielding) {
                let point = crate::material::PlasticPoint { plastic_strain_eq: p.plastic_strain_eq, yielding: true, failed: false };
                let f = vm.yield_function(&p.stress, &point).abs() / vm.yield_stress;
                max = max.max(f);
                sum += f;
                n += 1;
            }
            let end = points.last().map(|p| p.stress).unwrap_or_default();
            rows.push(DriftRow {
                source: "material_point",
                integrator: name,
                dt_factor: None,
                strain_increment: inc,
                stress_error: Some((end - reference).norm() / vm.yield_stress),
                drift_max: max,
                drift_mean: if n > 0 { sum / n as f64 } else { 0.0 },
                samples: n,
            });
        }
    }
    rows
}
