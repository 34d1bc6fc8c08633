//! The simulation state and one time step. [`Simulation::step`] reads like the paper's flow
//! chart (Fig. 2): neighbours → velocity gradient and strain rate (eq. 11) → stress update
//! (eq. 12, Dp or radial return, Jaumann rate) → accelerations (eq. 10) → move the particles.

use crate::analytical::cantilever;
use crate::boundary::{self, Ghosts, SurfaceForce, VelocityConstraint};
use crate::forces::{self, ArtificialStressTerm, ForceModel, ForceWork, MonaghanViscosity, PenaltyContact};
use crate::integrator;
use crate::kernel::Kernel;
use crate::kinematics;
use crate::material::{Material, PlasticPoint};
use crate::math::{cayley_rotation, embed_matrix, in_plane, Matrix, SymTensor, Vector};
use crate::monitor::{EnergyAccount, EnergyReport};
use crate::neighbours::{CellGrid, NeighbourList};
use crate::output::StageTimes;
use crate::particles::Particles;
use crate::scene::{geometry, BoundaryKind, ContactModel, Formulation, InitialVelocity, PlaneMode, Reorder, Scene};
use crate::total_lagrangian::TotalLagrangian;
use crate::{Error, Result};
use rayon::prelude::*;
use std::ops::Range;
use std::time::Instant;

/// One body of the scene as the solver sees it.
#[derive(Clone, Debug)]
pub struct BodyState {
    pub name: String,
    pub material: usize,
    pub range: Range<usize>,
    pub rigid: bool,
    /// Plastic state per particle (indexed from `range.start`); empty for elastic and rigid bodies.
    pub plastic: Vec<PlasticPoint>,
}

/// A boundary condition's particles and its latest reaction.
#[derive(Clone, Debug)]
pub struct BoundaryGroup<const D: usize> {
    /// Index into the scene's boundaries.
    pub boundary: usize,
    /// Range in `Simulation::constraints` (velocity-type boundaries only).
    pub constraints: Range<usize>,
    /// Force the boundary exerts on the body, averaged over the last step (N; N/m in 2D).
    pub reaction: Vector<D>,
}

pub struct Simulation<const D: usize> {
    pub scene: Scene,
    pub particles: Particles<D>,
    /// Number of real particles; ghosts follow.
    pub n_real: usize,
    pub bodies: Vec<BodyState>,
    pub kernel: Kernel<D>,
    pub time: f64,
    pub steps: u64,
    /// Last step size (s).
    pub dt: f64,
    pub stage_times: StageTimes,
    pub energy: EnergyAccount,
    pub boundary_groups: Vec<BoundaryGroup<D>>,
    /// Per-step impulse of each constraint (N·s), for reactions.
    constraint_impulse: Vec<Vector<D>>,
    constraints: Vec<VelocityConstraint<D>>,
    surface_forces: Vec<SurfaceForce<D>>,
    ghosts: Ghosts<D>,
    sph_neighbours: NeighbourList,
    contact_neighbours: NeighbourList,
    /// Positions at the last neighbour rebuild (real particles).
    rebuild_position: Vec<Vector<D>>,
    pub rebuilds: u64,
    /// Number of re-sorts into spatial order so far (see [`Simulation::resort`]).
    pub resorts: u64,
    /// Current index of the real particle of each id (`particles.id` inverted); empty until
    /// the first permutation (id = index), which saves its 4 B per particle in runs that
    /// never re-sort.
    index_of_id: Vec<u32>,
    /// [`Simulation::index_spread`] of the lists of the last rebuild.
    index_spread: f64,
    /// The index spread right after the last re-sort, or of the set-up order if none: the
    /// locality the `auto` trigger compares with.
    spread_reference: f64,
    /// A re-sort has happened since the lists were last measured.
    resorted_since_measure: bool,
    /// The stable step of the first step (s): a collapse below 1/1000 of it is an instability.
    initial_stable_dt: f64,
    /// Search radius h·(1 + skin) (m).
    search_radius: f64,
    sound_speed: Vec<f64>,
    contact_modulus: Vec<f64>,
    /// True for real particles that move freely (not constrained, not rigid): damping acts on them.
    damped: Vec<bool>,
    viscosity: Option<MonaghanViscosity>,
    artificial_stress: Option<ArtificialStressTerm>,
    force_work: ForceWork,
    /// Reference configuration and F under `formulation = "total_lagrangian"`; `None` for the
    /// paper's updated-Lagrangian sums.
    pub total_lagrangian: Option<TotalLagrangian<D>>,
}

fn vec_d<const D: usize>(a: &[f64; 3]) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| a[k])
}

