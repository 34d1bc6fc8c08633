//! The offset punch at variable resolution (`scenes/punch_offset_refined.toml`, docs/theory.md
//! §27): the half model with refined zones around the footprint, run once and measured as the
//! uniform ladder is (the force at 0.1 mm × 2 against the FEM's Richardson estimate), so the
//! accuracy-against-cost chart shows it as its own series beside the ladder.

use super::{ReportOptions, SphLevel};
use crate::scene::BoundaryKind;
use crate::{Error, Result, Simulation};
use std::time::Instant;

/// The shipped refined scene of the offset punch.
pub const SCENE: &str = "scenes/punch_offset_refined.toml";

/// Runs the refined punch to its end time: one level whose error is taken against `reference`
/// (N, full body).
pub fn run(o: &ReportOptions, reference: f64) -> Result<SphLevel> {
    let scene = crate::scene::load(&o.root.join(SCENE))?;
    let foot = scene
        .boundaries
        .iter()
        .position(|b| matches!(b.kind, BoundaryKind::Velocity { .. }))
        .ok_or_else(|| Error::Output(format!("{SCENE}: no footprint (velocity boundary)")))?;
    let (c0, t0) = (crate::study::cpu_seconds(), Instant::now());
    let mut sim = Simulation::<3>::new(&scene)?;
    let group = sim.boundary_groups.iter().position(|g| g.boundary == foot).expect("a group per boundary");
    while sim.time() < scene.run.end_time * (1.0 - 1e-12) {
        sim.step(scene.run.end_time - sim.time())?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = c0.and_then(|c| crate::study::cpu_seconds().map(|d| d - c));
    // The half model: × 2 for the full body.
    let value = -2.0 * sim.boundary_groups[group].reaction[2];
    if !o.quiet {
        eprintln!(
            "verification report: {SCENE}: {} particles × {} steps, F = {value:.3} N ({:+.2} % from the FEM's Richardson estimate), {wall:.1} s wall",
            sim.n_real(),
            sim.steps(),
            100.0 * (value / reference - 1.0)
        );
    }
    let finest = sim.particles().spacing[..sim.n_real()].iter().copied().fold(f64::INFINITY, f64::min);
    Ok(SphLevel {
        spacing_m: finest,
        particles: sim.n_real(),
        steps: sim.steps(),
        wall_s: wall,
        cpu_s: cpu,
        value,
        error: ((value - reference) / reference).abs(),
    })
}
