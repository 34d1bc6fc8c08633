//! Material-point verification of the von Mises model (issue 3): both integrators against the
//! closed forms of `sphsolid::analytical::uniaxial`, yield consistency, unloading, plane stress,
//! hardening-law sanity and the Jaumann rotation of a pre-stressed point. No SPH.
//!
//! Material: the aluminium of docs/theory.md §18 (E = 68.6 GPa, ν = 0.3, σy = 100 MPa) with the
//! paper's power law (C = 0.002, n = 10), linear hardening H' = E/10, or perfect plasticity.
//! Run with `--nocapture` to see the error and drift tables.

use nalgebra::Matrix3;
use sphsolid::analytical::uniaxial;
use sphsolid::material::point_driver::{drive, PathPoint, StrainPath};
use sphsolid::material::{Elastic, Hardening, Material, PlasticIntegrator, PlasticPoint, VonMises};
use sphsolid::math::SymTensor;

const E: f64 = 68.6e9;
const SY: f64 = 100e6;
const LAWS: [(&str, Hardening); 3] = [
    ("power", Hardening::Power { c: 0.002, n: 10.0 }),
    ("linear", Hardening::Linear { modulus: E / 10.0 }),
    ("perfect", Hardening::Perfect),
];
const INTEGRATORS: [PlasticIntegrator; 2] = [PlasticIntegrator::DpMatrix, PlasticIntegrator::RadialReturn];
/// Step sizes Δε/ε_y of the Dp-matrix convergence study.
const DP_STEPS: [f64; 7] = [10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01];
/// Step sizes Δε/ε_y at which radial return must be exact.
const RR_STEPS: [f64; 4] = [0.01, 0.1, 1.0, 10.0];

fn vm(hardening: Hardening, integrator: PlasticIntegrator) -> VonMises {
    VonMises {
        elastic: Elastic { density: 2700.0, youngs_modulus: E, poisson_ratio: 0.3 },
        yield_stress: SY,
        hardening,
        integrator,
        failure_strain: f64::INFINITY,
    }
}

fn amax(t: &SymTensor) -> f64 {
    t.0.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Uniaxial {
    Stress,
    Strain,
    PlaneStress,
}

/// Yield strain of the path: σy/E for uniaxial stress, σy/(2G) for uniaxial strain.
fn yield_strain(m: &VonMises, kind: Uniaxial) -> f64 {
    match kind {
        Uniaxial::Stress | Uniaxial::PlaneStress => uniaxial::uniaxial_stress_yield_strain(m),
        Uniaxial::Strain => uniaxial::uniaxial_strain_yield_strain(m),
    }
}

/// Closed-form stress tensor and ε̄p of a monotonic uniaxial path at axial strain `e`.
fn exact(m: &VonMises, kind: Uniaxial, e: f64) -> (SymTensor, f64) {
    match kind {
        Uniaxial::Stress | Uniaxial::PlaneStress => {
            let u = uniaxial::uniaxial_stress(m, e);
            (SymTensor::new(u.stress, 0.0, 0.0, 0.0, 0.0, 0.0), u.plastic_strain_eq)
        }
        Uniaxial::Strain => {
            let u = uniaxial::uniaxial_strain(m, e);
            (SymTensor::new(u.axial_stress, u.lateral_stress, u.lateral_stress, 0.0, 0.0, 0.0), u.plastic_strain_eq)
        }
    }
}

fn run(m: &VonMises, kind: Uniaxial, waypoints: Vec<f64>, step: f64) -> Vec<PathPoint> {
    let mat = Material::VonMises(*m);
    let path = match kind {
        Uniaxial::Stress => StrainPath::UniaxialStress(waypoints),
        Uniaxial::Strain => StrainPath::UniaxialStrain(waypoints),
        Uniaxial::PlaneStress => StrainPath::PlaneStressUniaxial(waypoints),
    };
    drive(&mat, &path, step)
}

/// Errors of a monotonic path to `sign`·20 ε_y against the closed form.
#[derive(Clone, Copy, Debug, Default)]
struct PathErrors {
    /// max |σ − σ_exact|∞ / σy over the path.
    stress_over_sy: f64,
    /// max |σ − σ_exact|∞ / |σ_exact|∞ over the path (virgin point excluded).
    stress_rel: f64,
    /// max |ε̄p − ε̄p_exact| / ε_y.
    plastic_strain: f64,
    /// max (σ̄ − σ_Y(ε̄p))/σy over the plastic steps (signed: > 0 outside the surface).
    drift: f64,
    /// max |f|/σy over the plastic steps.
    drift_abs: f64,
    /// max relative residual of the mixed control.
    residual: f64,
}

fn monotonic_errors(m: &VonMises, kind: Uniaxial, sign: f64, step_over_ey: f64) -> PathErrors {
    let ey = yield_strain(m, kind);
    let path = run(m, kind, vec![sign * 20.0 * ey], step_over_ey * ey);
    let mut r = PathErrors { drift: f64::NEG_INFINITY, ..Default::default() };
    for p in &path[1..] {
        let (s, ep) = exact(m, kind, p.strain.0[0]);
        let d = amax(&(p.stress - s));
        r.stress_over_sy = r.stress_over_sy.max(d / SY);
        r.stress_rel = r.stress_rel.max(d / amax(&s));
        r.plastic_strain = r.plastic_strain.max((p.plastic_strain_eq - ep).abs() / ey);
        r.residual = r.residual.max(p.residual);
        if p.yielding {
            let f = (p.stress.von_mises() - m.flow_stress(p.plastic_strain_eq)) / SY;
            r.drift = r.drift.max(f);
            r.drift_abs = r.drift_abs.max(f.abs());
        }
    }
    assert!((path.last().unwrap().strain.0[0] - sign * 20.0 * ey).abs() < 1e-12 * ey);
    r
}

/// Least-squares slope of log y against log x.
fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let num: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let den: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    num / den
}

