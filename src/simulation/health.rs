//! Instability detection after every step (docs/theory.md §15, "Instability detection",
//! (15.4)–(15.9)). The detectors are data: a list of [`Detector`]s with their bounds, set up
//! from the scene's `[stability]` table; each judges the measures of a [`Sweep`] (energies,
//! extremes, the first non-finite particle; fixed blocks folded in order, so the same for any
//! thread count) and returns an optional [`Diagnosis`] naming the cause, the particle and its
//! body. After a step the stress-side measures come folded out of the stress update's loop
//! (`stress.rs`) and one light pass adds the velocities' ([`Simulation::sweep_after_step`]);
//! [`Simulation::sweep`] measures any state in one pass. The first detector of the list
//! that fires stops the run. Clumping needs pairs, so it runs on its own cadence
//! ([`CLUMP_INTERVAL`]) and also keeps a warning count.
//!
//! Nothing here changes the state: a stable run's results are those of a run without it.

use super::Simulation;
use crate::monitor::EnergyState;
use crate::neighbours::CellGrid;
use crate::scene::{BoundaryKind, Stability};
use crate::Result;
use rayon::prelude::*;
use std::ops::Range;

/// Particles per block of the passes (the block results are folded in block order). Small
/// enough that a body of a few thousand particles still splits over the threads (the stress
/// update folds in these blocks, and rayon splits it only at block boundaries).
pub(super) const BLOCK: usize = 256;

/// Steps between two clumping checks (15.9): a pair check costs about a third of a step
/// (`benches/health.rs`), so it runs on this cadence rather than every step (0.3 % of a step).
pub const CLUMP_INTERVAL: u64 = 100;

/// Start-up allowance c of the energy-balance bound ε_E + c/n at step n (15.7): the powers
/// booked at the half-step velocity lag the kicks by ½Δt·a, a relative error (2p + 1)/(4n)
/// of the dissipated energy after n steps of a load growing as tᵖ from rest; c = 2 covers
/// p ≤ 3.5 (a smooth traction ramp gives p = 3).
pub const BALANCE_STARTUP_ALLOWANCE: f64 = 2.0;

/// What went wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    /// A position, velocity, acceleration, stress or density is NaN or infinite (15.4).
    NonFinite,
    /// ρ/ρ₀ (total-Lagrangian: 1/det F) outside its bounds (15.5).
    DensityRatio,
    /// A particle faster than the scene's speed limit (15.6).
    Speed,
    /// Energy-balance error (16.8) above its bound (15.7).
    EnergyBalance,
    /// Strain energy or plastic dissipation negative beyond the tolerance (15.8).
    NegativeEnergy,
    /// Too large a share of a body's particles with a same-body neighbour too close (15.9).
    Clumping,
}

impl Cause {
    /// The name the messages start with.
    pub fn name(self) -> &'static str {
        match self {
            Cause::NonFinite => "non-finite state",
            Cause::DensityRatio => "density ratio",
            Cause::Speed => "speed",
            Cause::EnergyBalance => "energy balance",
            Cause::NegativeEnergy => "negative energy",
            Cause::Clumping => "clumping",
        }
    }
}

/// One check and its bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Detector {
    /// (15.4)
    NonFinite,
    /// (15.5): ρ/ρ₀ must stay in [min, max].
    DensityRatio { min: f64, max: f64 },
    /// (15.6): |v| ≤ limit (m/s).
    Speed { limit: f64 },
    /// (15.7): |balance error| ≤ bound + c/n.
    EnergyBalance { bound: f64 },
    /// (15.8): U_strain, D_plastic ≥ −tolerance · E_scale.
    NegativeEnergy { tolerance: f64 },
    /// (15.9): a pair closer than distance · dx is clumped; more than `fraction` of a body's
    /// particles clumped stops the run.
    Clumping { distance: f64, fraction: f64 },
}

/// A detector's finding.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnosis {
    pub cause: Cause,
    /// Step and time (s) of the state that failed the check.
    pub step: u64,
    pub time: f64,
    /// Id (`particles.id`) of the worst particle, for the per-particle checks.
    pub particle: Option<u32>,
    /// The body of that particle (or of the clumped share).
    pub body: Option<String>,
    /// The measured value and the bound it broke (units of the check).
    pub value: f64,
    pub bound: f64,
    /// The whole text (starts with "unstable (<cause>)").
    pub message: String,
}

