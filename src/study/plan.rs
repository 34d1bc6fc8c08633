//! What a study will do, checked before anything runs: the quantities, the reference, the
//! ladder of spacings and the memory each level needs ([`plan`]); refusals name the flag.

use super::ladder;
use super::quantity::{self, Quantity, Source};
use super::reference::Reference;
use crate::scene::Scene;
use crate::{Error, Result};
use std::path::PathBuf;

/// Memory per particle (bytes) for the refusal of a ladder: the measured peak of a 3D
/// elastic-plastic step at 1 M particles, 978 B (BENCHMARKS.md), rounded up.
pub const BYTES_PER_PARTICLE: f64 = 1000.0;
/// Share of MemAvailable a level may take: the rest is headroom for the system and other jobs.
pub const MEMORY_SHARE: f64 = 0.8;
/// The largest level a study accepts (particles).
pub const MAX_PARTICLES: f64 = 1e8;
/// The order assumed for a two-level study (Roache's two-grid GCI needs one): first order,
/// what the shipped punch and plate measure (docs/theory.md §22).
pub const ASSUMED_ORDER: f64 = 1.0;

/// What the user asked for (`sphsolid study` flags).
#[derive(Clone, Debug)]
pub struct StudyOptions {
    pub levels: usize,
    pub refine: f64,
    /// Explicit spacings (m); overrides `levels` and `refine`.
    pub spacings: Option<Vec<f64>>,
    pub quantities: Vec<String>,
    pub target: Option<f64>,
    /// `FILE` or `FILE:COLUMN`, compared with the first quantity.
    pub reference: Option<String>,
    pub out_dir: PathBuf,
    pub quiet: bool,
}

/// A checked study, ready to run.
#[derive(Clone, Debug)]
pub struct Plan {
    pub scene: Scene,
    /// Coarsest first.
    pub spacings: Vec<f64>,
    pub scenes: Vec<Scene>,
    pub particles: Vec<usize>,
    pub layers: Vec<ladder::LayerBound>,
    pub quantities: Vec<Quantity>,
    pub reference: Option<Reference>,
    pub target: Option<f64>,
    pub out_dir: PathBuf,
    pub quiet: bool,
}

fn refuse(flag: &str, message: impl Into<String>) -> Error {
    Error::Study { flag: flag.into(), message: message.into() }
}

/// MemAvailable of /proc/meminfo (bytes), if readable.
pub fn memory_available() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Checks a study before anything runs or is written.
pub fn plan(scene: &Scene, o: &StudyOptions) -> Result<Plan> {
    let h0 = ladder::scene_spacing(scene);
    let mut spacings = match &o.spacings {
        Some(s) => s.clone(),
        None => {
            if o.levels < 2 {
                return Err(refuse("--levels", format!("{}: a study needs at least 2 levels (default 3)", o.levels)));
            }
            if !(o.refine > 1.0) || !o.refine.is_finite() {
                return Err(refuse("--refine", format!("{}: the refinement ratio must be a number > 1 (default 2)", o.refine)));
            }
            ladder::geometric(h0, o.levels, o.refine)
        }
    };
    if spacings.len() < 2 {
        return Err(refuse("--spacings", format!("{} spacing(s): a study needs at least 2", spacings.len())));
    }
    if spacings.iter().any(|h| !(*h > 0.0) || !h.is_finite()) {
        return Err(refuse("--spacings", "every spacing must be a positive number of metres, e.g. 0.5e-3,0.25e-3,0.125e-3"));
    }
    spacings.sort_by(|a, b| b.partial_cmp(a).unwrap());
    if spacings.windows(2).any(|w| w[0] / w[1] < 1.0 + 1e-9) {
        return Err(refuse("--spacings", "a spacing appears twice"));
    }
    if o.quantities.is_empty() {
        return Err(refuse("--quantity", format!("none given; at least one of: {}", quantity::GRAMMAR)));
    }
    let quantities: Vec<Quantity> =
        o.quantities.iter().map(|q| quantity::parse(q, scene).map_err(|m| refuse("--quantity", m))).collect::<Result<_>>()?;
    if let Some(t) = o.target {
        if !(t > 0.0 && t < 1.0) {
            return Err(refuse("--target", format!("{t}: a relative tolerance in (0, 1), e.g. 0.02 for 2 %")));
        }
    }
    let reference = match &o.reference {
        None => None,
        Some(arg) => {
            let b = match quantities[0].source {
                Source::Reaction { boundary, .. } => Some(boundary),
                _ => None,
            };
            Some(Reference::load(arg, scene, b).map_err(|m| refuse("--reference", m))?)
        }
    };
    // Size before filling anything: the finest level's particles from the scene's count.
    let base = ladder::particles(scene);
    let finest = *spacings.last().unwrap();
    let estimate = ladder::estimated_particles(scene, base, finest);
    let flag = if o.spacings.is_some() { "--spacings" } else { "--levels/--refine" };
    if estimate > MAX_PARTICLES {
        return Err(refuse(
            flag,
            format!("the finest level (dx = {finest:.4e} m) would have ≈ {estimate:.3e} particles, above the limit 1e8"),
        ));
    }
    if let Some(avail) = memory_available() {
        let need = estimate * BYTES_PER_PARTICLE;
        if need > MEMORY_SHARE * avail {
            return Err(refuse(
                flag,
                format!(
                    "the finest level (dx = {finest:.4e} m, ≈ {estimate:.3e} particles) needs ≈ {:.2} GB at {BYTES_PER_PARTICLE} B/particle; a study takes at most {:.0} % of this machine's MemAvailable, {:.2} GB",
                    need / 1e9,
                    100.0 * MEMORY_SHARE,
                    avail / 1e9
                ),
            ));
        }
    }
    let layers = ladder::layer_bounds(scene);
    let scenes: Vec<Scene> =
        spacings.iter().map(|&h| ladder::scene_at_spacing(scene, h, &layers).map_err(|m| refuse(flag, m))).collect::<Result<_>>()?;
    let particles = scenes.iter().map(ladder::particles).collect();
    Ok(Plan {
        scene: scene.clone(),
        spacings,
        scenes,
        particles,
        layers,
        quantities,
        reference,
        target: o.target,
        out_dir: o.out_dir.clone(),
        quiet: o.quiet,
    })
}
