//! A simulation: the [`State`] (what a restart needs), the [`Workspace`] (rebuilt from it), the
//! [`Model`] (what set-up derives from the scene) and the [`Formulation`] of the SPH sums.
//! [`Simulation::step`] reads like the paper's flow chart (Fig. 2; `step.rs`).
//!
//! - `setup.rs` — the builder from a validated `Scene`;
//! - `step.rs` — one time step and the stable step;
//! - `stress.rs` — stage 4, the stress update (strain rate, spin, Jaumann, plasticity, plane stress);
//! - `resort.rs` — neighbour rebuilds and the re-sort policy;
//! - `restart.rs` — a simulation set up from the scene takes over a checkpoint's state and carried workspace;
//! - `energy.rs` — stored energies, the energy report and the output-time health checks;
//! - `health/` — the instability detectors run after every step (`mod.rs` the detectors and their bounds, `sweep.rs` the measuring passes, `check.rs` the judging and the diagnosis);
//! - `roughness.rs` — the stress roughness norm of each body, at output times (23.1);
//! - `smoothing.rs` — the optional Shepard smoothing of the stress (23.2)–(23.3);
//! - `nonlocal_plasticity.rs` — the optional non-local radial return (23.8)–(23.10).

mod energy;
mod grading;
mod health;
pub(crate) mod nonlocal_plasticity;
mod resort;
mod restart;
mod roughness;
mod setup;
mod smoothing;
mod step;
mod stress;

pub use energy::deterministic_sum;
pub use health::{Cause, ClumpingRecord, Detector, Diagnosis, Health, HealthRecord, Sweep, BALANCE_STARTUP_ALLOWANCE, CLUMP_INTERVAL};
pub use resort::{spatial_keys, RESORT_MIN_SPREAD, RESORT_SPREAD_GROWTH};
pub use restart::Carried;
pub use setup::SimulationOptions;

use crate::boundary::{SurfaceForce, VelocityConstraint};
use crate::forces::{ArtificialStressTerm, MonaghanViscosity};
use crate::formulation::Formulation;
use crate::kernel::Kernel;
use crate::material::{Material, PlasticPoint};
use crate::math::{Matrix, Vector};
use crate::output::StageTimes;
use crate::particles::Particles;
use crate::pressure::PressureLoad;
use crate::scene::Scene;
use crate::simd::Backend;
use crate::state::State;
use crate::workspace::Workspace;
use std::ops::Range;

/// One body of the scene as the solver sees it.
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    /// Index into the scene's materials.
    pub material: usize,
    /// Its real particles.
    pub range: Range<usize>,
    pub rigid: bool,
}

/// A boundary condition's particles and its latest reaction.
#[derive(Clone, Debug)]
pub struct BoundaryGroup<const D: usize> {
    /// Index into the scene's boundaries.
    pub boundary: usize,
    /// Range in `Model::constraints` (velocity-type boundaries only).
    pub constraints: Range<usize>,
    /// Force the boundary exerts on the body, averaged over the last step (N; N/m in 2D).
    pub reaction: Vector<D>,
}

/// What set-up derives from the scene and the steps read: settings, the kernel, bodies,
/// boundary conditions. A re-sort renumbers the particle indices it holds; nothing else
/// changes it.
#[derive(Clone, Debug)]
pub struct Model<const D: usize> {
    pub scene: Scene,
    pub kernel: Kernel<D>,
    pub bodies: Vec<Body>,
    /// Prescribed velocities (boundaries, then rigid bodies), by particle index.
    pub constraints: Vec<VelocityConstraint<D>>,
    pub surface_forces: Vec<SurfaceForce<D>>,
    /// Pressure boundaries and their surface particles (docs/theory.md (14.7)–(14.10)).
    pub pressure_loads: Vec<PressureLoad>,
    /// Rigid walls (docs/theory.md (14.11)–(14.13)).
    pub walls: Vec<crate::wall::WallPlane<D>>,
    /// True for real particles that move freely (not constrained, not rigid): damping acts on
    /// them.
    pub damped: Vec<bool>,
    pub viscosity: Option<MonaghanViscosity>,
    pub artificial_stress: Option<ArtificialStressTerm>,
    /// Search radius h·(1 + skin) (m), h the largest support.
    pub search_radius: f64,
    /// True when the particles' spacings differ (bodies of different spacings, refined
    /// zones): each pair then takes h_IJ = ½(h_I + h_J) of `Particles::support` (docs/theory.md
    /// (27.1)); false for one spacing, where every pair uses `kernel` as before.
    pub variable_resolution: bool,
    /// The density rate's sum (docs/theory.md (4.4)–(4.6)): `sph.density_rate`, and (4.4b) in
    /// place of (4.4) where bodies of different reference densities share the SPH sums.
    pub continuity: crate::kinematics::ContinuityForm,
    /// The pair loops (resolved: `Plain`, `Avx512` or `Avx2`).
    pub backend: Backend,
}

