//! Pressure loads (docs/theory.md (14.7)–(14.10)): a pressure acting on a body's surface
//! particles along their inward normal, with the normal and the area taken from the particle
//! distribution and recomputed every step, so that the load follows the surface as it deforms.
//!
//! The area vector of a particle is g_I = 2 V_I ∇c_I, the kernel gradient of the colour
//! function (Shepard sum) c = Σ_J V_J W_IJ (14.7); under the total-Lagrangian formulation it
//! is taken in the reference configuration and carried to the current one by Nanson's formula.
//! g points into the body and vanishes inside; n = −g/|g| is the outward normal, |g| the area
//! (14.8); it is the momentum sum (5.5) of a unit stress without the correction, so the loads of
//! a column of particles add up to the face area that the sums carry a stress across (14.9).
//! Surface particles are the particles of the region whose |g| exceeds
//! [`SURFACE_THRESHOLD`]·dx^(D−1) at set-up; a face on a symmetry plane has none (its mirror
//! ghosts complete the sums).

use crate::kernel::PairKernel;
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::scene::Ramp;

/// |g_I| / dx^(D−1) above which a particle is a surface particle (14.8): interior particles of
/// the set-up lattice have |g| at round-off (~1e-15 dx^(D−1)); the deepest surface layers that
/// the kernel reaches carry a few per cent of a face each, so 1e-3 separates the two by
/// orders of magnitude either way.
pub const SURFACE_THRESHOLD: f64 = 1e-3;

/// One `type = "pressure"` boundary as the solver applies it.
#[derive(Clone, Debug)]
pub struct PressureLoad {
    /// Index into the scene's boundaries.
    pub boundary: usize,
    /// Pressure at full ramp (Pa); positive pushes into the body.
    pub pressure: f64,
    pub ramp: Ramp,
    /// The surface particles it loads (indices; a re-sort renumbers them).
    pub particles: Vec<usize>,
}

/// What the area vectors are formed from: the current particles (ghosts included) and the SPH
/// lists and kernel.
pub struct Surface<'a, const D: usize> {
    pub particles: &'a Particles<D>,
    pub neighbours: &'a NeighbourList,
    /// The pairs' kernels (h_IJ under variable resolution, (27.1)).
    pub kernel: PairKernel<'a, D>,
}

impl<const D: usize> Surface<'_, D> {
    /// The area vector g_I = 2 V_I Σ_J V_J ∇_I W_IJ (m^(D−1); m per metre in 2D) over the
    /// same-body neighbours, ghosts included (14.7): inward, |g_I| the share of the surface that
    /// particle I carries.
    pub fn area_vector(&self, i: usize) -> Vector<D> {
        let p = self.particles;
        let xi = p.position[i];
        let mut sum = Vector::<D>::zeros();
        for &j in self.neighbours.of(i) {
            let j = j as usize;
            if p.body[j] != p.body[i] {
                continue;
            }
            let x_ij = xi - p.position[j];
            let r = x_ij.norm();
            sum += self.kernel.gradient(i, j, &x_ij, r) * (p.mass[j] / p.density[j]);
        }
        sum * (2.0 * p.mass[i] / p.density[i])
    }
}

/// The particles of `candidates` that are surface particles (14.8): |g_I| > threshold·dx_I^(D−1),
/// with `area(i)` = g_I.
pub fn surface_particles<const D: usize>(area: impl Fn(usize) -> Vector<D>, spacing: &[f64], candidates: &[usize]) -> Vec<usize> {
    candidates.iter().copied().filter(|&i| area(i).norm() > SURFACE_THRESHOLD * spacing[i].powi(D as i32 - 1)).collect()
}

/// Forces p r(t) g_I of every load at time `t` (14.10), with `area(i)` = g_I, in `forces` (one
/// vector per loaded particle, loads in order), and each load's total in `totals` (N; N/m in
/// 2D). Allocates only when the buffers are too short.
pub fn pressure_forces<const D: usize>(
    area: impl Fn(usize) -> Vector<D>,
    loads: &[PressureLoad],
    t: f64,
    forces: &mut Vec<Vector<D>>,
    totals: &mut Vec<Vector<D>>,
) {
    forces.clear();
    totals.clear();
    for load in loads {
        let scale = load.pressure * load.ramp.value(t);
        let mut total = Vector::<D>::zeros();
        for &i in &load.particles {
            let f = area(i) * scale;
            total += f;
            forces.push(f);
        }
        totals.push(total);
    }
}
/// Adds the forces of [`pressure_forces`] to the accelerations and returns their power
/// Σ F·v (W; W/m in 2D), in load order (fixed, so thread-count independent).
pub fn apply_pressure_forces<const D: usize>(particles: &mut Particles<D>, loads: &[PressureLoad], forces: &[Vector<D>]) -> f64 {
    let mut power = 0.0;
    let mut k = 0;
    for load in loads {
        for &i in &load.particles {
            let f = forces[k];
            k += 1;
            particles.acceleration[i] += f / particles.mass[i];
            power += f.dot(&particles.velocity[i]);
        }
    }
    power
}
