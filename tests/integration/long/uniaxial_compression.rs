//! Issue 3, items 5c and 5d: SPH uniaxial compression of the aluminium cube of
//! `scenes/uniaxial_cube_{power,linear,perfect}.toml` (docs/theory.md §19) against the closed form
//! of `sphsolid::analytical::uniaxial`, and elastic unloading from 5 % strain.
//!
//! Physics. The 10 mm cube (1 mm spacing, 1000 particles) has symmetry planes on x = 0, y = 0,
//! z = 0; the top layer's z velocity is prescribed (smooth 50 µs ramp, then constant), its x, y are free,
//! the side faces are free: a homogeneous uniaxial-stress state, σ_zz = σ(ε) of the hardening
//! law, every other component zero. SPH is an updated-Lagrangian, finite-strain method
//! (hypoelastic rate form, Jaumann, strain increments ε̇Δt with ε̇ = sym ∇v): in this
//! rotation-free homogeneous motion it integrates the logarithmic strain exactly and returns
//! the Cauchy stress. So the closed form (a small-strain relation σ = f(ε)) is compared in those
//! measures: strain ε = −ln(1 + u_top/H) (H = 9.5 mm, the height of the top particle layer above
//! the z = 0 plane, u_top its displacement) and Cauchy stress. At 5 % the engineering measures
//! differ by 2.6 % in strain and 5 % in area, more than the tolerance, so the measure matters.
//!
//! Measured stress: the axial force the prescribed layers take (`boundary_groups[..].reaction`)
//! over the current cross-section A = A₀·(x̄/x̄₀)(ȳ/ȳ₀) (mean positions of the outer side
//! layers) — what a test machine measures, and it exercises the SPH momentum equation and the
//! boundary treatment, not only the material update. The volume-mean particle σ_zz is
//! reported beside it and must meet the same tolerance.
//!
//! Three changes to the shipped scene, all measured: (1) the z velocity of the
//! second layer (z = 8.5 mm) is prescribed too, to the homogeneous value −v·8.5/9.5 ("grip").
//! With only the top layer prescribed, the two layers within one kernel support of the loaded
//! face carry about half the stress (the symmetric SPH momentum form is not zeroth-order
//! consistent at a surface), stay elastic while the rest flows, and act as a rough platen: the
//! cube barrels, the interior is confined (σ_xx ≈ −10 MPa, σ_yz ≈ −7 MPa at the centre) and the
//! reaction is 4–5 % above the closed form. The grip prescribes the exact homogeneous solution,
//! so the continuum problem is unchanged. (2) Artificial viscosity α = 0.2, β = 0 (now in the
//! scene files): without it near-zero-energy particle modes grow once the cube is plastic
//! (from ~2 % strain, kinetic energy ×10 within 50 µs); its stress ≈ α ρ c (h/2) ε̇ ≈ 0.4 MPa
//! is 0.3 % of the flow stress. (3) 0.8 m/s instead of 1 m/s (end time moved to keep 5 %):
//! the kinetic energy of the homogeneous motion itself is 1.06 % of the elastic strain energy
//! at 1 m/s (perfect plasticity), 0.68–0.80 % at 0.8 m/s. All three are in the scene files
//! (the FEM scripts read only their materials and geometry), and the test checks them.
//!
//! Measured (2 cores, shared; ≈ 27 s CPU and 12 065 steps per loading run): relative L2 of the
//! reaction curve 0.58 % (power, radial return), 0.59 % (power, Dp matrix), 0.76 % (linear),
//! 0.59 % (perfect); of the mean σ_zz 0.14 / 0.15 / 0.12 / 0.19 %; first yield −0.28 / −0.28 /
//! −0.28 / −0.30 %; max K/U after the ramp 0.72 / 0.72 / 0.68 / 0.80 %; unloading slope
//! (reaction) 1.0129 E, (mean σ_zz) 0.9986 E; residual strain +0.04 % from ε̄p_max.
//!
//! Tolerances (issue 3): the stress–strain curve within 2 % relative L2 over the loading curve
//! (samples every 10 steps from t = 0 to 5 %), for the reaction stress and for the mean σ_zz;
//! first yield within 2 % of σy/E, first yield defined as the strain at which the mean particle
//! σ_zz first falls 0.2 % below E·ε (interpolated zero of σ − 0.998 E ε, searched from 0.2 σy/E).
//! The mean stress is used there because first yield (t ≈ 40 µs) falls inside the 50 µs
//! loading ramp, where the reaction also carries the inertia of the accelerating cube (a
//! ±1.5 % ripple, more than the 0.2 % criterion resolves); the same criterion on the reaction,
//! against its own fitted elastic line, is printed. Quasi-static: kinetic energy < 1 % of the
//! elastic strain energy at every sample after the ramp. Unloading (5d): slope within 2 % of E
//! (least squares over the part of the unloading between 80 % and 20 % of the peak stress) and
//! residual strain at zero stress within 2 % of ε̄p_max = ε_max − σ(ε_max)/E.
//!
//! Unloading is done without a new API: the loading run is decelerated smoothly to rest by
//! walking the ramp clock (`sim.time()`, which only the velocity ramps read) back through the
//! smooth ramp, then the state is moved into a second `Simulation` of the same scene whose
//! prescribed velocities point up (smooth ramp from zero), so the top never jumps in velocity.
//!
//! Run with `--nocapture` for every measured number.

