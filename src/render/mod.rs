//! `sphsolid render`: PNG pictures of a run's snapshots, particles as shaded discs.
//!
//! [`render`] reads the run's output folder ([`snapshot`]), picks the snapshots (the one nearest
//! `--time`, or all), colours each particle by a point field ([`field`], [`colour`]), projects it
//! with an orthographic camera ([`camera`]) and paints the discs far to near (painter's
//! algorithm) on a raster ([`canvas`]) with a title, a colour bar with units and an axis triad.
//! Everything the options name is checked before the output folder is created, so a refused
//! request writes nothing.
//!
//! Disc radius: 0.6 particle spacings, projected to pixels. The spacing is the median
//! nearest-neighbour distance in the run's first snapshot (the undeformed lattice), since
//! snapshots carry no spacing. 0.6 rather than 0.5 closes most of the gaps a lattice seen along
//! an axis would show between touching discs, without hiding a neighbour's centre.

pub mod camera;
pub mod canvas;
pub mod colour;
pub mod field;
pub mod snapshot;

use crate::error::{Error, Result};
use camera::{Camera, Slice, View};
use canvas::{Canvas, TextSize, BLACK, WHITE};
use snapshot::{Series, Snapshot};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Disc radius over the particle spacing.
const RADIUS_OVER_SPACING: f64 = 0.6;
/// Colour of a plastic particle with `plastic_black`: near-black, so shading still shows a ball.
const PLASTIC_COLOUR: [f32; 3] = [0.14, 0.14, 0.14];

/// Picture size in pixels, `WIDTHxHEIGHT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    pub width: usize,
    pub height: usize,
}

impl Size {
    pub const MIN: Size = Size { width: 320, height: 240 };
    pub const MAX: usize = 8192;
}

impl Default for Size {
    fn default() -> Self {
        Size { width: 1200, height: 900 }
    }
}

impl FromStr for Size {
    type Err = Error;
    fn from_str(s: &str) -> Result<Size> {
        let bad = || {
            Error::render(
                "--size",
                format!(
                    "`{s}`: expected WIDTHxHEIGHT in pixels, e.g. 1200x900, from {}x{} to {m}x{m}",
                    Size::MIN.width,
                    Size::MIN.height,
                    m = Size::MAX
                ),
            )
        };
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let (width, height): (usize, usize) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
        if width < Size::MIN.width || height < Size::MIN.height || width > Size::MAX || height > Size::MAX {
            return Err(bad());
        }
        Ok(Size { width, height })
    }
}

/// What to draw. `Default` is: every snapshot, coloured by `eqps`, the default view, 1200×900.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Time (s): render only the snapshot nearest to it. `None`: every snapshot.
    pub time: Option<f64>,
    /// `None`: along the slice axis with `slice`, else iso in 3D and along z in 2D.
    pub view: Option<View>,
    /// Scalar to colour by (see [`field`]).
    pub color: String,
    pub slice: Option<Slice>,
    /// Draw particles that have yielded (the `plastic` field, else `eqps` > 0) black.
    pub plastic_black: bool,
    pub size: Size,
    /// Output folder; `None`: `<run>/render`.
    pub out: Option<PathBuf>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { time: None, view: None, color: "eqps".into(), slice: None, plastic_black: false, size: Size::default(), out: None }
    }
}

/// One picture written.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub path: PathBuf,
    /// The snapshot's index (`snapshot_NNNNN.vtu`) and time (s).
    pub index: usize,
    pub time: f64,
    /// The projection used, to map run coordinates to the picture's pixels.
    pub camera: Camera,
    /// Disc radius (px).
    pub radius: f64,
}

/// One snapshot prepared for drawing: the particles kept by the slice, their values and flags.
struct Frame {
    index: usize,
    time: f64,
    points: Vec<[f64; 3]>,
    values: Vec<f64>,
    plastic: Vec<bool>,
}