impl<const D: usize> Simulation<D> {
    /// Builds particles, boundary sets and neighbour lists from a validated scene; refuses a
    /// fixed time step above the stable limit unless the scene allows it.
    pub fn new(scene: &Scene) -> Result<Self> {
        assert_eq!(scene.dimension, D, "scene dimension and solver dimension differ");
        let mut particles = Particles::<D>::default();
        let mut bodies = Vec::new();
        let mut point_lists = Vec::new();
        let deformable_spacing = scene
            .bodies
            .iter()
            .filter(|b| !b.rigid)
            .map(|b| b.spacing)
            .fold(f64::NEG_INFINITY, f64::max);
        let max_spacing = if deformable_spacing.is_finite() {
            deformable_spacing
        } else {
            scene.bodies.iter().map(|b| b.spacing).fold(0.0, f64::max)
        };
        for (b, body) in scene.bodies.iter().enumerate() {
            let mat = &scene.materials[body.material];
            let rho = mat.elastic().density;
            let pts = geometry::fill(&body.shape, body.spacing, D);
            if pts.is_empty() {
                return Err(Error::scene(&scene.file, format!("bodies[{b}].shape"), "the shape holds no particle at this spacing"));
            }
            let mass = rho * body.spacing.powi(D as i32);
            let start = particles.len();
            for p in &pts {
                let v = match &body.initial_velocity {
                    InitialVelocity::Uniform(v) => vec_d::<D>(v),
                    InitialVelocity::CantileverMode { amplitude, clamp_x, length } => {
                        let e = mat.elastic();
                        let mut v = Vector::<D>::zeros();
                        v[1] = cantilever::first_mode_velocity(p[0] - clamp_x, *length, *amplitude, e);
                        v
                    }
                };
                particles.push(vec_d::<D>(p), v, mass, rho, body.spacing, b as u32);
            }
            let plastic = if mat.is_plastic() && !body.rigid { vec![PlasticPoint::default(); pts.len()] } else { Vec::new() };
            bodies.push(BodyState {
                name: body.name.clone(),
                material: body.material,
                range: start..particles.len(),
                rigid: body.rigid,
                plastic,
            });
            point_lists.push(pts);
        }
        let n_real = particles.len();

        // Boundary conditions, in scene order (a later one overrides an earlier on shared components).
        let mut constraints = Vec::new();
        let mut surface_forces = Vec::new();
        let mut boundary_groups = Vec::new();
        for (k, bc) in scene.boundaries.iter().enumerate() {
            let body = &bodies[bc.body];
            let sel = geometry::select(&point_lists[bc.body], &bc.region, D);
            if sel.is_empty() {
                return Err(Error::scene(&scene.file, format!("boundaries[{k}].region"), "selects no particle of its body"));
            }
            let start = constraints.len();
            for &local in &sel {
                let i = body.range.start + local;
                match &bc.kind {
                    BoundaryKind::Fixed => constraints.push(VelocityConstraint {
                        particle: i,
                        mask: [true; D],
                        velocity: Vector::<D>::zeros(),
                        ramp: bc.ramp,
                    }),
                    BoundaryKind::Velocity { velocity, components } => {
                        let mut mask = [false; D];
                        for a in 0..D {
                            mask[a] = components[a];
                        }
                        constraints.push(VelocityConstraint { particle: i, mask, velocity: vec_d::<D>(velocity), ramp: bc.ramp });
                    }
                    BoundaryKind::Traction { traction } => {
                        let area = scene.bodies[bc.body].spacing.powi(D as i32 - 1);
                        surface_forces.push(SurfaceForce { particle: i, force: vec_d::<D>(traction) * area, ramp: bc.ramp });
                    }
                }
            }
            boundary_groups.push(BoundaryGroup { boundary: k, constraints: start..constraints.len(), reaction: Vector::<D>::zeros() });
        }
        // Rigid bodies: every particle's whole velocity is prescribed.
        for (b, body) in bodies.iter().enumerate() {
            if body.rigid {
                for i in body.range.clone() {
                    let v = particles.velocity[i];
                    constraints.push(VelocityConstraint { particle: i, mask: [true; D], velocity: v, ramp: crate::scene::Ramp::None });
                }
                let _ = b;
            }
        }
        let mut damped = vec![true; n_real];
        for c in &constraints {
            damped[c.particle] = false;
        }

        let h = scene.sph.support_ratio * max_spacing;
        let kernel = Kernel::<D>::new(scene.sph.kernel, h);
        let search_radius = h * (1.0 + scene.sph.skin);
        let viscosity = scene
            .sph
            .artificial_viscosity
            .map(|av| MonaghanViscosity { alpha: av.alpha, beta: av.beta, smoothing_length: 0.5 * h });
        let artificial_stress = scene
            .sph
            .artificial_stress
            .map(|a| ArtificialStressTerm::new(a.epsilon, a.exponent, &kernel, max_spacing));
        if artificial_stress.is_some() {
            particles.artificial_stress = vec![Matrix::<D>::zeros(); n_real];
        }

        let mut sim = Simulation {
            scene: scene.clone(),
            particles,
            n_real,
            bodies,
            kernel,
            time: 0.0,
            steps: 0,
            dt: 0.0,
            stage_times: StageTimes::default(),
            energy: EnergyAccount::default(),
            boundary_groups,
            constraint_impulse: vec![Vector::<D>::zeros(); constraints.len()],
            constraints,
            surface_forces,
            ghosts: Ghosts::default(),
            sph_neighbours: NeighbourList::default(),
            contact_neighbours: NeighbourList::default(),
            rebuild_position: Vec::new(),
            rebuilds: 0,
            resorts: 0,
            index_of_id: Vec::new(),
            index_spread: 0.0,
            spread_reference: 0.0,
            resorted_since_measure: false,
            initial_stable_dt: 0.0,
            search_radius,
            sound_speed: Vec::new(),
            contact_modulus: Vec::new(),
            damped,
            viscosity,
            artificial_stress,
            force_work: ForceWork::default(),
            total_lagrangian: None,
        };
        // Prescribed velocities hold from t = 0 (ramps start at zero).
        let mut scratch = vec![Vector::<D>::zeros(); sim.constraints.len()];
        boundary::apply_velocity_constraints(&mut sim.particles, &sim.constraints, 0.0, &mut scratch);
        sim.rebuild_neighbours();
        if scene.sph.formulation == Formulation::TotalLagrangian {
            let youngs: Vec<f64> =
                (0..n_real).map(|i| sim.material_of(sim.particles.body[i] as usize).elastic().youngs_modulus).collect();
            let tl = TotalLagrangian::new(&mut sim.particles, n_real, &sim.sph_neighbours, &sim.kernel, &youngs, scene.sph.hourglass_control);
            sim.total_lagrangian = Some(tl);
        }
        let limit = sim.stable_time_step();
        if let Some(dt) = scene.run.dt {
            if dt > limit && !scene.run.allow_unstable_dt {
                return Err(Error::UnstableTimeStep { file: scene.file.clone(), dt, limit });
            }
        }
        sim.update_stress_factors();
        sim.compute_accelerations(0.0);
        sim.energy.start(&sim.energy_state());
        Ok(sim)
    }