use sphsolid::analytical::uniaxial;
use sphsolid::material::{Material, PlasticIntegrator, VonMises};
use sphsolid::scene::{BoundaryKind, Ramp, Scene};
use sphsolid::Simulation;
use std::path::Path;
use std::time::Instant;

/// Height of the top particle layer above the symmetry plane z = 0 (m).
const H: f64 = 0.0095;
/// z of the second (grip) layer (m).
const GRIP_Z: f64 = 0.0085;
/// Lateral coordinate of the outer side layers at t = 0 (m).
const OUTER: f64 = 0.0095;
/// Cross-section at t = 0 (m²).
const A0: f64 = 1e-4;

#[derive(Clone, Copy, Debug, Default)]
struct Sample {
    time: f64,
    /// Logarithmic axial strain, positive in compression.
    strain: f64,
    /// Axial Cauchy stress from the reaction, positive in compression (Pa).
    stress: f64,
    /// Volume-mean particle −σ_zz (Pa).
    mean_stress: f64,
    kinetic: f64,
    strain_energy: f64,
}

fn load_scene(law: &str, integrator: PlasticIntegrator) -> Scene {
    let file = format!("scenes/uniaxial_cube_{law}.toml");
    let mut scene = sphsolid::scene::load(Path::new(&file)).unwrap();
    if let Material::VonMises(v) = &mut scene.materials[0] {
        v.integrator = integrator;
    } else {
        panic!("{file}: the cube must be plastic");
    }
    // 0.8 m/s instead of the scene's 1 m/s, the end time moved so the top still travels 5 % of
    // H: the kinetic energy of the homogeneous motion itself (½ m v²/3 axially plus the lateral
    // flow) is ≈ 1.06 % of the elastic strain energy at 1 m/s, 0.68 % at 0.8 m/s.
    // The scenes carry the three set-up choices (grip, 0.8 m/s, weak viscosity); check the
    // ones the numbers below depend on, so an edit of the scene cannot pass silently.
    let ramp = ramp_duration(&scene);
    let BoundaryKind::Velocity { velocity, .. } = scene.boundaries[0].kind else {
        panic!("{file}: boundaries[0] must be the top velocity")
    };
    assert_eq!(velocity[2], -0.8, "{file}: top velocity");
    assert!((scene.run.end_time - (0.05 * H / 0.8 + 0.5 * ramp)).abs() < 1e-12, "{file}: end time for 5 % strain");
    let grip = &scene.boundaries[1];
    let (lo, hi) = (grip.region.min[2], grip.region.max[2]);
    assert!(
        lo > GRIP_Z - 0.001 && lo <= GRIP_Z && (GRIP_Z..GRIP_Z + 0.001).contains(&hi),
        "{file}: boundaries[1] must select the grip layer only"
    );
    if let BoundaryKind::Velocity { velocity, .. } = grip.kind {
        assert!((velocity[2] - (-0.8 * GRIP_Z / H)).abs() < 1e-12, "{file}: grip velocity");
    }
    scene
}

