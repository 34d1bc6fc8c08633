//! Penalty contact between bodies along the surface normal, with Coulomb friction
//! (docs/theory.md (14.14)–(14.17); `contact.friction` in the scene). The pair spring of (13.1)
//! keeps its magnitude k (d − r) but acts along the contact normal taken from the two bodies'
//! surfaces — the colour-gradient area vectors of `crate::pressure` (14.7) — rather than along
//! the pair's own direction, whose tangential part makes two lattices interlock like a rough
//! wall. A rigid body's surface is the normal where it meets a deformable one. The tangential
//! force is Coulomb's, at most µ times the normal force and at most what stops the pair's
//! relative sliding within one step (the regularised sticking branch).
//!
//! Each pair's force is exactly antisymmetric in I and J (the normal, the spring, the cap are
//! symmetric expressions), so momentum is conserved to round-off; every per-particle input is
//! computed before the force loop by [`SurfaceNormals::update`], which allocates only when the
//! particle count grows.

use crate::kernel::PairKernel;
use crate::math::Vector;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::pressure::{Surface, SURFACE_THRESHOLD};
use rayon::prelude::*;

/// Per-particle inputs of the surface contact, ghosts included: the area vector g_I (14.7)
/// (m^(D−1); inward, zero for particles without contact partners) and the number of contact
/// partners within touching distance; and whether each body is rigid.
#[derive(Clone, Debug, Default)]
pub struct SurfaceNormals<const D: usize> {
    pub area: Vec<Vector<D>>,
    pub touching: Vec<u32>,
    /// By body index.
    pub rigid: Vec<bool>,
}

impl<const D: usize> SurfaceNormals<D> {
    /// g_I and the touching count of every real particle with a non-empty contact list, over
    /// the same-body SPH lists; the ghosts' from their sources (g' = S g, (14.5)).
    /// `ghost_source` and `ghost_sign` are the mirror maps of `crate::boundary::Ghosts`,
    /// `rigid` each body's flag.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        rigid: impl Iterator<Item = bool>,
        particles: &Particles<D>,
        n_real: usize,
        sph: &NeighbourList,
        contact: &NeighbourList,
        kernel: PairKernel<'_, D>,
        ghost_source: &[u32],
        ghost_sign: &[Vector<D>],
    ) {
        self.rigid.clear();
        self.rigid.extend(rigid);
        let n = particles.mass.len();
        self.area.resize(n, Vector::<D>::zeros());
        self.touching.resize(n, 0);
        let surface = Surface { particles, neighbours: sph, kernel };
        let (x, dx) = (&particles.position, &particles.spacing);
        self.area[..n_real].par_iter_mut().zip(self.touching[..n_real].par_iter_mut()).enumerate().for_each(|(i, (g, c))| {
            let list = contact.of(i);
            *c = list.iter().filter(|&&j| (x[i] - x[j as usize]).norm() < 0.5 * (dx[i] + dx[j as usize])).count() as u32;
            *g = if list.is_empty() { Vector::<D>::zeros() } else { surface.area_vector(i) };
        });
        for (k, (&s, sign)) in ghost_source.iter().zip(ghost_sign).enumerate() {
            self.area[n_real + k] = self.area[s as usize].component_mul(sign);
            self.touching[n_real + k] = self.touching[s as usize];
        }
    }
}

/// The surface contact of a force pass.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceContact<'a, const D: usize> {
    /// κ·M of each particle (Pa), ghosts included (13.2).
    pub modulus: &'a [f64],
    pub normals: &'a SurfaceNormals<D>,
    /// Coulomb coefficient µ ≥ 0.
    pub friction: f64,
    /// The step of the kicks that apply the forces (s); 0 at set-up: no sticking cap.
    pub kick_dt: f64,
}

/// The particle fields a pair reads (ghosts included).
#[derive(Clone, Copy)]
pub struct PairData<'a> {
    /// Spacing dx (m).
    pub spacing: &'a [f64],
    /// Mass (kg; kg/m in 2D).
    pub mass: &'a [f64],
    /// Body index.
    pub body: &'a [u32],
}

