//! The report's four problems: their scenes, ladders (per tier), measures and references, and
//! the SPH runs.
//!
//! - Offset punch: `scenes/punch_offset.toml` as the half model y ≥ 5 mm (exact: body and
//!   footprint are mirror symmetric, as in the FEM), force at 0.1 mm × 2 against the FEM's
//!   Richardson estimate. Spacings 5 mm / n with n even: the footprint edges x = 0.5 and 4.5 mm
//!   then lie between particle rows (for odd multiples of 5 they sit on particle centres).
//! - Centred punch, quarter model (`punch_centred_quarter.toml`): force at 0.1 mm against the
//!   FEM's Richardson estimate; its edges (7 mm) lie between rows at every 5 mm / n.
//! - Uniaxial cube (`uniaxial_cube_power.toml`): the centre's −σzz against −εzz (relative L2
//!   over the output times) against the FEM curve (which equals the closed form to 3e-10).
//!   At each spacing the "grip" (the second particle layer from the top) is moved to that
//!   lattice with the homogeneous velocity v·z₂/z₁, as the scene does at 1 mm.
//! - Oscillating plate (`oscillating_plate.toml`, total-Lagrangian): the first period against
//!   the FEM modal solve's Richardson estimate.
//!
//! The punches and the cube run through `study::plan`/`study::execute` (the ladder's layer rule
//! keeps the fixed bottom and the footprint one layer thick); the plate steps a
//! [`Simulation`] on the ladder's scenes until its first period.

use super::fem::Table;
use super::{Curve, ProblemResult, ReportOptions, SphLevel, Tier};
use crate::scene::{BoundaryKind, Probe, Scene, Shape, SymmetryPlane};
use crate::study::{self, analysis, ladder, StudyOptions, StudyReport};
use crate::{Error, Result, Simulation};
use std::path::Path;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    PunchOffset,
    PunchCentredQuarter,
    Cube,
    Plate,
}

#[derive(Clone, Copy, Debug)]
pub struct Problem {
    pub kind: Kind,
}

/// The four problems, in report order.
pub fn all() -> Vec<Problem> {
    [Kind::PunchOffset, Kind::PunchCentredQuarter, Kind::Cube, Kind::Plate].into_iter().map(|kind| Problem { kind }).collect()
}

impl Problem {
    pub fn key(&self) -> &'static str {
        match self.kind {
            Kind::PunchOffset => "punch_offset",
            Kind::PunchCentredQuarter => "punch_centred_quarter",
            Kind::Cube => "uniaxial_cube_power",
            Kind::Plate => "oscillating_plate",
        }
    }

    pub fn title(&self) -> &'static str {
        match self.kind {
            Kind::PunchOffset => "Offset punch",
            Kind::PunchCentredQuarter => "Centred punch (quarter model)",
            Kind::Cube => "Uniaxial cube (power-law hardening)",
            Kind::Plate => "Oscillating plate (cantilever)",
        }
    }

    pub fn has_zones(&self) -> bool {
        matches!(self.kind, Kind::PunchOffset | Kind::PunchCentredQuarter)
    }

    /// The ladder (m), coarsest first.
    pub fn spacings(&self, tier: Tier) -> Vec<f64> {
        let per = |ns: &[f64], len: f64| ns.iter().map(|n| len / n).collect();
        match (self.kind, tier) {
            (Kind::PunchOffset, Tier::Quick) => per(&[6.0, 8.0, 10.0, 12.0], 5e-3),
            (Kind::PunchOffset, Tier::Full) => per(&[10.0, 14.0, 20.0, 28.0], 5e-3),
            (Kind::PunchCentredQuarter, Tier::Quick) => per(&[4.0, 5.0, 6.0, 8.0], 5e-3),
            (Kind::PunchCentredQuarter, Tier::Full) => per(&[5.0, 10.0, 15.0, 20.0, 30.0], 5e-3),
            (Kind::Cube, Tier::Quick) => per(&[5.0, 6.0, 8.0, 10.0], 10e-3),
            (Kind::Cube, Tier::Full) => per(&[5.0, 8.0, 10.0, 15.0, 20.0], 10e-3),
            (Kind::Plate, Tier::Quick) => per(&[4.0, 5.0, 8.0, 10.0], 20e-3),
            (Kind::Plate, Tier::Full) => per(&[5.0, 10.0, 20.0, 40.0], 20e-3),
        }
    }

    pub fn scene_file(&self) -> String {
        match self.kind {
            Kind::Plate => "scenes/oscillating_plate.toml".into(),
            _ => format!("scenes/{}.toml", self.key()),
        }
    }

    /// The FEM reference value the errors are taken against (the cube: none, a curve).
    pub fn reference_value(&self, o: &ReportOptions) -> Result<Option<f64>> {
        let read =
            |f: &str, k: &str| -> Result<Option<f64>> { Ok(Some(Table::read(&o.root.join("reference").join(f))?.header_number(k)?)) };
        match self.kind {
            Kind::PunchOffset => read("punch_offset_convergence.csv", "richardson_force_at_final_depth_N"),
            Kind::PunchCentredQuarter => read("punch_centred_quarter_convergence.csv", "richardson_force_at_final_depth_N"),
            Kind::Plate => read("cantilever_modal.csv", "richardson_period_s"),
            Kind::Cube => Ok(None),
        }
    }
}