fn material(scene: &Scene) -> VonMises {
    match &scene.materials[0] {
        Material::VonMises(v) => *v,
        _ => unreachable!(),
    }
}

fn top_velocity(scene: &Scene) -> f64 {
    match scene.boundaries[0].kind {
        BoundaryKind::Velocity { velocity, .. } => velocity[2],
        _ => panic!("boundaries[0] must be the top velocity boundary"),
    }
}

fn ramp_duration(scene: &Scene) -> f64 {
    match scene.boundaries[0].ramp {
        Ramp::Smooth { duration } | Ramp::Linear { duration } => duration,
        Ramp::None => 0.0,
    }
}

struct Probe {
    top: Vec<usize>,
    outer_x: Vec<usize>,
    outer_y: Vec<usize>,
}

impl Probe {
    fn new(sim: &Simulation<3>) -> Self {
        let p = &sim.particles().initial_position;
        let sel = |f: &dyn Fn(usize) -> bool| (0..sim.n_real()).filter(|&i| f(i)).collect::<Vec<_>>();
        Probe {
            top: sel(&|i| (p[i][2] - H).abs() < 1e-9),
            outer_x: sel(&|i| (p[i][0] - OUTER).abs() < 1e-9),
            outer_y: sel(&|i| (p[i][1] - OUTER).abs() < 1e-9),
        }
    }

    fn sample(&self, sim: &mut Simulation<3>) -> Sample {
        let e = sim.energy_report();
        let p = &sim.particles();
        let mean = |set: &[usize], k: usize| set.iter().map(|&i| p.position[i][k]).sum::<f64>() / set.len() as f64;
        let u_top = mean(&self.top, 2) - H;
        let area = A0 * (mean(&self.outer_x, 0) / OUTER) * (mean(&self.outer_y, 1) / OUTER);
        let force: f64 = sim.boundary_groups.iter().map(|g| g.reaction[2]).sum();
        let (mut sv, mut v) = (0.0, 0.0);
        for i in 0..sim.n_real() {
            let vol = p.mass[i] / p.density[i];
            sv += -p.stress[i].0[2] * vol;
            v += vol;
        }
        Sample {
            time: sim.time(),
            strain: -(1.0 + u_top / H).ln(),
            stress: -force / area,
            mean_stress: sv / v,
            kinetic: e.kinetic,
            strain_energy: e.strain_energy,
        }
    }
}

/// Relative L2 error of `f(sample)` against the closed form over the samples.
fn relative_l2(samples: &[Sample], m: &VonMises, f: impl Fn(&Sample) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for s in samples {
        let exact = uniaxial::uniaxial_stress(m, s.strain).stress;
        num += (f(s) - exact).powi(2);
        den += exact * exact;
    }
    (num / den).sqrt()
}

struct Loading {
    samples: Vec<Sample>,
    sim: Simulation<3>,
    probe: Probe,
    wall: f64,
}

/// Runs the scene's loading to its end time, sampling every `every` steps.
fn load(scene: &Scene, every: u64) -> Loading {
    let t0 = Instant::now();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let probe = Probe::new(&sim);
    assert_eq!(probe.top.len(), 100);
    let end = scene.run.end_time;
    let mut samples = vec![probe.sample(&mut sim)];
    while sim.time() < end * (1.0 - 1e-12) {
        sim.step(end - sim.time()).unwrap();
        if sim.steps().is_multiple_of(every) || sim.time() >= end * (1.0 - 1e-12) {
            samples.push(probe.sample(&mut sim));
        }
    }
    sim.check_health().unwrap();
    Loading { samples, sim, probe, wall: t0.elapsed().as_secs_f64() }
}