/// What the clumping checks saw over the run (warnings: a clumped pair below the error share).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ClumpingRecord {
    /// Checks made.
    pub checks: u64,
    /// Checks that found at least one clumped particle.
    pub warnings: u64,
    /// Most clumped particles found in one check (all bodies).
    pub max_clumped_particles: u64,
    /// Smallest same-body pair distance over dx seen (null if never checked).
    pub smallest_distance_over_dx: Option<f64>,
}

/// Per-body constants of the pass.
#[derive(Clone, Copy, Debug)]
struct BodyConstants {
    /// ρ₀ (kg/m³).
    reference_density: f64,
    /// The elastic constants, for the strain energy density (9.4).
    elastic: crate::material::Elastic,
    deformable: bool,
    plastic: bool,
}

/// The detectors and what they remember between steps.
#[derive(Clone, Debug, Default)]
pub struct Health {
    /// In priority order: the first that fires is reported.
    pub detectors: Vec<Detector>,
    /// (body, particle range) of the fused pass: each body cut into blocks of [`BLOCK`].
    blocks: Vec<(usize, Range<usize>)>,
    bodies: Vec<BodyConstants>,
    /// E_scale of (16.8) as the detector meets it: the largest over every step (J).
    scale: f64,
    /// Largest |balance error| of the steps checked so far (start-up steps included).
    pub largest_balance_error: f64,
    /// Largest |balance error| / its bound ε_E + 2/n over the steps (< 1: never stopped).
    pub largest_balance_to_bound: f64,
    pub clumping: ClumpingRecord,
    /// The finding that stopped the run, if any.
    pub diagnosis: Option<Diagnosis>,
    /// The stress-side measures of the last stress update, per block of each deformable body
    /// in order (folded by `Simulation::update_stress`).
    pub(super) stress_blocks: Vec<StressBlock>,
}

/// What the detectors remember across steps (besides their bounds, which come from the
/// scene): what a restart must carry for the run to go on as if never stopped.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HealthRecord {
    /// E_scale of (16.8) as the detector met it (J).
    pub scale: f64,
    pub largest_balance_error: f64,
    pub largest_balance_to_bound: f64,
    pub clumping: ClumpingRecord,
}

impl Health {
    /// What a checkpoint stores of the detectors.
    pub fn record(&self) -> HealthRecord {
        HealthRecord {
            scale: self.scale,
            largest_balance_error: self.largest_balance_error,
            largest_balance_to_bound: self.largest_balance_to_bound,
            clumping: self.clumping,
        }
    }

    /// Takes over a checkpoint's record (the detectors and bounds stay those of the scene).
    pub(super) fn set_record(&mut self, r: HealthRecord) {
        self.scale = r.scale;
        self.largest_balance_error = r.largest_balance_error;
        self.largest_balance_to_bound = r.largest_balance_to_bound;
        self.clumping = r.clumping;
    }
}

/// What the stress update measures of one particle for the detectors.
#[derive(Clone, Copy, Debug)]
pub(super) struct StressMeasure {
    /// V u(σ) (J) and m e (J).
    pub strain: f64,
    pub work: f64,
    /// ρ/ρ₀.
    pub ratio: f64,
    /// σ, ρ and e all finite.
    pub finite: bool,
}

/// The stress-side measures of one block.
#[derive(Clone, Copy, Debug)]
pub(super) struct StressBlock {
    pub strain: f64,
    /// Σ m e; for an elastic body, set to `strain` (no plastic dissipation).
    pub work: f64,
    pub non_finite: Option<usize>,
    pub densest: (f64, usize),
    pub thinnest: (f64, usize),
}

impl Default for StressBlock {
    fn default() -> Self {
        StressBlock { strain: 0.0, work: 0.0, non_finite: None, densest: (f64::NEG_INFINITY, 0), thinnest: (f64::INFINITY, 0) }
    }
}