/// Radial return against the closed forms of uniaxial stress and uniaxial strain, to ±20 ε_y,
/// every hardening law, steps Δε/ε_y = 0.01 … 10.
///
/// Expected: exact to round-off and iteration tolerance at any step size. Both paths are
/// proportional (the deviatoric trial direction never changes), so backward Euler with the
/// consistency condition enforced at the end of the step reproduces the exact solution; the
/// first plastic step is handled exactly too because the trial starts from the elastic state.
/// Tolerance 1e-8 relative: the mixed control is converged to 1e-12, the power-law return to
/// 1e-13 and the closed form's Newton to round-off, so 1e-8 leaves four orders of margin while
/// any real integration error (≥ 1e-4 at these steps for a first-order scheme) fails it.
#[test]
fn radial_return_matches_closed_forms_at_any_step() {
    for (name, law) in LAWS {
        let m = vm(law, PlasticIntegrator::RadialReturn);
        for kind in [Uniaxial::Stress, Uniaxial::Strain] {
            for sign in [1.0, -1.0] {
                for step in RR_STEPS {
                    let r = monotonic_errors(&m, kind, sign, step);
                    assert!(
                        r.stress_rel < 1e-8 && r.stress_over_sy < 1e-8 && r.plastic_strain < 1e-8,
                        "{name} {kind:?} sign {sign} step {step}: {r:?}"
                    );
                    assert!(r.residual <= 1e-12, "{name} {kind:?}: mixed control residual {}", r.residual);
                }
            }
        }
    }
}

