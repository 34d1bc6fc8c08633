//! The study's files: `study.csv` (one row per level, quantity and output time), `study.json`
//! (the whole [`StudyReport`]) and `index.html` — one self-contained page (no network, no
//! scripts) with the tables and inline SVG charts drawn by `plotters`' SVG backend: per
//! quantity its history per level with the extrapolation and the reference over it, its error
//! against particle count (log-log, with the fitted order) and against wall time.

use super::{QuantityReport, StudyReport};
use crate::{Error, Result};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Writes the three files into `dir` (temporary files renamed into place).
pub fn write(dir: &Path, r: &StudyReport) -> Result<()> {
    put(&dir.join("study.csv"), &csv(r))?;
    let mut json = serde_json::to_string_pretty(r).map_err(|e| Error::Output(format!("study.json: {e}")))?;
    json.push('\n');
    put(&dir.join("study.json"), &json)?;
    put(&dir.join("index.html"), &html(r)?)
}

fn put(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// `study.csv`: level (1 = coarsest), spacing, particles, steps, wall and CPU seconds, then the
/// quantity, its unit, the output time and the value.
pub fn csv(r: &StudyReport) -> String {
    let mut s = String::from("level,spacing_m,particles,steps,wall_s,cpu_s,quantity,unit,time_s,value\n");
    for q in &r.quantities {
        for (l, (run, h)) in r.levels.iter().zip(&q.histories).enumerate() {
            for (t, v) in h.time.iter().zip(&h.value) {
                let _ = writeln!(
                    s,
                    "{},{:e},{},{},{:.3},{},{},{},{:e},{:e}",
                    l + 1,
                    run.spacing_m,
                    run.particles,
                    run.steps,
                    run.wall_s,
                    run.cpu_s.map_or(String::new(), |c| format!("{c:.2}")),
                    q.quantity.spec,
                    q.quantity.unit,
                    t,
                    v
                );
            }
        }
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or("–".into(), f)
}

fn pct(v: f64) -> String {
    format!("{:.2} %", 100.0 * v)
}

/// Level colours, coarsest to finest (also the verification report's).
pub const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn chart_error(e: impl std::fmt::Display) -> Error {
    Error::Output(format!("index.html chart: {e}"))
}

/// The page.
pub fn html(r: &StudyReport) -> Result<String> {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>Convergence study: {}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em; max-width: 1320px; }}\ntable {{ border-collapse: collapse; margin: 0.5em 0 1em 0; }}\nth, td {{ border: 1px solid #bbb; padding: 3px 8px; text-align: right; }}\nth {{ background: #eee; }}\nfigure {{ display: inline-block; margin: 0.5em; }}\n.note {{ color: #a40; }}\n.headline {{ font-size: 1.15em; background: #f4f8ff; padding: 0.6em; border: 1px solid #9bd; }}\n</style>\n</head>\n<body>\n<h1>Convergence study: {}</h1>\n",
        esc(&r.scene),
        esc(&r.scene)
    );
    let _ = writeln!(
        s,
        "<p>Scene <code>{}</code>, {}D, sphsolid {}, {} thread(s). Levels rerun the scene at each spacing; boundary layers kept: {}.</p>",
        esc(&r.scene_file.display().to_string()),
        r.dimension,
        esc(&r.version),
        r.threads,
        if r.layer_bounds.is_empty() { "none".into() } else { esc(&r.layer_bounds.join("; ")) }
    );
    s.push_str("<h2>Levels</h2>\n<table>\n<tr><th>level</th><th>dx (m)</th><th>particles</th><th>steps</th><th>wall (s)</th><th>CPU (s)</th><th>predicted wall (s)</th></tr>\n");
    for (i, l) in r.levels.iter().enumerate() {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{:.4e}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{}</td></tr>",
            i + 1,
            l.spacing_m,
            l.particles,
            l.steps,
            l.wall_s,
            opt(l.cpu_s, |c| format!("{c:.2}")),
            opt(l.predicted_wall_s, |c| format!("{c:.2}"))
        );
    }
    s.push_str("</table>\n");
    for q in &r.quantities {
        quantity_section(&mut s, r, q)?;
    }
    s.push_str("<p>Method: docs/theory.md §22 (observed order from the finest three levels, Richardson extrapolation, Roache's grid convergence index with safety factor 1.25 for three or more levels and 3 for two). Headline values are at the final output time; the relative L2 norms are over the output history.</p>\n</body>\n</html>\n");
    Ok(s)
}

