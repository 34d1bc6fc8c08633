//! The remedies of issue 11 (items 3–4), each measured on the case where it matters
//! (docs/theory.md (4.6), (12.9), §23):
//!
//! - tangent-scaled hourglass control (`sph.hourglass_scaling = "tangent"`): identical to the
//!   elastic scaling in elastic material (the plate, bit for bit); on the plastic offset punch
//!   (total-Lagrangian, α = 1, dx = 0.5 mm) the force at 0.1 mm against the FEM;
//! - the strain-rate density (`sph.density_rate = "strain_rate"`): the volume error beyond
//!   elastic compression (15.10) of the offset collision over its first 2 ms, default vs remedy;
//! - the artificial stress (`[sph.artificial_stress]`, (7.1)–(7.3)) on the offset collision's
//!   clumping over the 5 ms run (docs/theory.md §4, "Clumping");
//! - Shepard stress smoothing (`[sph.stress_smoothing]`): the stress roughness (23.1) and the
//!   force of the updated-Lagrangian offset punch with and without it;
//! - updated-Lagrangian hourglass control (`[sph.ul_hourglass]`, (23.4)–(23.7)): roughness,
//!   the probes P1–P3 as particle values against the FEM, force and energy balance on the same
//!   punch, and 1 vs 2 threads bit for bit;
//! - the non-local radial return (`[sph.nonlocal_plasticity]`, (23.8)–(23.10)): the same measures
//!   on the punch (the probes also Shepard-interpolated), the uniaxial cube with and without it,
//!   and 1 vs 2 threads bit for bit.
//!
//! Slow (minutes: punch runs of 4000 particles × 3900 steps and two 2 ms collisions), so not in
//! `cargo test-fast`; `cargo test --release --test integration long::remedies:: -- --nocapture` prints the numbers.

use crate::common;
use common::edited_shipped_scene as edited;
use sphsolid::kinematics::ContinuityForm;
use sphsolid::scene::Scene;
use sphsolid::Simulation;
use std::path::Path;

/// Runs to the scene's end time; `each(sim)` after every step.
fn run_to_end<const D: usize>(scene: &Scene, mut each: impl FnMut(&Simulation<D>)) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(scene).unwrap();
    while sim.time() < scene.run.end_time * (1.0 - 1e-12) {
        sim.step(scene.run.end_time - sim.time()).unwrap_or_else(|e| panic!("{}: {e}", scene.name));
        each(&sim);
    }
    sim
}

/// FEM footprint force at 0.1 mm depth of the offset punch (N), from reference/ (the finest
/// mesh, written by verification/punch.py).
fn fem_force_at_final_depth() -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/punch_offset_force_depth.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let last = text.lines().rfind(|l| !l.starts_with('#') && !l.starts_with("depth")).unwrap();
    let cols: Vec<f64> = last.split(',').map(|c| c.trim().parse().unwrap()).collect();
    assert!((cols[0] - 1e-4).abs() < 1e-12, "last reference depth {}", cols[0]);
    cols[1]
}

/// The footprint's force on the block, −F_z of boundary 1 (N).
fn footprint_force(sim: &Simulation<3>) -> f64 {
    -sim.boundary_groups[1].reaction[2]
}

const TL: &str = "gradient_correction = true\nformulation = \"total_lagrangian\"\nhourglass_control = 1.0";

/// In elastic material E_t = E, so the tangent-scaled plate is the shipped plate bit for bit
/// (the pair's min(αE, αE) = αE), after 300 steps of its oscillation.
#[test]
fn tangent_hourglass_equals_elastic_in_elastic_material() {
    let plain = edited("oscillating_plate.toml", &[]);
    let tangent =
        edited("oscillating_plate.toml", &[("hourglass_control = 1.0", "hourglass_control = 1.0\nhourglass_scaling = \"tangent\"")]);
    let (mut a, mut b) = (Simulation::<2>::new(&plain).unwrap(), Simulation::<2>::new(&tangent).unwrap());
    for _ in 0..300 {
        a.step(f64::INFINITY).unwrap();
        b.step(f64::INFINITY).unwrap();
    }
    assert_eq!(a.particles().position, b.particles().position);
    assert_eq!(a.particles().stress, b.particles().stress);
}