fn load(o: &ReportOptions, p: &Problem) -> Result<Scene> {
    crate::scene::load(&o.root.join(p.scene_file()))
}

/// The half model y ≥ y₀ of a body and footprint mirror symmetric about y = y₀.
fn half_model_y(mut scene: Scene, y0: f64) -> Scene {
    if let Shape::Box { min, max } = scene.bodies[0].shape {
        scene.bodies[0].shape = Shape::Box { min: [min[0], y0, min[2]], max };
    }
    for b in &mut scene.boundaries {
        if matches!(b.kind, BoundaryKind::Velocity { .. }) {
            b.region.min[1] = b.region.min[1].max(y0);
        }
    }
    scene.symmetry.push(SymmetryPlane { axis: 1, position: y0 });
    scene.name = format!("{}_half", scene.name);
    scene
}

/// The FEM probe points of a punch (`# probe points (m): {json}` of its probes file).
fn probe_points(o: &ReportOptions, key: &str) -> Result<Vec<Probe>> {
    let t = Table::read(&o.root.join("reference").join(format!("{key}_probes.csv")))?;
    let v: serde_json::Value = serde_json::from_str(t.header("probe points (m)")?)
        .map_err(|e| Error::Output(format!("{}: probe points: {e}", t.path.display())))?;
    let mut out = Vec::new();
    for name in ["P1", "P2", "P3"] {
        let a = v[name].as_array().ok_or_else(|| Error::Output(format!("{}: no probe {name}", t.path.display())))?;
        let c: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
        out.push(Probe { name: name.into(), point: [c[0], c[1], c[2]] });
    }
    Ok(out)
}

/// Prepares the cube's regions for the ladder: the top region's lower bound onto the cell face
/// one spacing below the top (the same particles at 1 mm, and then the ladder's layer rule keeps
/// it one layer at every spacing), and the grip as the whole cube for the plan's per-level check
/// (a fixed 8–9 mm slab selects no particle at some spacings); [`cube_grip`] then sets each
/// level's grip.
fn cube_ladder_regions(s: &mut Scene) {
    let h = s.bodies[0].spacing;
    if let Shape::Box { min, max } = s.bodies[0].shape {
        s.boundaries[0].region.min[2] = max[2] - h;
        s.boundaries[1].region.min = [min[0] - 1.0, min[1] - 1.0, min[2] - 1.0];
        s.boundaries[1].region.max = [max[0] + 1.0, max[1] + 1.0, max[2] + 1.0];
    }
}

