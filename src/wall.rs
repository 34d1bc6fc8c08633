//! Rigid walls (docs/theory.md (14.11)–(14.13)): planes that push particles back along their
//! normal by a penalty spring and resist sliding by Coulomb friction. A wall acts on every free
//! real particle (not rigid, no prescribed component) whose half-spacing sphere crosses it.

use crate::math::Vector;
use crate::particles::Particles;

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
/// (14.11) with the spring of (13.2) at d = dx, and the friction (14.12) opposing the tangential
/// velocity, at most µ times the push and at most what stops the sliding within one step
/// `kick_dt` (no reversal; 0 at set-up: no cap). The push's energy ½ k s² goes to
/// `contact_energy`, the friction's power (≤ 0) to `numerical_power` (14.13), per particle.
#[allow(clippy::too_many_arguments)]
pub fn apply_walls<const D: usize>(
    particles: &mut Particles<D>,
    walls: &[WallPlane<D>],
    free: &[bool],
    modulus: &[f64],
    kick_dt: f64,
    numerical_power: &mut [f64],
    contact_energy: &mut [f64],
) {
    for wall in walls {
        for i in 0..free.len() {
            if !free[i] {
                continue;
            }
            let dx = particles.spacing[i];
            let s = (particles.position[i] - wall.point).dot(&wall.normal) - 0.5 * dx;
            if s >= 0.0 {
                continue;
            }
            let m = particles.mass[i];
            let k = modulus[i] * dx.powi(D as i32 - 2);
            let push = -k * s;
            let mut a = wall.normal * (push / m);
            contact_energy[i] += 0.5 * k * s * s;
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
