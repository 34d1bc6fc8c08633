//! Perforation of the pipe (docs/theory.md §26): from a run of `scenes/pipe_perforation.toml`
//! (or any scene of the same kind), the force–displacement curve of the drive, the moment of
//! perforation and the energies that say whether the drive was quasi-static.
//!
//! Read from the run's CSVs at each output time: the beam's mean force over the output interval
//! before it, from the work it did, ΔW_ext / Δδ (`energy.csv`: the beam is the only body that
//! does work, the support holds still, so the external work is the beam's; unlike a sampled
//! force, this average has no ringing of the lattice in it), the support's reaction at that
//! instant (`reactions.csv`), the plug's depth below the wall beside it (two probes of
//! `probes.csv`), and the energy accounts. The beam moves at a constant prescribed speed, so its
//! displacement is speed × time.

use crate::error::{Error, Result};
use crate::render::snapshot::{Series, Snapshot};
use crate::scene::{BoundaryKind, InitialVelocity, Scene, Shape};
use std::collections::HashMap;
use std::path::Path;

/// What to read: probe names, the support boundary and the drive.
#[derive(Clone, Debug)]
pub struct PerforationSpec {
    /// Probe on the crown under the beam's face (the plug).
    pub plug_probe: String,
    /// Probe on the crown beside the face, outside it.
    pub beside_probe: String,
    /// Index of the support's boundary in the scene (its reaction is the force).
    pub support_boundary: usize,
    /// The beam's prescribed speed (m/s).
    pub drive_speed: f64,
    /// Wall thickness (m): the plug's depth at perforation.
    pub wall_thickness: f64,
}

impl PerforationSpec {
    /// The spec of a scene built like `scenes/pipe_perforation.toml`: probes `crown` and
    /// `beside`, the first fixed boundary as the support, the first rigid body's speed as the
    /// drive, the first tube's wall thickness. Refused, naming what is missing, otherwise.
    pub fn of_scene(scene: &Scene) -> Result<PerforationSpec> {
        let missing = |what: &str| Error::Output(format!("{}: not a perforation scene: {what}", scene.file.display()));
        for name in ["crown", "beside"] {
            if !scene.probes.iter().any(|p| p.name == name) {
                return Err(missing(&format!("no probe `{name}`")));
            }
        }
        let support_boundary =
            scene.boundaries.iter().position(|b| b.kind == BoundaryKind::Fixed).ok_or_else(|| missing("no fixed boundary"))?;
        let drive_speed = scene
            .bodies
            .iter()
            .find(|b| b.rigid)
            .map(|b| match b.initial_velocity {
                InitialVelocity::Uniform(v) => v.iter().map(|c| c * c).sum::<f64>().sqrt(),
                InitialVelocity::CantileverMode { .. } => 0.0,
            })
            .filter(|&v| v > 0.0)
            .ok_or_else(|| missing("no moving rigid body"))?;
        let wall_thickness = scene
            .bodies
            .iter()
            .find_map(|b| match b.shape {
                Shape::Tube { inner_radius, outer_radius, .. } => Some(outer_radius - inner_radius),
                _ => None,
            })
            .ok_or_else(|| missing("no tube"))?;
        Ok(PerforationSpec { plug_probe: "crown".into(), beside_probe: "beside".into(), support_boundary, drive_speed, wall_thickness })
    }
}

/// One output time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub time: f64,
    /// Beam displacement (m).
    pub displacement: f64,
    /// Magnitude of the support's reaction at this instant (N).
    pub force: f64,
    /// The beam's mean force over the output interval that ends here, ΔW_ext / Δδ (N); zero at
    /// the first output time.
    pub mean_force: f64,
    /// The plug's depth below the wall beside it, u_z(beside) − u_z(plug) (m).
    pub plug_depth: f64,
    /// Failed particles in the snapshot of this time.
    pub failed: usize,
    /// Kinetic energy (J), the rigid beam's constant ½ m v² included.
    pub kinetic: f64,
    pub plastic_dissipation: f64,
    pub viscous_dissipation: f64,
    pub external_work: f64,
}