impl StressBlock {
    /// Adds particle `i` (in index order within the block).
    #[inline(always)]
    pub fn add(&mut self, i: usize, m: &StressMeasure) {
        self.strain += m.strain;
        self.work += m.work;
        if !m.finite && self.non_finite.is_none() {
            self.non_finite = Some(i);
        }
        if m.ratio > self.densest.0 {
            self.densest = (m.ratio, i);
        }
        if m.ratio < self.thinnest.0 {
            self.thinnest = (m.ratio, i);
        }
    }
}

/// Sums and extremes of one fused pass: what the per-particle detectors judge.
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    pub energy: EnergyState,
    /// Lowest index of a particle with a non-finite field, if any.
    non_finite: Option<usize>,
    /// Largest |v|² (m²/s²) and its particle.
    fastest: (f64, usize),
    /// Smallest and largest ρ/ρ₀ of the deformable particles, and their particles.
    densest: (f64, usize),
    thinnest: (f64, usize),
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep {
            energy: EnergyState::default(),
            non_finite: None,
            fastest: (0.0, 0),
            densest: (f64::NEG_INFINITY, 0),
            thinnest: (f64::INFINITY, 0),
        }
    }
}

impl Sweep {
    /// Folds the next block's sweep in (blocks in index order: ties keep the lower index).
    fn merge(&mut self, o: &Sweep) {
        self.energy.kinetic += o.energy.kinetic;
        self.energy.strain += o.energy.strain;
        self.energy.plastic += o.energy.plastic;
        self.energy.contact += o.energy.contact;
        self.non_finite = self.non_finite.or(o.non_finite);
        if o.fastest.0 > self.fastest.0 {
            self.fastest = o.fastest;
        }
        if o.densest.0 > self.densest.0 {
            self.densest = o.densest;
        }
        if o.thinnest.0 < self.thinnest.0 {
            self.thinnest = o.thinnest;
        }
    }
}

impl Health {
    /// The detectors of a scene's bounds. `speed_limit` (m/s) from (15.6).
    pub fn new(s: &Stability, speed_limit: f64) -> Self {
        let detectors = vec![
            Detector::NonFinite,
            Detector::DensityRatio { min: s.min_density_ratio, max: s.max_density_ratio },
            Detector::Speed { limit: speed_limit },
            Detector::NegativeEnergy { tolerance: s.negative_energy },
            Detector::EnergyBalance { bound: s.energy_balance },
            Detector::Clumping { distance: s.clump_distance, fraction: s.clump_fraction },
        ];
        Health { detectors, ..Health::default() }
    }

    /// The energy-balance bound at step `n` (15.7), or None without that detector.
    pub fn balance_bound(&self, n: u64) -> Option<f64> {
        self.detectors.iter().find_map(|d| match d {
            Detector::EnergyBalance { bound } => Some(bound + BALANCE_STARTUP_ALLOWANCE / (n.max(1) as f64)),
            _ => None,
        })
    }
}

impl<const D: usize> Simulation<D> {
    /// Sets up the detectors (after the initial state is complete): the speed limit (15.6),
    /// the per-body constants and the blocks of the fused pass.
    pub(super) fn set_up_health(&mut self) {
        let scene = &self.model.scene;
        let p = &self.state.particles;
        let n = self.state.n_real;
        let initial_speed = p.velocity[..n].iter().map(|v| v.norm()).fold(0.0, f64::max);
        let prescribed = scene
            .boundaries
            .iter()
            .filter_map(|b| match b.kind {
                BoundaryKind::Velocity { velocity, .. } => Some(velocity.iter().map(|c| c * c).sum::<f64>().sqrt()),
                _ => None,
            })
            .fold(0.0, f64::max);
        let wave_speed =
            self.model.bodies.iter().filter(|b| !b.rigid).map(|b| scene.materials[b.material].elastic().sound_speed()).fold(0.0, f64::max);
        let speed_limit = scene.stability.speed_factor * initial_speed.max(prescribed) + wave_speed;
        let mut health = Health::new(&scene.stability, speed_limit);
        for (b, body) in self.model.bodies.iter().enumerate() {
            let e = scene.materials[body.material].elastic();
            health.bodies.push(BodyConstants {
                reference_density: e.density,
                elastic: *e,
                deformable: !body.rigid,
                plastic: !self.state.plastic[b].is_empty(),
            });
            let mut s = body.range.start;
            while s < body.range.end {
                let e = (s + BLOCK).min(body.range.end);
                health.blocks.push((b, s..e));
                s = e;
            }
        }
        health.scale = self.state.energy.scale();
        self.health = health;
    }

