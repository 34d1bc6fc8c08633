//! The paper's figures (Figs. 6, 7, 9, 10, 12) regenerated from the shipped scenes: runs, PNG
//! pictures through [`crate::render`], the stress–strain history at the contact point P (Fig. 7)
//! as CSV and a chart, the large-deformation numbers of Fig. 10, the perforation of the pipe
//! (Fig. 12 carried on, [`perforation`]) and a Markdown gallery.
//! `cargo run --release --example paper_figures` calls [`generate`] on [`paper_plan`].
//!
//! Every output is a deterministic function of the scenes (no wall times in the files), so a
//! second run rewrites the same bytes.
//!
//! **Large-deformation numbers** ([`LargeDeformation`]), from the snapshot nearest each time:
//! B's volume Σ m/ρ over V₀ = Σ m/ρ₀ (every particle of a body has mass ρ₀·dx³, so the ratio is
//! the mean of ρ₀/ρ), the smallest distance between two particles of B over its spacing dx, and
//! the `balance_error` column of `energy.csv` at the same time.
//!
//! **Fig. 7** ([`stress_strain`]): from `probes.csv`, the particle nearest P at t = 0 (followed by
//! id). Strain is the solver's accumulated strain ∫ D dt (the integral of the rate of deformation,
//! docs/theory.md (8.5)); the file gives its compressive normal component −ε_zz (the loading
//! direction) with −σ_zz, and its von Mises equivalent ε_eq = √(2/3 e′:e′) (e′ the strain
//! deviator) with the von Mises stress. For elastic deviatoric loading σ_vM = 3G·ε_eq.

mod chart;
pub mod perforation;

use crate::error::{Error, Result};
use crate::material::Material;
use crate::math::SymTensor;
use crate::render::camera::{Slice, View};
use crate::render::snapshot::{Series, Snapshot};
use crate::render::{self, RenderOptions, Size};
use crate::run::{self, RunOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One picture per listed time: how it is drawn and what the gallery says it shows.
#[derive(Clone, Debug)]
pub struct Picture {
    /// File-name suffix, e.g. `plastic` or `eqps_slice`.
    pub suffix: &'static str,
    /// One line for the gallery.
    pub label: &'static str,
    pub color: &'static str,
    pub view: Option<View>,
    pub slice: Option<Slice>,
    pub plastic_black: bool,
}

impl Picture {
    /// Plastic particles black, iso view (the paper's pictures).
    pub fn plastic() -> Picture {
        Picture {
            suffix: "plastic",
            label: "plastic particles black (the paper's marking), coloured by eqps",
            color: "eqps",
            view: Some(View::Iso),
            slice: None,
            plastic_black: true,
        }
    }
    /// Coloured by `color` in a cut.
    pub fn slice(suffix: &'static str, label: &'static str, color: &'static str, slice: Slice, plastic_black: bool) -> Picture {
        Picture { suffix, label, color, view: None, slice: Some(slice), plastic_black }
    }
}

/// One run of a scene and what is drawn from it.
#[derive(Clone, Debug)]
pub struct FigureRun {
    /// Figure tag used in file names and headings, e.g. `fig06`.
    pub figure: &'static str,
    /// Heading of its gallery section.
    pub title: String,
    /// What the paper's figure shows, in our words.
    pub caption: String,
    pub scene: PathBuf,
    /// Overrides of the scene's `[run]` keys (`None`: as in the file).
    pub end_time: Option<f64>,
    pub output_interval: Option<f64>,
    /// Times (s) of the pictures: the snapshot nearest each.
    pub times: Vec<f64>,
    pub pictures: Vec<Picture>,
    /// Probe whose stress–strain history is Fig. 7.
    pub stress_strain_probe: Option<String>,
    /// Report B's volume, clumping and energy balance at `times` (Fig. 10).
    pub large_deformation: bool,
    /// Report the force–displacement curve to perforation ([`perforation`]).
    pub perforation: bool,
}

/// Everything [`generate`] does.
#[derive(Clone, Debug)]
pub struct Plan {
    pub runs: Vec<FigureRun>,
    /// Pictures, CSVs and `GALLERY.md` (e.g. `results/figures`).
    pub out_dir: PathBuf,
    /// Run outputs (snapshots), one folder per scene (e.g. `out/paper_figures`).
    pub work_dir: PathBuf,
    pub size: Size,
}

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

/// What [`generate`] wrote.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Every file written to `out_dir`.
    pub files: Vec<PathBuf>,
    pub large_deformation: Vec<LargeDeformation>,
    pub stress_strain: Vec<StressStrainPoint>,
    /// Wall time (s) of each run, by scene name (printed by the example, not written to files).
    pub run_wall_times: Vec<(String, f64)>,
}

