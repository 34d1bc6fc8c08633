//! Single material point driver (no SPH): drive a strain path through [`Material::update`] and
//! get the stress path — the material-point verification of issue 3, and a tool for scripts.
//!
//! A path is a list of waypoints of the controlled quantity, starting from the virgin state
//! (zero strain, zero stress, ε̄p = 0); each leg between waypoints is cut into equal steps no
//! larger than `max_increment` (in the largest prescribed strain component). Mixed control
//! (uniaxial stress) solves for the free strain increments of each step so that the
//! corresponding stresses vanish, by Newton's method with a forward-difference Jacobian
//! (the update is a black box, either integrator) to a relative residual `tolerance`.
//!
//! ```
//! use sphsolid::material::{Elastic, Hardening, Material, PlasticIntegrator, VonMises};
//! use sphsolid::material::point_driver::{drive, StrainPath};
//! let m = Material::VonMises(VonMises {
//!     elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
//!     yield_stress: 100e6,
//!     hardening: Hardening::Perfect,
//!     integrator: PlasticIntegrator::RadialReturn,
//!     failure_strain: f64::INFINITY,
//! });
//! let path = drive(&m, &StrainPath::UniaxialStress(vec![0.01]), 1e-4);
//! let last = path.last().unwrap();
//! assert!((last.stress.0[0] - 100e6).abs() < 1e-3);
//! ```

use super::{Material, PlasticPoint};
use crate::math::SymTensor;
use nalgebra::{SMatrix, SVector};

/// What is prescribed along a path. Waypoints are total values reached at the end of each
/// leg; the path starts at zero.
#[derive(Clone, Debug, PartialEq)]
pub enum StrainPath {
    /// All six total strain components prescribed (tensor components).
    Strain(Vec<SymTensor>),
    /// Uniaxial strain: ε_xx = waypoint, every other strain component zero.
    UniaxialStrain(Vec<f64>),
    /// Uniaxial stress in 3D: ε_xx = waypoint; σ_yy = σ_zz = σ_yz = σ_zx = σ_xy = 0 by
    /// iteration on the five other strain components.
    UniaxialStress(Vec<f64>),
    /// Uniaxial stress through the plane-stress update: ε_xx = waypoint; σ_zz = 0 by
    /// [`Material::update_plane_stress`], σ_yy = σ_xy = 0 by iteration on ε_yy, ε_xy.
    PlaneStressUniaxial(Vec<f64>),
}

/// One state along a driven path (after a step; the first is the virgin state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Total strain (tensor components).
    pub strain: SymTensor,
    /// Cauchy stress (Pa).
    pub stress: SymTensor,
    /// Equivalent plastic strain ε̄p.
    pub plastic_strain_eq: f64,
    /// Plastic loading in the step that led here.
    pub yielding: bool,
    /// Relative residual of the mixed control, max |σ_free| / scale with
    /// scale = max(|σ|∞ before and after, E·|Δε|∞); 0 for pure strain control. Compare with
    /// [`DriveOptions::tolerance`] to check convergence.
    pub residual: f64,
}

/// Step size and iteration controls of [`drive_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveOptions {
    /// Largest strain increment per step (in the largest prescribed component).
    pub max_increment: f64,
    /// Relative residual of the mixed control at which a step is accepted (default 1e-12).
    pub tolerance: f64,
    /// Newton iterations per step at most (default 50); the best iterate is kept.
    pub max_iterations: usize,
}

impl DriveOptions {
    pub fn new(max_increment: f64) -> Self {
        DriveOptions { max_increment, tolerance: 1e-12, max_iterations: 50 }
    }
}

/// Drive `path` with steps of at most `max_increment` and default tolerances. Returns the
/// virgin state followed by the state after every step.
pub fn drive(material: &Material, path: &StrainPath, max_increment: f64) -> Vec<PathPoint> {
    drive_with(material, path, &DriveOptions::new(max_increment))
}

#[derive(Clone, Copy, PartialEq)]
enum Control {
    Strain,
    Stress3D,
    PlaneStress,
}

/// Free (stress-controlled, target zero) strain components of each control, Voigt indices.
const FREE_3D: [usize; 5] = [1, 2, 3, 4, 5];
const FREE_PLANE: [usize; 2] = [1, 5];