/// Renders the snapshots of the run in `run_dir` as PNG files; returns what was written.
pub fn render(run_dir: &Path, opts: &RenderOptions) -> Result<Vec<Rendered>> {
    let series = Series::open(run_dir)?;
    let (t0, t1) = series.time_range();
    let entries = match opts.time {
        None => series.entries.clone(),
        Some(t) => {
            let tol = 1e-9 * t0.abs().max(t1.abs()).max(f64::MIN_POSITIVE);
            if !(t >= t0 - tol && t <= t1 + tol) {
                return Err(Error::render("--time", format!("{t:e} s is outside the run: its snapshots span {t0:e} s to {t1:e} s")));
            }
            vec![series.nearest(t).clone()]
        }
    };
    let first = Snapshot::read(&series.entries[0].file)?;
    let spacing = median_spacing(&first.points);
    let thickness = opts.slice.map(|s| s.thickness.unwrap_or(spacing));

    let mut frames = Vec::with_capacity(entries.len());
    for e in &entries {
        let snap = if e.file == series.entries[0].file { first.clone() } else { Snapshot::read(&e.file)? };
        let values = field::require(&snap, &opts.color)?;
        let plastic = if opts.plastic_black {
            let flag = field::scalar(&snap, "plastic")
                .or_else(|| field::scalar(&snap, "eqps"))
                .ok_or_else(|| Error::render("--plastic-black", "the snapshots have neither a `plastic` nor an `eqps` field"))?;
            flag.iter().map(|&v| v > 0.0).collect()
        } else {
            vec![false; snap.points.len()]
        };
        let keep: Vec<usize> = match (opts.slice, thickness) {
            (Some(s), Some(th)) => (0..snap.points.len()).filter(|&i| s.contains(&snap.points[i], th)).collect(),
            _ => (0..snap.points.len()).collect(),
        };
        if keep.is_empty() {
            let s = opts.slice.expect("only a slice removes particles");
            let axis = ["x", "y", "z"][s.axis];
            let (lo, hi) = snap.points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[s.axis]), b.max(p[s.axis])));
            return Err(Error::render(
                "--slice",
                format!(
                    "{axis}={:e} (thickness {:e} m) holds no particle at t = {:e} s; the particles span {axis} = {lo:e} to {hi:e} m",
                    s.position,
                    thickness.unwrap_or(spacing),
                    e.time
                ),
            ));
        }
        frames.push(Frame {
            index: e.index,
            time: e.time,
            points: keep.iter().map(|&i| snap.points[i]).collect(),
            values: keep.iter().map(|&i| values[i]).collect(),
            plastic: keep.iter().map(|&i| plastic[i]).collect(),
        });
    }

    let view = opts.view.unwrap_or_else(|| match (opts.slice, series.dimension) {
        (Some(s), _) => s.view(),
        (None, Some(2)) => View::Z,
        (None, _) if first.points.iter().all(|p| p[2] == 0.0) => View::Z,
        _ => View::Iso,
    });
    // One colour range and one camera for the whole series, so pictures of it compare.
    let (lo, hi) = frames
        .iter()
        .flat_map(|f| f.values.iter())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
    let all_points: Vec<[f64; 3]> = frames.iter().flat_map(|f| f.points.iter().copied()).collect();
    let unit = field::unit_of(&opts.color);
    let heading_width = Canvas::text_width(&colour::heading(&opts.color, &unit), TextSize::Medium, true) as f64;
    let layout = Layout::new(opts.size, heading_width);
    let camera = Camera::fit(view, &all_points, RADIUS_OVER_SPACING * spacing, layout.plot);
    let radius = (RADIUS_OVER_SPACING * spacing * camera.scale).max(1.0);

    let out_dir = opts.out.clone().unwrap_or_else(|| run_dir.join("render"));
    std::fs::create_dir_all(&out_dir).map_err(|e| Error::io(&out_dir, e))?;
    let file_field: String = opts.color.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '-' }).collect();
    let mut written = Vec::with_capacity(frames.len());
    for f in &frames {
        let mut canvas = Canvas::new(opts.size.width, opts.size.height, WHITE);
        let mut order: Vec<usize> = (0..f.points.len()).collect();
        let depth: Vec<f64> = f.points.iter().map(|p| camera.project(p).2).collect();
        order.sort_by(|&a, &b| depth[a].total_cmp(&depth[b]));
        for &i in &order {
            let (x, y, _) = camera.project(&f.points[i]);
            let c = if f.plastic[i] { PLASTIC_COLOUR } else { colour::colour(f.values[i], lo, hi) };
            canvas.disc(x, y, radius, c, true);
        }
        let title = format!("{}   t = {} s", series.name, colour::format_number(f.time));
        canvas.text(layout.margin, layout.margin, &title, TextSize::Large, true, BLACK);
        let mut sub = format!("snapshot {}  |  colour: {}  |  view: {}", f.index, opts.color, view.name());
        if let (Some(s), Some(th)) = (opts.slice, thickness) {
            sub.push_str(&format!("  |  slice {}={} m, {} m thick", ["x", "y", "z"][s.axis], s.position, colour::format_number(th)));
        }
        canvas.text(layout.margin, layout.margin + TextSize::Large.height() as f64 + 2.0, &sub, TextSize::Small, false, BLACK);
        colour::draw_bar(&mut canvas, layout.bar, &opts.color, &unit, lo, hi);
        if opts.plastic_black {
            let (x, y) = (layout.bar.0 + 10.0, layout.bar.1 + layout.bar.3 + 24.0);
            canvas.disc(x, y, 8.0, PLASTIC_COLOUR, true);
            canvas.text(x + 14.0, y - 8.0, "plastic (eqps > 0)", TextSize::Small, false, BLACK);
        }
        draw_axes(
            &mut canvas,
            &camera,
            series.dimension == Some(2) || (view == View::Z && all_points.iter().all(|p| p[2] == 0.0)),
            &layout,
        );
        let path = out_dir.join(format!("snapshot_{:05}_{file_field}.png", f.index));
        canvas.save_png(&path)?;
        written.push(Rendered { path, index: f.index, time: f.time, camera, radius });
    }
    Ok(written)
}