/// What one pair contributes to I.
pub struct PairForce<const D: usize> {
    /// Force on I (N; N/m in 2D).
    pub force: Vector<D>,
    /// The spring's energy ½ k (d − r)² (J).
    pub energy: f64,
    /// The part of the force on I that is not the gradient of the spring's energy: friction
    /// and the normal push's departure from the pair direction, k (d − r)(n_IJ − x_IJ/r), for
    /// its power (N; (14.17)).
    pub nonconservative: Vector<D>,
}

impl<const D: usize> SurfaceContact<'_, D> {
    /// The contact normal of the pair, the direction of the push on I (14.14): the rigid
    /// side's outward normal against a deformable side, else the bisector of the two outward
    /// normals n̂_J − n̂_I; a side whose |g| is below the surface threshold (a particle pushed
    /// under the other's surface layer) gives way to the other, and the pair direction x_IJ/r
    /// is left where neither has a surface.
    #[inline]
    fn normal(&self, i: usize, j: usize, p: &PairData<'_>, x_ij: &Vector<D>, r: f64) -> Vector<D> {
        let (gi, gj) = (self.normals.area[i], self.normals.area[j]);
        let (ai, aj) = (gi.norm(), gj.norm());
        let (ti, tj) = (SURFACE_THRESHOLD * p.spacing[i].powi(D as i32 - 1), SURFACE_THRESHOLD * p.spacing[j].powi(D as i32 - 1));
        let (ri, rj) = (self.normals.rigid[p.body[i] as usize], self.normals.rigid[p.body[j] as usize]);
        // Inward unit normals (g points into its body); zero where a side has no surface.
        let ni = if ai > ti { gi / ai } else { Vector::<D>::zeros() };
        let nj = if aj > tj { gj / aj } else { Vector::<D>::zeros() };
        let n = match (ri, rj) {
            (true, false) if ai > ti => ni,
            (false, true) if aj > tj => -nj,
            _ => ni - nj,
        };
        let len = n.norm();
        if len > 1e-6 {
            n / len
        } else {
            x_ij / r
        }
    }

    /// Force on I from J (14.14)–(14.16), with `v_ij` = v_I − v_J.
    #[inline]
    pub fn pair(&self, i: usize, j: usize, p: &PairData<'_>, x_ij: &Vector<D>, v_ij: &Vector<D>) -> PairForce<D> {
        let d = 0.5 * (p.spacing[i] + p.spacing[j]);
        let r = x_ij.norm();
        if r >= d || r <= 0.0 {
            return PairForce { force: Vector::<D>::zeros(), energy: 0.0, nonconservative: Vector::<D>::zeros() };
        }
        let k = self.modulus[i].min(self.modulus[j]) * d.powi(D as i32 - 2);
        let overlap = d - r;
        let n = self.normal(i, j, p, x_ij, r);
        let push = k * overlap;
        let mut friction = Vector::<D>::zeros();
        if self.friction > 0.0 {
            let vt = v_ij - n * v_ij.dot(&n);
            let speed = vt.norm();
            if speed > 0.0 {
                let mut f = self.friction * push;
                if self.kick_dt > 0.0 {
                    // (14.16): the relative sliding of the pair stopped within one step, its
                    // share of each particle's touching pairs.
                    let (mi, mj) = (p.mass[i], p.mass[j]);
                    let m = match (self.normals.rigid[p.body[i] as usize], self.normals.rigid[p.body[j] as usize]) {
                        (false, true) => mi,
                        (true, false) => mj,
                        _ => mi * mj / (mi + mj),
                    };
                    let shares = self.normals.touching[i].max(self.normals.touching[j]).max(1) as f64;
                    f = f.min(m * speed / (self.kick_dt * shares));
                }
                friction = vt * (-f / speed);
            }
        }
        let force = n * push + friction;
        PairForce { force, energy: 0.5 * push * overlap, nonconservative: force - x_ij * (push / r) }
    }
}
