//! The report's files: `sph_levels.csv`, `fem_levels.csv`, `table.csv`, `table.md`,
//! `report.json`, the SVG charts (`accuracy_cost.svg` for all problems, and per problem
//! `<key>_error_wall.svg`, `<key>_error_size.svg`, `<key>_stress_strain.svg`) and
//! `index.html`: one page, the charts inline, the PNG zone pictures beside it (opens from disk,
//! no network, no scripts).

use super::charts::{self, Cost};
use super::problems::mm;
use super::table::{self, How};
use super::{Report, Tier};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

fn put(dir: &Path, name: &str, text: &str) -> Result<()> {
    let path = dir.join(name);
    let tmp = dir.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.3}"))
}

/// Writes every file into `dir`.
pub fn write_all(dir: &Path, r: &Report) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut sph = String::from("problem,method,spacing_m,particles,steps,wall_s,cpu_s,value,unit,relative_error\n");
    let mut fem = String::from("problem,mesh,dofs,wall_s,timed_in_this_run,value,relative_error\n");
    for p in &r.problems {
        for l in &p.sph {
            let _ = writeln!(
                sph,
                "{},{},{:e},{},{},{:.3},{},{:.8e},{},{:.6e}",
                p.key,
                p.sph_method,
                l.spacing_m,
                l.particles,
                l.steps,
                l.wall_s,
                opt(l.cpu_s),
                l.value,
                p.unit,
                l.error
            );
        }
        for l in &p.fem {
            let _ = writeln!(fem, "{},{},{},{:.3},{},{:.8e},{:.6e}", p.key, l.mesh, l.dofs, l.wall_s, l.timed_here, l.value, l.error);
        }
    }
    put(dir, "sph_levels.csv", &sph)?;
    put(dir, "fem_levels.csv", &fem)?;
    let rows = table::rows(&r.problems);
    let mut tc = String::from(
        "problem,tolerance,sph_how,sph_spacing,sph_particles,sph_wall_s,fem_how,fem_mesh,fem_dofs,fem_wall_s,fem_wall_from_reference\n",
    );
    let how = |h: &How| match h {
        How::Measured => "measured",
        How::Extrapolated => "extrapolated",
        How::NotReached(_) => "not_reached",
    };
    for row in &rows {
        let _ = writeln!(
            tc,
            "{},{},{},{},{},{},{},{},{},{},{}",
            row.problem,
            row.tolerance,
            how(&row.sph.how),
            row.sph.at,
            opt(row.sph.size),
            opt(row.sph.wall_s),
            how(&row.fem.how),
            row.fem.at,
            opt(row.fem.size),
            opt(row.fem.wall_s),
            row.fem.committed_wall
        );
    }
    put(dir, "table.csv", &tc)?;
    let md = table::markdown(&rows);
    put(dir, "table.md", &md)?;
    let mut json = serde_json::to_string_pretty(r).map_err(|e| Error::Output(format!("report.json: {e}")))?;
    json.push('\n');
    put(dir, "report.json", &json)?;
    let overview = charts::overview(&r.problems)?;
    put(dir, "accuracy_cost.svg", &overview)?;
    let mut html = head(r);
    let _ = writeln!(html, "<h2>Speed and accuracy</h2>\n<figure>{overview}</figure>");
    let _ = writeln!(html, "<h2>Spacing that first reaches 5 %, 2 %, 1 %</h2>\n{}", table_html(&md));
    for p in &r.problems {
        let _ = writeln!(html, "<h2 id=\"{}\">{}</h2>", p.key, esc(&p.title));
        let _ = writeln!(
            html,
            "<p>Error: {}{}. Fitted SPH order {}, cost growth b = {} (wall ∝ (particles × steps)^b, two finest levels){}.</p>",
            esc(&p.measure),
            p.reference_value.map_or(String::new(), |v| format!(" ({v:.6e} {})", esc(&p.unit))),
            p.sph_order.map_or("–".into(), |v| format!("{v:.2}")),
            p.cost_exponent.map_or("–".into(), |v| format!("{v:.2}")),
            p.fem_process_wall_s
                .map_or(String::new(), |w| format!("; the FEM scripts of this run took {w:.1} s wall (process, start-up included)"))
        );
        html.push_str("<table><tr><th>SPH dx</th><th>particles</th><th>steps</th><th>wall (s)</th><th>CPU (s)</th><th>value</th><th>error</th></tr>\n");
        for l in &p.sph {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{:.6e}</td><td>{:.2} %</td></tr>",
                mm(l.spacing_m),
                l.particles,
                l.steps,
                l.wall_s,
                l.cpu_s.map_or("–".into(), |c| format!("{c:.2}")),
                l.value,
                100.0 * l.error
            );
        }
        html.push_str("</table>\n<table><tr><th>FEM mesh</th><th>dofs</th><th>wall (s)</th><th>value</th><th>error</th></tr>\n");
        for l in &p.fem {
            let _ = writeln!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{:.2}{}</td><td>{:.6e}</td><td>{:.3e} %</td></tr>",
                esc(&l.mesh),
                l.dofs,
                l.wall_s,
                if l.timed_here { "" } else { " †" },
                l.value,
                100.0 * l.error
            );
        }
        html.push_str("</table>\n");
        for n in &p.notes {
            let _ = writeln!(html, "<p class=\"note\">{}</p>", esc(n));
        }
        for (cost, suffix) in [(Cost::Wall, "error_wall"), (Cost::Size, "error_size")] {
            let svg = charts::accuracy(p, cost)?;
            put(dir, &format!("{}_{suffix}.svg", p.key), &svg)?;
            let _ = writeln!(html, "<figure data-chart=\"{suffix}\">{svg}</figure>");
        }
        if let Some(svg) = charts::stress_strain(p)? {
            put(dir, &format!("{}_stress_strain.svg", p.key), &svg)?;
            let _ = writeln!(html, "<figure data-chart=\"stress_strain\">{svg}</figure>");
        }
        if let Some(png) = &p.zones_png {
            let _ = writeln!(html, "<figure><img src=\"{png}\" alt=\"plastic zones, SPH beside FEM\" style=\"max-width:100%\"/></figure>");
        }
    }
    html.push_str("</body>\n</html>\n");
    put(dir, "index.html", &html)
}