struct Checked {
    l2_reaction: f64,
    l2_mean: f64,
    yield_strain: f64,
    elastic_slope: f64,
    max_kinetic_ratio: f64,
}

/// The 5c measures of a loading curve (printed and returned).
fn check_loading(label: &str, scene: &Scene, run: &Loading) -> Checked {
    let m = material(scene);
    let e = m.elastic.youngs_modulus;
    let ey = uniaxial::uniaxial_stress_yield_strain(&m);
    let s = &run.samples;
    let l2_reaction = relative_l2(s, &m, |x| x.stress);
    let l2_mean = relative_l2(s, &m, |x| x.mean_stress);
    // Initial elastic slope of the reaction curve, least squares through the origin on 0.2–0.7 ε_y.
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for x in s.iter().filter(|x| x.strain >= 0.2 * ey && x.strain <= 0.7 * ey) {
        sxy += x.strain * x.stress;
        sxx += x.strain * x.strain;
    }
    let slope = sxy / sxx;
    // First yield: where a curve first falls 0.2 % below its elastic line (interpolated zero of
    // σ − 0.998·slope·ε, searched from 0.2 ε_y on).
    let first_yield = |f: &dyn Fn(&Sample) -> f64, slope: f64| {
        let dev = |x: &Sample| f(x) - 0.998 * slope * x.strain;
        for w in s.windows(2) {
            if w[0].strain >= 0.2 * ey && dev(&w[0]) >= 0.0 && dev(&w[1]) < 0.0 {
                let t = dev(&w[0]) / (dev(&w[0]) - dev(&w[1]));
                return w[0].strain + t * (w[1].strain - w[0].strain);
            }
        }
        f64::NAN
    };
    let yield_strain = first_yield(&|x| x.mean_stress, e);
    let yield_reaction = first_yield(&|x| x.stress, slope);
    eprintln!(
        "{label}: first yield (mean σzz leaves E·ε by 0.2 %) at {:.4e} = {:+.2} % from σy/E = {:.4e}; (reaction leaves its own line S_el·ε by 0.2 %: {:.4e}, {:+.2} %)",
        yield_strain,
        100.0 * (yield_strain / ey - 1.0),
        ey,
        yield_reaction,
        100.0 * (yield_reaction / ey - 1.0)
    );
    let ramp = ramp_duration(scene);
    let after: Vec<&Sample> = s.iter().filter(|x| x.time >= ramp).collect();
    let worst = after.iter().max_by(|a, b| (a.kinetic / a.strain_energy).partial_cmp(&(b.kinetic / b.strain_energy)).unwrap()).unwrap();
    let max_kinetic_ratio = worst.kinetic / worst.strain_energy;
    eprintln!(
        "{label}: worst K/U_strain after the ramp at t = {:.3e} s: K = {:.3e} J, U_strain = {:.3e} J",
        worst.time, worst.kinetic, worst.strain_energy
    );
    let last = s.last().unwrap();
    let exact_last = uniaxial::uniaxial_stress(&m, last.strain).stress;
    eprintln!(
        "{label}: {} samples, {} steps, {:.1} s; at ε_ln = {:.4}: σ(reaction/A) = {:.2} MPa, mean σzz = {:.2} MPa, closed form {:.2} MPa",
        s.len(),
        run.sim.steps(),
        run.wall,
        last.strain,
        last.stress / 1e6,
        last.mean_stress / 1e6,
        exact_last / 1e6
    );
    eprintln!(
        "{label}: relative L2 over the curve: reaction {:.3} %, mean σzz {:.3} %; reaction elastic slope S_el/E = {:.4}; max K/U_strain after the ramp {:.3} %",
        100.0 * l2_reaction,
        100.0 * l2_mean,
        slope / e,
        100.0 * max_kinetic_ratio
    );
    // A few points of the curve, for the record.
    for f in [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 34.0] {
        if let Some(x) = s.iter().find(|x| x.strain >= f * ey) {
            let ex = uniaxial::uniaxial_stress(&m, x.strain).stress;
            eprintln!(
                "{label}:   ε_ln = {:.5}: reaction {:8.3} MPa ({:+.2} %), mean σzz {:8.3} MPa ({:+.2} %), closed form {:8.3} MPa",
                x.strain,
                x.stress / 1e6,
                100.0 * (x.stress / ex - 1.0),
                x.mean_stress / 1e6,
                100.0 * (x.mean_stress / ex - 1.0),
                ex / 1e6
            );
        }
    }
    Checked { l2_reaction, l2_mean, yield_strain, elastic_slope: slope, max_kinetic_ratio }
}

