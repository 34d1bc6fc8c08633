//! The map's files: `map.csv` (a line per cell), `runs.csv` (every run of the threshold
//! searches), `map.md` (the table, the legend and the drift section; the README includes it),
//! `map.svg` (the table as coloured cells), `drift.csv` and `drift.svg`.

use super::cases::Knob;
use super::drift::DriftRow;
use super::runs::Outcome;
use super::{Cell, Map};
use crate::error::{Error, Result};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

fn chart_error<E: std::fmt::Display>(e: E) -> Error {
    Error::Output(format!("chart: {e}"))
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4e}")).unwrap_or_default()
}

fn status(o: &Outcome) -> &'static str {
    if o.stable {
        "stable"
    } else {
        "unstable"
    }
}

fn cause(o: &Outcome) -> String {
    o.cause.clone().unwrap_or_default()
}

fn knob_value(k: Knob, v: f64) -> String {
    match k {
        Knob::Amplitude => format!("V_f = {v}"),
        Knob::Viscosity { .. } => format!("α = {v}"),
        Knob::TimeStep => format!("{v}×"),
    }
}

/// The threshold in words, e.g. "largest stable 4× (5×: energy balance)".
fn threshold_text(cell: &Cell) -> String {
    let Some(t) = &cell.threshold else { return String::new() };
    let beyond = |(v, o): &(f64, Outcome)| {
        let why = if o.stable { format!("{} clumping warnings", o.clumping_warnings) } else { cause(o) };
        format!("{}: {why}", knob_value(t.knob, *v))
    };
    match (t.knob, t.holds, &t.fails) {
        (Knob::Amplitude, Some(h), Some(f)) => format!("clumps from {} (none at {h})", beyond(f)),
        (Knob::Amplitude, Some(h), None) => format!("no clumping up to V_f = {h}"),
        (Knob::Amplitude, None, Some(f)) => format!("clumps already at {}", beyond(f)),
        (Knob::Viscosity { .. }, Some(h), Some(f)) => format!("holds from α = {h} ({})", beyond(f)),
        (Knob::Viscosity { .. }, Some(h), None) => format!("holds at every α down to {h}"),
        (Knob::Viscosity { .. }, None, Some(f)) => format!("fails up to {}", beyond(f)),
        (Knob::TimeStep, Some(h), Some(f)) => format!("stable to {h}× ({})", beyond(f)),
        (Knob::TimeStep, Some(h), None) => format!("stable to {h}× (whole grid)"),
        (Knob::TimeStep, None, Some(f)) => format!("unstable already at {}", beyond(f)),
        (_, None, None) => String::new(),
    }
}

fn percent(v: f64) -> String {
    format!("{:+.2} %", 100.0 * v)
}

/// One cell in words (the Markdown table and the progress lines).
pub fn cell_text(cell: &Cell, case: &super::cases::Case) -> String {
    if let Some(why) = &cell.not_applicable {
        return format!("n/a ({why})");
    }
    let Some(o) = &cell.nominal else { return String::new() };
    let mut s = if o.stable { "**stable**".to_string() } else { format!("**unstable** ({}, t = {:.3e} s)", cause(o), o.time) };
    if let Some(e) = o.error {
        let _ = write!(s, "; error {}", percent(e));
    }
    if case.key == "offset_collision" || o.clumping_warnings > 0 {
        if let Some(d) = o.smallest_distance_over_dx {
            let _ = write!(s, "; min distance {d:.2} dx");
        }
        if o.clumping_warnings > 0 {
            let _ = write!(s, " ({} clumping warnings)", o.clumping_warnings);
        }
    }
    if case.key == "offset_collision" {
        if let Some(v) = o.volume_error {
            let _ = write!(s, "; volume error {}", percent(v));
        }
    }
    let t = threshold_text(cell);
    if !t.is_empty() {
        let _ = write!(s, "; {t}");
    }
    s
}

