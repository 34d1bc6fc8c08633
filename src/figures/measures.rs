//! Numbers read back from a run's outputs: Fig. 10's large-deformation measures (volume,
//! smallest particle distance, energy balance) from snapshots and `energy.csv`, and Fig. 7's
//! stress–strain history at a probe from `probes.csv`.

use crate::error::{Error, Result};
use crate::material::Material;
use crate::math::SymTensor;
use crate::render::snapshot::{Series, Snapshot};
use std::fmt::Write as _;
use std::path::Path;

/// Fig. 10's numbers at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct LargeDeformation {
    pub scene: String,
    /// Snapshot time (s).
    pub time: f64,
    /// Σ m/ρ over Σ m/ρ₀ for the deformable body.
    pub volume_ratio: f64,
    /// Smallest distance between two of its particles over its spacing.
    pub min_distance_over_dx: f64,
    pub balance_error: f64,
    pub external_work: f64,
    pub plastic_dissipation: f64,
}

/// Fig. 7 at one output time.
#[derive(Clone, Debug, PartialEq)]
pub struct StressStrainPoint {
    pub time: f64,
    /// −ε_zz, −σ_zz (Pa).
    pub strain_zz: f64,
    pub stress_zz: f64,
    /// √(2/3 e′:e′), σ_vM (Pa).
    pub strain_eq: f64,
    pub von_mises: f64,
    pub eqps: f64,
}

/// Time (s) of the first snapshot in which some particle has ε̄p > 0.
pub(super) fn first_yield(series: &Series) -> Result<Option<f64>> {
    for e in &series.entries {
        let snap = Snapshot::read(&e.file)?;
        if snap.array("eqps").is_some_and(|a| a.values.iter().any(|&v| v > 0.0)) {
            return Ok(Some(e.time));
        }
    }
    Ok(None)
}

/// The first body that is not rigid (B in the collisions).
pub(super) fn deformable_body(scene: &crate::scene::Scene) -> Option<usize> {
    scene.bodies.iter().position(|b| !b.rigid)
}

/// Fig. 10's numbers at each of `times` (the snapshot nearest each).
pub fn large_deformation(scene: &crate::scene::Scene, run_dir: &Path, series: &Series, times: &[f64]) -> Result<Vec<LargeDeformation>> {
    let b = deformable_body(scene).ok_or_else(|| Error::Output(format!("{}: no deformable body", scene.name)))?;
    let body = &scene.bodies[b];
    let rho0 = scene.materials[body.material].elastic().density;
    let energy = read_energy(&run_dir.join("energy.csv"))?;
    let mut rows = Vec::new();
    for &t in times {
        let entry = series.nearest(t);
        let snap = Snapshot::read(&entry.file)?;
        let field = |name: &str| {
            snap.array(name)
                .filter(|a| a.components == 1)
                .map(|a| a.values.clone())
                .ok_or_else(|| Error::Output(format!("{}: no `{name}` field", entry.file.display())))
        };
        let (ids, density) = (field("body")?, field("density")?);
        let members: Vec<usize> = (0..snap.points.len()).filter(|&i| ids[i] == b as f64).collect();
        if members.is_empty() {
            return Err(Error::Output(format!("{}: no particle of body {}", entry.file.display(), body.name)));
        }
        let volume_ratio = members.iter().map(|&i| rho0 / density[i]).sum::<f64>() / members.len() as f64;
        let mut min2 = f64::INFINITY;
        for (k, &i) in members.iter().enumerate() {
            for &j in &members[k + 1..] {
                let (p, q) = (snap.points[i], snap.points[j]);
                min2 = min2.min((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2));
            }
        }
        let row = energy
            .iter()
            .min_by(|a, b| (a[0] - entry.time).abs().total_cmp(&(b[0] - entry.time).abs()))
            .ok_or_else(|| Error::Output(format!("{}: energy.csv has no rows", run_dir.display())))?;
        rows.push(LargeDeformation {
            scene: scene.name.clone(),
            time: entry.time,
            volume_ratio,
            min_distance_over_dx: min2.sqrt() / body.spacing,
            balance_error: row[7],
            external_work: row[6],
            plastic_dissipation: row[3],
        });
    }
    Ok(rows)
}