    /// The fused pass over the real particles: energies (16.1)–(16.4) and the extremes the
    /// per-particle detectors judge, in fixed blocks folded in order. Branch-light: one sum
    /// per particle tells whether any of its fields is non-finite (a sum with a NaN or ±inf
    /// term is not finite), and the extremes are kept by comparison.
    pub fn sweep(&self) -> Sweep {
        let p = &self.state.particles;
        let h = &self.health;
        let contact = &self.workspace.force_work.contact_energy;
        let blocks: Vec<Sweep> = h
            .blocks
            .par_iter()
            .map(|(b, r)| {
                let c = h.bodies[*b];
                let mut out = Sweep::default();
                let (mut kinetic, mut strain, mut work, mut contact_e) = (0.0, 0.0, 0.0, 0.0);
                let inv_rho0 = 1.0 / c.reference_density;
                let rows = p.position[r.clone()]
                    .iter()
                    .zip(&p.velocity[r.clone()])
                    .zip(&p.acceleration[r.clone()])
                    .zip(&p.stress[r.clone()])
                    .zip(&p.density[r.clone()])
                    .zip(&p.mass[r.clone()])
                    .zip(&p.internal_energy[r.clone()]);
                for (k, ((((((x, v), a), s), &rho), &m), &e)) in rows.enumerate() {
                    let i = r.start + k;
                    let v2 = v.norm_squared();
                    kinetic += m * v2;
                    let sv = s.0;
                    let probe = x.sum() + v.sum() + a.sum() + sv.iter().sum::<f64>() + rho;
                    if !probe.is_finite() && out.non_finite.is_none() {
                        out.non_finite = Some(i);
                    }
                    if v2 > out.fastest.0 {
                        out.fastest = (v2, i);
                    }
                    if c.deformable {
                        let ratio = rho * inv_rho0;
                        if ratio > out.densest.0 {
                            out.densest = (ratio, i);
                        }
                        if ratio < out.thinnest.0 {
                            out.thinnest = (ratio, i);
                        }
                        // u(σ) of (9.4), as the energy report (energy.rs) forms it.
                        strain += m / rho * c.elastic.strain_energy_density(s);
                        work += m * e;
                    }
                }
                if let Some(cs) = contact.get(r.clone()) {
                    contact_e = cs.iter().sum();
                }
                let plastic = if c.plastic { work - strain } else { 0.0 };
                out.energy = EnergyState { kinetic: 0.5 * kinetic, strain, plastic, contact: contact_e };
                out
            })
            .collect();
        let mut total = Sweep::default();
        for s in &blocks {
            total.merge(s);
        }
        total
    }