/// Writes every file of the map into `dir` (created).
pub fn write(map: &Map, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    write_map_csv(map, &dir.join("map.csv"))?;
    write_runs_csv(map, &dir.join("runs.csv"))?;
    write_drift_csv(&map.drift.rows, &dir.join("drift.csv"))?;
    let md = markdown(map);
    let p = dir.join("map.md");
    std::fs::write(&p, md).map_err(io(&p))?;
    map_svg(map, &dir.join("map.svg"))?;
    drift_svg(&map.drift.rows, &dir.join("drift.svg"))
}

fn write_map_csv(map: &Map, path: &Path) -> Result<()> {
    let mut t = String::from("case,method,status,cause,error,reference,threshold,threshold_holds,threshold_beyond,beyond_status,beyond_cause,volume_error,smallest_distance_over_dx,clumping_warnings,largest_energy_balance_error,runs,not_applicable\n");
    for (mi, m) in map.methods.iter().enumerate() {
        for (ci, c) in map.cases.iter().enumerate() {
            let cell = map.cell(mi, ci);
            let q = |s: &str| format!("\"{}\"", s.replace('"', "'"));
            let (st, ca, er, vol, dist, warn, bal) = match &cell.nominal {
                Some(o) => (
                    status(o).to_string(),
                    cause(o),
                    opt(o.error),
                    opt(o.volume_error),
                    opt(o.smallest_distance_over_dx),
                    o.clumping_warnings.to_string(),
                    format!("{:.4e}", o.largest_balance_error),
                ),
                None => ("n/a".into(), String::new(), String::new(), String::new(), String::new(), String::new(), String::new()),
            };
            let (tk, th, tb, bs, bc) = match &cell.threshold {
                Some(t) => (
                    t.knob.label().to_string(),
                    opt(t.holds),
                    opt(t.fails.as_ref().map(|f| f.0)),
                    t.fails.as_ref().map(|f| status(&f.1).to_string()).unwrap_or_default(),
                    t.fails.as_ref().map(|f| cause(&f.1)).unwrap_or_default(),
                ),
                None => Default::default(),
            };
            let _ = writeln!(
                t,
                "{},{},{st},{},{er},{},{},{th},{tb},{bs},{},{vol},{dist},{warn},{bal},{},{}",
                c.key,
                m.key,
                q(&ca),
                q(c.reference),
                q(&tk),
                q(&bc),
                cell.runs.len(),
                q(cell.not_applicable.as_deref().unwrap_or(""))
            );
        }
    }
    std::fs::write(path, t).map_err(io(path))
}

fn write_runs_csv(map: &Map, path: &Path) -> Result<()> {
    let mut t = String::from("case,method,knob,value,status,cause,clumping_warnings,smallest_distance_over_dx,largest_energy_balance_error,volume_error,time_s,steps,particles,error\n");
    for cell in &map.cells {
        let case = map.cases.iter().find(|c| c.key == cell.case);
        let knob = case.and_then(|c| c.search.as_ref()).map(|s| s.knob.label()).unwrap_or("nominal");
        for r in &cell.runs {
            let o = &r.outcome;
            let _ = writeln!(
                t,
                "{},{},\"{knob}\",{},{},\"{}\",{},{},{:.4e},{},{:.6e},{},{},{}",
                cell.case,
                cell.method,
                opt(r.value),
                status(o),
                cause(o),
                o.clumping_warnings,
                opt(o.smallest_distance_over_dx),
                o.largest_balance_error,
                opt(o.volume_error),
                o.time,
                o.steps,
                o.particles,
                opt(o.error)
            );
        }
    }
    std::fs::write(path, t).map_err(io(path))
}

fn write_drift_csv(rows: &[DriftRow], path: &Path) -> Result<()> {
    let mut t = String::from(
        "source,integrator,dt_factor,strain_increment_per_step,stress_error_over_sy,drift_max_over_sy,drift_mean_over_sy,samples\n",
    );
    for r in rows {
        let _ = writeln!(
            t,
            "{},{},{},{:.4e},{},{:.4e},{:.4e},{}",
            r.source,
            r.integrator,
            r.dt_factor.map(|f| f.to_string()).unwrap_or_default(),
            r.strain_increment,
            opt(r.stress_error),
            r.drift_max,
            r.drift_mean,
            r.samples
        );
    }
    std::fs::write(path, t).map_err(io(path))
}