/// The paper's Dp matrix against the closed forms, error vs step size Δε/ε_y ∈ {10 … 0.01}.
///
/// Expected: forward Euler on the elastic-plastic tangent with an exact elastic-plastic split.
/// - Power law: H' falls with ε̄p and is taken at the start of each step, so the path is first
///   order in the step. On both paths the total strain fixes σ in terms of ε̄p
///   (uniaxial stress σ = E(ε − ε̄p); uniaxial strain σ̄ = 2G|e| − 3Gε̄p), and ε̄p obeys the
///   autonomous ODE dε̄p/dε = a_e/(a + H'(ε̄p)) (a = E, a_e = E resp. a = 3G, a_e = 2G). The
///   leading global error of Euler for y' = F(y) is −(h/2)·F(y)·ln(F(y)/F(y₀)), which gives
///   |Δσ|/σy ≈ k·½(Δε/ε_y)·ln(1 + H'(0)/a) with k = 1 (uniaxial stress) and k = 2/3
///   (uniaxial strain, σ_xx error = 2G·Δε̄p with ε_y = σy/2G): 3.5e-4 resp. 2.0e-4 at
///   Δε/ε_y = 0.01 for H'(0) = σy/(Cn) = 5 GPa. Asserted: fitted log-log slope over
///   Δε/ε_y ∈ {0.3, 0.1, 0.03, 0.01} ≥ 0.8, and the error at 0.01 between 0.5 and 1.1 times this
///   leading-order estimate (the O(Δε²) remainder is ~1e-2 of it there).
/// - Linear and perfect hardening: along a proportional path s/σ̄ and H' are constant, so Dp
///   is constant on the plastic branch and forward Euler is exact. Asserted: error < 1e-8·σy
///   at every step size (a convergence order is meaningless there).
#[test]
fn dp_matrix_converges_first_order() {
    for (name, law) in LAWS {
        let m = vm(law, PlasticIntegrator::DpMatrix);
        for kind in [Uniaxial::Stress, Uniaxial::Strain] {
            for sign in [1.0, -1.0] {
                let errs: Vec<PathErrors> = DP_STEPS.iter().map(|&s| monotonic_errors(&m, kind, sign, s)).collect();
                eprintln!("Dp matrix, {name}, {kind:?}, sign {sign:+}: to 20 ε_y");
                eprintln!("  Δε/ε_y   max|Δσ|/σy   max|Δε̄p|/ε_y   drift f/σy (max)");
                for (s, e) in DP_STEPS.iter().zip(&errs) {
                    eprintln!("  {s:6.2}   {:.3e}    {:.3e}      {:+.3e}", e.stress_over_sy, e.plastic_strain, e.drift);
                }
                for e in &errs {
                    assert!(e.residual <= 1e-12, "mixed control did not converge: {e:?}");
                }
                let small = &DP_STEPS[3..];
                let small_err: Vec<f64> = errs[3..].iter().map(|e| e.stress_over_sy).collect();
                match law {
                    Hardening::Power { .. } => {
                        let slope = loglog_slope(small, &small_err);
                        eprintln!("  fitted order (Δε/ε_y ≤ 0.3): {slope:.3}");
                        assert!(slope >= 0.8, "{name} {kind:?}: order {slope}");
                        let (k, a) = match kind {
                            Uniaxial::Strain => (2.0 / 3.0, 3.0 * m.elastic.shear_modulus()),
                            _ => (1.0, E),
                        };
                        let h0 = law.hardening_modulus(SY, 0.0);
                        let estimate = k * 0.5 * 0.01 * (1.0 + h0 / a).ln();
                        let e001 = small_err[small_err.len() - 1];
                        eprintln!("  error at 0.01: {e001:.3e}, leading-order estimate {estimate:.3e}");
                        assert!(e001 > 0.5 * estimate && e001 < 1.1 * estimate, "{name} {kind:?}: {e001} vs {estimate}");
                    }
                    _ => {
                        for e in &errs {
                            assert!(e.stress_over_sy < 1e-8, "{name} {kind:?}: Dp not exact on a proportional path: {e:?}");
                        }
                    }
                }
            }
        }
    }
}

/// A non-proportional, strain-controlled path: uniaxial strain to 3 e_y, then shear ε_xy to
/// 3 e_y at fixed ε_xx, then ε_xx back to 0 (e_y = σy/2G).
fn non_proportional_path(m: &VonMises) -> StrainPath {
    let ey = uniaxial::uniaxial_strain_yield_strain(m);
    StrainPath::Strain(vec![
        SymTensor::new(3.0 * ey, 0.0, 0.0, 0.0, 0.0, 0.0),
        SymTensor::new(3.0 * ey, 0.0, 0.0, 0.0, 0.0, 3.0 * ey),
        SymTensor::new(0.0, 0.0, 0.0, 0.0, 0.0, 3.0 * ey),
    ])
}

fn drift_of(m: &VonMises, path: &[PathPoint]) -> (f64, f64) {
    let mut signed = f64::NEG_INFINITY;
    let mut abs = 0.0f64;
    for p in path.iter().filter(|p| p.yielding) {
        let f = (p.stress.von_mises() - m.flow_stress(p.plastic_strain_eq)) / SY;
        signed = signed.max(f);
        abs = abs.max(f.abs());
    }
    (signed, abs)
}

