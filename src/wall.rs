//! Rigid walls (docs/theory.md (14.11)–(14.13), (14.20)): planes that push particles back along
//! their normal by a penalty spring and resist sliding by Coulomb friction. A wall acts on every
//! free real particle (not rigid, no prescribed component) whose cell crosses it: the particle's
//! half-spacing sphere carried by its deformation gradient F, whose half-thickness along the
//! wall normal is ½ dx |Fᵀn| (14.20), so the spring's rest length follows the compression of the
//! layer it presses against the wall.

use crate::boundary::Ghosts;
use crate::math::{Matrix, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::scene::SymmetryPlane;

/// A wall as the solver applies it.
#[derive(Clone, Copy, Debug)]
pub struct WallPlane<const D: usize> {
    /// A point of the plane (m).
    pub point: Vector<D>,
    /// Unit normal towards the side the bodies are on.
    pub normal: Vector<D>,
    /// Coulomb coefficient µ ≥ 0.
    pub friction: f64,
}

/// Adds the wall forces to the accelerations of the free real particles: the penalty push
/// (14.11) with the spring of (13.2) at d = dx, its rest length the half-thickness (14.20) of
/// the particle's cell along the normal from `deformation` F (empty: F = 1, the half-spacing),
/// and the friction (14.12) opposing the tangential velocity, at most µ times the push and at
/// most what stops the sliding within one step `kick_dt` (no reversal; 0 at set-up: no cap).
/// The push's energy ½ k s² goes to `contact_energy`; to `numerical_power` (14.13) the
/// friction's power (≤ 0) and the push times the rate of the rest length, from
/// `velocity_gradient` L (14.21), per particle.
#[allow(clippy::too_many_arguments)]
pub fn apply_walls<const D: usize>(
    particles: &mut Particles<D>,
    walls: &[WallPlane<D>],
    free: &[bool],
    modulus: &[f64],
    deformation: &[Matrix<D>],
    velocity_gradient: &[Matrix<D>],
    kick_dt: f64,
    numerical_power: &mut [f64],
    contact_energy: &mut [f64],
) {
    let tracked = !deformation.is_empty();
    for wall in walls {
        for i in 0..free.len() {
            if !free[i] {
                continue;
            }
            let dx = particles.spacing[i];
            let (h, h_rate) = if tracked { half_thickness(&deformation[i], &velocity_gradient[i], &wall.normal) } else { (1.0, 0.0) };
            let s = (particles.position[i] - wall.point).dot(&wall.normal) - 0.5 * dx * h;
            if s >= 0.0 {
                continue;
            }
            let m = particles.mass[i];
            let k = modulus[i] * dx.powi(D as i32 - 2);
            let push = -k * s;
            let mut a = wall.normal * (push / m);
            contact_energy[i] += 0.5 * k * s * s;
            // (14.21): U = ½ k s² changes by push · ḋ as the rest length d = ½ dx h moves.
            numerical_power[i] += push * 0.5 * dx * h_rate;
            let v = particles.velocity[i];
            let vt = v - wall.normal * v.dot(&wall.normal);
            let speed = vt.norm();
            if wall.friction > 0.0 && speed > 0.0 {
                let mut f = wall.friction * push;
                if kick_dt > 0.0 {
                    f = f.min(m * speed / kick_dt);
                }
                let af = vt * (-f / (m * speed));
                a += af;
                numerical_power[i] += m * v.dot(&af);
            }
            particles.acceleration[i] += a;
        }
    }
}

/// The half-thickness factor h = |Fᵀn| of a cell carried by F along the unit normal n, and its
/// rate ḣ = (Fᵀn)·(Fᵀ Lᵀ n)/h for Ḟ = L F (docs/theory.md (14.20), (14.21)): the deformed cell
/// F·{|y| ≤ ½dx} reaches ½ dx h along n, which is also the thickness ratio of the material layer
/// whose current normal is n.
#[inline]
pub fn half_thickness<const D: usize>(f: &Matrix<D>, l: &Matrix<D>, n: &Vector<D>) -> (f64, f64) {
    let ftn = f.transpose() * n;
    let h = ftn.norm();
    if h <= 0.0 {
        return (1.0, 0.0);
    }
    let rate = ftn.dot(&(f.transpose() * (l.transpose() * n))) / h;
    (h, rate)
}

impl<const D: usize> WallPlane<D> {
    /// The axis of a wall whose normal is ±e_a (mirror images across it: (14.22)); None for an
    /// oblique wall.
    pub fn axis(&self) -> Option<usize> {
        let a = (0..D).find(|&a| self.normal[a].abs() == 1.0)?;
        (0..D).all(|b| b == a || self.normal[b] == 0.0).then_some(a)
    }

    /// The wall as a mirror plane (axis-aligned walls only).
    pub fn mirror_plane(&self) -> Option<SymmetryPlane> {
        self.axis().map(|axis| SymmetryPlane { axis, position: self.point[axis] })
    }

    /// Whether real particle `i` presses on the wall: its cell (14.20) crosses it.
    #[inline]
    fn touches(&self, particles: &Particles<D>, deformation: &[Matrix<D>], i: usize) -> bool {
        let h = if deformation.is_empty() { 1.0 } else { (deformation[i].transpose() * self.normal).norm() };
        (particles.position[i] - self.point).dot(&self.normal) < 0.5 * particles.spacing[i] * h
    }
}

/// The wall images of the kinematic sums (14.22): sets the mass of each mirror ghost across an
/// axis-aligned wall to its source's while the contact is closed there — the source, or one of
/// its same-body SPH neighbours, a free particle whose cell crosses every wall the image is
/// taken across — and to 0 otherwise (an image of zero mass adds nothing to any sum). With
/// `kinematic` false every wall image gets mass 0: the momentum sums, the colour function and
/// the pressure areas then see the wall's cut, and the wall pushes through (14.11) only.
#[allow(clippy::too_many_arguments)]
pub fn gate_wall_images<const D: usize>(
    particles: &mut Particles<D>,
    n_real: usize,
    ghosts: &mut Ghosts<D>,
    walls: &[WallPlane<D>],
    symmetry: &[SymmetryPlane],
    free: &[bool],
    deformation: &[Matrix<D>],
    sph: &NeighbourList,
    kinematic: bool,
) {
    ghosts.wall_image.resize(ghosts.len(), false);
    for k in 0..ghosts.len() {
        let s = ghosts.source[k] as usize;
        let mut across = false;
        let mut closed = true;
        for wall in walls {
            let Some(a) = wall.axis() else { continue };
            let p = wall.point[a];
            let image = ghosts.sign[k][a] < 0.0 && ghosts.offset[k][a] == 2.0 * p;
            if !image || symmetry.iter().any(|sp| sp.axis == a && sp.position == p) {
                continue;
            }
            across = true;
            if kinematic && closed {
                let press = |j: usize| j < n_real && free[j] && particles.body[j] == particles.body[s] && wall.touches(particles, deformation, j);
                closed = press(s) || sph.of(s).iter().any(|&j| press(j as usize));
            }
        }
        ghosts.wall_image[k] = across;
        if across {
            particles.mass[n_real + k] = if kinematic && closed { particles.mass[s] } else { 0.0 };
        }
    }
}
