//! Set-up: a [`Simulation`] built from a validated scene — particles on each body's lattice,
//! boundary sets, the kernel and the numerical terms, the first neighbour lists, the
//! formulation, and the accelerations of the initial state.

use super::{Body, BoundaryGroup, Model, Simulation};
use crate::boundary::{self, SurfaceForce, VelocityConstraint};
use crate::forces::{ArtificialStressTerm, MonaghanViscosity};
use crate::formulation::{TotalLagrangian, UpdatedLagrangian};
use crate::kernel::Kernel;
use crate::kinematics::ContinuityForm;
use crate::material::PlasticPoint;
use crate::math::{Matrix, Vector};
use crate::output::StageTimes;
use crate::particles::Particles;
use crate::pressure::{self, PressureLoad};
use crate::scene::{self, geometry, BoundaryKind, InitialVelocity, Scene};
use crate::simd::Backend;
use crate::state::State;
use crate::workspace::Workspace;
use crate::{Error, Result};

/// How to build a simulation beyond what the scene says.
#[derive(Clone, Copy, Debug)]
pub struct SimulationOptions {
    /// The pair loops ([`Backend::Auto`]: the fastest this CPU has).
    pub backend: Backend,
    /// Largest particle count whose momentum factors the vectorised momentum loop packs in
    /// records (default [`crate::simd::PACKED_X_MAX_PARTICLES`]; 0: always gather them).
    pub packed_x_max_particles: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions { backend: Backend::Auto, packed_x_max_particles: crate::simd::PACKED_X_MAX_PARTICLES }
    }
}

fn vec_d<const D: usize>(a: &[f64; 3]) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| a[k])
}

