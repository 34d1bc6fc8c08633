//! Pressure loads (docs/theory.md (14.7)–(14.10)): a pressure acting on a body's surface
//! particles along their inward normal, with the normal and the area taken from the particle
//! distribution and recomputed every step, so that the load follows the surface as it deforms.
//!
//! The area vector of a particle is the discrete divergence of the unit tensor in the
//! momentum sum (5.5), a_I = s_I Σ_J w_J (X_I + X_J)·∇_I W_IJ, evaluated with σ = 1:
//! g_I = m_I s_I Σ_J w_J (X̂_I + X̂_J) ∇_I W_IJ with X̂ = Bᵀ (corrected) or 1/ρ² (the paper's
//! form) (14.7). Without correction it is 2 V_I ∇c_I, c the colour function (Shepard sum)
//! Σ_J V_J W_IJ; g points into the body, is zero inside, and a uniform pressure field −p·1 is an
//! exact equilibrium of the discrete momentum equation under the load p·g (14.9). Surface
//! particles are the particles of the region whose |g| exceeds
//! [`SURFACE_THRESHOLD`]·dx^(D−1) at set-up (14.8); a face on a symmetry plane has none (its
//! mirror ghosts complete the sums).

use crate::boundary::Ghosts;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::scene::Ramp;
use crate::workspace::StepFields;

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

/// What the area vectors are formed from: the current particles, the step's fields (B, w), the
/// ghosts, the SPH lists and the kernel.
pub struct Surface<'a, const D: usize> {
    pub particles: &'a Particles<D>,
    pub fields: &'a StepFields<D>,
    pub ghosts: &'a Ghosts<D>,
    pub n_real: usize,
    pub neighbours: &'a NeighbourList,
    pub kernel: &'a Kernel<D>,
    /// The Bonet–Lok form (5.3) of the momentum sum (X̂ = Bᵀ, w = V, s = 1/ρ).
    pub corrected: bool,
}

impl<const D: usize> Surface<'_, D> {
    /// X̂_J of (14.7): B_Jᵀ (corrected) or 1/ρ_J² (the paper's form); a ghost's is its source's
    /// mirrored (14.5).
    #[inline]
    fn unit_factor(&self, j: usize) -> Matrix<D> {
        if !self.corrected {
            let rho = self.particles.density[j];
            return Matrix::<D>::identity() / (rho * rho);
        }
        if j < self.n_real {
            self.fields.correction[j].transpose()
        } else {
            let k = j - self.n_real;
            let s = self.ghosts.source[k] as usize;
            self.ghosts.mirror_matrix(k, &self.fields.correction[s].transpose())
        }
    }

    /// The area vector g_I (m^(D−1); m in 2D, per metre of thickness): inward, |g_I| the share of
    /// the surface that particle I carries (14.7). Same-body neighbours only.
    pub fn area_vector(&self, i: usize) -> Vector<D> {
        let p = self.particles;
        let xi = p.position[i];
        let xh_i = self.unit_factor(i);
        let mut sum = Vector::<D>::zeros();
        for &j in self.neighbours.of(i) {
            let j = j as usize;
            if p.body[j] != p.body[i] {
                continue;
            }
            let x_ij = xi - p.position[j];
            let r = x_ij.norm();
            let grad = self.kernel.gradient(&x_ij, r);
            sum += ((xh_i + self.unit_factor(j)) * grad) * self.fields.pair_weight[j];
        }
        let s = if self.corrected { 1.0 / p.density[i] } else { 1.0 };
        sum * (p.mass[i] * s)
    }

    /// Outward unit normal and area (m^(D−1)) of particle I: n = −g/|g|, A = |g| (14.8).
    pub fn normal_and_area(&self, i: usize) -> (Vector<D>, f64) {
        let g = self.area_vector(i);
        let a = g.norm();
        if a > 0.0 {
            (-g / a, a)
        } else {
            (Vector::<D>::zeros(), 0.0)
        }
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
