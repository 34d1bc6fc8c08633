//! Time stepping: the stable step (docs/theory.md (15.2)) and the kick/drift updates of the
//! leapfrog (velocity Verlet) scheme (15.1) used by `simulation::Simulation::step`.

use crate::math::Vector;
use crate::particles::LIGHT_LOOP_MIN_LEN;
use rayon::prelude::*;

/// Δt = C_cfl · min_I dx_I / (c_I + |v_I|) over the given particles (s).
pub fn stable_time_step<const D: usize>(cfl: f64, spacing: &[f64], sound_speed: &[f64], velocity: &[Vector<D>]) -> f64 {
    let worst = spacing
        .par_iter()
        .zip(sound_speed.par_iter())
        .zip(velocity.par_iter())
        .with_min_len(LIGHT_LOOP_MIN_LEN)
        .map(|((dx, c), v)| dx / (c + v.norm()))
        .reduce(|| f64::INFINITY, f64::min);
    cfl * worst
}

/// v += dt·a (a kick).
pub fn kick<const D: usize>(velocity: &mut [Vector<D>], acceleration: &[Vector<D>], dt: f64) {
    velocity.par_iter_mut().zip(acceleration.par_iter()).with_min_len(LIGHT_LOOP_MIN_LEN).for_each(|(v, a)| *v += a * dt);
}

/// x += dt·v (a drift).
pub fn drift<const D: usize>(position: &mut [Vector<D>], velocity: &[Vector<D>], dt: f64) {
    position.par_iter_mut().zip(velocity.par_iter()).with_min_len(LIGHT_LOOP_MIN_LEN).for_each(|(x, v)| *x += v * dt);
}