    pub fn material_of(&self, body: usize) -> &Material {
        &self.scene.materials[self.bodies[body].material]
    }

    /// The neighbour rebuild of a step: first the re-sort into spatial order when it is due
    /// ([`Self::resort_due`]), then ghosts and lists ([`Self::build_neighbours`]).
    fn rebuild_neighbours(&mut self) {
        if self.resort_due() {
            let t0 = Instant::now();
            self.sort_spatially();
            self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
        }
        self.build_neighbours();
    }

    /// Mirror ghosts, per-particle material constants and the neighbour lists: SPH neighbours
    /// (same body, or any body under the paper's contact model) and contact neighbours
    /// (other bodies, penalty model); then their index spread, for the re-sort trigger.
    fn build_neighbours(&mut self) {
        let t0 = Instant::now();
        let n_real = self.n_real;
        self.ghosts = Ghosts::generate(&mut self.particles, n_real, &self.scene.symmetry, self.search_radius);
        let n_all = self.particles.len();
        self.sound_speed.clear();
        self.contact_modulus.clear();
        for i in 0..n_all {
            let m = self.scene.materials[self.bodies[self.particles.body[i] as usize].material].elastic();
            self.sound_speed.push(m.sound_speed());
            self.contact_modulus.push(self.scene.contact.stiffness * m.p_wave_modulus());
        }
        // Free the old lists first: the rebuild's peak is then one set of lists.
        self.sph_neighbours = NeighbourList::default();
        self.contact_neighbours = NeighbourList::default();
        let grid = CellGrid::build(&self.particles.position, self.search_radius);
        let all = grid.neighbour_list_of_first(&self.particles.position, n_real, self.search_radius);
        let body = &self.particles.body;
        let (sph, contact) = match self.scene.contact.model {
            ContactModel::Sph => (all, NeighbourList::empty(n_real)),
            ContactModel::Penalty => all.split(|i, j| body[i] == body[j]),
            ContactModel::None => {
                let (s, _) = all.split(|i, j| body[i] == body[j]);
                (s, NeighbourList::empty(n_real))
            }
        };
        self.sph_neighbours = sph;
        self.contact_neighbours = contact;
        self.rebuild_position.clear();
        self.rebuild_position.extend_from_slice(&self.particles.position[..n_real]);
        self.index_spread = self.measure_index_spread();
        if self.rebuilds == 0 || self.resorted_since_measure {
            self.spread_reference = self.index_spread;
            self.resorted_since_measure = false;
        }
        self.rebuilds += 1;
        self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
    }

    /// Whether this rebuild re-sorts the particles first, by `sph.reorder`: `off` never,
    /// `always` at every rebuild, `auto` when the lists of the last rebuild have an index spread
    /// ([`Self::index_spread`]) above both [`RESORT_SPREAD_GROWTH`] × its value after the last
    /// re-sort (or of the set-up order) and [`RESORT_MIN_SPREAD`]. Never under the
    /// total-Lagrangian formulation, whose reference neighbours are held by index.
    fn resort_due(&self) -> bool {
        if self.scene.sph.formulation == Formulation::TotalLagrangian {
            return false;
        }
        match self.scene.sph.reorder {
            Reorder::Off => false,
            Reorder::Always => true,
            Reorder::Auto => {
                self.rebuilds > 0
                    && self.index_spread > RESORT_MIN_SPREAD
                    && self.index_spread > RESORT_SPREAD_GROWTH * self.spread_reference
            }
        }
    }