/// Yield consistency after every plastic step.
///
/// Radial return: the stress is returned onto σ̄ = σ_Y(ε̄p) by construction (closed form, or
/// Newton to 1e-13·σ_Y), so |f|/σy < 1e-10 after every plastic step — on the uniaxial paths and
/// on a non-proportional tension–shear path, at every step size (the 1e-10 bound leaves three
/// orders above the Newton tolerance for the round-off of σ̄ from six components).
///
/// Dp matrix: no return, so f drifts. On proportional paths it drifts only for the power law
/// (H' evaluated at the step start overestimates the hardening: f > 0); on the non-proportional
/// path the tangent step also leaves the curved surface (f > 0) for every law. Measured per
/// step size and printed; on the tension+shear path asserted to be positive and to shrink
/// monotonically with the step for Δε/ε_y ≤ 1 (larger steps cut its 3 e_y legs into one or two
/// steps only), with a first-order fit slope ≥ 0.8 over Δε/ε_y ≤ 0.3.
#[test]
fn yield_consistency_and_dp_drift() {
    for (name, law) in LAWS {
        let rr = vm(law, PlasticIntegrator::RadialReturn);
        for kind in [Uniaxial::Stress, Uniaxial::Strain] {
            for sign in [1.0, -1.0] {
                for step in RR_STEPS {
                    let r = monotonic_errors(&rr, kind, sign, step);
                    assert!(r.drift_abs < 1e-10, "{name} {kind:?} {sign} {step}: |f|/σy = {}", r.drift_abs);
                }
            }
        }
        let ey = uniaxial::uniaxial_strain_yield_strain(&rr);
        for step in RR_STEPS {
            let path = drive(&Material::VonMises(rr), &non_proportional_path(&rr), step * ey);
            let (_, abs) = drift_of(&rr, &path);
            assert!(path.iter().any(|p| p.yielding));
            assert!(abs < 1e-10, "{name} non-proportional step {step}: |f|/σy = {abs}");
        }

        let dp = vm(law, PlasticIntegrator::DpMatrix);
        eprintln!("Dp-matrix drift f/σy (max over plastic steps), {name}");
        eprintln!("  Δε/ε_y   uniax. stress   uniax. strain   tension+shear");
        let mut shear_drift = Vec::new();
        for step in DP_STEPS {
            let a = monotonic_errors(&dp, Uniaxial::Stress, 1.0, step).drift;
            let b = monotonic_errors(&dp, Uniaxial::Strain, 1.0, step).drift;
            let path = drive(&Material::VonMises(dp), &non_proportional_path(&dp), step * ey);
            let (c, _) = drift_of(&dp, &path);
            eprintln!("  {step:6.2}   {a:+.3e}      {b:+.3e}      {c:+.3e}");
            shear_drift.push(c);
        }
        for w in shear_drift[2..].windows(2) {
            assert!(w[1] < w[0] && w[1] > 0.0, "{name}: Dp drift does not shrink with the step: {shear_drift:?}");
        }
        let slope = loglog_slope(&DP_STEPS[3..], &shear_drift[3..]);
        eprintln!("  fitted order of the tension+shear drift (Δε/ε_y ≤ 0.3): {slope:.3}");
        assert!(slope >= 0.8, "{name}: drift order {slope}");
    }
}