/// The paper's figures from the scenes in `root/scenes`, into `root/results/figures`, runs in
/// `root/out/paper_figures`. Pictures 800×600.
pub fn paper_plan(root: &Path) -> Plan {
    let scene = |name: &str| root.join("scenes").join(format!("{name}.toml"));
    let cut = |axis, position| Slice { axis, position, thickness: None };
    let small_times = vec![6.0e-5, 9.0e-5, 1.2e-4];
    let large_times = vec![1.0e-3, 3.0e-3, 5.0e-3];
    // B's top layer (z = 4.5 mm) seen from above: the contact face, which A hides in the iso view.
    let top_layer = Picture::slice("top_layer", "B's top layer (z = 4.5 mm) from above, plastic black", "eqps", cut(2, 4.5e-3), true);
    let large = |figure, which: &str, name: &str, probe: Option<&str>| {
        FigureRun {
        figure,
        title: format!("Fig. 10 — large deformation, {which} collision, 1, 3 and 5 ms"),
        caption: format!(
            "The {which} collision carried on to 5 ms (0.5 mm of indentation at 0.1 m/s): block B's deformation at 1, 3 and 5 ms. \
             The paper notes that plastic volume is not held constant and that particles tend to clump locally; the table below measures both."
        ),
        scene: scene(name),
        end_time: None,
        output_interval: None,
        times: large_times.clone(),
        pictures: vec![Picture::plastic(), Picture::slice("eqps_cut", "cut at y = 5.5 mm, coloured by eqps", "eqps", cut(1, 5.5e-3), false)],
        stress_strain_probe: probe.map(String::from),
        large_deformation: true,
        perforation: false,
    }
    };
    Plan {
        runs: vec![
            FigureRun {
                figure: "fig06",
                title: "Fig. 6 — offset collision: plastic zone growth".into(),
                caption: "Steel block A pressed at 0.1 m/s onto aluminium block B off centre; particles that have yielded are black at \
                          6, 9 and 12 × 10⁻⁵ s. In the paper the plastic zone appears on the contact face and grows towards the corner under \
                          the punch. The second row shows B's top layer from above, which A hides in the first."
                    .into(),
                scene: scene("paper_offset_collision"),
                end_time: None,
                output_interval: None,
                times: small_times.clone(),
                pictures: vec![Picture::plastic(), top_layer.clone()],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
            },
            FigureRun {
                figure: "fig09",
                title: "Fig. 9 — head-on collision: plastic zone".into(),
                caption: "The same blocks, A centred on B. In the paper, yield starts at the corners of the contact face and spreads round \
                          it into a ring, while a large plastic zone develops inside B. To compare: B's top layer from above (first row) and a \
                          cut through B under the punch (second row)."
                    .into(),
                scene: scene("paper_headon_collision"),
                end_time: None,
                output_interval: None,
                times: small_times,
                pictures: vec![top_layer.clone(), Picture::slice("plastic_cut", "cut at y = 4.5 mm through B, plastic black", "eqps", cut(1, 4.5e-3), true)],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
            },
            large("fig10_offset", "offset", "paper_offset_collision_5ms", Some("P")),
            large("fig10_headon", "head-on", "paper_headon_collision_5ms", None),
            FigureRun {
                figure: "fig12",
                title: "Fig. 12 — pipe penetration".into(),
                caption: "A rigid steel beam driven side-on at 0.1 m/s into an aluminium pipe; the paper shows the plastic zone spreading \
                          from the contact at 10, 14 and 16 × 10⁻⁵ s, and ran 500 steps of 10⁻⁶ s. Here the run goes to 5 × 10⁻⁴ s, the length of the paper's \
                          run, since in this model the wall yields later than the paper's pictures show (first yield below). At 0.1 m/s the beam has \
                          moved 0.05 mm by then: the wall only dents. The next section carries the run on to perforation."
                    .into(),
                scene: scene("paper_pipe_penetration_fig12"),
                end_time: None,
                output_interval: None,
                times: vec![1.0e-4, 1.4e-4, 1.6e-4, 4.0e-4, 5.0e-4],
                pictures: vec![Picture::slice("plastic_cut", "cut at x = 0, 1.2 mm thick (the beam's middle layer and the pipe's two nearest), plastic black", "eqps", Slice { axis: 0, position: 0.0, thickness: Some(1.2e-3) }, true)],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: false,
            },
            FigureRun {
                figure: "fig12_perforation",
                title: "Fig. 12 carried on — perforation of the pipe".into(),
                caption: "The same pipe and beam with a failure strain for the aluminium (ε̄f = 0.3, docs/theory.md §26), the beam driven \
                          at 2 m/s with the artificial viscosity at α = 0.05, quasi-static as tests/failure.rs checks, through 4.5 mm. The crown under the beam's face is sheared off \
                          along the face's edges and pushed in. Cuts through the pipe's middle (y = 0, seen along y) coloured by failure: red \
                          particles have failed and carry only pressure."
                    .into(),
                scene: scene("pipe_perforation"),
                end_time: None,
                output_interval: None,
                times: vec![5.0e-4, 1.0e-3, 1.5e-3, 2.25e-3],
                pictures: vec![Picture::slice(
                    "failed_cut",
                    "cut at y = 0, 1.2 mm thick, coloured by failure (1 = failed)",
                    "failed",
                    Slice { axis: 1, position: 0.0, thickness: Some(1.2e-3) },
                    false,
                )],
                stress_strain_probe: None,
                large_deformation: false,
                perforation: true,
            },
        ],
        out_dir: root.join("results").join("figures"),
        work_dir: root.join("out").join("paper_figures"),
        size: Size { width: 800, height: 600 },
    }
}