/// `map.md`: the table, the legend and the drift section.
pub fn markdown(map: &Map) -> String {
    let mut s = String::new();
    let variant = if map.quick { "`--quick`" } else { "full" };
    let _ = writeln!(
        s,
        "<!-- generated by `cargo run --release --example stability_map{}`; do not edit -->",
        if map.quick { " -- --quick" } else { "" }
    );
    let _ = writeln!(s, "Stability map ({variant} run). Rows: methods; columns: cases. Each cell: the nominal run's status and the detector that stopped it (summary.json `stability.cause`), the error against the case's reference, and the threshold found by bisection on the grid below.\n");
    let _ = write!(s, "| method |");
    for c in &map.cases {
        let _ = write!(s, " {} |", c.label);
    }
    let _ = write!(s, "\n| --- |");
    for _ in &map.cases {
        let _ = write!(s, " --- |");
    }
    s.push('\n');
    for (mi, m) in map.methods.iter().enumerate() {
        let _ = write!(s, "| {} |", m.label);
        for (ci, c) in map.cases.iter().enumerate() {
            let _ = write!(s, " {} |", cell_text(map.cell(mi, ci), c).replace('|', "/"));
        }
        s.push('\n');
    }
    s.push_str("\nCases (error reference; threshold grid):\n\n");
    for c in &map.cases {
        let reference = if c.reference.is_empty() { "no reference" } else { c.reference };
        let grid = c.search.as_ref().map(|g| format!("{} on {:?}", g.knob.label(), g.grid)).unwrap_or_else(|| "no threshold search".into());
        let _ = writeln!(s, "- `{}` — {}: {reference}; {grid}.", c.key, c.label);
    }
    s.push_str("\n### Integrator drift: Dp matrix against radial return\n\n");
    s.push_str("|f|/σy with f = σ̄ − σ_Y(ε̄p), over the particles loading plastically (SPH, sampled every 10 steps) or the plastic steps (material point). Stress error: SPH cube, the centre particle's |σzz − σ_closed(εzz)|/σy at the end; material point, ‖σ − σ_ref‖/σy at the end of the path (tension to 1 %, then shear to 1 %), σ_ref by radial return at Δε = 1e-7.\n\n");
    s.push_str("| source | integrator | Δt/Δt_stable | Δε per step | stress error / σy | max \\|f\\|/σy | mean \\|f\\|/σy |\n| --- | --- | --- | --- | --- | --- | --- |\n");
    for r in &map.drift.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2e} | {} | {:.2e} | {:.2e} |",
            r.source,
            r.integrator,
            r.dt_factor.map(|f| f.to_string()).unwrap_or_else(|| "—".into()),
            r.strain_increment,
            r.stress_error.map(|e| format!("{e:.2e}")).unwrap_or_else(|| "—".into()),
            r.drift_max,
            r.drift_mean
        );
    }
    s
}