/// The plastic offset punch, total-Lagrangian with α = 1, dx = 0.5 mm, at 0.1 mm depth. Measured
/// (punch_offset, 1 thread): α = 0 5006 N (+5.8 %), α = 1 elastic-scaled 7079 N (+49.7 %),
/// α = 1 tangent-scaled 5197 N (+9.9 %), against the FEM's 4730 N. Tolerance 10 %: the
/// discretisation error of the forms without hourglass force at this spacing (updated-Lagrangian
/// +7.6 %, total-Lagrangian α = 0 +5.8 %) plus the finest FEM mesh's own 2 % (it is 1.95 %
/// above its Richardson limit); the elastic-scaled force is five times outside it.
#[test]
fn tangent_hourglass_punch_force_against_fem() {
    let scene = edited("punch_offset.toml", &[("gradient_correction = true", &format!("{TL}\nhourglass_scaling = \"tangent\""))]);
    let sim = run_to_end::<3>(&scene, |_| {});
    let (f, fem) = (footprint_force(&sim), fem_force_at_final_depth());
    let e = f / fem - 1.0;
    eprintln!("TL α = 1 tangent-scaled: {f:.0} N at 0.1 mm, FEM {fem:.0} N: {:+.2} %", 100.0 * e);
    assert!(e.abs() <= 0.10, "tangent-scaled force {f:.0} N is {:+.1} % from the FEM's {fem:.0} N", 100.0 * e);
    let balance = sim.health().largest_balance_error;
    assert!(balance < 0.05, "energy balance {balance}");
}

/// The 2 ms offset collision (paper_offset_collision_5ms capped), steel on aluminium through the
/// SPH sums: the paper's mass-weighted continuity (4.4) loses more than 0.5 % of B's volume
/// beyond elastic compression (measured −0.62 % at 2 ms, −1.39 % at 5 ms), most of it B's top rows
/// weighed by the steel's masses; the default for two densities, (4.4b), and the strain-rate
/// density (4.6) each hold it below 0.5 % at every 100th step (measured −0.029 % and −8.4e-7 at
/// 2 ms; −0.109 % and −1.2e-6 at 5 ms), with the energy balance within the detector's 5 %.
#[test]
fn strain_rate_density_holds_the_volume_of_the_offset_collision() {
    let cap = [("end_time = 5.0e-3", "end_time = 2.0e-3")];
    let base = edited("paper_offset_collision_5ms.toml", &cap);
    let remedy = edited(
        "paper_offset_collision_5ms.toml",
        &[cap[0], ("gradient_correction = true", "gradient_correction = true\ndensity_rate = \"strain_rate\"")],
    );
    let b_error = |sim: &Simulation<3>| sim.volume_errors().into_iter().find(|(n, _)| n == "B").unwrap().1;
    // The volume error at the end and the largest |error| at every 100th step, with the sum
    // `form` (None: the scene's choice).
    let run = |scene: &Scene, form: Option<ContinuityForm>| {
        let mut sim = Simulation::<3>::new(scene).unwrap();
        if let Some(form) = form {
            sim.model.continuity = form;
        }
        let mut worst: f64 = 0.0;
        while sim.time() < scene.run.end_time * (1.0 - 1e-12) {
            sim.step(scene.run.end_time - sim.time()).unwrap_or_else(|e| panic!("{}: {e}", scene.name));
            if sim.steps().is_multiple_of(100) {
                worst = worst.max(b_error(&sim).abs());
            }
        }
        let (end, balance) = (b_error(&sim), sim.health().largest_balance_error);
        (end, worst.max(end.abs()), balance, sim.model.continuity)
    };
    let (paper, _, _, _) = run(&base, Some(ContinuityForm::Mass));
    let (default, default_worst, default_balance, chosen) = run(&base, None);
    let (after, worst, balance, _) = run(&remedy, None);
    eprintln!(
        "offset collision at 2 ms: volume error beyond elastic {:+.3} % (paper's continuity (4.4)), {:+.3} % ({chosen:?}, largest {:.3} %), {after:+.2e} (strain rate; largest {worst:.2e}); balance {default_balance:.2e}, {balance:.2e}",
        100.0 * paper,
        100.0 * default,
        100.0 * default_worst
    );
    assert_eq!(chosen, ContinuityForm::Volume);
    assert!(paper.abs() > 0.005, "the paper's continuity should show the loss: {paper}");
    assert!(default_worst < 0.005, "(4.4b): {default_worst}");
    assert!(worst < 0.005, "remedy: {worst} / {after}");
    assert!(default_balance < 0.05 && balance < 0.05, "energy balance {default_balance} / {balance}");
}