/// The rows of `energy.csv` as numbers, in its column order.
fn read_energy(path: &Path) -> Result<Vec<Vec<f64>>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
        let row: std::result::Result<Vec<f64>, _> = rec.iter().map(str::parse::<f64>).collect();
        rows.push(row.map_err(|e| Error::Output(format!("{}: {e}", path.display())))?);
    }
    Ok(rows)
}

/// Fig. 7: the history of probe `probe` in `probes.csv` (see the module notes for the measures).
pub fn stress_strain(probes_csv: &Path, probe: &str) -> Result<Vec<StressStrainPoint>> {
    let bad = |m: String| Error::Output(format!("{}: {m}", probes_csv.display()));
    let mut r = csv::Reader::from_path(probes_csv).map_err(|e| bad(e.to_string()))?;
    let headers = r.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name).ok_or_else(|| bad(format!("no column `{name}`")));
    // The columns read, by their names in the writer's header (`output::csv::PROBE_COLUMNS`).
    let names = ["time_s", "szz_Pa", "exx", "eyy", "ezz", "eyz", "ezx", "exy", "eqps", "von_mises_Pa"];
    debug_assert!(names.iter().all(|n| crate::output::csv::PROBE_COLUMNS.contains(n)));
    let cols: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_>>()?;
    let probe_col = col("probe")?;
    let mut points = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        if &rec[probe_col] != probe {
            continue;
        }
        let v: Vec<f64> =
            cols.iter().map(|&c| rec[c].parse::<f64>().map_err(|e| bad(format!("`{}`: {e}", &rec[c])))).collect::<Result<_>>()?;
        // Strain in Voigt order with tensor shears; ε_eq = √(2/3 e′:e′).
        let strain = SymTensor::new(v[2], v[3], v[4], v[5], v[6], v[7]);
        let e_dev = strain.deviator();
        points.push(StressStrainPoint {
            time: v[0],
            strain_zz: -v[4],
            stress_zz: -v[1],
            strain_eq: (2.0 / 3.0 * e_dev.ddot(&e_dev)).sqrt(),
            von_mises: v[9],
            eqps: v[8],
        });
    }
    if points.is_empty() {
        return Err(bad(format!("no rows for probe `{probe}`")));
    }
    Ok(points)
}

pub(super) fn write_stress_strain(path: &Path, points: &[StressStrainPoint]) -> Result<()> {
    let mut text = String::from("time_s,strain_zz_compressive,stress_zz_compressive_Pa,strain_equivalent,von_mises_Pa,eqps\n");
    for p in points {
        let _ =
            writeln!(text, "{:e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}", p.time, p.strain_zz, p.stress_zz, p.strain_eq, p.von_mises, p.eqps);
    }
    super::write(path, &text)
}

/// The deformable body's law for proportional loading, as (ε_eq, σ_vM) points up to the largest
/// strain of `points`: ε_eq = σ/(3G) + ε̄p(σ). `None` for an elastic material.
pub(super) fn material_law(scene: &crate::scene::Scene, points: &[StressStrainPoint]) -> Option<Vec<(f64, f64)>> {
    let b = deformable_body(scene)?;
    let Material::VonMises(m) = &scene.materials[scene.bodies[b].material] else { return None };
    let g = m.elastic.shear_modulus();
    let e_max = points.iter().map(|p| p.strain_eq.max(p.strain_zz)).fold(0.0, f64::max) * 1.05;
    let first_yield = m.yield_stress / (3.0 * g);
    if e_max <= first_yield {
        return Some(vec![(0.0, 0.0), (e_max, 3.0 * g * e_max)]);
    }
    let mut law = vec![(0.0, 0.0), (first_yield, m.yield_stress)];
    let mut eqps = 0.0;
    loop {
        eqps += e_max / 200.0;
        let s = m.flow_stress(eqps);
        let e = s / (3.0 * g) + eqps;
        if e > e_max {
            break;
        }
        law.push((e, s));
    }
    Some(law)
}