fn map_svg(map: &Map, path: &Path) -> Result<()> {
    let (label_w, cell_w, head_h, cell_h) = (300i32, 190i32, 60i32, 70i32);
    let w = label_w + cell_w * map.cases.len() as i32 + 10;
    let h = head_h + cell_h * map.methods.len() as i32 + 10;
    let root = SVGBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(chart_error)?;
    let font = |size: f64| ("sans-serif", size).into_font();
    let wrap = |text: &str, width: usize| -> Vec<String> {
        let mut lines = vec![String::new()];
        for word in text.split_whitespace() {
            let last = lines.last_mut().unwrap();
            if !last.is_empty() && last.chars().count() + word.chars().count() + 1 > width {
                lines.push(word.to_string());
            } else {
                if !last.is_empty() {
                    last.push(' ');
                }
                last.push_str(word);
            }
        }
        lines
    };
    for (ci, c) in map.cases.iter().enumerate() {
        let x = label_w + cell_w * ci as i32 + 4;
        for (k, line) in wrap(&c.label, 30).iter().take(3).enumerate() {
            root.draw(&Text::new(line.clone(), (x, 6 + 15 * k as i32), font(12.0))).map_err(chart_error)?;
        }
    }
    for (mi, m) in map.methods.iter().enumerate() {
        let y = head_h + cell_h * mi as i32;
        root.draw(&Text::new(m.label.to_string(), (6, y + cell_h / 2 - 7), font(13.0))).map_err(chart_error)?;
        for (ci, c) in map.cases.iter().enumerate() {
            let cell = map.cell(mi, ci);
            let x = label_w + cell_w * ci as i32;
            let colour = match &cell.nominal {
                None => RGBColor(215, 215, 215),
                Some(o) if !o.stable => RGBColor(235, 140, 130),
                Some(o) if o.clumped() => RGBColor(245, 215, 120),
                Some(_) => RGBColor(150, 215, 150),
            };
            root.draw(&Rectangle::new([(x + 1, y + 1), (x + cell_w - 1, y + cell_h - 1)], colour.filled())).map_err(chart_error)?;
            let text = cell_text(cell, c).replace("**", "");
            for (k, line) in wrap(&text, 34).iter().take(5).enumerate() {
                root.draw(&Text::new(line.clone(), (x + 4, y + 4 + 13 * k as i32), font(10.5))).map_err(chart_error)?;
            }
        }
    }
    root.present().map_err(chart_error)
}

/// A chart series: label, points, colour, joined by a line.
type Series = (String, Vec<(f64, f64)>, RGBColor, bool);

fn drift_svg(rows: &[DriftRow], path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (760, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(chart_error)?;
    let floor = 1e-16;
    let series: Vec<Series> = [
        ("material_point", "dp_matrix", false, RGBColor(200, 40, 30), "point, Dp: stress error"),
        ("material_point", "radial_return", false, RGBColor(30, 90, 200), "point, RR: stress error"),
        ("material_point", "dp_matrix", true, RGBColor(240, 140, 40), "point, Dp: max |f|/σy"),
        ("sph_cube", "dp_matrix", true, RGBColor(120, 20, 120), "SPH cube, Dp: max |f|/σy"),
        ("sph_punch", "dp_matrix", true, RGBColor(20, 140, 120), "SPH punch, Dp: max |f|/σy"),
        ("sph_cube", "dp_matrix", false, RGBColor(90, 90, 90), "SPH cube, Dp: stress error"),
        ("sph_cube", "radial_return", false, RGBColor(160, 160, 160), "SPH cube, RR: stress error"),
    ]
    .iter()
    .map(|&(src, int, drift, colour, label)| {
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.source == src && r.integrator == int && r.strain_increment > 0.0)
            .filter_map(|r| Some((r.strain_increment, if drift { r.drift_max } else { r.stress_error? })))
            .map(|(x, y)| (x, y.max(floor)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        (label.to_string(), pts, colour, src == "material_point")
    })
    .filter(|s| !s.1.is_empty())
    .collect();
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    let lo = |f: fn(&(f64, f64)) -> f64| 10f64.powf(all.iter().map(f).fold(f64::INFINITY, f64::min).log10().floor());
    let hi = |f: fn(&(f64, f64)) -> f64| 10f64.powf(all.iter().map(f).fold(0.0, f64::max).log10().ceil());
    let (x0, x1, y0, y1) = (lo(|p| p.0), hi(|p| p.0), lo(|p| p.1).max(1e-8), hi(|p| p.1));
    let mut c = ChartBuilder::on(&root)
        .caption("Dp matrix vs radial return: error and yield-surface drift against Δε per step", ("sans-serif", 15))
        .margin(10)
        .margin_right(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(chart_error)?;
    c.configure_mesh()
        .x_desc("strain increment per step")
        .y_desc("/ σy")
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(chart_error)?;
    for (label, pts, colour, line) in series {
        let pts: Vec<(f64, f64)> = pts.into_iter().map(|(x, y)| (x, y.max(y0))).collect();
        if line {
            c.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2))).map_err(chart_error)?;
        }
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(chart_error)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
    }
    c.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(chart_error)?;
    root.present().map_err(chart_error)
}