/// Unloading: uniaxial stress to ±10 ε_y, then back to the closed-form residual strain
/// ε_res = ε_max − σ_max/E.
///
/// Expected: unloading is elastic with slope E and ε̄p frozen; the stress reaches zero exactly at
/// ε_res. Radial return is exact on the loading branch (see above), and the unloading steps are
/// Hooke's law, so slope, ε̄p and the residual stress at ε_res agree with the closed form within
/// 1e-8 (relative to E, ε̄p and σy). The Dp matrix unloads with slope E as well (asserted the same
/// way, the slope is Hooke's law), and its residual-strain error is that of its loading branch
/// (first order, printed).
#[test]
fn unloading_slope_and_residual_strain() {
    for (name, law) in LAWS {
        for integrator in INTEGRATORS {
            let m = vm(law, integrator);
            let ey = uniaxial::uniaxial_stress_yield_strain(&m);
            for sign in [1.0, -1.0] {
                let emax = sign * 10.0 * ey;
                let eres = uniaxial::uniaxial_stress_residual_strain(&m, emax);
                let pmax = uniaxial::uniaxial_stress(&m, emax).plastic_strain_eq;
                assert!((eres - sign * pmax).abs() < 1e-12 * pmax);
                let steps: &[f64] = if integrator == PlasticIntegrator::RadialReturn { &[0.1, 1.0, 3.0] } else { &[1.0, 0.1, 0.01] };
                for &step in steps {
                    let path = run(&m, Uniaxial::Stress, vec![emax, eres], step * ey);
                    let top = path.iter().position(|p| p.strain.0[0] == emax).expect("waypoint reached");
                    let unload = &path[top..];
                    for w in unload.windows(2) {
                        let slope = (w[1].stress.0[0] - w[0].stress.0[0]) / (w[1].strain.0[0] - w[0].strain.0[0]);
                        assert!((slope - E).abs() < 1e-8 * E, "{name} {integrator:?}: unloading slope {slope}");
                        assert!(!w[1].yielding && w[1].plastic_strain_eq == w[0].plastic_strain_eq);
                    }
                    let last = unload.last().unwrap();
                    // Residual plastic strain of the simulation: where its unloading line hits σ = 0.
                    let res_sim = last.strain.0[0] - last.stress.0[0] / E;
                    let err_res = (res_sim - eres).abs() / pmax;
                    let err_p = (last.plastic_strain_eq - pmax).abs() / pmax;
                    if integrator == PlasticIntegrator::RadialReturn {
                        assert!(last.stress.0[0].abs() < 1e-8 * SY, "{name}: σ at ε_res = {}", last.stress.0[0]);
                        assert!(err_res < 1e-8 && err_p < 1e-8, "{name}: residual strain error {err_res}, ε̄p error {err_p}");
                    } else {
                        eprintln!(
                            "Dp unloading, {name}, sign {sign:+}, Δε/ε_y = {step}: residual-strain error {err_res:.3e}·ε̄p, ε̄p error {err_p:.3e}"
                        );
                    }
                }
            }
        }
    }
}

/// Plane stress via `Material::update_plane_stress`: uniaxial stress in the plane (σ_yy = σ_xy = 0
/// iterated by the driver, σ_zz = 0 by the plane-stress update) to ±20 ε_y.
///
/// Expected: σ_zz stays zero to the plane-stress iteration's tolerance (1e-13 of the stress
/// scale; asserted < 1e-10·|σ|∞ at every point), and the path is the 3D uniaxial-stress one:
/// radial return matches the closed form within 1e-8 (as in 3D), including the lateral strains
/// ε_yy = ε_zz = −νσ/E ∓ ε̄p/2; the Dp matrix matches its own 3D mixed-control path within 1e-8·σy
/// (same steps, same integrator; only the iteration differs).
#[test]
fn plane_stress_reproduces_uniaxial_stress() {
    for (name, law) in LAWS {
        for integrator in INTEGRATORS {
            let m = vm(law, integrator);
            let ey = uniaxial::uniaxial_stress_yield_strain(&m);
            for sign in [1.0, -1.0] {
                for step in [0.1, 1.0] {
                    let ps = run(&m, Uniaxial::PlaneStress, vec![sign * 20.0 * ey], step * ey);
                    let d3 = run(&m, Uniaxial::Stress, vec![sign * 20.0 * ey], step * ey);
                    assert_eq!(ps.len(), d3.len());
                    for (p, q) in ps.iter().zip(&d3).skip(1) {
                        let scale = amax(&p.stress);
                        assert!(p.stress.0[2].abs() < 1e-10 * scale, "{name} {integrator:?}: σzz/|σ| = {}", p.stress.0[2] / scale);
                        assert!(p.residual <= 1e-12);
                        let u = uniaxial::uniaxial_stress(&m, p.strain.0[0]);
                        if integrator == PlasticIntegrator::RadialReturn {
                            let err = amax(&(p.stress - SymTensor::new(u.stress, 0.0, 0.0, 0.0, 0.0, 0.0)));
                            assert!(err < 1e-8 * u.stress.abs(), "{name}: plane-stress error {err}");
                            for lat in [p.strain.0[1], p.strain.0[2]] {
                                assert!(
                                    (lat - u.lateral_strain).abs() < 1e-8 * u.lateral_strain.abs(),
                                    "{name}: lateral strain {lat} vs {}",
                                    u.lateral_strain
                                );
                            }
                        } else {
                            let err = amax(&(p.stress - q.stress));
                            assert!(err < 1e-8 * SY, "{name} Dp: plane stress vs 3D {err}");
                        }
                    }
                }
            }
        }
    }
}