fn quantity_section(s: &mut String, r: &StudyReport, q: &QuantityReport) -> Result<()> {
    let e = &q.final_time.estimate;
    let unit = &q.quantity.unit;
    let f1 = *q.final_time.values.last().unwrap();
    let _ = writeln!(s, "<h2>Quantity <code>{}</code> ({})</h2>", esc(&q.quantity.spec), esc(unit));
    let band = match (e.extrapolated, e.gci_fine) {
        (Some(x), Some(g)) => format!(
            "extrapolated <b>{x:.6e} {unit}</b>; finest level {f1:.6e} {unit} with GCI {} (band {:.6e} … {:.6e} {unit}); order {} ({}); {:?}",
            pct(g),
            f1 - g * f1.abs(),
            f1 + g * f1.abs(),
            opt(e.order, |p| format!("{p:.3}")),
            if e.order_assumed { "assumed" } else { "observed" },
            e.convergence
        ),
        _ => format!("finest level {f1:.6e} {unit}; <b>not fitted</b>: {:?}", e.convergence),
    };
    let _ = writeln!(
        s,
        "<p class=\"headline\">At t = {:.4e} s: {}</p>",
        q.final_time.time_s,
        esc(&band).replace("&lt;b&gt;", "<b>").replace("&lt;/b&gt;", "</b>")
    );
    let _ = writeln!(
        s,
        "<p>Asymptotic range: GCI₂₃/(r^p GCI₁₂) = {} with p = {} — {}{}.</p>",
        opt(e.asymptotic_ratio, |v| format!("{v:.4}")),
        opt(e.asymptotic_order, |v| format!("{v:.3}")),
        match e.asymptotic {
            Some(true) => "in range",
            Some(false) => "not in range",
            None => "not judged",
        },
        if e.asymptotic_independent {
            ""
        } else {
            " (three levels: the ratio equals |f₁/f₂| by construction, a necessary condition only; a fourth level makes it a test)"
        }
    );
    s.push_str("<table>\n<tr><th>level</th><th>dx (m)</th><th>value</th><th>error vs extrapolation (final)</th><th>L2 vs extrapolation (history)</th>");
    if q.reference.is_some() {
        s.push_str("<th>error vs reference (final)</th><th>L2 vs reference (history)</th>");
    }
    s.push_str("</tr>\n");
    for (i, er) in q.errors.iter().enumerate() {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{:.4e}</td><td>{:.6e}</td><td>{}</td><td>{}</td>",
            i + 1,
            er.spacing_m,
            q.final_time.values[i],
            opt(er.final_vs_extrapolated, pct),
            opt(er.history_vs_extrapolated, pct)
        );
        if q.reference.is_some() {
            let _ = write!(s, "<td>{}</td><td>{}</td>", opt(er.final_vs_reference, pct), opt(er.history_vs_reference, pct));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n");
    if let Some(rf) = &q.reference {
        let _ = writeln!(
            s,
            "<p>Reference: <code>{}</code>, column <code>{}</code>; fitted order of the final errors against it {}.</p>",
            esc(&rf.path.display().to_string()),
            esc(&rf.column),
            opt(q.fitted_order_vs_reference, |v| format!("{v:.3}"))
        );
    }
    if let Some(t) = &q.target {
        let _ = writeln!(
            s,
            "<p class=\"headline\">Target {}: coarsest spacing <b>{}</b> (exact {}), {} particles, {} steps, predicted wall {}{}. <small>{}</small></p>",
            pct(t.tolerance),
            opt(t.spacing_m, |v| format!("{v:.4e} m")),
            opt(t.spacing_exact_m, |v| format!("{v:.4e} m")),
            opt(t.particles, |v| format!("{v:.0}")),
            opt(t.steps, |v| format!("{v:.0}")),
            opt(t.predicted_wall_s, |v| format!("{v:.1} s")),
            match t.finest_meets_reference {
                Some(true) => "; the finest level already meets it against the reference",
                Some(false) => "; the finest level does not meet it against the reference",
                None => "",
            },
            esc(&t.note)
        );
    }
    for n in &q.notes {
        let _ = writeln!(s, "<p class=\"note\">{}</p>", esc(n));
    }
    let _ = writeln!(s, "<figure data-chart=\"history\" data-quantity=\"{}\">{}</figure>", esc(&q.quantity.spec), history_chart(r, q)?);
    let np: Vec<(f64, f64)> =
        r.levels.iter().zip(&q.errors).map(|(l, e)| (l.particles as f64, e.final_vs_extrapolated.unwrap_or(0.0))).collect();
    let rp: Vec<(f64, f64)> =
        r.levels.iter().zip(&q.errors).map(|(l, e)| (l.particles as f64, e.final_vs_reference.unwrap_or(0.0))).collect();
    let _ = writeln!(
        s,
        "<figure data-chart=\"error-particles\" data-quantity=\"{}\">{}</figure>",
        esc(&q.quantity.spec),
        error_chart("error against particle count (final time)", "particles", &np, &rp, q, r.dimension)?
    );
    let nw: Vec<(f64, f64)> = r.levels.iter().zip(&q.errors).map(|(l, e)| (l.wall_s, e.final_vs_extrapolated.unwrap_or(0.0))).collect();
    let rw: Vec<(f64, f64)> = r.levels.iter().zip(&q.errors).map(|(l, e)| (l.wall_s, e.final_vs_reference.unwrap_or(0.0))).collect();
    let _ = writeln!(
        s,
        "<figure data-chart=\"error-wall\" data-quantity=\"{}\">{}</figure>",
        esc(&q.quantity.spec),
        error_chart("error against wall time (speed–accuracy)", "wall time (s)", &nw, &rw, q, 0)?
    );
    Ok(())
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = (hi - lo).abs().max(1e-12 * hi.abs().max(lo.abs()).max(1e-300));
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The quantity against time (or depth) per level, the extrapolation dashed, the reference black.
fn history_chart(r: &StudyReport, q: &QuantityReport) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (600, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(chart_error)?;
        let xs = &q.abscissa;
        let mut ys: Vec<f64> = q.histories.iter().flat_map(|h| h.value.iter().copied()).collect();
        ys.extend(q.reference_at_times.iter().flatten());
        ys.extend(q.per_time.iter().filter_map(|a| a.estimate.extrapolated));
        let (x0, x1) = padded(xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let (y0, y1) = padded(ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let mut c = ChartBuilder::on(&root)
            .caption(format!("{} against {}", q.quantity.spec, q.abscissa_label.split(" (").next().unwrap_or("time")), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(75)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(chart_error)?;
        c.configure_mesh()
            .x_desc(q.abscissa_label.clone())
            .y_desc(format!("{} ({})", q.quantity.spec, q.quantity.unit))
            .x_label_formatter(&|v| format!("{v:.2e}"))
            .y_label_formatter(&|v| format!("{v:.3e}"))
            .draw()
            .map_err(chart_error)?;
        for (i, h) in q.histories.iter().enumerate() {
            let col = COLOURS[i % COLOURS.len()];
            let pts: Vec<(f64, f64)> = xs.iter().copied().zip(h.value.iter().copied()).collect();
            c.draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(chart_error)?
                .label(format!("dx = {:.3e} m", r.levels[i].spacing_m))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        }
        let ext: Vec<(f64, f64)> = xs.iter().zip(&q.per_time).filter_map(|(&x, a)| a.estimate.extrapolated.map(|e| (x, e))).collect();
        if !ext.is_empty() {
            let grey = RGBColor(90, 90, 90);
            c.draw_series(DashedLineSeries::new(ext, 6, 4, grey.stroke_width(2)))
                .map_err(chart_error)?
                .label("Richardson extrapolation")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(1)));
        }
        if let Some(rf) = &q.reference {
            let pts: Vec<(f64, f64)> = rf.x.iter().copied().zip(rf.y.iter().copied()).filter(|(x, _)| *x >= x0 && *x <= x1).collect();
            c.draw_series(LineSeries::new(pts, BLACK.stroke_width(1)))
                .map_err(chart_error)?
                .label(format!("reference {}", rf.column))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        }
        c.configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .map_err(chart_error)?;
        root.present().map_err(chart_error)?;
    }
    Ok(svg)
}

/// Log-log error chart: against the extrapolation (with the line of the fitted order through
/// the points when `dimension` > 0: error ∝ N^(−p/D)), and against the reference if any.
fn error_chart(title: &str, xlabel: &str, ext: &[(f64, f64)], refp: &[(f64, f64)], q: &QuantityReport, dimension: usize) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (600, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(chart_error)?;
        let ext: Vec<(f64, f64)> = ext.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect();
        let refp: Vec<(f64, f64)> =
            if q.reference.is_some() { refp.iter().copied().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect() } else { vec![] };
        let all: Vec<(f64, f64)> = ext.iter().chain(&refp).copied().collect();
        let (x0, x1, y0, y1) = if all.is_empty() {
            (1.0, 10.0, 1e-3, 1.0)
        } else {
            let f = |it: &mut dyn Iterator<Item = f64>, lo: bool| {
                it.fold(if lo { f64::INFINITY } else { 0.0 }, |a, b| if lo { a.min(b) } else { a.max(b) })
            };
            let (a, b) = (f(&mut all.iter().map(|p| p.0), true), f(&mut all.iter().map(|p| p.0), false));
            let (c, d) = (f(&mut all.iter().map(|p| p.1), true), f(&mut all.iter().map(|p| p.1), false));
            // Whole decades: plotters labels a log axis at powers of ten from the first one inside
            // the range, so a range starting inside a decade would leave its lower part unlabelled.
            let down = |v: f64| 10f64.powf(v.log10().floor());
            let up = |v: f64| 10f64.powf(v.log10().ceil());
            // The extra 1.5 keeps the end decades' labels off the plot's edges.
            (down(a / 1.2) / 1.5, up(b * 1.2) * 1.5, down(c / 1.2) / 1.5, up(d * 1.2) * 1.5)
        };
        let mut c = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .margin_right(30)
            .x_label_area_size(40)
            .y_label_area_size(65)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(chart_error)?;
        c.configure_mesh()
            .x_desc(xlabel)
            .y_desc("relative error")
            .x_label_formatter(&|v| format!("{v:.2e}"))
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(chart_error)?;
        let blue = COLOURS[0];
        if !ext.is_empty() {
            c.draw_series(LineSeries::new(ext.clone(), blue.stroke_width(2)))
                .map_err(chart_error)?
                .label("vs Richardson extrapolation")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], blue.stroke_width(2)));
            c.draw_series(ext.iter().map(|&p| Circle::new(p, 4, blue.filled()))).map_err(chart_error)?;
        }
        if let (Some(p), true, Some(&(xa, ya))) = (q.final_time.estimate.order, dimension > 0, ext.first()) {
            // Error ∝ dx^p ∝ N^(−p/D): the observed order drawn through the coarsest point.
            let slope = -p / dimension as f64;
            let line: Vec<(f64, f64)> = [x0, x1].iter().map(|&x| (x, ya * (x / xa).powf(slope))).filter(|(_, y)| *y > 0.0).collect();
            let grey = RGBColor(120, 120, 120);
            c.draw_series(DashedLineSeries::new(line, 5, 4, grey.stroke_width(1)))
                .map_err(chart_error)?
                .label(format!("observed order p = {p:.2} (slope −p/{dimension})"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
        }
        if !refp.is_empty() {
            let red = COLOURS[3];
            c.draw_series(LineSeries::new(refp.clone(), red.stroke_width(2)))
                .map_err(chart_error)?
                .label("vs reference")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red.stroke_width(2)));
            c.draw_series(refp.iter().map(|&p| TriangleMarker::new(p, 5, red.filled()))).map_err(chart_error)?;
        }
        c.configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(chart_error)?;
        root.present().map_err(chart_error)?;
    }
    Ok(svg)
}
