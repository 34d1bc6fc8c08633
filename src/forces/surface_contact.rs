//! Penalty contact between bodies along the surface normal, with Coulomb friction
//! (docs/theory.md (14.14)–(14.19); `contact.friction` in the scene). The pair spring acts along
//! the contact normal taken from the two bodies' surfaces — the colour-gradient area vectors of
//! `crate::pressure` (14.7) — rather than along the pair's own direction, whose tangential part
//! makes two lattices interlock like a rough wall. Its magnitude is the overlap along that
//! normal, k (d − x_IJ·n), shared among the other surface's particles by a weight of the
//! tangential offset that sums to one over a lattice (14.18), so that a particle sliding over a
//! flat face feels the same normal force wherever it is relative to the face's particles (the
//! overlap d − r of (13.1) makes each particle of the face a bump of radius d to ride over).
//! A rigid body's surface is the normal where it meets a deformable one. The tangential force
//! is Coulomb's, at most µ times the normal force and at most the pair's weighted share of what
//! stops the relative sliding within one step (the regularised sticking branch, (14.19)).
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
/// (m^(D−1); inward, zero for particles without contact partners) and the sum Φ_I of the
/// weights of I's pushing pairs (14.19); and whether each body is rigid.
#[derive(Clone, Debug, Default)]
pub struct SurfaceNormals<const D: usize> {
    pub area: Vec<Vector<D>>,
    pub weight_sum: Vec<f64>,
    /// By body index.
    pub rigid: Vec<bool>,
}

impl<const D: usize> SurfaceNormals<D> {
    /// g_I of every real particle with a non-empty contact list, over the same-body SPH lists,
    /// then its weight sum Φ_I over its contact list (14.19); the ghosts' from their sources
    /// (g' = S g, (14.5)).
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
        self.weight_sum.resize(n, 0.0);
        let surface = Surface { particles, neighbours: sph, kernel };
        self.area[..n_real].par_iter_mut().enumerate().for_each(|(i, g)| {
            *g = if contact.of(i).is_empty() { Vector::<D>::zeros() } else { surface.area_vector(i) };
        });
        for (k, (&s, sign)) in ghost_source.iter().zip(ghost_sign).enumerate() {
            self.area[n_real + k] = self.area[s as usize].component_mul(sign);
        }
        // Φ_I needs every particle's normal, so it is a second pass.
        let p = PairData { spacing: &particles.spacing, mass: &particles.mass, body: &particles.body };
        let x = &particles.position;
        let mut weight_sum = std::mem::take(&mut self.weight_sum);
        weight_sum[..n_real].par_iter_mut().enumerate().for_each(|(i, phi)| {
            *phi = contact.of(i).iter().map(|&j| self.geometry(i, j as usize, &p, &(x[i] - x[j as usize])).map_or(0.0, |g| g.weight)).sum();
        });
        for (k, &s) in ghost_source.iter().enumerate() {
            weight_sum[n_real + k] = weight_sum[s as usize];
        }
        self.weight_sum = weight_sum;
    }

    /// The contact normal of the pair, the direction of the push on I (14.14): the rigid
    /// side's outward normal against a deformable side, else the bisector of the two outward
    /// normals n̂_J − n̂_I; a side whose |g| is below the surface threshold (a particle pushed
    /// under the other's surface layer) gives way to the other. None where neither has a
    /// surface (the pair direction is used then).
    #[inline]
    fn normal(&self, i: usize, j: usize, p: &PairData<'_>) -> Option<Vector<D>> {
        let (gi, gj) = (self.area[i], self.area[j]);
        let (ai, aj) = (gi.norm(), gj.norm());
        let (ti, tj) = (SURFACE_THRESHOLD * p.spacing[i].powi(D as i32 - 1), SURFACE_THRESHOLD * p.spacing[j].powi(D as i32 - 1));
        let (ri, rj) = (self.rigid[p.body[i] as usize], self.rigid[p.body[j] as usize]);
        // Inward unit normals (g points into its body); zero where a side has no surface.
        let ni = if ai > ti { gi / ai } else { Vector::<D>::zeros() };
        let nj = if aj > tj { gj / aj } else { Vector::<D>::zeros() };
        let n = match (ri, rj) {
            (true, false) if ai > ti => ni,
            (false, true) if aj > tj => -nj,
            _ => ni - nj,
        };
        let len = n.norm();
        (len > 1e-6).then(|| n / len)
    }

    /// The pair's spring geometry (14.15), (14.18): None where it does not push.
    #[inline]
    fn geometry(&self, i: usize, j: usize, p: &PairData<'_>, x_ij: &Vector<D>) -> Option<PairGeometry<D>> {
        let d = 0.5 * (p.spacing[i] + p.spacing[j]);
        let r = x_ij.norm();
        // The weight reaches 2d sideways and the push d along the normal: r < √5 d.
        if r >= REACH * d || r <= 0.0 {
            return None;
        }
        let one_rigid = self.rigid[p.body[i] as usize] != self.rigid[p.body[j] as usize];
        match self.normal(i, j, p) {
            // Between two deformable bodies: the spring k (d − r) along the bisector (14.15).
            Some(n) if !one_rigid => {
                (r < d).then(|| PairGeometry { n, overlap: d - r, weight: 1.0, side: Vector::<D>::zeros(), d, radial: Some(*x_ij / r) })
            }
            Some(n) => {
                let gap = x_ij.dot(&n);
                let side = x_ij - n * gap;
                let s = side.norm();
                let (weight, slope) = tangential_weight::<D>(s, d);
                (gap < d && weight > 0.0).then(|| PairGeometry {
                    n,
                    overlap: d - gap,
                    weight,
                    side: if s > 0.0 { side * (slope / s) } else { Vector::<D>::zeros() },
                    d,
                    radial: None,
                })
            }
            // Neither side on a surface: the pair spring of (13.1).
            None => (r < d).then(|| PairGeometry {
                n: x_ij / r,
                overlap: d - r,
                weight: 1.0,
                side: Vector::<D>::zeros(),
                d,
                radial: Some(*x_ij / r),
            }),
        }
    }
}