fn assert_loading(label: &str, scene: &Scene, c: &Checked) {
    let ey = uniaxial::uniaxial_stress_yield_strain(&material(scene));
    assert!(c.l2_reaction < 0.02, "{label}: reaction curve L2 error {:.3} %", 100.0 * c.l2_reaction);
    assert!(c.l2_mean < 0.02, "{label}: mean-stress curve L2 error {:.3} %", 100.0 * c.l2_mean);
    assert!((c.yield_strain / ey - 1.0).abs() < 0.02, "{label}: first yield at {:e}, σy/E = {ey:e}", c.yield_strain);
    assert!(c.max_kinetic_ratio < 0.01, "{label}: kinetic energy {:.3} % of strain energy", 100.0 * c.max_kinetic_ratio);
    let _ = c.elastic_slope;
}

fn loading_test(law: &str, integrator: PlasticIntegrator) {
    let scene = load_scene(law, integrator);
    let run = load(&scene, 10);
    let label = format!("{law}/{integrator:?}");
    let c = check_loading(&label, &scene, &run);
    assert_loading(&label, &scene, &c);
}

#[test]
fn power_law_radial_return_follows_the_closed_form() {
    loading_test("power", PlasticIntegrator::RadialReturn);
}

#[test]
fn power_law_dp_matrix_follows_the_closed_form() {
    loading_test("power", PlasticIntegrator::DpMatrix);
}

#[test]
fn linear_hardening_radial_return_follows_the_closed_form() {
    loading_test("linear", PlasticIntegrator::RadialReturn);
}

#[test]
fn perfect_plasticity_radial_return_follows_the_closed_form() {
    loading_test("perfect", PlasticIntegrator::RadialReturn);
}