/// The offset collision to 5 ms (the paper's Fig. 10 times) clumps: B's particles under A's
/// centre line, in tension, close to 0.002 dx here (0.0006 dx in the CLI run, whose steps land on
/// the output times; docs/theory.md §4, "Clumping"). The artificial stress of the shipped
/// updated-Lagrangian plate (ε = 0.3, n = 4), acting within each body (7.3), holds the pairs
/// apart. Measured (25 Dec, the CLI run): no same-body pair closer than the clumping distance
/// (0.5 dx), B's volume error beyond elastic −0.107 % (−0.109 % without), largest balance error
/// 1.1e-3 (1.4e-3 without), the base reaction 8.5 % apart (relative L2) from the run without it,
/// B's plastic dissipation 0.93 J (0.85 J without), the term's work −0.025 J. Acting across the
/// contact with the steel as well (the code until 25 Dec) it fed −0.49 J, B's plastic
/// dissipation rose to 1.43 J and a particle beside A's edge was thrown off at 4.98 ms (the
/// kinetic energy 2600× the driven body's). Asserted: without the remedy the run clumps (a pair
/// below 0.1 dx); with it no clumping warning, the volume within the 0.5 % of issue 11, item 3,
/// the balance inside the detector's bound, the term's work within 5 % of the plastic
/// dissipation (the energy balance's own scale: the term must not be a source comparable to the
/// physics), and no burst: the largest kinetic energy within 100× the run's without it (which is
/// the driven steel's, quasi-static).
#[test]
fn artificial_stress_holds_the_offset_collisions_clumping() {
    let base = edited("paper_offset_collision_5ms.toml", &[]);
    let remedy =
        edited("paper_offset_collision_5ms.toml", &[("[contact]", "[sph.artificial_stress]\nepsilon = 0.3\nexponent = 4.0\n\n[contact]")]);
    assert!(base.sph.artificial_stress.is_none() && remedy.sph.artificial_stress.is_some());
    let b_error = |sim: &Simulation<3>| sim.volume_errors().into_iter().find(|(n, _)| n == "B").unwrap().1;
    let run = |scene: &Scene| {
        let mut base_force = Vec::new();
        let mut kinetic: f64 = 0.0;
        let sim = run_to_end::<3>(scene, |sim| {
            if sim.steps().is_multiple_of(1000) {
                base_force.push(sim.boundary_groups[0].reaction[2]);
                kinetic = kinetic.max(sim.energy_state().kinetic);
            }
        });
        (sim, base_force, kinetic)
    };
    let ((without, f0, k0), (with, f1, k1)) = (run(&base), run(&remedy));
    let l2 = (f0.iter().zip(&f1).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / f0.iter().map(|a| a * a).sum::<f64>()).sqrt();
    let (c0, c1) = (without.health().clumping, with.health().clumping);
    let numerical = |sim: &Simulation<3>| sim.state.energy.numerical_dissipation;
    let plastic = |sim: &Simulation<3>| sim.energy_state().plastic;
    eprintln!(
        "offset collision at 5 ms: without / with artificial stress: clumping warnings {} / {}, smallest pair {:?} / {:?} dx, volume error {:+.3} / {:+.3} %, largest balance error {:.2e} / {:.2e}, base reaction L2 apart {:.1} %, numerical dissipation {:.3e} / {:.3e} J against plastic {:.3e} / {:.3e} J, largest kinetic energy (every 1000 steps) {k0:.2e} / {k1:.2e} J",
        c0.warnings,
        c1.warnings,
        c0.smallest_distance_over_dx,
        c1.smallest_distance_over_dx,
        100.0 * b_error(&without),
        100.0 * b_error(&with),
        without.health().largest_balance_error,
        with.health().largest_balance_error,
        100.0 * l2,
        numerical(&without),
        numerical(&with),
        plastic(&without),
        plastic(&with)
    );
    assert!(c0.smallest_distance_over_dx.is_some_and(|d| d < 0.1), "the paper's run no longer clumps: {c0:?}");
    assert_eq!(c1.warnings, 0, "artificial stress: {c1:?}");
    assert!(b_error(&with).abs() < 0.005, "volume error {}", b_error(&with));
    assert!(with.health().largest_balance_error < 0.05, "balance {}", with.health().largest_balance_error);
    assert!(numerical(&with).abs() < 0.05 * plastic(&with), "the term's work: {} J against {} J plastic", numerical(&with), plastic(&with));
    assert!(k1 < 100.0 * k0, "a burst: largest kinetic energy {k1:.3e} J against {k0:.3e} J without the term");
}