/// Runs every scene of the plan, renders its pictures and writes the CSVs, the chart and
/// `GALLERY.md` to `plan.out_dir`. Stops at the first error (a refused scene, an unstable run).
pub fn generate(plan: &Plan) -> Result<Report> {
    std::fs::create_dir_all(&plan.out_dir).map_err(|e| Error::io(&plan.out_dir, e))?;
    let mut report = Report::default();
    let mut gallery = String::from(
        "# The paper's figures, regenerated\n\n\
         Written by `cargo run --release --example paper_figures` (`sphsolid::figures`); do not edit by hand. \
         Black particles have yielded (ε̄p > 0), as the paper marks its plastic zones; the others are coloured by the field named in the picture.\n",
    );
    for fig in &plan.runs {
        let mut scene = crate::scene::load(&fig.scene)?;
        if let Some(t) = fig.end_time {
            scene.run.end_time = t;
        }
        if let Some(dt) = fig.output_interval {
            scene.run.output_interval = dt;
        }
        let run_dir = plan.work_dir.join(&scene.name);
        let started = std::time::Instant::now();
        run::run(&scene, &RunOptions { out_dir: run_dir.clone(), quiet: true, ..Default::default() })?;
        report.run_wall_times.push((scene.name.clone(), started.elapsed().as_secs_f64()));

        let series = Series::open(&run_dir)?;
        let yielded = match first_yield(&series)? {
            Some(t) => format!("first snapshot with a yielded particle: t = {}", time_label(t)),
            None => "no particle yields in this run".into(),
        };
        let _ = writeln!(gallery, "\n## {}\n\n{}\n\nScene `scenes/{}`; {yielded}.\n", fig.title, fig.caption, file_name(&fig.scene));
        let mut header = String::from("|");
        let mut rule = String::from("|");
        for &t in &fig.times {
            let _ = write!(header, " t = {} |", time_label(t));
            rule.push_str(" --- |");
        }
        let _ = writeln!(gallery, "{header}\n{rule}");
        for pic in &fig.pictures {
            let mut row = String::from("|");
            for &t in &fig.times {
                let name = format!("{}_{}_{}.png", fig.figure, time_tag(t), pic.suffix);
                let path = render_one(&run_dir, &plan.out_dir, &name, t, pic, plan.size)?;
                let _ = write!(row, " ![{} at {}]({name}) |", pic.label, time_label(t));
                report.files.push(path);
            }
            let _ = writeln!(gallery, "{row}");
        }
        let labels: Vec<_> = fig.pictures.iter().map(|p| p.label).collect();
        let _ = writeln!(gallery, "\nRows: {}.", labels.join("; "));

        if fig.large_deformation {
            let rows = large_deformation(&scene, &run_dir, &series, &fig.times)?;
            let _ = writeln!(
                gallery,
                "\n| t | V / V₀ of {b} (Σ m/ρ over Σ m/ρ₀) | smallest distance in {b} / dx | energy balance error | external work (J) | plastic work (J) |\n| --- | --- | --- | --- | --- | --- |",
                b = deformable_body(&scene).map(|b| scene.bodies[b].name.as_str()).unwrap_or("?")
            );
            for r in &rows {
                let _ = writeln!(
                    gallery,
                    "| {} | {:.4} | {:.3} | {:.2e} | {:.4e} | {:.4e} |",
                    time_label(r.time),
                    r.volume_ratio,
                    r.min_distance_over_dx,
                    r.balance_error,
                    r.external_work,
                    r.plastic_dissipation
                );
            }
            report.large_deformation.extend(rows);
        }
        if fig.perforation {
            let spec = perforation::PerforationSpec::of_scene(&scene)?;
            let result = perforation::analyse(&run_dir, &spec)?;
            let csv = plan.out_dir.join(format!("{}_force_displacement.csv", fig.figure));
            perforation::write_csv(&csv, &result)?;
            let png = csv.with_extension("png");
            let reaction = result.curve.iter().map(|p| (p.displacement * 1e3, p.force / 1e3)).collect();
            let mean = result.curve.windows(2).map(|w| (0.5e3 * (w[0].displacement + w[1].displacement), w[1].mean_force / 1e3)).collect();
            let mut lines = vec![
                chart::Line { label: "support reaction, sampled", points: reaction, colour: chart::GREY, dashed: true, markers: false },
                chart::Line { label: "beam force, mean from its work", points: mean, colour: chart::BLUE, dashed: false, markers: true },
            ];
            if let Some(k) = result.perforated_at {
                let (x, top) = (result.curve[k].displacement * 1e3, result.curve[result.peak].force / 1e3);
                lines.push(chart::Line {
                    label: "perforation",
                    points: vec![(x, 0.0), (x, top)],
                    colour: chart::RED,
                    dashed: true,
                    markers: false,
                });
            }
            let title = format!("Perforation of the pipe, {}: force against beam displacement", scene.name);
            let chart = chart::LineChart { title: &title, x_label: "beam displacement [mm]", y_label: "force [kN]", lines };
            chart::line_chart(&png, &chart, plan.size)?;
            let peak = result.curve[result.peak_mean];
            let perforated = match result.perforated_at.map(|k| result.curve[k]) {
                Some(at) => format!(
                    "The crown is perforated (the plug one wall thickness, {:.1} mm, past the wall beside it) at {:.2} mm of travel, t = {}, \
                     the beam's mean force there {:.2} kN; the largest mean force is {:.2} kN at {:.2} mm. Up to perforation the plastic dissipation \
                     is {:.2} J, the artificial viscosity's {:.2} J, of {:.2} J of external work.",
                    spec.wall_thickness * 1e3,
                    at.displacement * 1e3,
                    time_label(at.time),
                    at.mean_force / 1e3,
                    peak.mean_force / 1e3,
                    peak.displacement * 1e3,
                    at.plastic_dissipation,
                    at.viscous_dissipation,
                    at.external_work
                ),
                None => format!("The crown is not perforated by the end of the run; the largest mean force is {:.2} kN.", peak.mean_force / 1e3),
            };
            let _ = writeln!(
                gallery,
                "\n### Force against displacement\n\n{perforated} Data: [{}]({}).\n\n![force against beam displacement]({})",
                file_name(&csv),
                file_name(&csv),
                file_name(&png)
            );
            report.files.push(csv);
            report.files.push(png);
        }
        if let Some(probe) = &fig.stress_strain_probe {
            let points = stress_strain(&run_dir.join("probes.csv"), probe)?;
            let csv = plan.out_dir.join(format!("fig07_stress_strain_{probe}.csv"));
            write_stress_strain(&csv, &points)?;
            let png = csv.with_extension("png");
            let law = material_law(&scene, &points);
            chart::stress_strain_chart(
                &png,
                &points,
                law.as_deref(),
                &format!("Fig. 7: stress-strain at {probe}, {}", scene.name),
                plan.size,
            )?;
            let first_yield = points
                .iter()
                .find(|p| p.eqps > 0.0)
                .map_or("does not yield in this run".to_string(), |p| format!("first yields at t = {}", time_label(p.time)));
            let _ = writeln!(
                gallery,
                "\n### Fig. 7 — stress–strain at the contact point {probe}\n\nThe paper's Fig. 7 shows that the D^p-matrix method carries the \
                 material's law into the solution. Here: the particle nearest {probe} (under the punch corner) in `scenes/{}`, one point per \
                 output time to {}; it {first_yield}. Strain is the accumulated ∫D dt; the chart shows the von Mises stress against the \
                 equivalent strain √(2/3 e′:e′) beside the material's law for proportional loading (σ/3G + ε̄p(σ)); the CSV also has −σzz \
                 and −εzz (the loading direction). Data: [{}]({}).\n\n![Fig. 7: stress-strain at {probe}]({})",
                file_name(&fig.scene),
                time_label(scene.run.end_time),
                file_name(&csv),
                file_name(&csv),
                file_name(&png)
            );
            report.files.push(csv);
            report.files.push(png);
            report.stress_strain = points;
        }
    }
    if !report.large_deformation.is_empty() {
        let path = plan.out_dir.join("large_deformation.csv");
        let mut text = String::from("scene,time_s,volume_ratio,min_distance_over_dx,balance_error,external_work_J,plastic_dissipation_J\n");
        for r in &report.large_deformation {
            let _ = writeln!(
                text,
                "{},{:e},{:.6},{:.6},{:.6e},{:.6e},{:.6e}",
                r.scene, r.time, r.volume_ratio, r.min_distance_over_dx, r.balance_error, r.external_work, r.plastic_dissipation
            );
        }
        write(&path, &text)?;
        let _ = writeln!(gallery, "\nThe numbers of the tables above are also in [large_deformation.csv](large_deformation.csv).");
        report.files.push(path);
    }
    let path = plan.out_dir.join("GALLERY.md");
    write(&path, &gallery)?;
    report.files.push(path);
    Ok(report)
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// `6e-5 s` → `60 µs`; `1e-3` → `1 ms`.
fn time_label(t: f64) -> String {
    if t >= 1e-3 {
        format!("{} ms", round_sig(t * 1e3))
    } else {
        format!("{} µs", round_sig(t * 1e6))
    }
}

/// Time in a file name, in microseconds: `0060us`.
fn time_tag(t: f64) -> String {
    format!("{:04}us", (t * 1e6).round() as u64)
}

fn round_sig(v: f64) -> f64 {
    (v * 1e3).round() / 1e3
}

/// Renders the snapshot nearest `t` and moves the picture to `out_dir/name`.
fn render_one(run_dir: &Path, out_dir: &Path, name: &str, t: f64, pic: &Picture, size: Size) -> Result<PathBuf> {
    let tmp = out_dir.join(".render_tmp");
    let opts = RenderOptions {
        time: Some(t),
        view: pic.view,
        color: pic.color.into(),
        slice: pic.slice,
        plastic_black: pic.plastic_black,
        size,
        out: Some(tmp.clone()),
    };
    let rendered = render::render(run_dir, &opts)?;
    let from = &rendered.first().ok_or_else(|| Error::Output(format!("{}: render wrote no picture", run_dir.display())))?.path;
    let to = out_dir.join(name);
    std::fs::rename(from, &to).map_err(|e| Error::io(&to, e))?;
    std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    Ok(to)
}

/// Time (s) of the first snapshot in which some particle has ε̄p > 0.
fn first_yield(series: &Series) -> Result<Option<f64>> {
    for e in &series.entries {
        let snap = Snapshot::read(&e.file)?;
        if snap.array("eqps").is_some_and(|a| a.values.iter().any(|&v| v > 0.0)) {
            return Ok(Some(e.time));
        }
    }
    Ok(None)
}

/// The first body that is not rigid (B in the collisions).
fn deformable_body(scene: &crate::scene::Scene) -> Option<usize> {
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

fn write_stress_strain(path: &Path, points: &[StressStrainPoint]) -> Result<()> {
    let mut text = String::from("time_s,strain_zz_compressive,stress_zz_compressive_Pa,strain_equivalent,von_mises_Pa,eqps\n");
    for p in points {
        let _ =
            writeln!(text, "{:e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}", p.time, p.strain_zz, p.stress_zz, p.strain_eq, p.von_mises, p.eqps);
    }
    write(path, &text)
}

/// The deformable body's law for proportional loading, as (ε_eq, σ_vM) points up to the largest
/// strain of `points`: ε_eq = σ/(3G) + ε̄p(σ). `None` for an elastic material.
fn material_law(scene: &crate::scene::Scene, points: &[StressStrainPoint]) -> Option<Vec<(f64, f64)>> {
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
