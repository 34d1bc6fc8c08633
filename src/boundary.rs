//! Boundary conditions (docs/theory.md §14): prescribed velocities (fixed supports, driven regions,
//! rigid bodies), surface tractions, and symmetry planes by mirror ghost particles. Free surfaces
//! need nothing: they are where the particles end.

use crate::math::{SymTensor, Vector};
use crate::particles::Particles;
use crate::scene::{Ramp, SymmetryPlane};
use crate::workspace::StepFields;

/// A prescribed velocity on some components of one particle.
#[derive(Clone, Copy, Debug)]
pub struct VelocityConstraint<const D: usize> {
    pub particle: usize,
    /// Which components are prescribed.
    pub mask: [bool; D],
    /// Target velocity at full ramp (m/s).
    pub velocity: Vector<D>,
    pub ramp: Ramp,
}

/// An external force on one particle (N; N/m in 2D) at full ramp.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceForce<const D: usize> {
    pub particle: usize,
    pub force: Vector<D>,
    pub ramp: Ramp,
}

/// Sets the prescribed velocity components at time t and returns the work increment
/// Σ J·v_p of the constraint impulses J = m (v_p − v_free) (J): the energy the supports and
/// drivers put in (zero for fixed supports). The impulse is also added to `reaction`
/// (N·s per constraint), from which the reaction forces are reported.
pub fn apply_velocity_constraints<const D: usize>(
    particles: &mut Particles<D>,
    constraints: &[VelocityConstraint<D>],
    t: f64,
    impulse: &mut [Vector<D>],
) -> f64 {
    let mut work = 0.0;
    for (c, imp) in constraints.iter().zip(impulse.iter_mut()) {
        let r = c.ramp.value(t);
        let v = &mut particles.velocity[c.particle];
        let m = particles.mass[c.particle];
        for k in 0..D {
            if c.mask[k] {
                let target = r * c.velocity[k];
                let j = m * (target - v[k]);
                work += j * target;
                imp[k] += j;
                v[k] = target;
            }
        }
    }
    work
}

/// Adds the surface forces at time t to the accelerations and returns their power Σ F·v (W).
pub fn apply_surface_forces<const D: usize>(particles: &mut Particles<D>, forces: &[SurfaceForce<D>], t: f64) -> f64 {
    let mut power = 0.0;
    for f in forces {
        let force = f.force * f.ramp.value(t);
        let i = f.particle;
        particles.acceleration[i] += force / particles.mass[i];
        power += force.dot(&particles.velocity[i]);
    }
    power
}

/// How far from a symmetry plane a real particle is mirrored (m).
#[derive(Clone, Debug)]
pub enum GhostBand {
    /// One distance for every particle: the search radius h (1 + skin).
    Uniform(f64),
    /// Each real particle's own: under variable resolution (1 + skin) · ½(h_i + h_max), the
    /// most any pair of i reaches (docs/theory.md (27.2)). A ghost is at least its source's
    /// distance from the plane away from every real particle, so no pair needs a ghost beyond.
    PerParticle(Vec<f64>),
}

impl GhostBand {
    #[inline]
    fn of(&self, i: usize) -> f64 {
        match self {
            GhostBand::Uniform(r) => *r,
            GhostBand::PerParticle(r) => r[i],
        }
    }
}

/// Mirror ghosts of the real particles near the symmetry planes (and their corners).
#[derive(Clone, Debug, Default)]
pub struct Ghosts<const D: usize> {
    /// Real particle each ghost mirrors.
    pub source: Vec<u32>,
    /// Per-axis sign of the mirror map x' = sign ∘ x + offset.
    pub sign: Vec<Vector<D>>,
    pub offset: Vec<Vector<D>>,
}

