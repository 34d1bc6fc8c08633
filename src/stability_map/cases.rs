//! The map's columns: each case is a shipped scene edited in code (spacing, end time, load),
//! the reading of its error against a reference where one exists, and the threshold search it
//! carries (the knob varied, on a coarse grid, by bisection in [`super::search`]).

use super::runs::{probe_column, Measure};
use crate::analytical::{cantilever, uniaxial};
use crate::error::Result;
use crate::material::Material;
use crate::scene::{self, ArtificialViscosity, BoundaryKind, InitialVelocity, Scene};
use crate::simulation::Simulation;
use std::path::Path;

/// What a case's threshold search varies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Knob {
    /// The plate's V_f (docs/theory.md (19.3)); the threshold is the smallest at which clumping
    /// starts (a clumping warning or stop).
    Amplitude,
    /// Artificial viscosity α (β = `beta_per_alpha`·α; docs/theory.md (6.3)); the threshold is the
    /// smallest α with which the run holds (completes).
    Viscosity { beta_per_alpha: f64 },
    /// Δt/Δt_stable, Δt_stable the solver's stable step (15.2) at the scene's cfl; the threshold
    /// is the largest factor with which the run holds.
    TimeStep,
}

impl Knob {
    /// The column heading of the threshold.
    pub fn label(self) -> &'static str {
        match self {
            Knob::Amplitude => "V_f at which clumping starts",
            Knob::Viscosity { .. } => "smallest viscosity α that holds",
            Knob::TimeStep => "largest stable Δt/Δt_stable",
        }
    }

    /// Sets the knob to `value` in a scene (the method already applied).
    pub fn set(self, s: &mut Scene, value: f64) -> Result<()> {
        match self {
            Knob::Amplitude => {
                for b in &mut s.bodies {
                    if let InitialVelocity::CantileverMode { amplitude, .. } = &mut b.initial_velocity {
                        *amplitude = value;
                    }
                }
            }
            Knob::Viscosity { beta_per_alpha } => {
                s.sph.artificial_viscosity = (value > 0.0).then_some(ArtificialViscosity { alpha: value, beta: beta_per_alpha * value });
            }
            Knob::TimeStep => {
                let mut base = s.clone();
                base.run.dt = None;
                let stable = match s.dimension {
                    2 => Simulation::<2>::new(&base)?.stable_time_step(),
                    _ => Simulation::<3>::new(&base)?.stable_time_step(),
                };
                s.run.dt = Some(value * stable);
                s.run.allow_unstable_dt = true;
            }
        }
        Ok(())
    }

    /// Whether a run "holds" for this knob's threshold.
    pub fn holds(self, o: &super::runs::Outcome) -> bool {
        match self {
            Knob::Amplitude => o.stable && !o.clumped(),
            _ => o.stable,
        }
    }
}

/// A threshold search: the knob, its coarse grid (ascending) and the case's nominal value on it.
#[derive(Clone, Debug)]
pub struct Search {
    pub knob: Knob,
    pub grid: Vec<f64>,
    pub nominal: f64,
}

/// One column of the map.
#[derive(Clone, Debug)]
pub struct Case {
    pub key: &'static str,
    pub label: String,
    /// What the error column is measured against ("" when there is no reference).
    pub reference: &'static str,
    /// The scene at the case's nominal settings.
    pub scene: Scene,
    pub measure: Option<Measure>,
    pub search: Option<Search>,
}

fn shipped(root: &Path, file: &str) -> Result<Scene> {
    scene::load(&root.join("scenes").join(file))
}

/// The plate's nominal V_f: ten times the shipped 0.001 (tip deflection ≈ 0.2 L).
pub const PLATE_AMPLITUDE: f64 = 0.01;

