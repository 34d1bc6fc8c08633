//! Limits that keep a scene from hanging or flooding the disk without a word: the expected
//! neighbour count per particle (mixed spacings), the number of snapshots, and a fixed time
//! step against the stable one — each computed from the scene alone, before the solver is set
//! up.

use super::format::num;
use super::Checker;
use crate::error::{Error, Result};
use crate::math::Vector;
use crate::scene::{Body, Boundary, BoundaryKind, InitialVelocity, RunControl, SphSettings};

/// Volume of the D-ball of radius r (m^D).
fn ball_volume(r: f64, dim: usize) -> f64 {
    use std::f64::consts::PI;
    if dim == 2 {
        PI * r * r
    } else {
        4.0 / 3.0 * PI * r * r * r
    }
}

/// The spacing the smoothing length is taken from, as the solver takes it
/// (`Simulation::with_options`): the coarsest deformable body's, or the coarsest body's if all
/// are rigid; with the index of that body.
pub(crate) fn smoothing_spacing(bodies: &[Body]) -> (usize, f64) {
    // The first of the coarsest (`max_by` would give the last).
    let coarsest = |rigid_too: bool| {
        bodies.iter().enumerate().filter(|(_, b)| rigid_too || !b.rigid).reduce(|a, b| if b.1.spacing > a.1.spacing { b } else { a })
    };
    let (i, b) = coarsest(false).or_else(|| coarsest(true)).expect("a scene has at least one body");
    (i, b.spacing)
}

/// Candidates per particle (pairs the cell grid tests) above which a mixed-spacing scene is
/// refused, as a multiple of `sph.max_neighbours`: the grid is sized by the largest h
/// (docs/theory.md (27.2)), so a body ρ times finer than the coarsest tests ~ρ^D × its own
/// lattice's count at each rebuild. 100 × 500 admits 10:1 (2D: ~2 200), refuses 100:1.
pub const MAX_CANDIDATES_PER_NEIGHBOUR_BOUND: f64 = 100.0;

impl Checker<'_> {
    /// Expected neighbours per particle ≈ the volume of the search ball of radius
    /// h_I (1 + skin), h_I = support_ratio · dx_I, over dx_I^D: the same for every lattice
    /// under per-particle h (docs/theory.md §27; 20 in 2D, 80 in 3D at the default 2.4 and 0.1);
    /// and the cell grid's candidates of the finest body, from the coarsest h, against
    /// [`MAX_CANDIDATES_PER_NEIGHBOUR_BOUND`] × the bound. O(bodies), from the spacings alone.
    pub(super) fn neighbour_estimate(&self, bodies: &[Body], sph: &SphSettings, max_neighbours: i64) -> Result<()> {
        if max_neighbours < 1 {
            return Err(self.err("sph.max_neighbours", format!("got {max_neighbours}; must be >= 1")));
        }
        let own = ball_volume(sph.support_ratio * (1.0 + sph.skin), self.dim);
        let bound = format!("more than `sph.max_neighbours` = {max_neighbours}");
        if own > max_neighbours as f64 {
            return Err(self.err(
                "sph.support_ratio",
                format!(
                    "with support_ratio = {} and skin = {} a particle has about {own:.0} neighbours, {bound}; lower sph.support_ratio or sph.skin (or raise sph.max_neighbours)",
                    num(sph.support_ratio),
                    num(sph.skin)
                ),
            ));
        }
        let (c, coarse) = smoothing_spacing(bodies);
        let Some((i, fine)) = bodies.iter().enumerate().min_by(|a, b| a.1.spacing.total_cmp(&b.1.spacing)) else {
            return Ok(());
        };
        let candidates = own * (coarse / fine.spacing).powi(self.dim as i32);
        let limit = MAX_CANDIDATES_PER_NEIGHBOUR_BOUND * max_neighbours as f64;
        if candidates <= limit {
            return Ok(());
        }
        Err(self.err(
            format!("bodies[{i}].spacing"),
            format!(
                "body \"{}\" (spacing {} m) is {}× finer than the coarsest body \"{}\" (bodies[{c}], spacing {} m): each of its particles would test about {candidates:.0} candidates in the neighbour grid (sized by the largest h), more than {} × `sph.max_neighbours` = {limit:.0}; give the bodies spacings closer together (a ratio up to ~{:.0}), or raise sph.max_neighbours if this is intended",
                fine.name,
                num(fine.spacing),
                super::format::short(coarse / fine.spacing),
                bodies[c].name,
                num(coarse),
                MAX_CANDIDATES_PER_NEIGHBOUR_BOUND,
                (limit / own).powf(1.0 / self.dim as f64),
            ),
        ))
    }

    /// The snapshots a run writes (one at t = 0, then one per output interval to the end).
    pub(super) fn snapshot_count(&self, run: &RunControl, max_snapshots: i64) -> Result<()> {
        if max_snapshots < 1 {
            return Err(self.err("run.max_snapshots", format!("got {max_snapshots}; must be >= 1")));
        }
        let count = (run.end_time / run.output_interval).ceil() + 1.0;
        if count > max_snapshots as f64 {
            return Err(self.err(
                "run.output_interval",
                format!(
                    "{} s with end_time = {} s makes about {:.3e} snapshots, more than `run.max_snapshots` = {max_snapshots}; use a larger output_interval (>= {} s) or raise run.max_snapshots",
                    num(run.output_interval),
                    num(run.end_time),
                    count,
                    super::format::short(run.end_time / (max_snapshots as f64 - 1.0).max(1.0)),
                ),
            ));
        }
        Ok(())
    }

    /// A fixed `run.dt` against the stable step cfl · min_I dx_I / (c_I + |v_I|) of the
    /// initial state, as `Simulation::with_options` computes it (the same expression and the
    /// same velocities: the initial ones with the prescribed components at t = 0), so that
    /// `check` refuses what `run` would. Returns the stable step (for the resource estimate).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn fixed_time_step(
        &self,
        run: &RunControl,
        bodies: &[Body],
        particles: &[Vec<[f64; 3]>],
        spacings: &[Vec<f64>],
        boundaries: &[Boundary],
        sound_speed: &[f64],
        elastic: &[crate::material::Elastic],
    ) -> Result<f64> {
        let limit = match self.dim {
            2 => stable_step::<2>(run.cfl, bodies, particles, spacings, boundaries, sound_speed, elastic),
            _ => stable_step::<3>(run.cfl, bodies, particles, spacings, boundaries, sound_speed, elastic),
        };
        match run.dt {
            Some(dt) if dt > limit && !run.allow_unstable_dt => Err(Error::UnstableTimeStep { file: self.file.to_path_buf(), dt, limit }),
            _ => Ok(limit),
        }
    }
}

