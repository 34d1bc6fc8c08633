//! The first period of a vibration started by an initial velocity field (the oscillating
//! plate): the verification report's plate measure, shared with `tests/integration/long/oscillating_plate.rs`.

use crate::{Result, Simulation};

/// Steps `sim` until the vibration started by the initial velocity has swung back, and returns
/// its first period (s): the modal velocity q̇ = Σ m v_y φ, with φ the initial v_y, crosses
/// zero downwards and then upwards half a period later (the projection filters the short waves
/// a single particle's velocity rings with). `None` if `t_max` (s) comes first.
pub fn first_period_of_initial_mode<const D: usize>(sim: &mut Simulation<D>, t_max: f64) -> Result<Option<f64>> {
    let n = sim.n_real();
    // By id, since a re-sort may reorder the particles on the way.
    let mut shape = vec![0.0; n];
    let p = sim.particles();
    for i in 0..n {
        shape[p.id[i] as usize] = p.velocity[i][1] * p.mass[i];
    }
    let modal = |s: &Simulation<D>| -> f64 {
        let p = s.particles();
        (0..n).map(|i| shape[p.id[i] as usize] * p.velocity[i][1]).sum()
    };
    let mut crossings = Vec::new();
    let mut last = (sim.time(), modal(sim));
    while crossings.len() < 2 && sim.time() < t_max {
        sim.step(f64::INFINITY)?;
        let v = modal(sim);
        let want_down = crossings.is_empty();
        if (want_down && last.1 > 0.0 && v <= 0.0) || (!want_down && last.1 < 0.0 && v >= 0.0) {
            crossings.push(last.0 + last.1 / (last.1 - v) * (sim.time() - last.0));
        }
        last = (sim.time(), v);
    }
    Ok((crossings.len() == 2).then(|| 2.0 * (crossings[1] - crossings[0])))
}