fn head(r: &Report) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>sphsolid verification report</title>\n<style>\nbody { font-family: sans-serif; margin: 2em; max-width: 1320px; }\ntable { border-collapse: collapse; margin: 0.5em 0 1em 0; }\nth, td { border: 1px solid #bbb; padding: 3px 8px; text-align: right; }\nth { background: #eee; }\nfigure { display: inline-block; margin: 0.5em; }\n.note { color: #a40; }\n</style>\n</head>\n<body>\n<h1>sphsolid verification report</h1>\n",
    );
    let _ = writeln!(
        s,
        "<p>{} report, sphsolid {}, {} thread(s), {}; made {} in {:.0} s wall. {}.</p>",
        if r.tier == Tier::Quick { "Quick (<code>--quick</code>: coarse ladders, coarsest FEM meshes)" } else { "Full" },
        esc(&r.version),
        r.threads,
        esc(&r.machine),
        esc(&r.date_utc),
        r.total_wall_s,
        esc(&r.fem_note)
    );
    if let Some(e) = &r.full_estimate {
        let _ = writeln!(
            s,
            "<p>The full report, estimated from this run's measured rates (not run): SPH {:.2e} particle-steps, {:.0} CPU s — {:.0} s wall with each of the {} threads on a free core, {:.0} s at this run's load; FEM {:.0} s (the full tier's meshes' wall times, † ones from reference/).</p>",
            e.sph_particle_steps, e.sph_cpu_s, e.sph_wall_unloaded_s, r.threads, e.sph_wall_at_this_load_s, e.fem_wall_s
        );
    }
    s
}

/// The Markdown table as an HTML table (its legend as a paragraph).
fn table_html(md: &str) -> String {
    let mut s = String::from("<table>\n");
    let mut rest = String::new();
    for (i, line) in md.lines().enumerate() {
        if !line.starts_with('|') {
            rest.push_str(line);
            continue;
        }
        if i == 1 {
            continue;
        }
        let tag = if i == 0 { "th" } else { "td" };
        s.push_str("<tr>");
        for c in line.trim_matches('|').split(" | ") {
            let c = esc(c.trim());
            let c = match c.strip_prefix("*extrapolated*") {
                Some(t) => format!("<i>extrapolated</i>{t}"),
                None => c,
            };
            let _ = write!(s, "<{tag}>{c}</{tag}>");
        }
        s.push_str("</tr>\n");
    }
    let _ = writeln!(s, "</table>\n<p>{}</p>", esc(rest.trim()).replace("*extrapolated*", "<i>extrapolated</i>"));
    s
}

/// The README's markers around the generated table.
pub const README_BEGIN: &str = "<!-- verification table: results/verification/table.md, generated -->\n";
pub const README_END: &str = "<!-- end of the generated table -->";

/// Replaces the README's table between the markers with `table` (`--update-readme`).
pub fn update_readme(readme: &Path, table: &str) -> Result<()> {
    let text = std::fs::read_to_string(readme).map_err(|e| Error::io(readme, e))?;
    let missing = || Error::Output(format!("{}: no `{}` … `{README_END}` section", readme.display(), README_BEGIN.trim_end()));
    let start = text.find(README_BEGIN).ok_or_else(missing)? + README_BEGIN.len();
    let end = start + text[start..].find(README_END).ok_or_else(missing)?;
    let new = format!("{}{table}{}", &text[..start], &text[end..]);
    let dir = readme.parent().unwrap_or(Path::new("."));
    put(dir, readme.file_name().and_then(|n| n.to_str()).unwrap_or("README.md"), &new)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readme_section_is_replaced_between_the_markers() {
        let dir = std::env::temp_dir().join(format!("sphsolid_readme_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let readme = dir.join("README.md");
        std::fs::write(&readme, format!("intro\n{README_BEGIN}| old |\n{README_END}\nrest\n")).unwrap();
        update_readme(&readme, "| new |\n| row |\n").unwrap();
        assert_eq!(std::fs::read_to_string(&readme).unwrap(), format!("intro\n{README_BEGIN}| new |\n| row |\n{README_END}\nrest\n"));
        std::fs::write(&readme, "no markers\n").unwrap();
        assert!(update_readme(&readme, "x").unwrap_err().to_string().contains("no `<!-- verification table"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn markdown_table_becomes_an_html_table() {
        let h = table_html("| a | b |\n| --- | --- |\n| *extrapolated*: 1 mm | ≈ 2 |\n\nlegend *extrapolated*\n");
        assert_eq!(h.matches("<tr>").count(), 2);
        assert!(
            h.contains("<th>a</th>") && h.contains("<td><i>extrapolated</i>: 1 mm</td>") && h.contains("<p>legend <i>extrapolated</i></p>")
        );
    }
}
