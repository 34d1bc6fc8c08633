//! The paper's figures (Figs. 6, 7, 9, 10, 12) regenerated from the shipped scenes: runs, PNG
//! pictures through [`crate::render`], the stress–strain history at the contact point P (Fig. 7)
//! as CSV and a chart, the large-deformation numbers of Fig. 10, the perforation of the pipe
//! (Fig. 12 carried on, [`perforation`]; at 2 m/s and at the paper's 0.1 m/s, the second
//! compared with the first) and a Markdown gallery.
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
mod measures;
pub mod perforation;
mod plan;

use measures::{deformable_body, first_yield, material_law, write_stress_strain};
pub use measures::{large_deformation, stress_strain, LargeDeformation, StressStrainPoint};
pub use plan::{paper_plan, FigureRun, Picture, Plan};

use crate::error::{Error, Result};
use crate::render::snapshot::Series;
use crate::render::{self, RenderOptions, Size};
use crate::run::{self, RunOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// Runs every scene of the plan, renders its pictures and writes the CSVs, the chart and
/// `GALLERY.md` to `plan.out_dir`. Stops at the first error (a refused scene, an unstable run).
pub fn generate(plan: &Plan) -> Result<Report> {
    std::fs::create_dir_all(&plan.out_dir).map_err(|e| Error::io(&plan.out_dir, e))?;
    let mut report = Report::default();
    // Each perforation run's curve, by figure tag, for a later run to compare with.
    let mut perforations: Vec<(&str, f64, perforation::Perforation)> = Vec::new();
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
            // Charted in mm and kN.
            let in_mm_kn = |points: Vec<(f64, f64)>| points.into_iter().map(|(d, f)| (d * 1e3, f / 1e3)).collect::<Vec<_>>();
            let mean = in_mm_kn(perforation::interval_means(&result.curve));
            let own_label = format!("beam force, mean from its work, drive at {} m/s", spec.drive_speed);
            let mut lines = vec![
                chart::Line { label: "support reaction, sampled", points: reaction, colour: chart::GREY, dashed: true, markers: false },
                chart::Line { label: &own_label, points: mean, colour: chart::BLUE, dashed: false, markers: true },
            ];
            let against = fig.perforation_against.map(|tag| {
                perforations.iter().find(|(t, _, _)| *t == tag).map(|(_, v, p)| (*v, p)).ok_or_else(|| {
                    Error::Output(format!(
                        "figure {}: compares with `{tag}`, which is not an earlier perforation run of the plan",
                        fig.figure
                    ))
                })
            });
            let against = against.transpose()?;
            let mut comparison = String::new();
            let other_label;
            if let Some((speed, other)) = against {
                let end = result.curve.last().map_or(0.0, |c| c.displacement);
                let points = in_mm_kn(perforation::interval_means(&other.curve).into_iter().filter(|p| p.0 <= end).collect());
                other_label = format!("beam force, mean, drive at {speed} m/s");
                lines.push(chart::Line { label: &other_label, points, colour: chart::ORANGE, dashed: false, markers: true });
                comparison = perforation_comparison(&result, other, fig.perforation_against.unwrap_or_default());
            }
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
                "\n### Force against displacement\n\n{perforated}{comparison} Data: [{}]({}).\n\n![force against beam displacement]({})",
                file_name(&csv),
                file_name(&csv),
                file_name(&png)
            );
            report.files.push(csv);
            report.files.push(png);
            perforations.push((fig.figure, spec.drive_speed, result));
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

/// The gallery's sentence comparing `this` perforation curve with `other` (`tag`'s) by the
/// relative L2 of the mean beam force: up to the last output before either run's first
/// failure, and up to the later perforation (or the shorter run's end).
fn perforation_comparison(this: &perforation::Perforation, other: &perforation::Perforation, tag: &str) -> String {
    let at = |p: &perforation::Perforation, k: Option<usize>| k.map(|k| p.curve[k].displacement);
    let end = this.curve.last().map_or(0.0, |c| c.displacement).min(other.curve.last().map_or(0.0, |c| c.displacement));
    let intact = this.intact_until().min(other.intact_until()).min(end);
    let perforated = [at(this, this.perforated_at), at(other, other.perforated_at)].into_iter().flatten().fold(0.0, f64::max);
    let through = if perforated > 0.0 { perforated.min(end) } else { end };
    format!(
        " Against `{tag}`'s curve (the same scene at its own drive speed), relative L2 of the mean beam force: {:.2} % up to the last \
         output before the first failure ({:.2} mm), {:.2} % up to {:.2} mm ({}).",
        100.0 * perforation::relative_l2(&this.curve, &other.curve, intact),
        intact * 1e3,
        100.0 * perforation::relative_l2(&this.curve, &other.curve, through),
        through * 1e3,
        if perforated > 0.0 { "the later perforation" } else { "the shorter run's end" }
    )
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