/// Updated-Lagrangian offset punch at 0.1 mm with and without the Shepard stress smoothing
/// (θ = 0.5 every 200 steps). Measured here (stepping straight to the end; the CLI run, whose
/// steps land on the output times, smooths at other instants): roughness 0.403 → 0.222, force
/// 5091 → 4814 N (FEM 4730 N: +7.6 % → +1.8 %). The test asserts that the smoothing lowers the roughness by at least a
/// third and does not stiffen the force, which stays within the 10 % of the tangent test above.
/// It does not meet the target for the probes as particle values (≤ 10 %): measured
/// P1 11 %, P2 65 %, P3 32 % (27.8, 118, 40 % without) — the mode grows back between smoothings.
#[test]
fn stress_smoothing_lowers_the_roughness_without_stiffening_the_punch() {
    let plain = edited("punch_offset.toml", &[]);
    let smoothed = edited(
        "punch_offset.toml",
        &[("gradient_correction = true", "gradient_correction = true\n[sph.stress_smoothing]\nweight = 0.5\ninterval = 200")],
    );
    let fem = fem_force_at_final_depth();
    let a = run_to_end::<3>(&plain, |_| {});
    let b = run_to_end::<3>(&smoothed, |_| {});
    let (ra, rb) = (a.stress_roughness()[0].1, b.stress_roughness()[0].1);
    let (fa, fb) = (footprint_force(&a), footprint_force(&b));
    let balance = b.health().largest_balance_error;
    eprintln!(
        "punch_offset roughness {ra:.3} → {rb:.3}; force {fa:.0} → {fb:.0} N (FEM {fem:.0}: {:+.1} → {:+.1} %); balance {balance:.2e}",
        100.0 * (fa / fem - 1.0),
        100.0 * (fb / fem - 1.0)
    );
    assert!(rb < ra * 2.0 / 3.0, "roughness {ra} → {rb}");
    assert!(fb <= fa && (fb / fem - 1.0).abs() <= 0.10, "force {fa} → {fb}, FEM {fem}");
    assert!(balance < 0.05, "energy balance {balance}");
}

/// σzz of the probe particles P1–P3 (the particle nearest each FEM probe point at t = 0, what
/// `probes.csv` reports) at the scene's output times, relative L2 against the FEM history of
/// `reference/punch_offset_probes.csv` at the same depths (tests/integration/long/verification.rs compares the
/// Shepard interpolation the same way); and the run's end state.
fn probe_particle_errors(scene: &Scene) -> (Simulation<3>, [f64; 3]) {
    let (sim, particle, _) = probe_errors(scene);
    (sim, particle)
}