/// The initial velocity of a particle at `p` (m/s).
fn initial_velocity<const D: usize>(initial: &InitialVelocity, p: &[f64; 3], material: &crate::material::Material) -> Vector<D> {
    match initial {
        InitialVelocity::Uniform(v) => vec_d::<D>(v),
        InitialVelocity::CantileverMode { amplitude, clamp_x, length } => {
            let mut v = Vector::<D>::zeros();
            v[1] = crate::analytical::cantilever::first_mode_velocity(p[0] - clamp_x, *length, *amplitude, material.elastic());
            v
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// Builds particles, boundary sets and neighbour lists from a validated scene; refuses a
    /// fixed time step above the stable limit unless the scene allows it.
    pub fn new(scene: &Scene) -> Result<Self> {
        Self::with_options(scene, SimulationOptions::default())
    }

    /// As [`Simulation::new`], with the options; refuses a backend this CPU cannot run.
    pub fn with_options(scene: &Scene, options: SimulationOptions) -> Result<Self> {
        assert_eq!(scene.dimension, D, "scene dimension and solver dimension differ");
        let backend = options.backend.resolve().ok_or_else(|| Error::Unsupported {
            setting: "backend".into(),
            message: format!(
                "`{}` needs a CPU with {}; this one has not (use `auto` or `plain`)",
                options.backend.name(),
                options.backend.requirement()
            ),
        })?;
        let mut particles = Particles::<D>::default();
        let mut bodies = Vec::new();
        let mut plastic = Vec::new();
        let mut point_lists = Vec::new();
        let deformable_spacing = scene.bodies.iter().filter(|b| !b.rigid).map(|b| b.spacing).fold(f64::NEG_INFINITY, f64::max);
        let max_spacing =
            if deformable_spacing.is_finite() { deformable_spacing } else { scene.bodies.iter().map(|b| b.spacing).fold(0.0, f64::max) };
        for (b, body) in scene.bodies.iter().enumerate() {
            let mat = &scene.materials[body.material];
            let rho = mat.elastic().density;
            // Each particle on its own lattice (refined zones, (27.3)), m = ρ dx_I^D.
            let (pts, dx) = body.lattice(D);
            if pts.is_empty() {
                return Err(Error::scene(&scene.file, format!("bodies[{b}].shape"), "the shape holds no particle at this spacing"));
            }
            let start = particles.len();
            for (p, &dx) in pts.iter().zip(&dx) {
                let mass = rho * dx.powi(D as i32);
                let h = scene.sph.support_ratio * dx;
                particles.push(vec_d::<D>(p), initial_velocity::<D>(&body.initial_velocity, p, mat), mass, rho, dx, h, b as u32);
            }
            if scene.sph.graded_support && !body.refine.is_empty() {
                let end = particles.len();
                super::grading::grade(&mut particles, start..end, scene.sph.support_ratio, &scene.symmetry);
            }
            plastic.push(if mat.is_plastic() && !body.rigid { vec![PlasticPoint::default(); pts.len()] } else { Vec::new() });
            bodies.push(Body { name: body.name.clone(), material: body.material, range: start..particles.len(), rigid: body.rigid });
            point_lists.push(pts);
        }
        let n_real = particles.len();
        let (constraints, surface_forces, pressure_loads, boundary_groups) = boundary_sets(scene, &bodies, &point_lists, &particles)?;
        let mut damped = vec![true; n_real];
        for c in &constraints {
            damped[c.particle] = false;
        }

        // Variable resolution (§27): deformable bodies of different spacings or refined
        // zones; the search then covers the largest spacing of any body.
        let deformable: Vec<f64> = scene.bodies.iter().filter(|b| !b.rigid).map(|b| b.spacing).collect();
        let variable = deformable.iter().any(|&s| s != max_spacing) || scene.bodies.iter().any(|b| !b.refine.is_empty());
        let max_spacing = if variable { scene.bodies.iter().map(|b| b.spacing).fold(max_spacing, f64::max) } else { max_spacing };
        let h = scene.sph.support_ratio * max_spacing;
        let kernel = Kernel::<D>::new(scene.sph.kernel, h);
        let search_radius = h * (1.0 + scene.sph.skin);
        let viscosity =
            scene.sph.artificial_viscosity.map(|av| MonaghanViscosity { alpha: av.alpha, beta: av.beta, smoothing_length: 0.5 * h });
        let artificial_stress = scene.sph.artificial_stress.map(|a| ArtificialStressTerm::new(a.epsilon, a.exponent, &kernel, max_spacing));
        let mut workspace = Workspace::<D>::default();
        if artificial_stress.is_some() {
            workspace.fields.artificial_stress = vec![Matrix::<D>::zeros(); n_real];
        }
        workspace.constraint_impulse = vec![Vector::<D>::zeros(); constraints.len()];
        workspace.simd.packed_x_max_particles = options.packed_x_max_particles;

        let model = Model {
            scene: scene.clone(),
            kernel,
            bodies,
            constraints,
            surface_forces,
            pressure_loads,
            walls: scene
                .walls
                .iter()
                .map(|w| crate::wall::WallPlane { point: vec_d::<D>(&w.point), normal: vec_d::<D>(&w.normal), friction: w.friction })
                .collect(),
            damped,
            viscosity,
            artificial_stress,
            search_radius,
            variable_resolution: variable,
            continuity: ContinuityForm::for_scene(scene),
            backend,
        };
        let state = State { particles, n_real, plastic, ..State::default() };
        let mut sim = Simulation {
            model,
            state,
            workspace,
            formulation: Box::new(UpdatedLagrangian),
            boundary_groups,
            stage_times: StageTimes::default(),
            health: Default::default(),
        };
        // Prescribed velocities hold from t = 0 (ramps start at zero).
        let mut scratch = vec![Vector::<D>::zeros(); sim.model.constraints.len()];
        boundary::apply_velocity_constraints(&mut sim.state.particles, &sim.model.constraints, 0.0, &mut scratch);
        sim.rebuild_neighbours();
        if scene.sph.formulation == scene::Formulation::TotalLagrangian {
            sim.formulation = Box::new(sim.total_lagrangian());
            sim.state.deformation_gradient = vec![Matrix::<D>::identity(); sim.state.particles.len()];
        } else if scene.sph.ul_hourglass.is_some() {
            // F of the updated-Lagrangian hourglass control (23.4), integrated from here.
            sim.state.deformation_gradient = vec![Matrix::<D>::identity(); sim.state.particles.len()];
            crate::formulation::ul_stabilisation::advance(&mut sim.state, &mut sim.workspace, 0.0);
        }
        let limit = sim.stable_time_step();
        if let Some(dt) = scene.run.dt {
            if dt > limit && !scene.run.allow_unstable_dt {
                return Err(Error::UnstableTimeStep { file: scene.file.clone(), dt, limit });
            }
        }
        if !sim.model.pressure_loads.is_empty() {
            sim.find_pressure_surfaces()?;
        }
        sim.formulation.stress_factors(&mut sim.state, &mut sim.workspace, &sim.model);
        sim.compute_accelerations(0.0);
        let energy = sim.energy_state();
        sim.state.energy.start(&energy);
        sim.set_up_health();
        Ok(sim)
    }

    /// Keeps of each pressure load's candidates (its region's particles) the surface particles
    /// (14.8) in the initial configuration; refuses a load left with none.
    fn find_pressure_surfaces(&mut self) -> Result<()> {
        let (state, ws, formulation) = (&self.state, &self.workspace, &self.formulation);
        let model = &self.model;
        let area = |i: usize| formulation.pressure_area_vector(state, ws, model, i);
        let kept: Vec<Vec<usize>> =
            model.pressure_loads.iter().map(|l| pressure::surface_particles(area, &state.particles.spacing, &l.particles)).collect();
        let scene = &self.model.scene;
        for (load, kept) in self.model.pressure_loads.iter_mut().zip(kept) {
            load.particles = kept;
            if load.particles.is_empty() {
                let bc = &scene.boundaries[load.boundary];
                return Err(Error::scene(
                    &scene.file,
                    format!("boundaries[{}].region", load.boundary),
                    format!(
                        "type = \"pressure\": the region holds no surface particle of body \"{}\" (only interior particles, or a face on a symmetry plane, which is no surface); move the region onto the loaded surface, to a depth of one support radius",
                        scene.bodies[bc.body].name
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The total-Lagrangian reference of the current (initial) configuration and lists.
    fn total_lagrangian(&mut self) -> TotalLagrangian<D> {
        let n_real = self.state.n_real;
        let youngs: Vec<f64> =
            (0..n_real).map(|i| self.model.material_of(self.state.particles.body[i] as usize).elastic().youngs_modulus).collect();
        TotalLagrangian::new(
            &self.state.particles,
            &mut self.workspace.fields,
            n_real,
            &self.workspace.sph_neighbours,
            self.model.pair_kernel(&self.state.particles),
            &youngs,
            self.model.scene.sph.hourglass_control,
            self.model.scene.sph.hourglass_scaling == scene::HourglassScaling::Tangent,
        )
    }
}

/// Boundary conditions in scene order (a later one overrides an earlier on shared components),
/// then the rigid bodies (every particle's whole velocity prescribed).
#[allow(clippy::type_complexity)]
fn boundary_sets<const D: usize>(
    scene: &Scene,
    bodies: &[Body],
    point_lists: &[Vec<[f64; 3]>],
    particles: &Particles<D>,
) -> Result<(Vec<VelocityConstraint<D>>, Vec<SurfaceForce<D>>, Vec<PressureLoad>, Vec<BoundaryGroup<D>>)> {
    let mut constraints = Vec::new();
    let mut surface_forces = Vec::new();
    let mut pressure_loads = Vec::new();
    let mut boundary_groups = Vec::new();
    for (k, bc) in scene.boundaries.iter().enumerate() {
        let body = &bodies[bc.body];
        let sel = geometry::select(&point_lists[bc.body], &bc.region, D);
        if sel.is_empty() {
            return Err(Error::scene(&scene.file, format!("boundaries[{k}].region"), "selects no particle of its body"));
        }
        let start = constraints.len();
        if let BoundaryKind::Pressure { pressure, within } = bc.kind {
            // Candidates: the region's particles (within the ball, if given); set-up keeps the
            // surface ones (14.8).
            let inside = |local: &usize| within.is_none_or(|w| w.contains(&point_lists[bc.body][*local], D));
            let particles = sel.iter().filter(|l| inside(l)).map(|&local| body.range.start + local).collect();
            pressure_loads.push(PressureLoad { boundary: k, pressure, ramp: bc.ramp, particles });
        }
        for &local in &sel {
            let i = body.range.start + local;
            match &bc.kind {
                BoundaryKind::Fixed => {
                    constraints.push(VelocityConstraint { particle: i, mask: [true; D], velocity: Vector::<D>::zeros(), ramp: bc.ramp })
                }
                BoundaryKind::Velocity { velocity, components } => {
                    let mut mask = [false; D];
                    mask.copy_from_slice(&components[..D]);
                    constraints.push(VelocityConstraint { particle: i, mask, velocity: vec_d::<D>(velocity), ramp: bc.ramp });
                }
                BoundaryKind::Traction { traction } => {
                    // Each particle's own share dx_I^(D−1) (refined zones, §27).
                    let area = particles.spacing[i].powi(D as i32 - 1);
                    surface_forces.push(SurfaceForce { particle: i, force: vec_d::<D>(traction) * area, ramp: bc.ramp });
                }
                BoundaryKind::Pressure { .. } => {}
            }
        }
        boundary_groups.push(BoundaryGroup { boundary: k, constraints: start..constraints.len(), reaction: Vector::<D>::zeros() });
    }
    for body in bodies.iter().filter(|b| b.rigid) {
        for i in body.range.clone() {
            let v = particles.velocity[i];
            constraints.push(VelocityConstraint { particle: i, mask: [true; D], velocity: v, ramp: scene::Ramp::None });
        }
    }
    Ok((constraints, surface_forces, pressure_loads, boundary_groups))
}