/// The cube's grip at spacing h: the second layer from the top with the homogeneous velocity.
fn cube_grip(s: &mut Scene) {
    let h = s.bodies[0].spacing;
    let Shape::Box { max, .. } = s.bodies[0].shape else { return };
    let top = max[2];
    let v_top = match s.boundaries[0].kind {
        BoundaryKind::Velocity { velocity, .. } => velocity[2],
        _ => return,
    };
    let (z1, z2) = (top - 0.5 * h, top - 1.5 * h);
    let g = &mut s.boundaries[1];
    g.region.min[2] = top - 2.0 * h;
    g.region.max[2] = top - h;
    if let BoundaryKind::Velocity { velocity, .. } = &mut g.kind {
        velocity[2] = v_top * z2 / z1;
    }
}

fn cost_exponent(levels: &[SphLevel]) -> Option<f64> {
    let n = levels.len();
    if n < 2 {
        return None;
    }
    let (a, b) = (&levels[n - 2], &levels[n - 1]);
    let (wa, wb) = (a.particles as f64 * a.steps as f64, b.particles as f64 * b.steps as f64);
    (wb > wa && a.wall_s > 0.0 && b.wall_s > 0.0).then(|| (b.wall_s / a.wall_s).ln() / (wb / wa).ln())
}