/// σzz at a point by Shepard interpolation over the real particles at their initial positions
/// (the probe follows the material, as in tests/integration/long/verification.rs).
fn shepard_szz(sim: &Simulation<3>, point: &[f64; 3]) -> f64 {
    let q = sphsolid::math::Vector::<3>::new(point[0], point[1], point[2]);
    let kernel = sphsolid::kernel::Kernel::<3>::new(sim.kernel().kind, sim.kernel().support_radius);
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..sim.n_real() {
        let p = sim.particles();
        // The block only (body 0), not a punch body above it.
        if p.body[i] != 0 {
            continue;
        }
        let w = kernel.w((p.initial_position[i] - q).norm()) * p.mass[i] / p.density[i];
        num += w * p.stress[i].0[2];
        den += w;
    }
    num / den
}

/// The probes P1–P3 as particle values (see `probe_particle_errors`) and as Shepard
/// interpolations, each a relative L2 against the FEM history over the output times.
fn probe_errors(scene: &Scene) -> (Simulation<3>, [f64; 3], [f64; 3]) {
    let refs = common::reference::Reference::load("punch_offset_probes.csv");
    let points = refs.header_json("probe points (m)");
    let (depth, probe, szz) = (refs.f64s("depth_m"), refs.strings("probe"), refs.f64s("stress_zz_Pa"));
    let names = ["P1", "P2", "P3"];
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let at: Vec<[f64; 3]> = names
        .iter()
        .map(|n| {
            let p: Vec<f64> = points[n].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            [p[0], p[1], p[2]]
        })
        .collect();
    let ids: Vec<u32> = at.iter().map(|p| sim.particles().id[sim.nearest_particle(p)]).collect();
    let times: Vec<f64> =
        (1..).map(|k| k as f64 * scene.run.output_interval).take_while(|t| *t <= scene.run.end_time * (1.0 + 1e-9)).collect();
    let (mut history, mut shepard) = (vec![Vec::new(); 3], vec![Vec::new(); 3]);
    for &t in &times {
        while sim.time() < t * (1.0 - 1e-12) {
            sim.step(t - sim.time()).unwrap_or_else(|e| panic!("{}: {e}", scene.name));
        }
        for k in 0..3 {
            history[k].push(sim.particles().stress[sim.index_of_id(ids[k])].0[2]);
            shepard[k].push(shepard_szz(&sim, &at[k]));
        }
    }
    let speed = 1.0; // m/s: the footprint's prescribed speed, depth = speed · t
    let fem: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            times
                .iter()
                .map(|t| {
                    let r = (0..depth.len()).find(|&r| probe[r] == names[k] && (depth[r] - speed * t).abs() < 1e-12).unwrap();
                    szz[r]
                })
                .collect()
        })
        .collect();
    let particle = std::array::from_fn(|k| common::reference::relative_l2(&history[k], &fem[k]));
    let interpolated = std::array::from_fn(|k| common::reference::relative_l2(&shepard[k], &fem[k]));
    (sim, particle, interpolated)
}

const UL_HOURGLASS: &str = "gradient_correction = true\n[sph.ul_hourglass]\nalpha = 1.0\nscaling = \"tangent\"";