/// The curve and what it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Perforation {
    pub curve: Vec<CurvePoint>,
    /// Index of the largest sampled reaction.
    pub peak: usize,
    /// Index of the largest mean beam force.
    pub peak_mean: usize,
    /// Index of the first output time with plug depth ≥ the wall thickness (None: not perforated).
    pub perforated_at: Option<usize>,
    /// Index of the first output time with a failed particle.
    pub first_failure_at: Option<usize>,
}

impl Perforation {
    /// The curve up to and including perforation (the whole curve if it does not perforate).
    pub fn to_perforation(&self) -> &[CurvePoint] {
        &self.curve[..self.perforated_at.map_or(self.curve.len(), |k| k + 1)]
    }

    /// The beam's displacement (m) at the last output time before the first failure: the
    /// curve up to it is the dented pipe's alone (the interval in which the first particle
    /// fails already holds the tearing). The last output if nothing fails.
    pub fn intact_until(&self) -> f64 {
        let k = self.first_failure_at.map_or(self.curve.len(), |k| k).saturating_sub(1);
        self.curve.get(k).map_or(0.0, |c| c.displacement)
    }
}

fn read_table(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>)> {
    let bad = |m: String| Error::Output(format!("{}: {m}", path.display()));
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let headers = r.headers().map_err(|e| bad(e.to_string()))?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        rows.push(rec.map_err(|e| bad(e.to_string()))?.iter().map(String::from).collect());
    }
    Ok((headers, rows))
}

fn column(path: &Path, headers: &[String], name: &str) -> Result<usize> {
    headers.iter().position(|h| h == name).ok_or_else(|| Error::Output(format!("{}: no column `{name}`", path.display())))
}

fn number(path: &Path, s: &str) -> Result<f64> {
    s.parse::<f64>().map_err(|e| Error::Output(format!("{}: `{s}`: {e}", path.display())))
}

/// The three files print times with different digits; the output times are the same, so rows are
/// matched by their order of appearance.
fn by_time_order(values: Vec<(f64, f64)>) -> Vec<f64> {
    let mut out: Vec<(f64, f64)> = values;
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.into_iter().map(|(_, v)| v).collect()
}

/// Reads the curve of a finished run in `run_dir`.
pub fn analyse(run_dir: &Path, spec: &PerforationSpec) -> Result<Perforation> {
    let energy_path = run_dir.join("energy.csv");
    let (eh, erows) = read_table(&energy_path)?;
    let [t, k, p, v, w] =
        ["time_s", "kinetic_J", "plastic_dissipation_J", "viscous_dissipation_J", "external_work_J"].map(|c| column(&energy_path, &eh, c));
    let (t, k, p, v, w) = (t?, k?, p?, v?, w?);

    let reactions_path = run_dir.join("reactions.csv");
    let (rh, rrows) = read_table(&reactions_path)?;
    let [rt, rb, fx, fy, fz] = ["time_s", "boundary", "fx_N", "fy_N", "fz_N"].map(|c| column(&reactions_path, &rh, c));
    let (rt, rb, fx, fy, fz) = (rt?, rb?, fx?, fy?, fz?);
    let mut forces = Vec::new();
    for r in rrows.iter().filter(|r| r[rb] == spec.support_boundary.to_string()) {
        let f = [number(&reactions_path, &r[fx])?, number(&reactions_path, &r[fy])?, number(&reactions_path, &r[fz])?];
        forces.push((number(&reactions_path, &r[rt])?, f.iter().map(|c| c * c).sum::<f64>().sqrt()));
    }
    let forces = by_time_order(forces);

    let probes_path = run_dir.join("probes.csv");
    let (ph, prows) = read_table(&probes_path)?;
    let [pt, pn, uz] = ["time_s", "probe", "uz_m"].map(|c| column(&probes_path, &ph, c));
    let (pt, pn, uz) = (pt?, pn?, uz?);
    let mut uz_of: HashMap<&str, Vec<(f64, f64)>> = HashMap::new();
    for r in &prows {
        if r[pn] == spec.plug_probe || r[pn] == spec.beside_probe {
            uz_of.entry(r[pn].as_str()).or_default().push((number(&probes_path, &r[pt])?, number(&probes_path, &r[uz])?));
        }
    }
    let mut probe = |name: &str| {
        uz_of.remove(name).map(by_time_order).ok_or_else(|| Error::Output(format!("{}: no rows for probe `{name}`", probes_path.display())))
    };
    let (plug, beside) = (probe(&spec.plug_probe)?, probe(&spec.beside_probe)?);

    let series = Series::open(run_dir)?;
    let mut failed = Vec::with_capacity(series.entries.len());
    for entry in &series.entries {
        let snapshot = Snapshot::read(&entry.file)?;
        failed.push(snapshot.array("failed").map_or(0, |a| a.values.iter().filter(|&&v| v > 0.5).count()));
    }
    let n = erows.len().min(forces.len()).min(plug.len()).min(beside.len()).min(failed.len());
    if n == 0 {
        return Err(Error::Output(format!("{}: no output times to read", run_dir.display())));
    }
    let mut curve: Vec<CurvePoint> = Vec::with_capacity(n);
    for (i, row) in erows.iter().take(n).enumerate() {
        let time = number(&energy_path, &row[t])?;
        let displacement = spec.drive_speed * time;
        let external_work = number(&energy_path, &row[w])?;
        let mean_force = match curve.last() {
            Some(prev) if displacement > prev.displacement => (external_work - prev.external_work) / (displacement - prev.displacement),
            _ => 0.0,
        };
        curve.push(CurvePoint {
            time,
            displacement,
            force: forces[i],
            mean_force,
            plug_depth: beside[i] - plug[i],
            failed: failed[i],
            kinetic: number(&energy_path, &row[k])?,
            plastic_dissipation: number(&energy_path, &row[p])?,
            viscous_dissipation: number(&energy_path, &row[v])?,
            external_work,
        });
    }
    let peak = (0..n).max_by(|&a, &b| curve[a].force.total_cmp(&curve[b].force)).unwrap_or(0);
    let peak_mean = (0..n).max_by(|&a, &b| curve[a].mean_force.total_cmp(&curve[b].mean_force)).unwrap_or(0);
    let perforated_at = curve.iter().position(|c| c.plug_depth >= spec.wall_thickness);
    let first_failure_at = curve.iter().position(|c| c.failed > 0);
    Ok(Perforation { curve, peak, peak_mean, perforated_at, first_failure_at })
}

