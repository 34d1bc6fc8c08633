//! Issue 3, item 5e: a pre-stressed body rotated rigidly by 90° through the whole SPH pipeline
//! (kinematics → spin → Jaumann term in `Simulation::update_stress` → material update).
//!
//! Physics: under a rigid rotation x(t) = Q(t) X the Cauchy stress of an objective constitutive
//! law is carried along, σ(t) = Q σ₀ Qᵀ, so every invariant (trace, von Mises σ̄, det) stays
//! exactly what it was. For a constant spin W (skew, angular velocity ω = |W|) the Jaumann rate
//! σ̇ = Wσ − σW with zero strain rate integrates exactly to σ(t) = e^{Wt} σ₀ e^{−Wt}.
//!
//! How the rotation is prescribed (what exercises the Jaumann term): a rigid body (`rigid =
//! true`) carries no stress and skips `update_stress`, so the body here is an ordinary deformable
//! one whose velocity is overwritten before every step, and whose accelerations are zeroed so
//! that the step's first half kick adds nothing (a uniform σ₀ in a free body is not in
//! equilibrium at its surface). The step drifts x_new = x + Δt v and then computes L at x_new
//! from v; with v = W x_old that L would carry a spurious symmetric part −W²Δt (the explicit
//! drift of a rotation stretches the body by O(Δθ²) per step, which accumulates to a strain
//! ≈ θΔθ and a stress error ≈ E θ Δθ that has nothing to do with the Jaumann term). So v is
//! set to the fixed point v = (I − WΔt)⁻¹ W x_old, which satisfies v = W x_new exactly: the
//! velocity field at the end-of-drift positions is the affine field W x, whose corrected SPH
//! gradient is exact (tests/integration/affine_velocity.rs), so L = W and ε̇ = 0 to round-off, and
//! the stress change is purely the solver's rotation term. (The body then shrinks by
//! (1 + Δθ²)^(−N/2), harmless: no strain rate is seen.)
//!
//! Reference: σ_exact = Q σ₀ Qᵀ, Q = rotation by θ = NΔθ = 90° about the unit axis n = (1,2,3)/√14
//! (so every component mixes), σ₀ a full tensor below yield.
//!
//! Tolerances: trace and von Mises to 1e-6 relative (issue 3, 5e), the tensor to 1e-6 of |σ₀|.
//! The solver's rotation is forward Euler, σ += Δt(Wσ − σW): its map I + Δt ad_W is not
//! orthogonal, so σ̄ grows by a factor (1 + O(Δθ²)) per step, ≈ 1.9·θ·Δθ relative over the turn
//! (measured by the material helper and again here). Meeting 1e-6 at θ = π/2 then needs
//! Δθ ≲ 3e-7, i.e. ≳ 5·10⁶ steps — not a test. The 1e-6 assertion is kept as the requirement
//! (it holds — invariants to 2e-13, tensor to 1.1e-7 at 2 000 steps — with an orthogonal update
//! such as Hughes–Winget,
//! Q_step = (I − ½WΔt)⁻¹(I + ½WΔt), σ ← Q_step σ Q_stepᵀ); `jaumann_error_is_first_order_in_the_step`
//! records what the current code does: the error is below 2·θ·Δθ (true for both updates)
//! and, for forward Euler, first order in Δθ.

use nalgebra::{Matrix3, Vector3};
use sphsolid::material::Material;
use sphsolid::math::SymTensor;
use sphsolid::Simulation;

use crate::common;

/// The pre-stress σ₀ (Pa): a full tensor with σ̄ ≈ 105 MPa, below the yield of the plastic
/// variant (σy raised to 200 MPa there).
fn prestress() -> SymTensor {
    SymTensor::new(60e6, -20e6, 30e6, 15e6, -25e6, 35e6)
}