/// The updated-Lagrangian hourglass control (docs/theory.md (23.4)–(23.7)), α = 1
/// tangent-scaled, on the offset punch at 0.1 mm against the same run without it. Measured
/// (1 thread): roughness (23.1) 0.403 → 0.447; probes P1–P3 as particle values against the FEM
/// 27.8 → 42.0 %, 117.9 → 127.3 %, 40.2 → 33.2 %; footprint force 5091 → 5245 N (FEM 4730 N:
/// +7.6 → +10.9 %); largest balance error 3.2e-3. The target (≤ 10 % as particle values)
/// is NOT met: under the footprint the material has yielded, E_t/E is 1e-3–7e-2 there, and the
/// tangent-scaled penalty is too weak to hold the sublattice displacement (layer 2 of the
/// column x = 4.25, y = 4.75 mm sinks 143 µm under a 100 µm punch, layer 3 20 µm), while the
/// elastic penalty stiffens the force (docs/theory.md §23). The test records the truth: each
/// measured value within ±10 % of its own size (the run is deterministic; the band absorbs
/// round-off across CPUs and compilers, and fails on any real change), the force within 5 % of
/// the uncorrected run (not stiffened beyond it) and within 15 % of the FEM, the balance
/// within the detector's 5 %.
#[test]
fn ul_hourglass_on_the_offset_punch() {
    let fem = fem_force_at_final_depth();
    let (plain, plain_probes) = probe_particle_errors(&edited("punch_offset.toml", &[]));
    let (remedy, probes) = probe_particle_errors(&edited("punch_offset.toml", &[("gradient_correction = true", UL_HOURGLASS)]));
    let (ra, rb) = (plain.stress_roughness()[0].1, remedy.stress_roughness()[0].1);
    let (fa, fb) = (footprint_force(&plain), footprint_force(&remedy));
    let balance = remedy.health().largest_balance_error;
    eprintln!(
        "punch_offset UL hourglass α = 1 tangent: roughness {ra:.3} → {rb:.3}; force {fa:.0} → {fb:.0} N (FEM {fem:.0}: {:+.2} → {:+.2} %); balance {balance:.2e}",
        100.0 * (fa / fem - 1.0),
        100.0 * (fb / fem - 1.0)
    );
    for (k, name) in ["P1", "P2", "P3"].iter().enumerate() {
        eprintln!("  {name} particle value vs FEM: {:.1} % → {:.1} % (target ≤ 10 %: missed)", 100.0 * plain_probes[k], 100.0 * probes[k]);
    }
    let near = |got: f64, measured: f64| (got / measured - 1.0).abs() <= 0.10;
    assert!(near(ra, 0.403) && near(rb, 0.447), "roughness {ra} → {rb}, measured 0.403 → 0.447");
    for (k, (&before, &after)) in [0.278, 1.179, 0.402].iter().zip(&[0.420, 1.273, 0.332]).enumerate() {
        assert!(
            near(plain_probes[k], before) && near(probes[k], after),
            "P{}: {} → {}, measured {before} → {after}",
            k + 1,
            plain_probes[k],
            probes[k]
        );
    }
    assert!((fb / fa - 1.0).abs() <= 0.05 && (fb / fem - 1.0).abs() <= 0.15, "force {fa} → {fb}, FEM {fem}");
    assert!(balance < 0.05, "energy balance {balance}");
}

/// The hourglass pass is a gather over each particle's own list: one thread and two give the
/// same bits (positions, stresses, F through them, and the energy account) after 200 steps of
/// the punch with the remedy.
#[test]
fn ul_hourglass_one_and_two_threads_identical() {
    let scene = edited("punch_offset.toml", &[("gradient_correction = true", UL_HOURGLASS)]);
    assert_same_on_one_and_two_threads(&scene);
}

/// 200 steps of `scene` on one thread and on two: the same positions, stresses and energy
/// balance, bit for bit.
fn assert_same_on_one_and_two_threads(scene: &Scene) {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = Simulation::<3>::new(scene).unwrap();
            for _ in 0..200 {
                sim.step(f64::INFINITY).unwrap();
            }
            (sim.particles().position.clone(), sim.particles().stress.clone(), sim.energy_report().balance_error.to_bits())
        })
    };
    assert!(run(1) == run(2), "1 and 2 threads differ");
}

const NONLOCAL: &str = "gradient_correction = true\n[sph.nonlocal_plasticity]\nweight = 1.0";