/// Valid parameters give finite results everywhere (bad parameters are the scene validator's
/// job): σ_Y and H' finite and H' ≥ 0 for ε̄p from 0 to 1e3, and one huge strain step
/// (1000 ε_y, all components) from a stressed state gives a finite stress and ε̄p for both
/// integrators, radial return on the surface (|f|/σy < 1e-10).
#[test]
fn valid_parameters_give_finite_results() {
    for (name, law) in LAWS {
        for k in -15..=3 {
            let p = if k == -15 { 0.0 } else { 10f64.powi(k) };
            let (s, h) = law.flow_stress_and_modulus(SY, p);
            assert!(s.is_finite() && h.is_finite() && h >= 0.0 && s >= SY, "{name} at {p}");
            assert_eq!(h, law.hardening_modulus(SY, p));
        }
        for integrator in INTEGRATORS {
            let m = vm(law, integrator);
            let ey = SY / E;
            let mut stress = SymTensor::new(50e6, -20e6, 10e6, 5e6, -5e6, 30e6);
            let mut point = PlasticPoint::default();
            let de = SymTensor::new(1.0, -0.7, 0.2, 0.5, -0.3, 0.9) * (1000.0 * ey);
            m.update(&mut stress, &de, &mut point);
            assert!(stress.is_finite() && point.plastic_strain_eq.is_finite() && point.yielding, "{name} {integrator:?}");
            if integrator == PlasticIntegrator::RadialReturn {
                assert!(m.yield_function(&stress, &point).abs() < 1e-10 * SY);
            }
        }
    }
}

/// Rigid rotation of a pre-stressed point: σ += Δt(ωσ − σω) with zero strain rate, spin about z
/// (and, separately, about a skew axis) by 90° in N steps.
///
/// Expected: a rigid rotation leaves every invariant unchanged. The update as the solver does it
/// (forward Euler on the Jaumann term) keeps the trace exactly (tr(ωσ − σω) = 0) but grows the
/// norm: ‖σ + Δθ[W,σ]‖² = ‖σ‖² + Δθ²‖[W,σ]‖² each step, so the von Mises error is
/// ≈ ½·θ·Δθ·‖[W,σ]‖²/‖σ‖² ≤ 2θΔθ — first order in the step angle Δθ = ωΔt (second order per
/// step). Asserted: at N = 1e7 (Δθ = 1.6e-7, bound 2θΔθ = 4.9e-7) trace and von Mises within
/// 1e-6, and the error ratio between N and 10N is ≈ 10 (first order). Printed beside it: a
/// midpoint (RK2) update of the same term, whose invariant error is of third order in Δθ.
#[test]
fn rigid_rotation_keeps_invariants() {
    let sigma0 = SymTensor::new(120e6, -40e6, 30e6, 20e6, -10e6, 50e6);
    let vm0 = sigma0.von_mises();
    let tr0 = sigma0.trace();
    let scale = amax(&sigma0);
    let theta = std::f64::consts::FRAC_PI_2;
    let axes: [(&str, [f64; 3]); 2] = [("z", [0.0, 0.0, 1.0]), ("skew", [1.0, 2.0, 2.0])];
    for (axis_name, a) in axes {
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let (x, y, z) = (a[0] / n, a[1] / n, a[2] / n);
        // Skew spin W with W v = axis × v (unit rate, 1 rad per unit time).
        let w = Matrix3::new(0.0, -z, y, z, 0.0, -x, -y, x, 0.0);
        let mut prev: Option<f64> = None;
        eprintln!("Jaumann rotation by 90° about {axis_name}: N, forward-Euler |Δσ̄|/σ̄, |Δtr|/|σ|∞, midpoint |Δσ̄|/σ̄");
        for exp in [2, 3, 4, 5, 6, 7] {
            let steps = 10usize.pow(exp);
            let dt = theta / steps as f64;
            let mut s = sigma0;
            for _ in 0..steps {
                s += s.jaumann_spin_term(&w) * dt;
            }
            let err_vm = (s.von_mises() - vm0).abs() / vm0;
            let err_tr = (s.trace() - tr0).abs() / scale;
            let err_mid = if exp <= 5 {
                let mut s = sigma0;
                for _ in 0..steps {
                    let half = s + s.jaumann_spin_term(&w) * (0.5 * dt);
                    s += half.jaumann_spin_term(&w) * dt;
                }
                format!("{:.3e}", (s.von_mises() - vm0).abs() / vm0)
            } else {
                "-".into()
            };
            eprintln!("  {steps:>9}  {err_vm:.3e}  {err_tr:.3e}  {err_mid}");
            assert!(err_vm <= 2.0 * theta * dt * 1.01, "error {err_vm} above the first-order bound");
            if let Some(p) = prev {
                let ratio = p / err_vm;
                assert!((8.0..12.0).contains(&ratio), "not first order: ratio {ratio}");
            }
            prev = Some(err_vm);
            if exp == 7 {
                assert!(err_vm < 1e-6 && err_tr < 1e-6, "invariants after 90°: {err_vm}, {err_tr}");
            }
        }
    }
}