/// The solver's initial stable step; `sound_speed` and `elastic` are per body, `spacings` per
/// particle (its lattice's dx_I: a refined zone's particles set the step, (27.6)).
fn stable_step<const D: usize>(
    cfl: f64,
    bodies: &[Body],
    particles: &[Vec<[f64; 3]>],
    spacings: &[Vec<f64>],
    boundaries: &[Boundary],
    sound_speed: &[f64],
    elastic: &[crate::material::Elastic],
) -> f64 {
    let mut of_body: Vec<Vec<&Boundary>> = vec![Vec::new(); bodies.len()];
    for bc in boundaries {
        of_body[bc.body].push(bc);
    }
    let mut worst = f64::INFINITY;
    for (b, ((body, pts), dx)) in bodies.iter().zip(particles).zip(spacings).enumerate() {
        let mut v: Vec<Vector<D>> = pts
            .iter()
            .map(|p| match body.initial_velocity {
                InitialVelocity::Uniform(u) => Vector::<D>::from_fn(|k, _| u[k]),
                InitialVelocity::CantileverMode { amplitude, clamp_x, length } => {
                    let mut v = Vector::<D>::zeros();
                    v[1] = crate::analytical::cantilever::first_mode_velocity(p[0] - clamp_x, length, amplitude, &elastic[b]);
                    v
                }
            })
            .collect();
        // Prescribed velocities hold from t = 0 (a ramp starts at its value at 0).
        for bc in &of_body[b] {
            if let BoundaryKind::Velocity { velocity, components } = bc.kind {
                let r = bc.ramp.value(0.0);
                for i in bc.select(pts, D) {
                    for k in 0..D {
                        if components[k] {
                            v[i][k] = r * velocity[k];
                        }
                    }
                }
            } else if let BoundaryKind::Fixed = bc.kind {
                for i in bc.select(pts, D) {
                    v[i] = Vector::<D>::zeros();
                }
            }
        }
        for (vi, dx) in v.iter().zip(dx) {
            worst = worst.min(dx / (sound_speed[b] + vi.norm()));
        }
    }
    cfl * worst
}