/// The non-local radial return (docs/theory.md (23.8)–(23.10)), θ = 1, on the offset punch at
/// 0.1 mm. Measured (the shipped scene otherwise; the run without it is the one of
/// `ul_hourglass_on_the_offset_punch`: R 0.403, 5091 N, P1–P3 27.8 / 117.9 / 40.2 % as particle
/// values, 23.5 / 3.5 / 43.4 % Shepard): roughness (23.1) 0.428; footprint force 4725 N (FEM
/// 4730 N: −0.1 %, the stiffening of the local return gone); P1–P3 as particle values 34.1 /
/// 97.2 / 49.0 %, Shepard-interpolated 29.7 / 7.8 / 47.9 %; largest balance error 1.6e-3. The
/// issue's target (≤ 10 % as particle values) is NOT met: the alternation starts in the elastic
/// range from the corrected boundary rows of the footprint (docs/theory.md §23, diagnosis), and
/// a smooth plastic multiplier leaves the alternating part of the strain increment elastic, so
/// σzz still alternates (column x = 4.25, y = 4.75 mm −395, −106, −444, −69, −322, −87 MPa).
/// The test records the truth: each value within ±10 % of its measured size (deterministic
/// run; the band absorbs round-off across CPUs and compilers), the force within 5 % of the
/// FEM, the balance within the detector's 5 %.
#[test]
fn nonlocal_plasticity_on_the_offset_punch() {
    let fem = fem_force_at_final_depth();
    let (sim, particle, shepard) = probe_errors(&edited("punch_offset.toml", &[("gradient_correction = true", NONLOCAL)]));
    let measured = Measured { roughness: 0.428, particle: [0.341, 0.972, 0.490], shepard: [0.297, 0.078, 0.479] };
    check_punch_remedy("punch_offset non-local return θ = 1", &sim, &particle, &shepard, fem, &measured);
}

/// A punch remedy's measured values (roughness R (23.1), P1–P3 relative L2 as particle values
/// and Shepard-interpolated), each held within ±10 % of its size.
struct Measured {
    roughness: f64,
    particle: [f64; 3],
    shepard: [f64; 3],
}

/// Prints and checks a punch run against its recorded `measured` values, its footprint force
/// within 5 % of the FEM's `fem` (N) and the energy balance within the detector's 5 %.
fn check_punch_remedy(label: &str, sim: &Simulation<3>, particle: &[f64], shepard: &[f64], fem: f64, measured: &Measured) {
    let r = sim.stress_roughness()[0].1;
    let f = footprint_force(sim);
    let balance = sim.health().largest_balance_error;
    eprintln!("{label}: roughness {r:.3}; force {f:.0} N (FEM {fem:.0}: {:+.2} %); balance {balance:.2e}", 100.0 * (f / fem - 1.0));
    for (k, name) in ["P1", "P2", "P3"].iter().enumerate() {
        eprintln!(
            "  {name} vs FEM: particle {:.1} %, Shepard {:.1} % (target ≤ 10 % as particle values: missed)",
            100.0 * particle[k],
            100.0 * shepard[k]
        );
    }
    let near = |got: f64, measured: f64| (got / measured - 1.0).abs() <= 0.10;
    assert!(near(r, measured.roughness), "roughness {r}, measured {}", measured.roughness);
    for (k, (&p, &s)) in measured.particle.iter().zip(&measured.shepard).enumerate() {
        assert!(near(particle[k], p) && near(shepard[k], s), "P{}: {} / {}, measured {p} / {s}", k + 1, particle[k], shepard[k]);
    }
    assert!((f / fem - 1.0).abs() <= 0.05, "force {f}, FEM {fem}");
    assert!(balance < 0.05, "energy balance {balance}");
}