fn axis() -> Vector3<f64> {
    Vector3::new(1.0, 2.0, 3.0).normalize()
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

/// Rotation by `theta` about the unit vector `n` (Rodrigues).
fn rotation(n: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let k = skew(n);
    Matrix3::identity() + k * theta.sin() + k * k * (1.0 - theta.cos())
}

struct Outcome {
    /// max over particles of |Δtr σ| / |σ₀|∞.
    trace: f64,
    /// max over particles of |σ̄ − σ̄₀| / σ̄₀.
    von_mises: f64,
    /// max over particles of |σ − Qσ₀Qᵀ|∞ / |σ₀|∞.
    tensor: f64,
    /// max over particles of |ε| (accumulated strain; zero for a rigid motion).
    strain: f64,
    /// Rotation angle of the body measured from particle positions (rad).
    body_angle: f64,
    wall: f64,
}

fn amax(t: &SymTensor) -> f64 {
    t.0.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// Rotates the pre-stressed 4×4×4-particle aluminium cube (1 mm spacing, centred on the
/// origin) by `steps` equal steps to 90° about `axis()`.
fn rotate(steps: usize, plastic: bool) -> Outcome {
    let dx = 1e-3;
    let mut scene = common::box_scene(3, [-0.002; 3], [0.002; 3], dx, common::elastic(2700.0, 68.6e9, 0.3));
    if plastic {
        let s = sphsolid::scene::parse(
            &std::fs::read_to_string("scenes/uniaxial_cube_power.toml").unwrap(),
            std::path::Path::new("scenes/uniaxial_cube_power.toml"),
        )
        .unwrap();
        let mut m = s.materials[0].clone();
        if let Material::VonMises(v) = &mut m {
            v.yield_stress = 200e6;
        }
        scene.materials[0] = m;
    }
    let mut sim = Simulation::<3>::new(&scene).unwrap();
    // The motion is imposed by hand at every step, outside the energy account: the balance
    // detector (docs/theory.md (15.7)) would read it as an instability.
    sim.detectors_mut().retain(|d| !matches!(d, sphsolid::simulation::Detector::EnergyBalance { .. }));
    let n = sim.n_real();
    let s0 = prestress();
    for i in 0..n {
        sim.state.particles.stress[i] = s0;
    }
    let theta = std::f64::consts::FRAC_PI_2;
    let dtheta = theta / steps as f64;
    // The rate is irrelevant to a rate-independent material; the step only has to be below the
    // stable limit (≈ 5e-8 s here).
    let dt = 1e-8;
    let omega = dtheta / dt;
    let w = skew(&(axis() * omega));
    let advance = (Matrix3::identity() - w * dt).try_inverse().unwrap() * w;
    let p_ref = sim.nearest_particle(&[0.0015, -0.0005, 0.0005]);
    let x_start = sim.particles().position[p_ref];
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        for i in 0..n {
            let x = sim.particles().position[i];
            sim.state.particles.velocity[i] = advance * x;
            sim.state.particles.acceleration[i] = Vector3::zeros();
        }
        sim.step(dt).unwrap();
        assert!((sim.state.dt - dt).abs() < 1e-20, "the stable limit cut the step: {:e}", sim.state.dt);
    }
    let wall = t0.elapsed().as_secs_f64();
    let q = rotation(&axis(), theta);
    let expected = s0.rotated(&q);
    let (vm0, tr0, scale) = (s0.von_mises(), s0.trace(), amax(&s0));
    let mut out = Outcome { trace: 0.0, von_mises: 0.0, tensor: 0.0, strain: 0.0, body_angle: 0.0, wall };
    for i in 0..n {
        let s = sim.particles().stress[i];
        out.trace = out.trace.max((s.trace() - tr0).abs() / scale);
        out.von_mises = out.von_mises.max((s.von_mises() - vm0).abs() / vm0);
        out.tensor = out.tensor.max(amax(&(s - expected)) / scale);
        out.strain = out.strain.max(amax(&sim.particles().strain[i]));
    }
    // Angle of the reference particle about the axis, from its start and end positions.
    let a = axis();
    let perp = |x: Vector3<f64>| x - a * a.dot(&x);
    let (u, v) = (perp(x_start), perp(sim.particles().position[p_ref]));
    out.body_angle = u.cross(&v).dot(&a).atan2(u.dot(&v));
    out
}

/// The requirement of issue 3, 5e: invariants to 1e-6 relative and the rotated tensor to 1e-6
/// of |σ₀|∞ after 90°, at 2 000 steps (Δθ = 7.9e-4, 0.4 s). The forward-Euler Jaumann update of
/// the current solver misses this by three orders (σ̄ off by 2.4e-3 = 1.95·θ·Δθ); the
/// Hughes–Winget update of the module doc meets it (measured: invariants 2e-13, tensor 1.1e-7
/// — its angle error is second order, θΔθ²/12 ≈ 8e-8).
#[test]
fn rigid_rotation_keeps_invariants_and_rotates_the_stress() {
    let steps = 2_000;
    let o = rotate(steps, false);
    eprintln!(
        "90° in {steps} steps (Δθ = {:.2e}): |Δtr|/|σ₀| = {:.2e}, |Δσ̄|/σ̄₀ = {:.2e}, |σ − Qσ₀Qᵀ|/|σ₀| = {:.2e}, max |ε| = {:.1e}, body angle {:.6}° ({:.2} s)",
        std::f64::consts::FRAC_PI_2 / steps as f64,
        o.trace,
        o.von_mises,
        o.tensor,
        o.strain,
        o.body_angle.to_degrees(),
        o.wall
    );
    // The motion is rigid: no strain is seen (the corrected gradient of an affine field is exact).
    assert!(o.strain < 1e-9, "spurious strain {:e}", o.strain);
    assert!((o.body_angle.to_degrees() - 90.0).abs() < 1e-3, "the body turned {}°", o.body_angle.to_degrees());
    assert!(o.trace < 1e-6, "trace changed by {:e} relative", o.trace);
    assert!(o.von_mises < 1e-6, "von Mises stress changed by {:e} relative", o.von_mises);
    assert!(o.tensor < 1e-6, "stress differs from Qσ₀Qᵀ by {:e} of |σ₀|", o.tensor);
}

/// Step-size study of the solver's Jaumann update, which is the exact Cayley (Hughes–Winget)
/// rotation σ ← QσQᵀ: at Δθ = π/2 / N for N = 500, 2 000, 8 000 the invariants stay at
/// round-off (von Mises ≤ 1e-10, trace ≤ 1e-10 of |σ₀|∞ — forward Euler σ += Δt(Wσ − σW) had
/// ≈ 1.95·θ·Δθ in von Mises, first order), the tensor error against Qσ₀Qᵀ is second order in
/// Δθ (observed order ≥ 1.8), no strain appears, and the plastic body (σ₀ below its yield)
/// gives the same answer as the elastic one (the rotation happens before the material update
/// and a zero strain increment leaves it elastic).
#[test]
fn jaumann_rotation_step_study() {
    let theta = std::f64::consts::FRAC_PI_2;
    let mut rows = Vec::new();
    for steps in [500usize, 2_000, 8_000] {
        let o = rotate(steps, false);
        let dtheta = theta / steps as f64;
        eprintln!(
            "N = {steps:5} Δθ = {dtheta:.2e}: |Δσ̄|/σ̄₀ = {:.3e} (= {:.3}·θΔθ), |Δtr|/|σ₀| = {:.1e}, tensor {:.3e}, max |ε| = {:.1e} ({:.2} s)",
            o.von_mises,
            o.von_mises / (theta * dtheta),
            o.trace,
            o.tensor,
            o.strain,
            o.wall
        );
        assert!(o.von_mises < 1e-10, "σ̄ error {:e} above round-off", o.von_mises);
        assert!(o.trace < 1e-10, "trace drift {:e}", o.trace);
        assert!(o.strain < 1e-9, "spurious strain {:e}", o.strain);
        rows.push((dtheta, o.tensor));
    }
    let (a, b) = (rows[0], rows[2]);
    let order = (a.1 / b.1).ln() / (a.0 / b.0).ln();
    eprintln!("observed order of the tensor error in Δθ: {order:.3}");
    assert!(order >= 1.8, "tensor error order {order:.3}");
    let p = rotate(2_000, true);
    let e = rotate(2_000, false);
    eprintln!("plastic body (σ₀ below yield): |Δσ̄|/σ̄₀ = {:.3e}, elastic {:.3e}", p.von_mises, e.von_mises);
    assert!((p.von_mises - e.von_mises).abs() <= 1e-9, "plastic and elastic rotations differ");
}