/// Runs the SPH ladder of a problem and measures its errors.
pub fn run_sph(o: &ReportOptions, p: &Problem) -> Result<ProblemResult> {
    let reference = p.reference_value(o)?;
    let spacings = p.spacings(o.tier);
    let mut r = ProblemResult {
        key: p.key().into(),
        title: p.title().into(),
        measure: String::new(),
        unit: String::new(),
        reference_value: reference,
        sph_method: String::new(),
        dimension: 3,
        sph: Vec::new(),
        refined: Vec::new(),
        fem: Vec::new(),
        sph_order: None,
        cost_exponent: None,
        fem_process_wall_s: None,
        stress_strain: Vec::new(),
        stress_strain_axes: ("−εzz".into(), "−σzz (MPa)".into()),
        zones_png: None,
        notes: Vec::new(),
    };
    let values: Vec<f64> = match p.kind {
        Kind::PunchOffset | Kind::PunchCentredQuarter => {
            let (mut scene, scale) = match p.kind {
                Kind::PunchOffset => (half_model_y(load(o, p)?, 5e-3), 2.0),
                _ => (load(o, p)?, 1.0),
            };
            let probes = probe_points(o, p.key())?;
            scene.probes.extend(probes.iter().cloned());
            let mut q = vec!["reaction:1:-z".to_string()];
            for pr in &probes {
                q.push(format!("probe:{}:ezz", pr.name));
                q.push(format!("probe:{}:szz_Pa", pr.name));
            }
            let s = study_levels(o, p, &scene, &spacings, q, |_| {})?;
            r.measure = format!(
                "footprint force at 0.1 mm depth{}, against the FEM's Richardson estimate",
                if scale == 2.0 { " (half model y ≥ 5 mm, × 2)" } else { "" }
            );
            r.unit = "N".into();
            r.sph_method = "SPH updated-Lagrangian (the scene's)".into();
            fill_levels(&mut r, &s);
            let fem = Table::read(&o.root.join("reference").join(format!("{}_probes.csv", p.key())))?;
            let (pc, ez, sz) = (fem.column("probe")?, fem.column("strain_zz")?, fem.column("stress_zz_Pa")?);
            for (k, pr) in probes.iter().enumerate() {
                let (he, hs) = (&s.quantities[1 + 2 * k].histories, &s.quantities[2 + 2 * k].histories);
                let fine = he.len() - 1;
                let pts = he[fine].value.iter().zip(&hs[fine].value).map(|(e, s)| (-e, -s)).collect();
                r.stress_strain.push(Curve { label: format!("{} SPH dx = {}", pr.name, mm(spacings[fine])), points: pts, fem: false });
                let mut fp = vec![(0.0, 0.0)];
                for row in fem.rows.iter().filter(|row| row[pc] == pr.name) {
                    let (e, s): (f64, f64) = (row[ez].parse().unwrap_or(f64::NAN), row[sz].parse().unwrap_or(f64::NAN));
                    fp.push((-e, -s));
                }
                r.stress_strain.push(Curve { label: format!("{} FEM finest mesh (reference/)", pr.name), points: fp, fem: true });
            }
            r.notes.push("SPH probes are the particle nearest the FEM probe point (probes.csv), not an interpolation".into());
            s.quantities[0].final_time.values.iter().map(|v| v * scale).collect()
        }
        Kind::Cube => {
            let mut scene = load(o, p)?;
            cube_ladder_regions(&mut scene);
            let q = vec!["probe:centre:ezz".to_string(), "probe:centre:szz_Pa".to_string()];
            let s = study_levels(o, p, &scene, &spacings, q, cube_grip)?;
            r.measure =
                "−σzz against −εzz at the centre, relative L2 over the output times, against the FEM curve (= closed form to 3e-10)".into();
            r.unit = "1".into();
            r.sph_method = "SPH updated-Lagrangian (the scene's)".into();
            fill_levels(&mut r, &s);
            let fem = Table::read(&o.root.join("reference/uniaxial_cube_power.csv"))?;
            let (fe, fs) = (fem.numbers("strain")?, fem.numbers("stress_fem")?);
            let mut errs = Vec::new();
            for (i, (he, hs)) in s.quantities[0].histories.iter().zip(&s.quantities[1].histories).enumerate() {
                let pts: Vec<(f64, f64)> = he.value.iter().zip(&hs.value).map(|(e, s)| (-e, -s)).collect();
                let (mut num, mut den) = (0.0, 0.0);
                for &(e, sig) in pts.iter().filter(|(e, _)| *e > 0.0 && *e <= fe[fe.len() - 1]) {
                    let k = fe.partition_point(|&x| x < e).clamp(1, fe.len() - 1);
                    let f = fs[k - 1] + (fs[k] - fs[k - 1]) * (e - fe[k - 1]) / (fe[k] - fe[k - 1]);
                    num += (sig - f).powi(2);
                    den += f * f;
                }
                errs.push((num / den.max(1e-300)).sqrt());
                r.stress_strain.push(Curve { label: format!("SPH dx = {}", mm(spacings[i])), points: pts, fem: false });
            }
            r.stress_strain.push(Curve {
                label: "FEM (reference/)".into(),
                points: fe.iter().copied().zip(fs.iter().copied()).collect(),
                fem: true,
            });
            r.stress_strain_axes = ("−εzz (log strain, SPH) / strain (FEM)".into(), "−σzz (MPa)".into());
            // The cube's error is the curve's L2 norm, not a value against a number.
            for (l, e) in r.sph.iter_mut().zip(&errs) {
                l.value = *e;
                l.error = *e;
            }
            errs
        }
        Kind::Plate => run_plate(o, p, &spacings, &mut r)?,
    };
    if let Some(rv) = reference {
        for (l, v) in r.sph.iter_mut().zip(&values) {
            l.value = *v;
            l.error = ((v - rv) / rv).abs();
        }
        let levels: Vec<analysis::Level> =
            spacings.iter().zip(&values).map(|(&spacing, &value)| analysis::Level { spacing, value }).collect();
        if let Ok(e) = analysis::analyse(&levels, study::ASSUMED_ORDER) {
            match (e.extrapolated, e.order) {
                (Some(x), Some(ord)) => r.notes.push(format!(
                    "SPH's own Richardson extrapolation (finest three levels, docs/theory.md §22): {x:.6e} {} ({:+.2} % from the FEM's {rv:.6e}), observed order {ord:.2}, {:?}",
                    r.unit,
                    100.0 * (x / rv - 1.0),
                    e.convergence
                )),
                _ => r.notes.push(format!("SPH levels not fitted by Richardson: {:?}", e.convergence)),
            }
        }
    }
    // One run of minutes (2 200 particles × 7 800 steps): the full tier only.
    if let (Kind::PunchOffset, Tier::Full, Some(rv)) = (p.kind, o.tier, reference) {
        r.refined.push(super::refined::run(o, rv)?);
    }
    let h: Vec<f64> = r.sph.iter().map(|l| l.spacing_m).collect();
    let e: Vec<f64> = r.sph.iter().map(|l| l.error).collect();
    r.sph_order = analysis::fitted_order(&h, &e);
    r.cost_exponent = cost_exponent(&r.sph);
    Ok(r)
}