impl<const D: usize> Model<D> {
    /// The pairs' kernels over `particles` (ghosts included), (27.1).
    pub fn pair_kernel<'a>(&'a self, particles: &'a crate::particles::Particles<D>) -> crate::kernel::PairKernel<'a, D> {
        crate::kernel::PairKernel::new(&self.kernel, &particles.spacing, &particles.support, self.variable_resolution)
    }

    pub fn material_of(&self, body: usize) -> &Material {
        &self.scene.materials[self.bodies[body].material]
    }
}

pub struct Simulation<const D: usize> {
    pub model: Model<D>,
    pub state: State<D>,
    pub workspace: Workspace<D>,
    /// The SPH sums (updated- or total-Lagrangian).
    formulation: Box<dyn Formulation<D>>,
    pub boundary_groups: Vec<BoundaryGroup<D>>,
    pub stage_times: StageTimes,
    /// The instability detectors and their record (docs/theory.md (15.4)–(15.9)).
    health: Health,
}

impl<const D: usize> Simulation<D> {
    /// The scene the simulation was built from.
    pub fn scene(&self) -> &Scene {
        &self.model.scene
    }

    /// The particles (real ones first, then ghosts).
    pub fn particles(&self) -> &Particles<D> {
        &self.state.particles
    }

    /// Number of real particles.
    pub fn n_real(&self) -> usize {
        self.state.n_real
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.state.steps
    }

    pub fn kernel(&self) -> &Kernel<D> {
        &self.model.kernel
    }

    pub fn bodies(&self) -> &[Body] {
        &self.model.bodies
    }

    pub fn material_of(&self, body: usize) -> &Material {
        self.model.material_of(body)
    }

    /// The instability detectors, their bounds and what they recorded.
    pub fn health(&self) -> &Health {
        &self.health
    }

    /// The finding that stopped the run, if a detector fired.
    pub fn diagnosis(&self) -> Option<&Diagnosis> {
        self.health.diagnosis.as_ref()
    }

    /// Replaces the SPH sums by `wrap(current)`: a distributed run's passes
    /// (`crate::distributed::DistributedPasses`) around the set-up's formulation.
    pub fn wrap_formulation(&mut self, wrap: impl FnOnce(Box<dyn Formulation<D>>) -> Box<dyn Formulation<D>>) {
        let placeholder: Box<dyn Formulation<D>> = Box::new(crate::formulation::UpdatedLagrangian);
        let current = std::mem::replace(&mut self.formulation, placeholder);
        self.formulation = wrap(current);
    }

    /// The SPH lists in the order the passes left them when the workspace's are not (a
    /// distributed run: on rank 0; `None` on its other ranks and in a plain run). A collective
    /// call in a distributed run: every rank makes it at the same step.
    pub fn pass_order_lists(&self) -> Option<crate::neighbours::NeighbourList> {
        self.formulation.pass_order_lists(&self.workspace)
    }

    /// Whether the SPH neighbours follow the particles (updated-Lagrangian) rather than being
    /// fixed at set-up (total-Lagrangian).
    pub fn neighbours_follow_particles(&self) -> bool {
        self.formulation.neighbours_follow_particles()
    }