fn amax(t: &SymTensor) -> f64 {
    t.0.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// [`drive`] with explicit options.
pub fn drive_with(material: &Material, path: &StrainPath, options: &DriveOptions) -> Vec<PathPoint> {
    let axial = |w: &[f64]| -> Vec<SymTensor> { w.iter().map(|&e| SymTensor::new(e, 0.0, 0.0, 0.0, 0.0, 0.0)).collect() };
    let (waypoints, control) = match path {
        StrainPath::Strain(w) => (w.clone(), Control::Strain),
        StrainPath::UniaxialStrain(w) => (axial(w), Control::Strain),
        StrainPath::UniaxialStress(w) => (axial(w), Control::Stress3D),
        StrainPath::PlaneStressUniaxial(w) => (axial(w), Control::PlaneStress),
    };
    let free: &[usize] = match control {
        Control::Strain => &[],
        Control::Stress3D => &FREE_3D,
        Control::PlaneStress => &FREE_PLANE,
    };
    let mut state = PathPoint { strain: SymTensor::ZERO, stress: SymTensor::ZERO, plastic_strain_eq: 0.0, yielding: false, residual: 0.0 };
    let mut point = PlasticPoint::default();
    let mut out = vec![state];
    // Prescribed part of the total strain reached so far (free components ignored).
    let mut target = SymTensor::ZERO;
    // Free increments per unit axial increment of the last step: the initial Newton guess.
    let mut ratio = [0.0f64; 5];
    for w in &waypoints {
        let mut leg = *w - target;
        for &i in free {
            leg.0[i] = 0.0;
        }
        let n = (amax(&leg) / options.max_increment).ceil().max(1.0) as usize;
        for k in 1..=n {
            let mut de = target + leg * (k as f64 / n as f64) - state.strain;
            for &i in free {
                de.0[i] = 0.0;
            }
            if control == Control::Strain {
                material.update(&mut state.stress, &de, material.is_plastic().then_some(&mut point));
                state.strain += de;
                state.residual = 0.0;
            } else {
                let (stress, p, de_full, residual) = mixed_step(material, &state.stress, &point, &de, free, control, &mut ratio, options);
                state.stress = stress;
                point = p;
                state.strain += de_full;
                state.residual = residual;
            }
            state.plastic_strain_eq = point.plastic_strain_eq;
            state.yielding = point.yielding;
            out.push(state);
        }
        target = *w;
    }
    out
}

/// One step of mixed control: find the free components of Δε (prescribed ones given in `de`)
/// such that the free stress components vanish. Returns (stress, plastic state, full Δε,
/// relative residual).
#[allow(clippy::too_many_arguments)]
fn mixed_step(
    material: &Material,
    stress0: &SymTensor,
    point0: &PlasticPoint,
    de: &SymTensor,
    free: &[usize],
    control: Control,
    ratio: &mut [f64; 5],
    options: &DriveOptions,
) -> (SymTensor, PlasticPoint, SymTensor, f64) {
    let k = free.len();
    let plastic = material.is_plastic();
    let eval = |x: &[f64; 5]| -> (SymTensor, PlasticPoint, SymTensor) {
        let mut d = *de;
        for (j, &i) in free.iter().enumerate() {
            d.0[i] = x[j];
        }
        let mut s = *stress0;
        let mut p = *point0;
        let pp = plastic.then_some(&mut p);
        if control == Control::PlaneStress {
            d.0[2] = material.update_plane_stress(&mut s, &d, pp);
            d.0[3] = 0.0;
            d.0[4] = 0.0;
        } else {
            material.update(&mut s, &d, pp);
        }
        (s, p, d)
    };
    let residual = |s: &SymTensor| -> SVector<f64, 5> {
        let mut r = SVector::<f64, 5>::zeros();
        for (j, &i) in free.iter().enumerate() {
            r[j] = s.0[i];
        }
        r
    };
    let e = material.elastic();
    // Diagonal of the elastic stiffness for the free components: the fallback Jacobian.
    let diag = |i: usize| if i < 3 { e.p_wave_modulus() } else { 2.0 * e.shear_modulus() };
    let known = amax(de);
    let mut x = [0.0f64; 5];
    for j in 0..k {
        x[j] = ratio[j] * de.0[0];
    }
    let mut best: Option<(f64, SymTensor, PlasticPoint, SymTensor)> = None;
    for _ in 0..options.max_iterations.max(1) {
        let (s, p, d) = eval(&x);
        let r = residual(&s);
        let scale = amax(&s).max(amax(stress0)).max(e.youngs_modulus * amax(&d)).max(f64::MIN_POSITIVE);
        let rel = r.amax() / scale;
        if best.as_ref().is_none_or(|b| rel < b.0) {
            best = Some((rel, s, p, d));
        }
        if rel <= options.tolerance {
            break;
        }
        // Forward-difference Jacobian of the free stresses in the free strains.
        let mut jac = SMatrix::<f64, 5, 5>::identity();
        for jc in 0..k {
            let h = 1e-7 * x[jc].abs().max(known).max(1e-300);
            let mut xh = x;
            xh[jc] += h;
            let rh = residual(&eval(&xh).0);
            for jr in 0..k {
                jac[(jr, jc)] = (rh[jr] - r[jr]) / h;
            }
        }
        let dx = jac.lu().solve(&(-r)).filter(|v| v.iter().all(|c| c.is_finite()));
        let mut moved = false;
        for (j, &i) in free.iter().enumerate() {
            let step = dx.map_or(-r[j] / diag(i), |v| v[j]);
            moved |= x[j] + step != x[j];
            x[j] += step;
        }
        if !moved {
            break;
        }
    }
    let (rel, s, p, d) = best.expect("at least one iteration");
    if de.0[0] != 0.0 {
        for (j, &i) in free.iter().enumerate() {
            ratio[j] = d.0[i] / de.0[0];
        }
    }
    (s, p, d, rel)
}