impl<const D: usize> Ghosts<D> {
    /// Appends to `particles` (after the `n_real` real ones, dropping old ghosts) the images of
    /// every real particle within its `band` of a plane, and of every subset of planes it is near
    /// (corner and edge images), so each real particle near a plane sees a full neighbourhood.
    /// `fields` is sized to the new particle count (the ghosts' entries neutral, then their
    /// momentum factors and weights mirrored).
    pub fn generate(
        particles: &mut Particles<D>,
        fields: &mut StepFields<D>,
        n_real: usize,
        planes: &[SymmetryPlane],
        band: &GhostBand,
    ) -> Self {
        particles.truncate(n_real);
        fields.truncate(n_real);
        let mut g = Ghosts { source: Vec::new(), sign: Vec::new(), offset: Vec::new() };
        let artificial_stress = !fields.artificial_stress.is_empty();
        if planes.is_empty() {
            fields.resize(&particles.mass, artificial_stress);
            return g;
        }
        let np = planes.len();
        for i in 0..n_real {
            let (x, radius) = (particles.position[i], band.of(i));
            let near: Vec<usize> = (0..np).filter(|&p| (x[planes[p].axis] - planes[p].position).abs() < radius).collect();
            if near.is_empty() {
                continue;
            }
            // Every non-empty subset of the nearby planes, one plane per axis.
            for subset in 1u32..(1 << near.len()) {
                let mut sign = Vector::<D>::repeat(1.0);
                let mut offset = Vector::<D>::zeros();
                let mut ok = true;
                for (b, &p) in near.iter().enumerate() {
                    if subset & (1 << b) != 0 {
                        let a = planes[p].axis;
                        if sign[a] < 0.0 {
                            ok = false;
                        }
                        sign[a] = -1.0;
                        offset[a] = 2.0 * planes[p].position;
                    }
                }
                if ok {
                    g.source.push(i as u32);
                    g.sign.push(sign);
                    g.offset.push(offset);
                }
            }
        }
        for k in 0..g.source.len() {
            let s = g.source[k] as usize;
            let x = particles.position[s].component_mul(&g.sign[k]) + g.offset[k];
            let v = particles.velocity[s].component_mul(&g.sign[k]);
            let (m, rho, dx, h, body) =
                (particles.mass[s], particles.density[s], particles.spacing[s], particles.support[s], particles.body[s]);
            particles.push(x, v, m, rho, dx, h, body);
        }
        fields.resize(&particles.mass, artificial_stress);
        g.update_kinematics(particles, n_real);
        g.update_state(particles, fields, n_real);
        g
    }

    pub fn len(&self) -> usize {
        self.source.len()
    }
    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// The image of a tensor field's value at ghost k's source: M'_ab = s_a s_b M_ab (σ, F, σBᵀ…).
    #[inline]
    pub fn mirror_matrix(&self, k: usize, m: &crate::math::Matrix<D>) -> crate::math::Matrix<D> {
        let sign = &self.sign[k];
        crate::math::Matrix::<D>::from_fn(|a, b| m[(a, b)] * sign[a] * sign[b])
    }

    /// Ghost deformation gradients from their sources: F' = S F S with S the mirror's sign
    /// matrix (`f` holds the real particles, then the ghosts).
    pub fn update_deformation_gradient(&self, f: &mut [crate::math::Matrix<D>], n_real: usize) {
        for k in 0..self.source.len() {
            f[n_real + k] = self.mirror_matrix(k, &f[self.source[k] as usize]);
        }
    }

    /// Ghost positions and velocities from their sources.
    pub fn update_kinematics(&self, p: &mut Particles<D>, n_real: usize) {
        for k in 0..self.source.len() {
            let s = self.source[k] as usize;
            let g = n_real + k;
            p.position[g] = p.position[s].component_mul(&self.sign[k]) + self.offset[k];
            p.velocity[g] = p.velocity[s].component_mul(&self.sign[k]);
        }
    }

    /// Ghost density and stress (σ'_ab = s_a s_b σ_ab), momentum factors, weights and
    /// artificial stress from their sources.
    pub fn update_state(&self, p: &mut Particles<D>, f: &mut StepFields<D>, n_real: usize) {
        for k in 0..self.source.len() {
            let s = self.source[k] as usize;
            let g = n_real + k;
            let sign = &self.sign[k];
            let mut s3 = [1.0; 3];
            for a in 0..D {
                s3[a] = sign[a];
            }
            let st = p.stress[s].0;
            p.stress[g] = SymTensor([st[0], st[1], st[2], st[3] * s3[1] * s3[2], st[4] * s3[2] * s3[0], st[5] * s3[0] * s3[1]]);
            p.density[g] = p.density[s];
            f.momentum_factor[g] = self.mirror_matrix(k, &f.momentum_factor[s]);
            f.pair_weight[g] = f.pair_weight[s];
            if !f.artificial_stress.is_empty() {
                f.artificial_stress[g] = self.mirror_matrix(k, &f.artificial_stress[s]);
            }
        }
    }
}