    /// Mean |i − j| over the SPH neighbour pairs (i, j) of the same body among real particles:
    /// how far apart in memory a particle's neighbours are. Rigid motion leaves it unchanged
    /// (it reads indices, not positions); it grows only as neighbourhoods mix. Pairs of
    /// different bodies are left out, since no order of the bodies' contiguous ranges brings
    /// them together; ghosts are left out, since they follow all real particles. Integer sums:
    /// exact, so the same for any thread count.
    fn measure_index_spread(&self) -> f64 {
        let n = self.n_real;
        let list = &self.sph_neighbours;
        let body = &self.particles.body;
        let (sum, count) = (0..n)
            .into_par_iter()
            .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
            .map(|i| {
                let mut sum = 0u64;
                let mut count = 0u64;
                for &j in list.of(i) {
                    let j = j as usize;
                    if j < n && body[j] == body[i] {
                        sum += i.abs_diff(j) as u64;
                        count += 1;
                    }
                }
                (sum, count)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if count == 0 { 0.0 } else { sum as f64 / count as f64 }
    }

    /// Mean |i − j| over the same-body SPH neighbour pairs of the last neighbour rebuild
    /// (particles apart in memory; see the re-sort trigger): about N/3 for a random order,
    /// about the particles of one lattice layer for the set-up order or a spatial sort.
    pub fn index_spread(&self) -> f64 {
        self.index_spread
    }

    /// Current index of the real particle with creation index `id` (`particles.id`): the way
    /// to follow a particle (a probe, a test) across re-sorts.
    pub fn index_of_id(&self, id: u32) -> usize {
        if self.index_of_id.is_empty() { id as usize } else { self.index_of_id[id as usize] as usize }
    }

    /// Re-sorts the real particles into spatial order now and rebuilds the neighbours (a
    /// benchmark, a test, or a caller who knows the order is poor); nothing under the
    /// total-Lagrangian formulation, whose reference neighbours are held by index.
    pub fn resort(&mut self) {
        if self.scene.sph.formulation == Formulation::TotalLagrangian {
            return;
        }
        let t0 = Instant::now();
        self.sort_spatially();
        self.stage_times.neighbour_search += t0.elapsed().as_secs_f64();
        self.build_neighbours();
    }

    /// Reorders the real particles so that the new particle k is the old particle `order[k]`,
    /// carrying all their state, and rebuilds the neighbours: results change only by the order
    /// of the sums (tests; benchmarks of a poor order). Panics if `order` is not a permutation
    /// of `0..n_real` that maps each body's range onto itself, or under the total-Lagrangian
    /// formulation.
    pub fn permute_particles(&mut self, order: &[u32]) {
        assert!(self.total_lagrangian.is_none(), "the total-Lagrangian reference holds its neighbours by index: no permutation");
        assert_eq!(order.len(), self.n_real, "a permutation of the real particles");
        for b in &self.bodies {
            let r = b.range.start as u32..b.range.end as u32;
            assert!(order[b.range.clone()].iter().all(|k| r.contains(k)), "the permutation moves a particle out of body `{}`", b.name);
        }
        self.particles.truncate(self.n_real);
        self.apply_permutation(order);
        self.build_neighbours();
    }

    /// Sorts the real particles of each body by the Z-order (Morton) key of their cell in a
    /// grid of cell size = the search radius, ties by id, so the order is a function of the
    /// positions and ids alone (not of the order before; identical for any thread count).
    /// Drops the ghosts; the caller rebuilds ghosts and lists.
    fn sort_spatially(&mut self) {
        let n = self.n_real;
        self.particles.truncate(n);
        let keys = spatial_keys(&self.particles.position[..n], self.search_radius);
        let mut order: Vec<u32> = Vec::with_capacity(n);
        for b in &self.bodies {
            let mut entries: Vec<(u64, u32, u32)> =
                b.range.clone().map(|i| (keys[i], self.particles.id[i], i as u32)).collect();
            entries.par_sort_unstable();
            order.extend(entries.iter().map(|e| e.2));
        }
        drop(keys);
        self.apply_permutation(&order);
        self.resorts += 1;
        self.resorted_since_measure = true;
    }

    /// Permutes (new k = old `order[k]`) the real particles (ghosts truncated) and everything
    /// that holds their index or per-particle data: plastic states, constraints, surface
    /// forces, the damping mask, the rebuild positions, the force by-products, the id map. The
    /// neighbour lists and ghosts are stale afterwards (the caller rebuilds them).
    fn apply_permutation(&mut self, order: &[u32]) {
        let n = self.n_real;
        debug_assert_eq!(self.particles.len(), n);
        self.particles.permute(order);
        self.damped = gathered(&self.damped, order);
        for b in self.bodies.iter_mut().filter(|b| !b.plastic.is_empty()) {
            let start = b.range.start;
            b.plastic = b.range.clone().map(|k| b.plastic[order[k] as usize - start]).collect();
        }
        let mut new_index = vec![0u32; n];
        for (k, &old) in order.iter().enumerate() {
            new_index[old as usize] = k as u32;
        }
        for c in self.constraints.iter_mut() {
            c.particle = new_index[c.particle] as usize;
        }
        for f in self.surface_forces.iter_mut() {
            f.particle = new_index[f.particle] as usize;
        }
        if self.rebuild_position.len() == n {
            self.rebuild_position = gathered(&self.rebuild_position, order);
        }
        for v in [&mut self.force_work.numerical_power, &mut self.force_work.contact_energy] {
            if v.len() == n {
                *v = gathered(v, order);
            }
        }
        self.index_of_id.resize(n, 0);
        for (k, &id) in self.particles.id.iter().enumerate() {
            self.index_of_id[id as usize] = k as u32;
        }
    }

    /// Rebuilds ghosts and neighbour lists now, re-sorting first if `sph.reorder` says so
    /// (benchmarks, tests; the step rebuilds by itself when a particle has moved more than
    /// half the skin).
    /// Under the total-Lagrangian formulation the neighbours are fixed and this does nothing.
    pub fn force_neighbour_rebuild(&mut self) {
        if self.total_lagrangian.is_some() {
            return;
        }
        self.rebuild_neighbours();
    }

    /// Mean number of SPH neighbours of a real particle.
    pub fn mean_neighbours(&self) -> f64 {
        if let Some(tl) = &self.total_lagrangian {
            return tl.mean_neighbours();
        }
        self.sph_neighbours.mean_count()
    }

    /// The stable step C_cfl · min dx/(c + |v|) over real particles (s).
    pub fn stable_time_step(&self) -> f64 {
        let n = self.n_real;
        integrator::stable_time_step(
            self.scene.run.cfl,
            &self.particles.spacing[..n],
            &self.sound_speed[..n],
            &self.particles.velocity[..n],
        )
    }

    fn needs_rebuild(&self) -> bool {
        if self.total_lagrangian.is_some() {
            return false;
        }
        let half_skin = 0.5 * self.scene.sph.skin * self.kernel.support_radius;
        let limit2 = half_skin * half_skin;
        self.particles.position[..self.n_real]
            .par_iter()
            .zip(self.rebuild_position.par_iter())
            .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
            .any(|(x, x0)| (x - x0).norm_squared() > limit2)
    }

    /// Advances one step; `max_dt` caps the step (to land on output times).
    pub fn step(&mut self, max_dt: f64) -> Result<()> {
        let stable = self.stable_time_step();
        if !stable.is_finite() || stable <= 0.0 {
            return Err(self.unstable("non-finite velocity (the time step limit is not finite)"));
        }
        if self.initial_stable_dt == 0.0 {
            self.initial_stable_dt = stable;
        }
        if stable < 1e-3 * self.initial_stable_dt {
            let n = self.n_real;
            let (i, v) = (0..n)
                .map(|i| (i, self.particles.velocity[i].norm()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            return Err(self.unstable(&format!(
                "the stable time step collapsed to {stable:.3e} s (from {:.3e} s at the start): particle {} of body `{}` moves at {v:.3e} m/s — the motion is unstable for these settings (more artificial viscosity, a smaller cfl, or a finer spacing may help)",
                self.initial_stable_dt,
                self.particles.id[i],
                self.bodies[self.particles.body[i] as usize].name
            )));
        }
        let dt = self.scene.run.dt.unwrap_or(stable).min(max_dt);
        let n = self.n_real;
        let t_half = self.time + 0.5 * dt;
        let t_new = self.time + dt;
        for imp in self.constraint_impulse.iter_mut() {
            *imp = Vector::<D>::zeros();
        }

        // Kick to t + dt/2, prescribe velocities, drift to t + dt.
        let t0 = Instant::now();
        integrator::kick(&mut self.particles.velocity[..n], &self.particles.acceleration[..n], 0.5 * dt);
        let w1 = boundary::apply_velocity_constraints(&mut self.particles, &self.constraints, t_half, &mut self.constraint_impulse);
        integrator::drift(&mut self.particles.position[..n], &self.particles.velocity[..n], dt);
        self.stage_times.integration += t0.elapsed().as_secs_f64();

        // Neighbours (Verlet skin) and ghosts.
        if self.needs_rebuild() {
            self.rebuild_neighbours();
        } else {
            self.ghosts.update_kinematics(&mut self.particles, n);
        }

        // Velocity gradient (eq. 11) and continuity.
        let t0 = Instant::now();
        if let Some(tl) = self.total_lagrangian.as_mut() {
            tl.velocity_gradient(&mut self.particles, &self.ghosts, n, dt);
        } else {
            kinematics::velocity_gradient(
                &mut self.particles,
                n,
                &mut self.sph_neighbours,
                &self.kernel,
                self.scene.sph.gradient_correction,
            );
        }
        self.stage_times.velocity_gradient += t0.elapsed().as_secs_f64();

        // Stress update (eq. 12 with the Jaumann rate; plasticity inside the material).
        let t0 = Instant::now();
        self.update_stress(dt);
        self.update_stress_factors();
        self.stage_times.constitutive_update += t0.elapsed().as_secs_f64();

        // Accelerations at t + dt (eq. 10), tractions and damping.
        self.time = t_new;
        let t0 = Instant::now();
        let (traction_power, damping_power) = self.compute_accelerations(dt);
        self.stage_times.forces += t0.elapsed().as_secs_f64();

        // Second kick to t + dt.
        let t0 = Instant::now();
        integrator::kick(&mut self.particles.velocity[..n], &self.particles.acceleration[..n], 0.5 * dt);
        let w2 = boundary::apply_velocity_constraints(&mut self.particles, &self.constraints, t_new, &mut self.constraint_impulse);
        for g in self.boundary_groups.iter_mut() {
            let mut sum = Vector::<D>::zeros();
            for c in g.constraints.clone() {
                sum += self.constraint_impulse[c];
            }
            g.reaction = sum / dt;
        }
        self.stage_times.integration += t0.elapsed().as_secs_f64();

        let numerical_power: f64 = deterministic_sum(&self.force_work.numerical_power);
        self.energy.add_step(w1 + w2 + traction_power * dt, -numerical_power * dt, damping_power * dt);
        self.dt = dt;
        self.steps += 1;
        Ok(())
    }

    /// Steps until the vibration started by the initial velocity has swung back, and returns its
    /// first period (s): the modal velocity q̇ = Σ m v_y φ, with φ the initial v_y, crosses zero
    /// downwards and then upwards half a period later (the projection filters the short waves a
    /// single particle's velocity rings with). `None` if `t_max` (s) comes first.
    pub fn first_period_of_initial_mode(&mut self, t_max: f64) -> Result<Option<f64>> {
        let n = self.n_real;
        // By id, since a re-sort may reorder the particles on the way.
        let mut shape = vec![0.0; n];
        for i in 0..n {
            shape[self.particles.id[i] as usize] = self.particles.velocity[i][1] * self.particles.mass[i];
        }
        let modal = |s: &Self| -> f64 { (0..n).map(|i| shape[s.particles.id[i] as usize] * s.particles.velocity[i][1]).sum() };
        let mut crossings = Vec::new();
        let mut last = (self.time, modal(self));
        while crossings.len() < 2 && self.time < t_max {
            self.step(f64::INFINITY)?;
            let v = modal(self);
            let want_down = crossings.is_empty();
            if (want_down && last.1 > 0.0 && v <= 0.0) || (!want_down && last.1 < 0.0 && v >= 0.0) {
                crossings.push(last.0 + last.1 / (last.1 - v) * (self.time - last.0));
            }
            last = (self.time, v);
        }
        Ok((crossings.len() == 2).then(|| 2.0 * (crossings[1] - crossings[0])))
    }

    /// Recomputes the velocity gradient and density rate from the current velocities (as the
    /// step does after its drift); for tests and diagnostics.
    pub fn compute_velocity_gradient(&mut self) {
        let n = self.n_real;
        self.ghosts.update_kinematics(&mut self.particles, n);
        if let Some(tl) = self.total_lagrangian.as_mut() {
            tl.velocity_gradient(&mut self.particles, &self.ghosts, n, 0.0);
            return;
        }
        kinematics::velocity_gradient(&mut self.particles, n, &mut self.sph_neighbours, &self.kernel, self.scene.sph.gradient_correction);
    }

    /// Number of SPH neighbours of real particle i (ghosts included).
    pub fn neighbour_count(&self, i: usize) -> usize {
        if let Some(tl) = &self.total_lagrangian {
            return tl.neighbour_count(i);
        }
        self.sph_neighbours.of(i).len()
    }

    fn unstable(&self, diagnosis: &str) -> Error {
        Error::Unstable { step: self.steps, time: self.time, diagnosis: diagnosis.to_string() }
    }

    /// Jaumann rotation, then the material's update with Δε = ε̇ Δt, per body (one branch on
    /// the material per body); accumulates strain and stress work; updates the density.
    fn update_stress(&mut self, dt: f64) {
        let plane_stress = D == 2 && self.scene.plane == PlaneMode::Stress;
        let Particles { stress, strain, velocity_gradient, density, density_rate, internal_energy, .. } = &mut self.particles;
        for body in self.bodies.iter_mut() {
            if body.rigid {
                continue;
            }
            let material = &self.scene.materials[body.material];
            let r = body.range.clone();
            let update_one = |sigma: &mut SymTensor,
                              eps: &mut SymTensor,
                              l: &Matrix<D>,
                              rho: &mut f64,
                              rho_rate: f64,
                              e: &mut f64,
                              point: Option<&mut PlasticPoint>| {
                *rho += dt * rho_rate;
                let l3 = embed_matrix(l);
                let rate = SymTensor::sym_part(&l3);
                let spin = 0.5 * (l3 - l3.transpose());
                let before = *sigma;
                // Jaumann rate, integrated as an exact rotation (objective at any ωΔt).
                *sigma = sigma.rotated(&cayley_rotation(&spin, dt));
                let mut de = rate * dt;
                if plane_stress {
                    de.0[2] = material.update_plane_stress(sigma, &de, point);
                } else {
                    material.update(sigma, &de, point);
                }
                *eps += de;
                // Stress power with the mid-step stress (trapezoidal in σ).
                *e += 0.5 * (before + *sigma).ddot(&de) / *rho;
            };
            let zipped = stress[r.clone()]
                .par_iter_mut()
                .zip(strain[r.clone()].par_iter_mut())
                .zip(velocity_gradient[r.clone()].par_iter())
                .zip(density[r.clone()].par_iter_mut())
                .zip(density_rate[r.clone()].par_iter())
                .zip(internal_energy[r.clone()].par_iter_mut());
            if body.plastic.is_empty() {
                zipped.for_each(|(((((s, eps), l), rho), rr), e)| update_one(s, eps, l, rho, *rr, e, None));
            } else {
                zipped
                    .zip(body.plastic.par_iter_mut())
                    .for_each(|((((((s, eps), l), rho), rr), e), p)| update_one(s, eps, l, rho, *rr, e, Some(p)));
            }
        }
    }

    /// σ/ρ² (and the artificial stress R) of every real particle, then the ghosts' copies.
    fn update_stress_factors(&mut self) {
        let n = self.n_real;
        if let Some(tl) = &self.total_lagrangian {
            tl.stress_factors(&mut self.particles, n);
            self.ghosts.update_state(&mut self.particles, n);
            return;
        }
        let ast = self.artificial_stress;
        let corrected = self.scene.sph.gradient_correction;
        let Particles { stress, density, mass, momentum_factor, pair_weight, correction, artificial_stress, .. } =
            &mut self.particles;
        momentum_factor[..n]
            .par_iter_mut()
            .zip(pair_weight[..n].par_iter_mut())
            .zip(stress[..n].par_iter())
            .zip(density[..n].par_iter())
            .zip(mass[..n].par_iter())
            .zip(correction[..n].par_iter())
            .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
            .for_each(|(((((x, w), sigma), rho), m), b)| {
                if corrected {
                    *x = in_plane::<D>(sigma) * b.transpose();
                    *w = m / rho;
                } else {
                    *x = in_plane::<D>(sigma) / (rho * rho);
                    *w = *m;
                }
            });
        if let Some(a) = ast {
            artificial_stress[..n]
                .par_iter_mut()
                .zip(stress[..n].par_iter())
                .zip(density[..n].par_iter())
                .for_each(|((r, sigma), rho)| *r = a.tensor::<D>(&in_plane::<D>(sigma), *rho));
        }
        self.ghosts.update_state(&mut self.particles, n);
    }

    /// Accelerations from the current state; returns (traction power, damping power) in W.
    /// `kick_dt` is the step of the kicks that will apply them (s; 0 at set-up).
    fn compute_accelerations(&mut self, kick_dt: f64) -> (f64, f64) {
        let n = self.n_real;
        let contact = match self.scene.contact.model {
            ContactModel::Penalty => Some(PenaltyContact { modulus: &self.contact_modulus }),
            _ => None,
        };
        let model = ForceModel {
            kernel: &self.kernel,
            sound_speed: &self.sound_speed,
            corrected: self.scene.sph.gradient_correction,
            viscosity: self.viscosity,
            artificial_stress: self.artificial_stress,
            contact,
        };
        if let Some(tl) = &self.total_lagrangian {
            tl.accelerations(&mut self.particles, n, self.viscosity, &self.sound_speed, 0.5 * kick_dt, &self.damped, &mut self.force_work);
        } else {
            forces::accelerations(
                &mut self.particles,
                n,
                &self.sph_neighbours,
                &self.contact_neighbours,
                &model,
                &mut self.force_work,
            );
        }
        let traction_power = boundary::apply_surface_forces(&mut self.particles, &self.surface_forces, self.time);
        let zeta = self.scene.run.damping;
        let mut damping_power = 0.0;
        if zeta > 0.0 {
            let Particles { acceleration, velocity, mass, .. } = &mut self.particles;
            for i in 0..n {
                if self.damped[i] {
                    acceleration[i] -= velocity[i] * zeta;
                    damping_power += zeta * mass[i] * velocity[i].norm_squared();
                }
            }
        }
        (traction_power, damping_power)
    }

    /// Stored energies now (J; J/m in 2D).
    pub fn energy_state(&self) -> crate::monitor::EnergyState {
        let p = &self.particles;
        let n = self.n_real;
        let kinetic: Vec<f64> = (0..n).map(|i| 0.5 * p.mass[i] * p.velocity[i].norm_squared()).collect();
        let mut strain = 0.0;
        let mut plastic = 0.0;
        for body in &self.bodies {
            if body.rigid {
                continue;
            }
            let e = self.scene.materials[body.material].elastic();
            let stored: Vec<f64> = body.range.clone().map(|i| p.mass[i] / p.density[i] * e.strain_energy_density(&p.stress[i])).collect();
            let s = deterministic_sum(&stored);
            strain += s;
            if !body.plastic.is_empty() {
                let work: Vec<f64> = body.range.clone().map(|i| p.mass[i] * p.internal_energy[i]).collect();
                plastic += deterministic_sum(&work) - s;
            }
        }
        crate::monitor::EnergyState {
            kinetic: deterministic_sum(&kinetic),
            strain,
            plastic,
            contact: deterministic_sum(&self.force_work.contact_energy),
        }
    }

    pub fn energy_report(&mut self) -> EnergyReport {
        let s = self.energy_state();
        self.energy.report(self.time, &s)
    }

    /// Checks the state for signs of instability (non-finite values, escaped particles).
    pub fn check_health(&self) -> Result<()> {
        let n = self.n_real;
        let p = &self.particles;
        let bad = (0..n).into_par_iter().find_first(|&i| !(p.position[i].iter().all(|v| v.is_finite()) && p.stress[i].is_finite()));
        if let Some(i) = bad {
            return Err(self.unstable(&format!("non-finite position or stress at particle {} (body `{}`); the time step or the method settings are unstable for this scene", p.id[i], self.bodies[p.body[i] as usize].name)));
        }
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        for x in &p.initial_position[..n] {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let size = (hi - lo).norm().max(1e-12);
        let far = (0..n).into_par_iter().find_first(|&i| (p.position[i] - p.initial_position[i]).norm() > 10.0 * size);
        if let Some(i) = far {
            return Err(self.unstable(&format!("particle {} moved more than 10× the model size from its start: particles are escaping", p.id[i])));
        }
        Ok(())
    }

    /// Index of the real particle nearest to a point in the initial configuration (now: a
    /// re-sort may move it; `particles.id` of it names it for good).
    pub fn nearest_particle(&self, point: &[f64; 3]) -> usize {
        let q = vec_d::<D>(point);
        // Ties (a point midway between lattice sites) go to the lowest id, whatever the order.
        let p = &self.particles;
        (0..self.n_real)
            .min_by(|&a, &b| {
                let da = (p.initial_position[a] - q).norm_squared();
                let db = (p.initial_position[b] - q).norm_squared();
                da.total_cmp(&db).then(p.id[a].cmp(&p.id[b]))
            })
            .unwrap_or(0)
    }

    /// ε̄p and the plastic flag of a real particle (0, false for elastic bodies).
    pub fn plastic_point(&self, i: usize) -> PlasticPoint {
        let b = &self.bodies[self.particles.body[i] as usize];
        if b.plastic.is_empty() { PlasticPoint::default() } else { b.plastic[i - b.range.start] }
    }
}

/// `v` reordered by `order` (new k = old `order[k]`), for the solver's arrays outside
/// `Particles` (a re-sort is rare: a copy is fine there).
fn gathered<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize]).collect()
}

/// `auto` re-sorts when the index spread has grown past this factor of its value after the
/// last re-sort (or of the set-up order). A lattice under small deformation keeps its
/// neighbours, so its spread stays within a few per cent and it never re-sorts (its results
/// stay bit for bit those of `off`); doubling means each particle's neighbours are read from
/// twice the memory span, i.e. whole neighbourhoods have mixed, and a re-sort (measured: less
/// than one neighbour rebuild, which happens every few to tens of steps; a random order steps
/// 2.6–4× slower than a sorted one at 100 k) pays back within a step or two.
pub const RESORT_SPREAD_GROWTH: f64 = 2.0;

/// ... and past this many particles (mean |i − j|): at ~1 kB of state per particle, a spread
/// below it keeps the neighbours within about 1 MB of each particle, inside the L2 cache, so no
/// order can do much better, and small scenes (all the accuracy tests) never re-sort.
pub const RESORT_MIN_SPREAD: f64 = 1024.0;

/// Z-order (Morton) key of each position's cell in a grid of cell size `cell` (m) anchored at
/// the bounding box of the finite positions: 21 bits per axis in 3D, 32 in 2D (cell
/// coordinates beyond are clamped, as is a non-finite position). Particles close in space get
/// close keys, in every direction at once, at every scale: the locality of the order does not
/// depend on the body's shape or size, where a row-by-row (lexicographic) cell order reads each
/// particle's neighbours from a window of a whole cross-section of the body. (Measured on the
/// 100 k and 1 M bench cubes, a lexicographic cell order steps 0–10 % faster than this one,
/// as fast as the set-up order — within the noise of the shared machine; BENCHMARKS.md.)
pub fn spatial_keys<const D: usize>(positions: &[Vector<D>], cell: f64) -> Vec<u64> {
    let bits = 64 / D as u32;
    let max = (1u64 << bits.min(32)) - 1;
    let mut lo = Vector::<D>::repeat(f64::INFINITY);
    for p in positions.iter().filter(|p| p.iter().all(|v| v.is_finite())) {
        lo = lo.inf(p);
    }
    let inv = 1.0 / cell;
    positions
        .par_iter()
        .with_min_len(crate::particles::LIGHT_LOOP_MIN_LEN)
        .map(|p| {
            let mut key = 0u64;
            for k in 0..D {
                // `as u64` saturates (NaN → 0); then clamp to the bits of an axis.
                let c = (((p[k] - lo[k]) * inv).floor().max(0.0) as u64).min(max);
                for b in 0..bits {
                    key |= ((c >> b) & 1) << (b * D as u32 + k as u32);
                }
            }
            key
        })
        .collect()
}

/// Sum in a fixed order (fixed blocks, then the block sums in sequence): the same result for
/// any number of threads.
pub fn deterministic_sum(values: &[f64]) -> f64 {
    const BLOCK: usize = 4096;
    let blocks: Vec<f64> = values.par_chunks(BLOCK).map(|c| c.iter().sum::<f64>()).collect();
    blocks.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cells of a 4 × 4 grid get their Z-order index: x in the even bits, y in the odd ones.
    #[test]
    fn spatial_keys_are_the_z_order_of_the_cells() {
        let cell = 0.5;
        let mut points = Vec::new();
        for y in 0..4 {
            for x in 0..4 {
                // The grid is anchored at the lowest point; all coordinates exact in binary.
                points.push(Vector::<2>::new(0.25 + cell * x as f64, 0.25 + cell * y as f64));
            }
        }
        let keys = spatial_keys(&points, cell);
        let expect = [0u64, 1, 4, 5, 2, 3, 6, 7, 8, 9, 12, 13, 10, 11, 14, 15];
        assert_eq!(keys, expect);
        // 3D: the axes interleave x, y, z from the lowest bit.
        let p3 = [Vector::<3>::zeros(), Vector::<3>::new(1.0, 0.0, 0.0), Vector::<3>::new(0.0, 1.0, 0.0), Vector::<3>::new(0.0, 0.0, 1.0), Vector::<3>::new(2.0, 2.0, 2.0)];
        assert_eq!(spatial_keys(&p3, 1.0), vec![0, 1, 2, 4, 0b111000]);
        // A non-finite position is clamped, not a panic.
        let bad = [Vector::<3>::zeros(), Vector::<3>::new(f64::NAN, f64::INFINITY, -1.0)];
        let k = spatial_keys(&bad, 1.0);
        assert_eq!(k[0], 0);
    }
}