/// 5d: power law, radial return, loaded to 5 % (the loading curve is checked as above), brought
/// smoothly to rest, then unloaded at 0.5 m/s until the axial stress has crossed zero.
#[test]
fn power_law_unloading_is_elastic_with_the_closed_form_residual_strain() {
    let scene = load_scene("power", PlasticIntegrator::RadialReturn);
    let m = material(&scene);
    let e = m.elastic.youngs_modulus;
    let mut run = load(&scene, 10);
    let c = check_loading("unloading run, loading part", &scene, &run);
    let t0 = Instant::now();

    // Decelerate: walk the ramp clock back through the smooth ramp (r: 1 → 0 over `ramp`).
    let ramp = ramp_duration(&scene);
    let mut back = 0.0;
    let mut samples = Vec::new();
    while back < ramp {
        let dt = run.sim.stable_time_step().min(ramp - back);
        run.sim.state.time = ramp - back - dt;
        run.sim.step(dt).unwrap();
        back += dt;
        samples.push(run.probe.sample(&mut run.sim));
    }
    let peak = *samples.iter().max_by(|a, b| a.strain.partial_cmp(&b.strain).unwrap()).unwrap();
    let rest_top_v = run.probe.top.iter().map(|&i| run.sim.particles().velocity[i][2].abs()).fold(0.0, f64::max);

    // Unload: the same scene with the prescribed velocities reversed (0.5 m/s up, smooth ramp
    // from zero over 10 µs), taking over the state.
    let mut up = scene.clone();
    let v_load = top_velocity(&scene);
    let v_up = -0.5 * v_load.signum();
    for (k, scale) in [(0, 1.0), (1, GRIP_Z / H)] {
        if let BoundaryKind::Velocity { velocity, .. } = &mut up.boundaries[k].kind {
            velocity[2] = v_up * scale;
        }
        up.boundaries[k].ramp = Ramp::Smooth { duration: 1e-5 };
    }
    let mut sim = Simulation::<3>::new(&up).unwrap();
    sim.state.particles = run.sim.state.particles.clone();
    sim.state.plastic = run.sim.state.plastic.clone();
    sim.state.energy = run.sim.state.energy;
    let start_stress = peak.stress;
    let mut unload = vec![run.probe.sample(&mut sim)];
    // The first step rebuilds neighbours and ghosts from the taken-over positions (they moved
    // far more than the Verlet skin since this simulation's construction).
    while unload.last().unwrap().stress > -0.05 * start_stress && sim.time() < 2e-4 {
        sim.step(f64::INFINITY).unwrap();
        if sim.steps().is_multiple_of(5) {
            unload.push(run.probe.sample(&mut sim));
        }
    }
    sim.check_health().unwrap();
    let wall = t0.elapsed().as_secs_f64();

    // Slope between 80 % and 20 % of the peak stress.
    let part: Vec<&Sample> = unload.iter().filter(|x| x.stress <= 0.8 * start_stress && x.stress >= 0.2 * start_stress).collect();
    let n = part.len() as f64;
    let (mx, my) = (part.iter().map(|x| x.strain).sum::<f64>() / n, part.iter().map(|x| x.stress).sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for x in &part {
        sxy += (x.strain - mx) * (x.stress - my);
        sxx += (x.strain - mx).powi(2);
    }
    let slope = sxy / sxx;
    let mean_part: Vec<(f64, f64)> = part.iter().map(|x| (x.strain, x.mean_stress)).collect();
    let (mmx, mmy) = (mean_part.iter().map(|x| x.0).sum::<f64>() / n, mean_part.iter().map(|x| x.1).sum::<f64>() / n);
    let (mut msxy, mut msxx) = (0.0, 0.0);
    for x in &mean_part {
        msxy += (x.0 - mmx) * (x.1 - mmy);
        msxx += (x.0 - mmx).powi(2);
    }
    let mean_slope = msxy / msxx;
    // Residual strain: zero crossing of the reaction stress.
    let mut residual = f64::NAN;
    for w in unload.windows(2) {
        if w[0].stress > 0.0 && w[1].stress <= 0.0 {
            let f = w[0].stress / (w[0].stress - w[1].stress);
            residual = w[0].strain + f * (w[1].strain - w[0].strain);
            break;
        }
    }
    let expected_residual = uniaxial::uniaxial_stress_residual_strain(&m, peak.strain);
    let mean_peq: f64 = (0..sim.n_real()).map(|i| sim.plastic_point(i).plastic_strain_eq).sum::<f64>() / sim.n_real() as f64;
    eprintln!(
        "unloading: peak ε_ln = {:.5} at σ = {:.2} MPa (closed form {:.2}); at rest |v_top| = {rest_top_v:.1e} m/s; {} unloading samples, {} in the fit, {:.1} s",
        peak.strain,
        peak.stress / 1e6,
        uniaxial::uniaxial_stress(&m, peak.strain).stress / 1e6,
        unload.len(),
        part.len(),
        wall
    );
    eprintln!(
        "unloading: slope (reaction) / E = {:.4} ({:+.2} %), slope (mean σzz) / E = {:.4}; residual strain {:.5e} vs ε̄p_max = {:.5e} ({:+.3} %); mean particle ε̄p {:.5e}",
        slope / e,
        100.0 * (slope / e - 1.0),
        mean_slope / e,
        residual,
        expected_residual,
        100.0 * (residual / expected_residual - 1.0),
        mean_peq
    );
    assert_loading("unloading run, loading part", &scene, &c);
    assert!((slope / e - 1.0).abs() < 0.02, "unloading slope {:.4} E", slope / e);
    assert!((residual / expected_residual - 1.0).abs() < 0.02, "residual strain {residual:e} vs {expected_residual:e}");
}