/// The cases, `quick` the CI variant (shorter runs, coarser grids).
pub fn cases(root: &Path, quick: bool) -> Result<Vec<Case>> {
    let mut out = Vec::new();

    // Oscillating plate, dx = 4 mm, to 0.3 s (just over one period).
    let mut plate = shipped(root, "oscillating_plate_updated_lagrangian.toml")?;
    plate.bodies[0].spacing = 4e-3;
    plate.run.end_time = 0.3;
    plate.run.output_interval = 2.5e-3;
    Knob::Amplitude.set(&mut plate, PLATE_AMPLITUDE)?;
    plate.name = "map_plate".into();
    let grid = if quick { vec![PLATE_AMPLITUDE, 0.05] } else { vec![0.002, 0.005, PLATE_AMPLITUDE, 0.02, 0.05, 0.1] };
    out.push(Case {
        key: "plate",
        label: format!("oscillating plate, V_f = {PLATE_AMPLITUDE} (dx 4 mm, 0.3 s)"),
        reference: "first period vs thin-plate theory (19.4)",
        scene: plate,
        measure: Some(plate_period_error),
        search: Some(Search { knob: Knob::Amplitude, grid, nominal: PLATE_AMPLITUDE }),
    });

    // Bar in uniaxial tension: the power-law cube pulled instead of pressed.
    let bar = tension_bar(root, if quick { 1.5e-4 } else { 6.1875e-4 })?;
    out.push(Case {
        key: "bar",
        label: format!("bar in uniaxial tension (cube, to {:.1} % strain)", if quick { 0.8 } else { 5.0 }),
        reference: "centre σzz vs closed form at its strain",
        scene: bar,
        measure: Some(bar_stress_error),
        search: None,
    });

    // 2D hypervelocity impact at 5000 m/s, as shipped (α = 1, β = 2).
    let mut hyper = shipped(root, "paper_hypervelocity_2d.toml")?;
    hyper.run.output_interval = hyper.run.end_time / 4.0;
    hyper.name = "map_hypervelocity".into();
    out.push(Case {
        key: "hypervelocity",
        label: "2D hypervelocity impact, 5000 m/s".into(),
        reference: "",
        scene: hyper,
        measure: None,
        search: Some(Search { knob: Knob::Viscosity { beta_per_alpha: 2.0 }, grid: vec![0.0, 0.1, 0.25, 0.5, 1.0, 2.0], nominal: 1.0 }),
    });

    // Offset collision carried to 5 ms (0.25 ms in --quick: it only has to tell the methods apart;
    // at 1 ms its four stable runs were 180 of the 400 s that --quick took), at the shipped 1 mm.
    let mut offset = shipped(root, "paper_offset_collision_5ms.toml")?;
    if quick {
        offset.run.end_time = 2.5e-4;
    }
    offset.run.output_interval = offset.run.end_time / 5.0;
    offset.name = "map_offset".into();
    out.push(Case {
        key: "offset_collision",
        label: format!("offset collision to {} ms (dx 1 mm)", offset.run.end_time * 1e3),
        reference: "",
        scene: offset,
        measure: None,
        search: None,
    });

    // Δt sweep on the tension bar, the first 5e-5 s (--quick) or 2e-4 s.
    let mut sweep = tension_bar(root, if quick { 5e-5 } else { 2e-4 })?;
    sweep.name = "map_dt_sweep".into();
    let grid = if quick { vec![1.0, 2.0, 4.0, 10.0] } else { vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0] };
    out.push(Case {
        key: "dt_sweep",
        label: format!("Δt/Δt_stable sweep (tension bar, {:.0e} s)", sweep.run.end_time),
        reference: "",
        scene: sweep,
        measure: None,
        search: Some(Search { knob: Knob::TimeStep, grid, nominal: 1.0 }),
    });
    Ok(out)
}

/// `scenes/uniaxial_cube_power.toml` with its prescribed velocities reversed (tension) and
/// the end time `end` (s).
fn tension_bar(root: &Path, end: f64) -> Result<Scene> {
    let mut s = shipped(root, "uniaxial_cube_power.toml")?;
    for b in &mut s.boundaries {
        if let BoundaryKind::Velocity { velocity, .. } = &mut b.kind {
            for v in velocity.iter_mut() {
                *v = -*v;
            }
        }
    }
    s.run.end_time = end;
    s.run.output_interval = end / 6.0;
    s.name = "map_bar".into();
    Ok(s)
}

/// First period from the tip probe's displacement u_y: it leaves zero, swings to its first
/// extreme at T/4 and is back through zero at T/2 (the first sign change after the start; linear
/// interpolation between outputs), so T = 2 t_zero. The displacement is read, not the velocity,
/// because short-wave noise in a particle's velocity can cross zero early. Relative error
/// against thin-plate theory (19.4); docs/theory.md §25.
fn plate_period_error(dir: &Path, scene: &Scene) -> Option<f64> {
    let u = probe_column(dir, "tip", "uy_m")?;
    let first = u.iter().map(|p| p.1).find(|v| *v != 0.0)?.signum();
    let t_zero = u.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (a.1 * first > 0.0 && b.1 * first <= 0.0).then(|| a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1))
    })?;
    let PlateSize { length, thickness } = plate_size(scene)?;
    let reference = cantilever::thin_plate_period(length, thickness, scene.materials[0].elastic());
    Some(2.0 * t_zero / reference - 1.0)
}

struct PlateSize {
    length: f64,
    thickness: f64,
}

fn plate_size(scene: &Scene) -> Option<PlateSize> {
    let b = &scene.bodies[0];
    match (&b.shape, &b.initial_velocity) {
        (scene::Shape::Box { min, max }, InitialVelocity::CantileverMode { length, .. }) => {
            Some(PlateSize { length: *length, thickness: max[1] - min[1] })
        }
        _ => None,
    }
}

/// The centre probe's σzz at the last output against the closed-form uniaxial stress at its
/// accumulated strain εzz (`analytical::uniaxial`): σ/σ_closed − 1.
fn bar_stress_error(dir: &Path, scene: &Scene) -> Option<f64> {
    let Material::VonMises(m) = &scene.materials[0] else { return None };
    let s = probe_column(dir, "centre", "szz_Pa")?;
    let e = probe_column(dir, "centre", "ezz")?;
    let (&(_, szz), &(_, ezz)) = (s.last()?, e.last()?);
    let closed = uniaxial::uniaxial_stress(m, ezz).stress;
    Some(szz / closed - 1.0)
}