/// Accuracy on the non-proportional tension+shear path (no closed form): both integrators
/// against radial return at Δε = 1e-4 e_y (its own error there is ~1e-4 of the one at 1 e_y,
/// first order), final stress and ε̄p, every law.
///
/// Expected: off a proportional path both integrators are first order (backward Euler and
/// forward Euler), so the fitted order over Δε/e_y ∈ {0.3 … 0.01} is ≥ 0.8 for both; the Dp
/// matrix is also exact no longer for linear and perfect hardening. Printed: the error table.
#[test]
fn non_proportional_path_first_order_for_both() {
    let steps = [1.0, 0.3, 0.1, 0.03, 0.01];
    for (name, law) in LAWS {
        let rr = vm(law, PlasticIntegrator::RadialReturn);
        let ey = uniaxial::uniaxial_strain_yield_strain(&rr);
        let reference = *drive(&Material::VonMises(rr), &non_proportional_path(&rr), 1e-4 * ey).last().unwrap();
        eprintln!("tension+shear path, {name}: final-state error |Δσ|∞/σy (|Δε̄p|/e_y)");
        eprintln!("  Δε/e_y   Dp matrix               radial return");
        let mut errs = [Vec::new(), Vec::new()];
        for &step in &steps {
            let mut line = format!("  {step:5.2}");
            for (k, integrator) in INTEGRATORS.iter().enumerate() {
                let m = vm(law, *integrator);
                let last = *drive(&Material::VonMises(m), &non_proportional_path(&m), step * ey).last().unwrap();
                let es = amax(&(last.stress - reference.stress)) / SY;
                let ep = (last.plastic_strain_eq - reference.plastic_strain_eq).abs() / ey;
                line += &format!("    {es:.3e} ({ep:.3e})");
                errs[k].push(es);
            }
            eprintln!("{line}");
        }
        for (k, integrator) in INTEGRATORS.iter().enumerate() {
            let slope = loglog_slope(&steps[1..], &errs[k][1..]);
            eprintln!("  fitted order {integrator:?}: {slope:.3}");
            assert!(slope >= 0.8, "{name} {integrator:?}: order {slope}");
        }
    }
}

/// The driver with an elastic material (no plastic state): uniaxial stress gives σ = Eε with
/// lateral strains −νε (3D and plane stress), uniaxial strain σ_xx = (λ+2G)ε, σ_lat = λε —
/// Hooke's law, so to the mixed-control tolerance (asserted 1e-10 relative).
#[test]
fn driver_with_elastic_material_is_hooke() {
    let el = Elastic { density: 2700.0, youngs_modulus: E, poisson_ratio: 0.3 };
    let mat = Material::Elastic(el);
    let e = 3e-3;
    for path in [StrainPath::UniaxialStress(vec![e, -e]), StrainPath::PlaneStressUniaxial(vec![e, -e])] {
        for p in drive(&mat, &path, 1e-4).iter().skip(1) {
            let x = p.strain.0[0];
            assert!((p.stress.0[0] - E * x).abs() < 1e-10 * E * e, "{path:?}");
            assert!(amax(&SymTensor::new(0.0, p.stress.0[1], p.stress.0[2], p.stress.0[3], p.stress.0[4], p.stress.0[5])) < 1e-10 * E * e);
            assert!((p.strain.0[1] + 0.3 * x).abs() < 1e-10 * e && (p.strain.0[2] + 0.3 * x).abs() < 1e-10 * e);
        }
    }
    for p in drive(&mat, &StrainPath::UniaxialStrain(vec![e]), 1e-4).iter().skip(1) {
        let x = p.strain.0[0];
        assert!((p.stress.0[0] - el.p_wave_modulus() * x).abs() < 1e-10 * E * e);
        assert!((p.stress.0[1] - el.lame_lambda() * x).abs() < 1e-10 * E * e);
    }
}