    /// The pair loops this simulation runs (resolved at set-up).
    pub fn backend(&self) -> Backend {
        self.model.backend
    }

    /// (vectorised, plain) passes run so far: a test that expects the fast path checks it ran.
    pub fn passes_by_backend(&self) -> (u64, u64) {
        (self.workspace.simd.vectorised_passes, self.workspace.simd.plain_passes)
    }

    /// Velocity gradient L of every particle from the last step (1/s).
    pub fn velocity_gradient(&self) -> &[Matrix<D>] {
        &self.workspace.fields.velocity_gradient
    }

    /// Neighbour rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.state.order.rebuilds
    }

    /// Re-sorts into spatial order so far.
    pub fn resorts(&self) -> u64 {
        self.state.order.resorts
    }

    /// Current index of the real particle with creation index `id` (`particles.id`): the way
    /// to follow a particle (a probe, a test) across re-sorts.
    pub fn index_of_id(&self, id: u32) -> usize {
        self.state.index_of_id(id)
    }

    /// Mean number of SPH neighbours of a real particle.
    pub fn mean_neighbours(&self) -> f64 {
        self.formulation.mean_neighbours(&self.workspace)
    }

    /// Number of SPH neighbours of real particle i (ghosts included).
    pub fn neighbour_count(&self, i: usize) -> usize {
        self.formulation.neighbour_count(&self.workspace, i)
    }

    /// Recomputes the velocity gradient and density rate from the current velocities (as the
    /// step does after its drift), leaving the state alone; for tests and diagnostics.
    pub fn compute_velocity_gradient(&mut self) {
        let n = self.state.n_real;
        self.workspace.ghosts.update_kinematics(&mut self.state.particles, n);
        self.formulation.velocity_gradient(&mut self.state, &mut self.workspace, &self.model, 0.0);
    }

    /// Index of the real particle nearest to a point in the initial configuration (now: a
    /// re-sort may move it; `particles.id` of it names it for good).
    pub fn nearest_particle(&self, point: &[f64; 3]) -> usize {
        let q = Vector::<D>::from_fn(|k, _| point[k]);
        // Ties (a point midway between lattice sites) go to the lowest id, whatever the order.
        let p = &self.state.particles;
        (0..self.state.n_real)
            .min_by(|&a, &b| {
                let da = (p.initial_position[a] - q).norm_squared();
                let db = (p.initial_position[b] - q).norm_squared();
                da.total_cmp(&db).then(p.id[a].cmp(&p.id[b]))
            })
            .unwrap_or(0)
    }

    /// The surface of pressure load `k` (in `Model::pressure_loads`) now: each loaded particle
    /// with its outward unit normal and area (m^(D−1); m per metre in 2D), docs/theory.md (14.8).
    pub fn pressure_surface(&self, k: usize) -> Vec<(usize, Vector<D>, f64)> {
        self.model.pressure_loads[k]
            .particles
            .iter()
            .map(|&i| {
                let g = self.formulation.pressure_area_vector(&self.state, &self.workspace, &self.model, i);
                let a = g.norm();
                (i, if a > 0.0 { -g / a } else { g }, a)
            })
            .collect()
    }

    /// ε̄p and the plastic flag of a real particle (0, false for elastic bodies).
    pub fn plastic_point(&self, i: usize) -> PlasticPoint {
        let b = self.state.particles.body[i] as usize;
        let plastic = &self.state.plastic[b];
        if plastic.is_empty() {
            PlasticPoint::default()
        } else {
            plastic[i - self.model.bodies[b].range.start]
        }
    }

    /// The number of failed particles (docs/theory.md §26) of each body whose material can fail.
    pub fn failed_counts(&self) -> Vec<(String, u64)> {
        let materials = &self.model.scene.materials;
        self.model
            .bodies
            .iter()
            .zip(&self.state.plastic)
            .filter(|(body, _)| !body.rigid && materials[body.material].can_fail())
            .map(|(body, points)| (body.name.clone(), points.iter().filter(|q| q.failed).count() as u64))
            .collect()
    }
}