/// The uniaxial cube (power-law hardening, 5 % compression) with and without the non-local
/// return: the SPH cube is not exactly homogeneous (roughness 0.069: free surfaces and the two
/// driven layers), so the multipliers differ from particle to particle and the average moves
/// them; measured largest stress change 5.8e-3 of the largest stress, ε̄p 7.6e-5 of 0.052, the
/// energy balance −3.84e-6 both. Bounds: 1e-2 and 2e-3 relative (the measured values with a
/// margin), the balance within 1e-6 of the local run's. In exactly homogeneous flow the two
/// agree to round-off (`nonlocal_plasticity::tests`).
#[test]
fn nonlocal_plasticity_leaves_the_uniaxial_cube() {
    let plain = edited("uniaxial_cube_power.toml", &[]);
    let nonlocal = edited("uniaxial_cube_power.toml", &[("gradient_correction = true", NONLOCAL)]);
    let (mut a, mut b) = (run_to_end::<3>(&plain, |_| {}), run_to_end::<3>(&nonlocal, |_| {}));
    let n = a.n_real();
    let scale = a.particles().stress[..n].iter().map(|s| s.norm()).fold(0.0, f64::max);
    let ds = (0..n).map(|i| (a.particles().stress[i] - b.particles().stress[i]).norm()).fold(0.0, f64::max);
    let pmax = (0..n).map(|i| a.plastic_point(i).plastic_strain_eq).fold(0.0, f64::max);
    let dp = (0..n).map(|i| (a.plastic_point(i).plastic_strain_eq - b.plastic_point(i).plastic_strain_eq).abs()).fold(0.0, f64::max);
    let (ba, bb) = (a.energy_report().balance_error, b.energy_report().balance_error);
    eprintln!(
        "uniaxial cube: largest stress change {:.2e} relative, ε̄p {:.2e} relative; balance {ba:.2e} → {bb:.2e}",
        ds / scale,
        dp / pmax
    );
    assert!(ds <= 1e-2 * scale && dp <= 2e-3 * pmax, "stress {ds} of {scale}, ε̄p {dp} of {pmax}");
    assert!((ba - bb).abs() <= 1e-6, "balance {ba} → {bb}");
}

/// The non-local pass is a gather in a fixed order: one thread and two give the same bits after
/// 200 steps of the punch with it.
#[test]
fn nonlocal_plasticity_one_and_two_threads_identical() {
    let scene = edited("punch_offset.toml", &[("gradient_correction = true", NONLOCAL)]);
    assert_same_on_one_and_two_threads(&scene);
}

/// The offset punch with the footprint modelled as a body of prescribed particles above the
/// block (three layers of the block's lattice over the footprint, whole velocity −1 m/s,
/// `contact.model = "sph"` so the block's sums include them) instead of a prescribed top row
/// (docs/theory.md §23, "Where the mode comes from"). Measured at 0.1 mm: roughness (23.1) of the
/// block 0.244 (0.403 with the prescribed row); force 4722 N (FEM 4730 N: −0.2 %); σzz down the
/// edge column x = 4.25, y = 4.75 mm −259, −288, −248, −229, −202, −173 MPa (no alternation);
/// probes P1–P3 as particle values 39.0 / 16.8 / 30.6 %, Shepard 13.8 / 6.5 / 31.6 %; largest
/// balance error 2.1e-3. The target (≤ 10 % as particle values) is NOT met: P1 sits on the
/// footprint's edge, whose singular field the 0.5 mm lattice does not resolve. The test records
/// the truth as the others do: each value within ±10 % of its measured size, the force within
/// 5 % of the FEM, the balance within 5 %.
#[test]
fn punch_as_a_prescribed_body_on_the_offset_punch() {
    let scene = edited(
        "punch_offset.toml",
        &[
            ("model = \"none\"", "model = \"sph\""),
            ("# the punch footprint: whole velocity prescribed (sticking)\nbody = \"block\"", "# the punch body\nbody = \"punch\""),
            (
                "region = { min = [0.0005, 0.003, 0.0045], max = [0.0045, 0.007, 0.0051] }",
                "region = { min = [0.0, 0.0, 0.0049], max = [0.01, 0.01, 0.008] }",
            ),
            (
                "max = [0.01, 0.01, 0.005]",
                "max = [0.01, 0.01, 0.005]\n\n[[bodies]]\nname = \"punch\"\nmaterial = \"aluminium\"\nspacing = 0.5e-3\n[bodies.shape]\ntype = \"box\"\nmin = [0.0005, 0.003, 0.005]\nmax = [0.0045, 0.007, 0.0065]",
            ),
        ],
    );
    let fem = fem_force_at_final_depth();
    let (sim, particle, shepard) = probe_errors(&scene);
    let measured = Measured { roughness: 0.244, particle: [0.390, 0.168, 0.306], shepard: [0.138, 0.065, 0.316] };
    check_punch_remedy("punch_offset, punch as a prescribed body", &sim, &particle, &shepard, fem, &measured);
}
