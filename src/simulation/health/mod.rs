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

mod check;
mod sweep;

pub use sweep::Sweep;
pub(super) use sweep::{StressBlock, StressMeasure};

use super::Simulation;
use crate::scene::{BoundaryKind, Stability};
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
}