    /// The light pass of a step's end: kinetic energy, contact energy, the fastest particle and
    /// the finiteness of v and a (x = x + Δt v stays finite while v is), folded with the stress
    /// update's blocks into the [`Sweep`] that [`Self::sweep`] would give (to round-off: the
    /// strain energy is summed in the same blocks, but as the stress update left it).
    pub fn sweep_after_step(&self) -> Sweep {
        let p = &self.state.particles;
        let n = self.state.n_real;
        let contact = &self.workspace.force_work.contact_energy;
        let motion: Vec<Sweep> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let r = b * BLOCK..((b + 1) * BLOCK).min(n);
                let mut out = Sweep::default();
                let mut kinetic = 0.0;
                for (k, ((v, a), &m)) in p.velocity[r.clone()].iter().zip(&p.acceleration[r.clone()]).zip(&p.mass[r.clone()]).enumerate() {
                    let v2 = v.norm_squared();
                    kinetic += m * v2;
                    let probe = v.sum() + a.sum();
                    if !probe.is_finite() && out.non_finite.is_none() {
                        out.non_finite = Some(r.start + k);
                    }
                    if v2 > out.fastest.0 {
                        out.fastest = (v2, r.start + k);
                    }
                }
                out.energy.kinetic = 0.5 * kinetic;
                if let Some(cs) = contact.get(r) {
                    out.energy.contact = cs.iter().sum();
                }
                out
            })
            .collect();
        let mut total = Sweep::default();
        for s in &motion {
            total.merge(s);
        }
        for b in &self.health.stress_blocks {
            total.energy.strain += b.strain;
            total.energy.plastic += b.work - b.strain;
            total.non_finite = match (total.non_finite, b.non_finite) {
                (Some(a), Some(c)) => Some(a.min(c)),
                (a, c) => a.or(c),
            };
            if b.densest.0 > total.densest.0 {
                total.densest = b.densest;
            }
            if b.thinnest.0 < total.thinnest.0 {
                total.thinnest = b.thinnest;
            }
        }
        total
    }

    /// Runs every detector on the current state (the end of a step); records and returns the
    /// first finding as an [`crate::Error::Unstable`].
    pub fn check_stability(&mut self) -> Result<()> {
        self.check_with(self.sweep())
    }

    /// [`Self::check_stability`] at the end of a step, on the measures the step folded.
    pub(super) fn check_after_step(&mut self) -> Result<()> {
        self.check_with(self.sweep_after_step())
    }

    fn check_with(&mut self, sweep: Sweep) -> Result<()> {
        let n = self.state.steps;
        let account = &self.state.energy;
        let e = &sweep.energy;
        self.health.scale =
            self.health.scale.max(e.kinetic.abs()).max((e.strain + e.plastic).abs()).max(account.external_work.abs()).max(e.stored().abs());
        let scale = self.health.scale;
        let balance = if scale > 0.0 { (account.total(e) - account.initial()) / scale } else { 0.0 };
        if balance.abs() > self.health.largest_balance_error {
            self.health.largest_balance_error = balance.abs();
        }
        if let Some(bound) = self.health.balance_bound(n) {
            self.health.largest_balance_to_bound = self.health.largest_balance_to_bound.max(balance.abs() / bound);
        }
        let clump_due = n.is_multiple_of(CLUMP_INTERVAL);
        let mut found = None;
        for d in self.health.detectors.clone() {
            let diagnosis = match d {
                Detector::NonFinite => sweep.non_finite.map(|i| self.particle_diagnosis(&d, i)),
                Detector::DensityRatio { min, max } => {
                    if sweep.thinnest.0 < min {
                        Some(self.particle_diagnosis(&d, sweep.thinnest.1))
                    } else if sweep.densest.0 > max {
                        Some(self.particle_diagnosis(&d, sweep.densest.1))
                    } else {
                        None
                    }
                }
                Detector::Speed { limit } => (sweep.fastest.0 > limit * limit).then(|| self.particle_diagnosis(&d, sweep.fastest.1)),
                Detector::EnergyBalance { bound } => {
                    let limit = bound + BALANCE_STARTUP_ALLOWANCE / (n.max(1) as f64);
                    // `!(≤)` also catches a NaN balance.
                    (!(balance.abs() <= limit)).then(|| {
                        self.whole_model_diagnosis(
                            Cause::EnergyBalance,
                            balance,
                            limit,
                            format!("the energy-balance error (16.8) is {balance:.4e}, beyond ±{limit:.4e} (stability.energy_balance = {bound} plus the start-up allowance {BALANCE_STARTUP_ALLOWANCE}/{n}); kinetic energy {:.4e} J, strain energy {:.4e} J, plastic dissipation {:.4e} J", e.kinetic, e.strain, e.plastic),
                        )
                    })
                }
                Detector::NegativeEnergy { tolerance } => {
                    let floor = -tolerance * scale;
                    let (name, value) = if e.strain < e.plastic { ("strain energy", e.strain) } else { ("plastic dissipation", e.plastic) };
                    (scale > 0.0 && value < floor).then(|| {
                        self.whole_model_diagnosis(
                            Cause::NegativeEnergy,
                            value / scale,
                            -tolerance,
                            format!(
                                "the {name} is {value:.4e} J, below −{tolerance} × E_scale = {floor:.4e} J (stability.negative_energy)"
                            ),
                        )
                    })
                }
                Detector::Clumping { distance, fraction } => {
                    if clump_due {
                        self.clumping_check(distance, fraction)
                    } else {
                        None
                    }
                }
            };
            if diagnosis.is_some() {
                found = diagnosis;
                break;
            }
        }
        match found {
            Some(d) => {
                let err = self.unstable(&d.message);
                self.health.diagnosis = Some(d);
                Err(err)
            }
            None => Ok(()),
        }
    }

    /// Runs the clumping detector now, off its cadence (benches, tests): its finding, if any
    /// (recorded in the clumping record, not as the run's diagnosis).
    pub fn check_clumping(&mut self) -> Option<Diagnosis> {
        let clumping = self.health.detectors.iter().find_map(|d| match *d {
            Detector::Clumping { distance, fraction } => Some((distance, fraction)),
            _ => None,
        });
        clumping.and_then(|(distance, fraction)| self.clumping_check(distance, fraction))
    }

    /// Volume error beyond elastic compression of each deformable body (docs/theory.md
    /// (15.10)): (Σ_I V_I (1 + p_I/K) − V₀) / V₀ with V = m/ρ, p = −tr σ/3 and V₀ = Σ m/ρ₀;
    /// zero for an elastic volume change (V = V₀(1 − p/K) to first order), so what remains is
    /// volume lost or gained by the method (plastic flow is incompressible). In 2D, areas.
    pub fn volume_errors(&self) -> Vec<(String, f64)> {
        let p = &self.state.particles;
        let mut out = Vec::new();
        for body in &self.model.bodies {
            if body.rigid {
                continue;
            }
            let e = self.model.scene.materials[body.material].elastic();
            let (rho0, k) = (e.density, e.bulk_modulus());
            let now: Vec<f64> = body.range.clone().map(|i| p.mass[i] / p.density[i] * (1.0 - p.stress[i].mean() / k)).collect();
            let initial: Vec<f64> = body.range.clone().map(|i| p.mass[i] / rho0).collect();
            let v0 = super::energy::deterministic_sum(&initial);
            out.push((body.name.clone(), (super::energy::deterministic_sum(&now) - v0) / v0));
        }
        out
    }

    /// Restarts the energy account (16.8) from the current state, for a state set by hand after
    /// set-up (tests): otherwise the balance detector (15.7) sees the change as an instability.
    pub fn restart_energy_account(&mut self) {
        let s = self.energy_state();
        self.state.energy.start(&s);
        self.health.scale = self.state.energy.scale();
    }

    /// The detector list, to change a bound or drop a detector (tests and studies; a scene sets
    /// the bounds through `[stability]`).
    pub fn detectors_mut(&mut self) -> &mut Vec<Detector> {
        &mut self.health.detectors
    }

    fn whole_model_diagnosis(&self, cause: Cause, value: f64, bound: f64, text: String) -> Diagnosis {
        Diagnosis {
            cause,
            step: self.state.steps,
            time: self.state.time,
            particle: None,
            body: None,
            value,
            bound,
            message: format!("unstable ({}): {text}", cause.name()),
        }
    }

    /// The diagnosis of a per-particle detector at real particle `i`.
    fn particle_diagnosis(&self, d: &Detector, i: usize) -> Diagnosis {
        let p = &self.state.particles;
        let b = p.body[i] as usize;
        let body = self.model.bodies[b].name.clone();
        let c = self.health.bodies[b];
        let id = p.id[i];
        let ratio = p.density[i] / c.reference_density;
        let (cause, value, bound, what) = match *d {
            Detector::NonFinite => {
                let fields = [
                    ("position", p.position[i].iter().all(|c| c.is_finite())),
                    ("velocity", p.velocity[i].iter().all(|c| c.is_finite())),
                    ("acceleration", p.acceleration[i].iter().all(|c| c.is_finite())),
                    ("stress", p.stress[i].is_finite()),
                    ("density", p.density[i].is_finite()),
                ];
                let bad: Vec<&str> = fields.iter().filter(|f| !f.1).map(|f| f.0).collect();
                {
                    let verb = if bad.len() == 1 { "is" } else { "are" };
                    (
                        Cause::NonFinite,
                        f64::NAN,
                        f64::NAN,
                        format!(
                            "its {} {verb} not finite (the lowest-numbered such particle: a NaN spreads one kernel support per pair loop)",
                            bad.join(", ")
                        ),
                    )
                }
            }
            Detector::DensityRatio { min, max } => (
                Cause::DensityRatio,
                ratio,
                if ratio < min { min } else { max },
                format!("ρ/ρ₀ = {ratio:.4} is outside [{min}, {max}] (stability.min_density_ratio, max_density_ratio)"),
            ),
            Detector::Speed { limit } => {
                let v = p.velocity[i].norm();
                (
                    Cause::Speed,
                    v,
                    limit,
                    format!("it moves at {v:.4e} m/s, above the limit {limit:.4e} m/s (stability.speed_factor × the largest initial or prescribed speed + the wave speed)"),
                )
            }
            _ => unreachable!("not a per-particle detector"),
        };
        Diagnosis {
            cause,
            step: self.state.steps,
            time: self.state.time,
            particle: Some(id),
            body: Some(body.clone()),
            value,
            bound,
            message: format!("unstable ({}): particle {id} of body `{body}`: {what}", cause.name()),
        }
    }

    /// (15.9): counts, per deformable body, the particles with a same-body neighbour closer
    /// than `distance` · min(dx_I, dx_J); records the count (a warning) and returns a diagnosis
    /// when a body's clumped share exceeds `fraction`.
    fn clumping_check(&mut self, distance: f64, fraction: f64) -> Option<Diagnosis> {
        let n = self.state.n_real;
        let p = &self.state.particles;
        let max_dx = p.spacing[..n].iter().fold(0.0, |a: f64, &b| a.max(b));
        if n == 0 || max_dx <= 0.0 {
            return None;
        }
        let x = &p.position[..n];
        let grid = CellGrid::build(x, distance * max_dx);
        let bodies = &self.model.bodies;
        // (clumped?, smallest distance / dx) per particle; integer counts and a minimum do not
        // depend on the order of the parallel loop.
        let near: Vec<(bool, f64)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let b = p.body[i];
                if bodies[b as usize].rigid {
                    return (false, f64::INFINITY);
                }
                let mut smallest = f64::INFINITY;
                grid.for_each_neighbour(x, i, distance * max_dx, |j| {
                    if p.body[j] == b {
                        let r = (x[i] - x[j]).norm() / p.spacing[i].min(p.spacing[j]);
                        smallest = smallest.min(r);
                    }
                });
                (smallest < distance, smallest)
            })
            .collect();
        let rec = &mut self.health.clumping;
        rec.checks += 1;
        let total = near.iter().filter(|c| c.0).count() as u64;
        if total > 0 {
            rec.warnings += 1;
        }
        rec.max_clumped_particles = rec.max_clumped_particles.max(total);
        let smallest = near.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        if smallest.is_finite() {
            rec.smallest_distance_over_dx = Some(rec.smallest_distance_over_dx.map_or(smallest, |s| s.min(smallest)));
        }
        for body in bodies {
            let r = body.range.clone();
            let count = near[r.clone()].iter().filter(|c| c.0).count();
            let share = count as f64 / r.len().max(1) as f64;
            if share > fraction {
                let worst = r.clone().min_by(|&a, &c| near[a].1.total_cmp(&near[c].1)).unwrap_or(r.start);
                let id = p.id[worst];
                let message = format!(
                    "unstable (clumping): {count} of the {} particles of body `{}` ({:.2} %) have a neighbour closer than {distance} dx, above the share {fraction} (stability.clump_fraction); the closest pair, at particle {id}, is {:.3} dx apart",
                    r.len(),
                    body.name,
                    100.0 * share,
                    near[worst].1
                );
                return Some(Diagnosis {
                    cause: Cause::Clumping,
                    step: self.state.steps,
                    time: self.state.time,
                    particle: Some(id),
                    body: Some(body.name.clone()),
                    value: share,
                    bound: fraction,
                    message,
                });
            }
        }
        None
    }
}