/// The pairs reach √5 d: the weight's support 2d sideways, the overlap d along the normal.
const REACH: f64 = 2.236_067_977_499_79;

/// The tangential weight of (14.18) and its derivative: φ(s) = d^(D−1) W_{D−1}(s) with W_{D−1}
/// the cubic spline (2.1) of the tangent space's dimension D − 1 and support 2d. Summed over a
/// lattice of spacing d it is 1: exactly on a line (the cubic B-spline's partition of unity), to
/// ±0.4 % on a square lattice (its radial form); so the pushes of a flat face's particles on a
/// particle add up to one spring whatever its offset along the face.
#[inline]
pub fn tangential_weight<const D: usize>(s: f64, d: f64) -> (f64, f64) {
    let support = 2.0 * d;
    let c = d.powi(D as i32 - 1) * crate::kernel::cubic_spline::normalisation(D - 1, support);
    let q = s / support;
    if q >= 1.0 {
        return (0.0, 0.0);
    }
    (c * crate::kernel::cubic_spline::shape(q), c * crate::kernel::cubic_spline::shape_derivative(q) / support)
}

/// A pushing pair's geometry: the normal n (direction of the push on I), the overlap along it,
/// the weight φ and φ'(s) ŝ (ŝ the unit tangential offset of I from J), the contact distance.
struct PairGeometry<const D: usize> {
    n: Vector<D>,
    overlap: f64,
    weight: f64,
    side: Vector<D>,
    d: f64,
    /// Some(x_IJ/r) where the overlap is d − r (13.1): its energy's gradient is along the pair.
    radial: Option<Vector<D>>,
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
    /// The spring's energy ½ k (d − x_IJ·n)² φ (J; (14.18)).
    pub energy: f64,
    /// The part of the force on I that is not minus the gradient of the spring's energy at a
    /// fixed normal: friction and the sideways part of that gradient, which the push leaves
    /// out, for its power (N; (14.17)).
    pub nonconservative: Vector<D>,
}

impl<const D: usize> SurfaceContact<'_, D> {
    /// Force on I from J (14.14)–(14.19), with `v_ij` = v_I − v_J.
    #[inline]
    pub fn pair(&self, i: usize, j: usize, p: &PairData<'_>, x_ij: &Vector<D>, v_ij: &Vector<D>) -> PairForce<D> {
        let Some(g) = self.normals.geometry(i, j, p, x_ij) else {
            return PairForce { force: Vector::<D>::zeros(), energy: 0.0, nonconservative: Vector::<D>::zeros() };
        };
        let k = self.modulus[i].min(self.modulus[j]) * g.d.powi(D as i32 - 2);
        let n = g.n;
        let push = k * g.overlap * g.weight;
        let mut friction = Vector::<D>::zeros();
        if self.friction > 0.0 {
            let vt = v_ij - n * v_ij.dot(&n);
            let speed = vt.norm();
            if speed > 0.0 {
                let mut f = self.friction * push;
                if self.kick_dt > 0.0 {
                    // (14.19): the relative sliding of the pair stopped within one step, its
                    // weighted share of each particle's pushing pairs.
                    let (mi, mj) = (p.mass[i], p.mass[j]);
                    let m = match (self.normals.rigid[p.body[i] as usize], self.normals.rigid[p.body[j] as usize]) {
                        (false, true) => mi,
                        (true, false) => mj,
                        _ => mi * mj / (mi + mj),
                    };
                    let shares = self.normals.weight_sum[i].max(self.normals.weight_sum[j]).max(g.weight);
                    f = f.min(m * speed * g.weight / (self.kick_dt * shares));
                }
                friction = vt * (-f / speed);
            }
        }
        let force = n * push + friction;
        // U = ½ k (d − x·n)² φ(s); with n held, −∇_I U = k (d − x·n) φ n − ½ k (d − x·n)² φ'(s) ŝ.
        let energy = 0.5 * k * g.overlap * g.overlap * g.weight;
        let conservative = match g.radial {
            Some(e) => e * push,
            None => n * push - g.side * (0.5 * k * g.overlap * g.overlap),
        };
        PairForce { force, energy, nonconservative: force - conservative }
    }
}

#[cfg(test)]
mod tests {
    use super::tangential_weight;

    /// (14.18): over a line of particles at spacing d the weights sum to 1 at any offset (the
    /// cubic B-spline's partition of unity), over a square lattice to within 0.4 % (measured
    /// ±0.39 %).
    #[test]
    fn tangential_weights_sum_to_one_over_a_lattice() {
        let d = 5e-4;
        for k in 0..=20 {
            let s = 0.05 * k as f64 * d;
            let line: f64 = (-4..=4).map(|j| tangential_weight::<2>((s - j as f64 * d).abs(), d).0).sum();
            assert!((line - 1.0).abs() < 1e-12, "offset {s}: {line}");
            for l in 0..=10 {
                let t = 0.05 * l as f64 * d;
                let plane: f64 = (-4..=4)
                    .flat_map(|a| (-4..=4).map(move |b| (a, b)))
                    .map(|(a, b)| tangential_weight::<3>((s - a as f64 * d).hypot(t - b as f64 * d), d).0)
                    .sum();
                assert!((plane - 1.0).abs() < 4e-3, "offset ({s}, {t}): {plane}");
            }
        }
    }
}