/// The beam's mean force over each output interval at the interval's midpoint: (displacement
/// (m), force (N)), one point fewer than the curve.
pub fn interval_means(curve: &[CurvePoint]) -> Vec<(f64, f64)> {
    curve.windows(2).map(|w| (0.5 * (w[0].displacement + w[1].displacement), w[1].mean_force)).collect()
}

/// Relative L2 difference of curve `b` from curve `a`, the beam's mean force as a function of
/// displacement: over a's intervals whose midpoints lie in (0, `up_to`] (m), b's interval means
/// interpolated linearly between its midpoints, ‖F̄_b − F̄_a‖₂ / ‖F̄_a‖₂.
pub fn relative_l2(a: &[CurvePoint], b: &[CurvePoint], up_to: f64) -> f64 {
    let (ma, mb) = (interval_means(a), interval_means(b));
    let interp = |d: f64| -> Option<f64> {
        mb.windows(2).find(|w| w[0].0 <= d && d <= w[1].0).map(|w| w[0].1 + (d - w[0].0) / (w[1].0 - w[0].0) * (w[1].1 - w[0].1))
    };
    let (mut num, mut den) = (0.0, 0.0);
    for &(d, fa) in ma.iter().filter(|p| p.0 > 0.0 && p.0 <= up_to) {
        if let Some(fb) = interp(d) {
            num += (fb - fa).powi(2);
            den += fa * fa;
        }
    }
    (num / den).sqrt()
}

/// The curve as CSV (SI units).
pub fn write_csv(path: &Path, result: &Perforation) -> Result<()> {
    let mut text = String::from(
        "time_s,displacement_m,support_reaction_N,mean_beam_force_N,plug_depth_m,failed_particles,kinetic_J,plastic_dissipation_J,viscous_dissipation_J,external_work_J,perforated\n",
    );
    for (i, c) in result.curve.iter().enumerate() {
        let perforated = result.perforated_at.is_some_and(|k| i >= k);
        text.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e},{},{:e},{:e},{:e},{:e},{}\n",
            c.time,
            c.displacement,
            c.force,
            c.mean_force,
            c.plug_depth,
            c.failed,
            c.kinetic,
            c.plastic_dissipation,
            c.viscous_dissipation,
            c.external_work,
            u8::from(perforated)
        ));
    }
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}
