//! The plastic zones of a punch side by side, PNG: SPH (the finest level's snapshot at each
//! zone depth, read with the render module's VTU reader) and FEM (`reference/<punch>_plastic_zone.csv`,
//! the finest mesh on the 0.25 mm lattice, plastic where the nearest quadrature point has
//! ε̄p > 0), on the cut plane through the footprint's centre line (the lattice row nearest
//! y = 5 mm), at the FEM's three zone depths. Both at the material points' initial positions
//! (x across, z up), as `tests/integration/long/verification.rs` compares them; black = plastic.

use super::fem::Table;
use super::problems::{level_dir, Problem};
use super::{ProblemResult, ReportOptions};
use crate::render::canvas::{Canvas, Rgb, TextSize, BLACK, WHITE};
use crate::render::snapshot::{Series, Snapshot};
use crate::{Error, Result};

const ELASTIC: Rgb = [0.82, 0.82, 0.82];
/// The plane the zones are cut on (m): the footprints' centre line, and the half / quarter
/// models' symmetry plane.
const Y_CUT: f64 = 5e-3;
/// The FEM lattice drawn (m): the finest of the reference file.
const FEM_LATTICE: f64 = 0.25e-3;

/// A panel's cells: (x, z, size, plastic), m.
type Cells = Vec<(f64, f64, f64, bool)>;

fn sph_cells(snap: &Snapshot, dx: f64) -> Result<Cells> {
    let bad = |m: &str| Error::Output(format!("plastic-zone picture: {m}"));
    let eqps = snap.array("eqps").ok_or_else(|| bad("snapshot has no `eqps`"))?;
    let disp = snap.array("displacement").ok_or_else(|| bad("snapshot has no `displacement`"))?;
    let x0: Vec<[f64; 3]> = snap
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| [p[0] - disp.values[3 * i], p[1] - disp.values[3 * i + 1], p[2] - disp.values[3 * i + 2]])
        .collect();
    let row = x0
        .iter()
        .map(|p| p[1])
        .min_by(|a, b| (a - Y_CUT).abs().partial_cmp(&(b - Y_CUT).abs()).unwrap())
        .ok_or_else(|| bad("empty snapshot"))?;
    Ok(x0.iter().zip(&eqps.values).filter(|(p, _)| (p[1] - row).abs() < 0.25 * dx).map(|(p, e)| (p[0], p[2], dx, *e > 0.0)).collect())
}

fn fem_cells(t: &Table, depth: f64) -> Result<Cells> {
    let (d, s, x, y, z, q) =
        (t.column("depth_m")?, t.column("spacing_m")?, t.column("x")?, t.column("y")?, t.column("z")?, t.column("plastic_qp")?);
    let num = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap_or(f64::NAN);
    let rows: Vec<&Vec<String>> = t
        .rows
        .iter()
        .filter(|r| (num(r, d) - depth).abs() < 1e-9 && (num(r, s) - FEM_LATTICE).abs() < 1e-9 && num(r, y) >= Y_CUT)
        .collect();
    let row = rows.iter().map(|r| num(r, y)).fold(f64::INFINITY, f64::min);
    Ok(rows
        .iter()
        .filter(|r| (num(r, y) - row).abs() < 0.25 * FEM_LATTICE)
        .map(|r| (num(r, x), num(r, z), FEM_LATTICE, r[q] == "1"))
        .collect())
}

fn panel(c: &mut Canvas, cells: &Cells, (x0, y0, w, h): (f64, f64, f64, f64), (xmin, xmax, zmax): (f64, f64, f64), label: &str) {
    let scale = (w / (xmax - xmin)).min(h / zmax);
    for &(x, z, s, plastic) in cells {
        let (px, pz) = (x0 + (x - 0.5 * s - xmin) * scale, y0 + h - (z + 0.5 * s) * scale);
        c.fill_rect(px + 0.5, pz + 0.5, px + s * scale - 0.5, pz + s * scale - 0.5, if plastic { BLACK } else { ELASTIC });
    }
    c.text(x0, y0 + h + 4.0, label, TextSize::Small, false, BLACK);
}

/// Draws `<key>_plastic_zones.png` into the report folder; returns its file name.
pub fn draw(o: &ReportOptions, p: &Problem, r: &ProblemResult) -> Result<String> {
    let conv = Table::read(&o.root.join("reference").join(format!("{}_convergence.csv", p.key())))?;
    let depths: Vec<f64> = serde_json::from_str(conv.header("zone_depths_m")?)
        .map_err(|e| Error::Output(format!("{}: zone_depths_m: {e}", conv.path.display())))?;
    let zone = Table::read(&o.root.join("reference").join(format!("{}_plastic_zone.csv", p.key())))?;
    let finest = r.sph.last().ok_or_else(|| Error::Output("plastic-zone picture: no SPH level".into()))?;
    let dx = finest.spacing_m;
    let series = Series::open(&level_dir(o, p, dx))?;
    let (xmin, xmax) = match p.kind {
        super::problems::Kind::PunchOffset => (0.0, 10e-3),
        _ => (5e-3, 10e-3),
    };
    let zmax = 5e-3;
    let (pw, ph, gap, top, left) = (520.0, 260.0, 40.0, 70.0, 20.0);
    let (w, h) = ((left + 2.0 * pw + 2.0 * gap) as usize, (top + depths.len() as f64 * (ph + gap + 10.0)) as usize);
    let mut c = Canvas::new(w, h, WHITE);
    c.text(
        left,
        12.0,
        &format!("{}: plastic zones (black: eqps > 0) on the cut y = 5 mm, x across, z up", r.title.replace('—', "-")),
        TextSize::Medium,
        true,
        BLACK,
    );
    c.text(
        left,
        38.0,
        &format!(
            "left: SPH, dx = {:.4} mm ({} particles); right: FEM finest mesh (reference/), nearest quadrature point on the 0.25 mm lattice",
            1e3 * dx,
            finest.particles
        ),
        TextSize::Small,
        false,
        BLACK,
    );
    for (k, &d) in depths.iter().enumerate() {
        let e = series.nearest(d / 1.0); // 1 m/s punch: the depth in m is the time in s
        let snap = Snapshot::read(&e.file)?;
        let y = top + k as f64 * (ph + gap + 10.0);
        let sph = sph_cells(&snap, dx)?;
        let fem = fem_cells(&zone, d)?;
        let frac = |c: &Cells| c.iter().filter(|c| c.3).count() as f64 / c.len().max(1) as f64;
        panel(
            &mut c,
            &sph,
            (left, y, pw, ph),
            (xmin, xmax, zmax),
            &format!("SPH at depth {:.0} um (t = {:.2e} s): {:.0} % of the cut plastic", 1e6 * d, e.time, 100.0 * frac(&sph)),
        );
        panel(
            &mut c,
            &fem,
            (left + pw + gap, y, pw, ph),
            (xmin, xmax, zmax),
            &format!("FEM at depth {:.0} um: {:.0} % of the cut plastic", 1e6 * d, 100.0 * frac(&fem)),
        );
    }
    let name = format!("{}_plastic_zones.png", p.key());
    std::fs::create_dir_all(&o.out_dir).map_err(|e| Error::io(&o.out_dir, e))?;
    c.save_png(&o.out_dir.join(&name))?;
    Ok(name)
}
