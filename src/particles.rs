//! Structure-of-arrays particle storage. Real particles come first, grouped by body (each body
//! a contiguous range, so per-body stages branch on the material once per body, not per
//! particle); mirror ghosts of the symmetry planes follow them and are rewritten from their
//! sources every step.

use crate::math::{Matrix, SymTensor, Vector};
use std::ops::Range;

/// Fewest particles per rayon task in the cheap per-particle loops (packing, kicks, drifts,
/// the time-step limit): below this a loop runs on the calling worker alone, since splitting
/// it would cost more than it does (small scenes). Results do not depend on it.
pub const LIGHT_LOOP_MIN_LEN: usize = 8192;

#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    /// Current position x (m).
    pub position: Vec<Vector<D>>,
    /// Position at t = 0 (m), for displacements.
    pub initial_position: Vec<Vector<D>>,
    /// Velocity v (m/s).
    pub velocity: Vec<Vector<D>>,
    /// Acceleration dv/dt (m/s²).
    pub acceleration: Vec<Vector<D>>,
    /// Mass m (kg; per metre of thickness in 2D).
    pub mass: Vec<f64>,
    /// Density ρ (kg/m³).
    pub density: Vec<f64>,
    /// dρ/dt by continuity (kg/m³/s).
    pub density_rate: Vec<f64>,
    /// Cauchy stress σ (Pa), full 3×3 even in 2D.
    pub stress: Vec<SymTensor>,
    /// Accumulated strain ∫ε̇ dt (the rate-of-deformation integral; small-strain strain).
    pub strain: Vec<SymTensor>,
    /// Velocity gradient L = ∇v (1/s), eq. 11.
    pub velocity_gradient: Vec<Matrix<D>>,
    /// Specific internal (stress-work) energy e, de/dt = σ:ε̇/ρ (J/kg).
    pub internal_energy: Vec<f64>,
    /// Lattice spacing dx of the particle's body (m).
    pub spacing: Vec<f64>,
    /// Body index (into `Simulation::bodies`).
    pub body: Vec<u32>,
    /// X_I, the per-particle factor of the momentum sum a_I = s_I Σ_J w_J (X_I + X_J)·∇_I W_IJ
    /// (see `forces`): σ/ρ² for the paper's eq. 10, σ Bᵀ with the gradient correction.
    pub momentum_factor: Vec<Matrix<D>>,
    /// w_J of the momentum sum: m for eq. 10, m/ρ with the gradient correction.
    pub pair_weight: Vec<f64>,
    /// Bonet–Lok correction matrix B (identity when switched off).
    pub correction: Vec<Matrix<D>>,
    /// Artificial stress R (Gray–Monaghan–Swift), in-plane block; empty when switched off.
    pub artificial_stress: Vec<Matrix<D>>,
    /// Scratch of the vectorised passes: x, v, m and V = m/ρ (pass 1) or ρ (pass 2) of every particle (ghosts included) packed
    /// per particle, rewritten by each pass (`crate::simd::Record`).
    pub pass_records: Vec<crate::simd::Record>,
    /// Scratch of the vectorised momentum pass: the momentum factor X of every particle
    /// (then w and c in 2D) packed per particle, rewritten by the pass.
    pub momentum_records: Vec<crate::simd::Record>,
}

impl<const D: usize> Particles<D> {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends one particle at rest, stress free.
    pub fn push(&mut self, x: Vector<D>, v: Vector<D>, mass: f64, density: f64, spacing: f64, body: u32) {
        self.position.push(x);
        self.initial_position.push(x);
        self.velocity.push(v);
        self.acceleration.push(Vector::<D>::zeros());
        self.mass.push(mass);
        self.density.push(density);
        self.density_rate.push(0.0);
        self.stress.push(SymTensor::ZERO);
        self.strain.push(SymTensor::ZERO);
        self.velocity_gradient.push(Matrix::<D>::zeros());
        self.internal_energy.push(0.0);
        self.spacing.push(spacing);
        self.body.push(body);
        self.momentum_factor.push(Matrix::<D>::zeros());
        self.pair_weight.push(mass);
        self.correction.push(Matrix::<D>::identity());
    }

    /// Drops every particle from index `n` on (the ghosts).
    pub fn truncate(&mut self, n: usize) {
        self.position.truncate(n);
        self.initial_position.truncate(n);
        self.velocity.truncate(n);
        self.acceleration.truncate(n);
        self.mass.truncate(n);
        self.density.truncate(n);
        self.density_rate.truncate(n);
        self.stress.truncate(n);
        self.strain.truncate(n);
        self.velocity_gradient.truncate(n);
        self.internal_energy.truncate(n);
        self.spacing.truncate(n);
        self.body.truncate(n);
        self.momentum_factor.truncate(n);
        self.pair_weight.truncate(n);
        self.correction.truncate(n);
        if !self.artificial_stress.is_empty() {
            self.artificial_stress.truncate(n);
        }
    }
}

/// Index range of each body's particles.
pub type BodyRange = Range<usize>;
