//! The workspace of a step: neighbour lists, mirror-ghost maps, the per-step by-products of
//! the passes and the backend's scratch — everything that can be rebuilt from the
//! [`crate::state::State`] (ARCHITECTURE.md, "State and workspace") — up to the order of the
//! neighbour lists, which pass 1 changes in place, so a checkpoint stores them
//! (`crate::simulation::Carried`).

use crate::boundary::Ghosts;
use crate::forces::ForceWork;
use crate::math::{Matrix, SymTensor, Vector};
use crate::neighbours::NeighbourList;
use crate::simd;

/// Per-particle fields that each step computes from the state before it reads them (ghosts
/// included where the pair loops read them).
#[derive(Clone, Debug, Default)]
pub struct StepFields<const D: usize> {
    /// Velocity gradient L = ∇v (1/s), docs/theory.md (4.2).
    pub velocity_gradient: Vec<Matrix<D>>,
    /// dρ/dt by continuity (kg/m³/s).
    pub density_rate: Vec<f64>,
    /// Bonet–Lok correction matrix B (identity when switched off); B₀ under the
    /// total-Lagrangian formulation (set once).
    pub correction: Vec<Matrix<D>>,
    /// X_I, the per-particle factor of the momentum sum a_I = s_I Σ_J w_J (X_I + X_J)·∇_I W_IJ
    /// (see `forces`): docs/theory.md (5.5): σ/ρ² for (5.2), σ Bᵀ for (5.3), P B₀ᵀ for (12.6).
    pub momentum_factor: Vec<Matrix<D>>,
    /// w_J of the momentum sum: m for (5.2), m/ρ for (5.3), V₀ under the
    /// total-Lagrangian formulation.
    pub pair_weight: Vec<f64>,
    /// Artificial stress R (Gray–Monaghan–Swift), in-plane block; empty when switched off.
    pub artificial_stress: Vec<Matrix<D>>,
}

impl<const D: usize> StepFields<D> {
    /// Drops the entries from particle `n` on (the ghosts).
    pub fn truncate(&mut self, n: usize) {
        self.velocity_gradient.truncate(n);
        self.density_rate.truncate(n);
        self.correction.truncate(n);
        self.momentum_factor.truncate(n);
        self.pair_weight.truncate(n);
        self.artificial_stress.truncate(n);
    }

    /// Sizes every field for `mass.len()` particles; new entries start neutral (L = 0, B = 1, X = 0, w
    /// = the particle's mass), and the artificial stress only with `artificial_stress`.
    pub fn resize(&mut self, mass: &[f64], artificial_stress: bool) {
        let n = mass.len();
        self.velocity_gradient.resize(n, Matrix::<D>::zeros());
        self.density_rate.resize(n, 0.0);
        self.correction.resize(n, Matrix::<D>::identity());
        self.momentum_factor.resize(n, Matrix::<D>::zeros());
        let old = self.pair_weight.len().min(n);
        self.pair_weight.truncate(n);
        self.pair_weight.extend_from_slice(&mass[old..]);
        if artificial_stress {
            self.artificial_stress.resize(n, Matrix::<D>::zeros());
        }
    }
}

/// Everything a step uses besides the state and the model; rebuilt from them at set-up, at
/// every neighbour rebuild and (its fields) at every step.
#[derive(Clone, Debug, Default)]
pub struct Workspace<const D: usize> {
    /// Mirror-ghost maps of the symmetry planes (the ghosts' data sit in the state's tail).
    pub ghosts: Ghosts<D>,
    /// SPH neighbours (same body, or any body under the paper's contact model).
    pub sph_neighbours: NeighbourList,
    /// Contact neighbours (other bodies, penalty model).
    pub contact_neighbours: NeighbourList,
    /// The passes' per-particle by-products.
    pub fields: StepFields<D>,
    /// Sound speed c of each particle's material (m/s), ghosts included.
    pub sound_speed: Vec<f64>,
    /// Penalty modulus of each particle (Pa), ghosts included.
    pub contact_modulus: Vec<f64>,
    /// Per-particle power and contact energy of the last force pass.
    pub force_work: ForceWork,
    /// Per-step impulse of each velocity constraint (N·s), for the reactions.
    pub constraint_impulse: Vec<Vector<D>>,
    /// The backend's records, list partition and kernel-factor cache.
    pub simd: simd::Scratch,
    /// Cycles of the last re-sort's permutation (kept so a re-sort allocates nothing).
    pub permute_cycles: Vec<u32>,
    /// Hourglass modulus α E_t of each particle (Pa), ghosts included, docs/theory.md (12.9),
    /// (23.6); empty unless `sph.hourglass_scaling = "tangent"` or `[sph.ul_hourglass]`.
    pub hourglass_modulus: Vec<f64>,
    /// Initial position X of each particle (m), the ghosts' mirrored from their sources'
    /// (`[sph.ul_hourglass]`, (23.5)); empty when it is off.
    pub reference_position: Vec<Vector<D>>,
    /// Index in the full simulation of this workspace's particle 0: 0, but on a distributed
    /// rank's piece (`crate::distributed::local`) the start of its owned range, since the
    /// model's per-particle arrays (`Model::damped`) keep the full numbering.
    pub first_particle: usize,
    /// The smoothed stresses of the real particles (`sph.stress_smoothing`, (23.2)) before they
    /// replace the state's; empty when the smoothing is off.
    pub smoothed_stress: Vec<SymTensor>,
    /// The two passes' arrays of the non-local radial return (`sph.nonlocal_plasticity`,
    /// (23.8)–(23.10)); empty when it is off.
    pub nonlocal: crate::simulation::nonlocal_plasticity::NonlocalScratch,
    /// Force on each particle of the pressure loads at the last acceleration pass (N; N/m in
    /// 2D), loads in order (`crate::pressure`).
    pub pressure_forces: Vec<Vector<D>>,
    /// Total force of each pressure load at the last acceleration pass.
    pub pressure_totals: Vec<Vector<D>>,
    /// Area vectors and touching counts of the surface-normal contact (`contact.friction`,
    /// docs/theory.md (14.14)), recomputed before each force pass.
    pub surface_normals: crate::forces::SurfaceNormals<D>,
}