/// A spacing in mm for labels.
pub fn mm(h: f64) -> String {
    let s = format!("{:.4}", 1e3 * h);
    format!("{} mm", s.trim_end_matches('0').trim_end_matches('.'))
}

fn fill_levels(r: &mut ProblemResult, s: &StudyReport) {
    r.dimension = s.dimension;
    r.sph = s
        .levels
        .iter()
        .map(|l| SphLevel {
            spacing_m: l.spacing_m,
            particles: l.particles,
            steps: l.steps,
            wall_s: l.wall_s,
            cpu_s: l.cpu_s,
            value: f64::NAN,
            error: f64::NAN,
        })
        .collect();
}

/// The study of a problem at its ladder, each level's scene adjusted by `fix`.
fn study_levels(
    o: &ReportOptions,
    p: &Problem,
    scene: &Scene,
    spacings: &[f64],
    quantities: Vec<String>,
    fix: impl Fn(&mut Scene),
) -> Result<StudyReport> {
    let dir = o.work_dir.join("sph").join(p.key());
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    }
    let opts = StudyOptions {
        levels: spacings.len(),
        refine: 2.0,
        spacings: Some(spacings.to_vec()),
        quantities,
        target: None,
        reference: None,
        out_dir: dir,
        quiet: o.quiet,
    };
    let mut plan = study::plan(scene, &opts)?;
    plan.scenes.iter_mut().for_each(fix);
    study::execute(&plan)
}

/// The plate's ladder: each level stepped until its first period.
fn run_plate(o: &ReportOptions, p: &Problem, spacings: &[f64], r: &mut ProblemResult) -> Result<Vec<f64>> {
    let scene = load(o, p)?;
    let layers = ladder::layer_bounds(&scene);
    r.dimension = 2;
    r.measure = "first period (modal velocity's zero crossings), against the FEM modal solve's Richardson estimate".into();
    r.unit = "s".into();
    r.sph_method = "SPH total-Lagrangian (the scene's)".into();
    let mut values = Vec::new();
    for (i, &h) in spacings.iter().enumerate() {
        let s = ladder::scene_at_spacing(&scene, h, &layers).map_err(|m| Error::Output(format!("{}: {m}", p.scene_file())))?;
        let (c0, t0) = (study::cpu_seconds(), Instant::now());
        let mut sim = Simulation::<2>::new(&s)?;
        let period = super::period::first_period_of_initial_mode(&mut sim, s.run.end_time)?.ok_or_else(|| {
            Error::Output(format!("{}: the plate did not swing back by {} s at dx = {h:e} m", p.scene_file(), s.run.end_time))
        })?;
        let wall = t0.elapsed().as_secs_f64();
        let cpu = c0.and_then(|c| study::cpu_seconds().map(|d| d - c));
        if !o.quiet {
            eprintln!(
                "verification report: plate level {}/{}: dx = {}, {} particles × {} steps, T = {period:.6} s, {wall:.1} s wall",
                i + 1,
                spacings.len(),
                mm(h),
                sim.n_real(),
                sim.steps()
            );
        }
        r.sph.push(SphLevel {
            spacing_m: h,
            particles: sim.n_real(),
            steps: sim.steps(),
            wall_s: wall,
            cpu_s: cpu,
            value: period,
            error: f64::NAN,
        });
        values.push(period);
    }
    r.stress_strain_axes = (String::new(), String::new());
    Ok(values)
}

/// The folder of a study level (for the plastic-zone pictures).
pub fn level_dir(o: &ReportOptions, p: &Problem, spacing: f64) -> std::path::PathBuf {
    o.work_dir.join("sph").join(p.key()).join("levels").join(ladder::spacing_label(spacing))
}

/// Whether `dir` holds a run (its `.pvd`).
pub fn has_run(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut d| d.any(|e| e.is_ok_and(|e| e.path().extension().is_some_and(|x| x == "pvd"))))
}