/// Where the parts of a picture go (px).
struct Layout {
    margin: f64,
    /// (x, y, width, height) of the particles' area.
    plot: (f64, f64, f64, f64),
    /// (x, y, width, height) of the colour bar with its heading and labels.
    bar: (f64, f64, f64, f64),
}

impl Layout {
    /// `heading_width` (px): the colour bar's heading, which its column must hold.
    fn new(size: Size, heading_width: f64) -> Layout {
        let (w, h) = (size.width as f64, size.height as f64);
        let margin = 12.0;
        let top = margin + (TextSize::Large.height() + TextSize::Small.height()) as f64 + 16.0;
        let bar_w = (0.16 * w).clamp(110.0, 190.0).max(heading_width + 4.0).min(0.45 * w);
        let bar_h = ((h - top - margin) * 0.6).max(80.0);
        Layout {
            margin,
            plot: (margin, top, w - bar_w - 3.0 * margin, h - top - margin),
            bar: (w - bar_w - margin, top + 0.1 * (h - top), bar_w, bar_h),
        }
    }
}

/// The run's axes as short arrows under the colour bar (those not seen end-on).
fn draw_axes(canvas: &mut Canvas, camera: &Camera, planar: bool, layout: &Layout) {
    let len = 36.0;
    // In the colour bar's column, below its legend, where no particle is drawn.
    let (ox, oy) = (layout.bar.0 + 0.5 * len, (layout.bar.1 + layout.bar.3 + 50.0 + 1.5 * len).min(canvas.height as f64 - len - 12.0));
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        if planar && k == 2 {
            continue;
        }
        let (dx, dy) = camera.axis_direction(k);
        if dx.hypot(dy) < 0.2 {
            continue;
        }
        let (ex, ey) = (ox + len * dx, oy + len * dy);
        canvas.line(ox, oy, ex, ey, 2.0, [0.25, 0.25, 0.25]);
        let tw = Canvas::text_width(name, TextSize::Small, true) as f64;
        canvas.text(ex + 10.0 * dx - 0.5 * tw, ey + 10.0 * dy - 8.0, name, TextSize::Small, true, BLACK);
    }
}

/// Median nearest-neighbour distance (m) of `points`, found on a uniform grid of cells about
/// one mean spacing wide; a lone particle gives a tenth of a millimetre.
fn median_spacing(points: &[[f64; 3]]) -> f64 {
    let pts: Vec<[f64; 3]> = points.iter().copied().filter(|p| p.iter().all(|c| c.is_finite())).collect();
    if pts.len() < 2 {
        return 1e-4;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &pts {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extents: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).filter(|&e| e > 0.0).collect();
    if extents.is_empty() {
        return 1e-4;
    }
    let volume: f64 = extents.iter().product();
    let cell = (volume / pts.len() as f64).powf(1.0 / extents.len() as f64) * 1.5;
    let key = |p: &[f64; 3]| [0, 1, 2].map(|k| ((p[k] - lo[k]) / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in pts.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    let mut nearest: Vec<f64> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let c = key(p);
        let mut best = f64::INFINITY;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).into_iter().flatten() {
                        if j != i {
                            let q = pts[j];
                            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                            if d2 > 0.0 {
                                best = best.min(d2);
                            }
                        }
                    }
                }
            }
        }
        if best.is_finite() {
            nearest.push(best.sqrt());
        }
    }
    if nearest.is_empty() {
        return cell;
    }
    nearest.sort_by(f64::total_cmp);
    nearest[nearest.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_a_lattice_and_sizes() {
        let pts: Vec<[f64; 3]> = (0..6)
            .flat_map(|i| (0..4).flat_map(move |j| (0..3).map(move |k| [i as f64 * 2e-3, j as f64 * 2e-3, k as f64 * 2e-3])))
            .collect();
        assert!((median_spacing(&pts) - 2e-3).abs() < 1e-12);
        let flat: Vec<[f64; 3]> = (0..10).flat_map(|i| (0..10).map(move |j| [i as f64 * 5e-4, j as f64 * 5e-4, 0.0])).collect();
        assert!((median_spacing(&flat) - 5e-4).abs() < 1e-12);
        assert_eq!("640x480".parse::<Size>().unwrap(), Size { width: 640, height: 480 });
        for bad in ["640", "10x10", "axb", "640x-1", "99999x480"] {
            let e = bad.parse::<Size>().unwrap_err().to_string();
            assert!(e.starts_with("--size") && e.contains("WIDTHxHEIGHT"), "{e}");
        }
    }
}
