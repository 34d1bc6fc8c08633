//! The reduced model (docs/theory.md (28.5)–(28.7)): the scene file edited in place (its
//! comments and layout kept) to the positive side x_a > p of each chosen plane, with a
//! `[[symmetry]]` table per plane and a header saying how to scale its results back.
//!
//! Per plane: a box starts at the plane; a tube or cylinder along the plane's normal keeps the
//! half of its length on the positive side; a tube or shell cut across its section keeps its
//! positive part (`keep_positive`); a region is clipped to the plane and a boundary left with
//! no particle is removed (its mirror twin on the kept side stays); a probe on the removed side
//! is moved to its mirror image. Walls are kept as they are. The reduced scene is validated and
//! its lattice must be the full lattice's kept part, site for site ([`lattice::same_sites`]).

use super::{lattice, Outcome, AXES};
use crate::error::{Error, Result};
use crate::scene::{geometry, Scene, Shape, SymmetryPlane};
use std::path::Path;
use toml_edit::{Array, DocumentMut, Item, Table};

/// Why the scene format cannot cut `scene` at `plane` although its lattice could be cut: a
/// solid cylinder or a sphere across its round section (the format keeps a positive part only
/// of tubes and shells).
pub fn unsupported_cut(scene: &Scene, plane: &SymmetryPlane) -> Option<String> {
    scene.bodies.iter().find_map(|b| {
        let kind = match b.shape {
            Shape::Cylinder { axis, .. } if !(scene.dimension == 3 && axis == plane.axis) => "cylinder",
            Shape::Sphere { .. } => "sphere",
            _ => return None,
        };
        Some(format!(
            "body \"{}\" is a {kind} cut across its round section, which the scene format cannot write (keep_positive exists for tubes and shells only)",
            b.name
        ))
    })
}

/// A reduced scene: its file text, the validated scene and the particle counts.
#[derive(Clone, Debug)]
pub struct Reduced {
    pub text: String,
    pub scene: Scene,
    pub particles: usize,
    pub full_particles: usize,
    pub planes: Vec<SymmetryPlane>,
}

/// The share of the full model a reduced model by `n` planes is, as a word.
pub fn fraction_name(n: usize) -> &'static str {
    match n {
        1 => "half",
        2 => "quarter",
        _ => "eighth",
    }
}

fn refuse(what: &str, message: String) -> Error {
    Error::Symmetry { what: what.into(), message }
}

/// Reduces the scene `scene` (read from `text`, the file `file`) by `planes`, each one of
/// [`super::reducible_planes`]; the result is validated as a scene file named `out`.
pub fn reduce(text: &str, scene: &Scene, planes: &[SymmetryPlane], out: &Path) -> Result<Reduced> {
    let edited = edit(text, scene, planes).map_err(|m| refuse(&scene.file.display().to_string(), m))?;
    let reduced = crate::scene::parse(&edited, out)?;
    let dim = scene.dimension;
    let mut particles = 0;
    let mut full_particles = 0;
    for (b, r) in scene.bodies.iter().zip(&reduced.bodies) {
        let full = b.particles(dim);
        let kept = lattice::kept(&full, planes);
        let cut = r.particles(dim);
        if !lattice::same_sites(&cut, &kept, lattice::key_grid(b), dim) {
            return Err(refuse(
                &format!("body \"{}\"", b.name),
                format!("the reduced lattice ({} particles) is not the full lattice's kept part ({} particles)", cut.len(), kept.len()),
            ));
        }
        particles += cut.len();
        full_particles += full.len();
    }
    Ok(Reduced { text: edited, scene: reduced, particles, full_particles, planes: planes.to_vec() })
}

/// The planes `--planes` asks for (axis names, e.g. "x,y"), or all reducible ones: each must
/// be reducible; `Err` names the flag, the allowed axes and why a refused one is not.
pub fn choose(detections: &[super::Detection], asked: Option<&str>) -> Result<Vec<SymmetryPlane>> {
    let allowed: Vec<&str> = detections.iter().filter(|d| d.outcome == Outcome::Reducible).map(|d| AXES[d.plane.axis]).collect();
    let allowed_text = if allowed.is_empty() { "none: this scene has no plane to reduce".to_string() } else { allowed.join(", ") };
    let why_not = || detections.iter().filter(|d| d.outcome != Outcome::Reducible).map(|d| d.describe()).collect::<Vec<_>>().join("; ");
    let Some(asked) = asked else {
        if allowed.is_empty() {
            return Err(refuse("scene", format!("has no plane to reduce ({})", why_not())));
        }
        return Ok(super::reducible_planes(detections));
    };
    let mut planes: Vec<SymmetryPlane> = Vec::new();
    for name in asked.split(',').map(str::trim) {
        let Some(d) = detections.iter().find(|d| AXES[d.plane.axis] == name) else {
            let axes = &AXES[..detections.len()];
            return Err(refuse(
                "--planes",
                format!("got \"{name}\"; must be a comma-separated list of axes from {} (allowed here: {allowed_text})", axes.join(", ")),
            ));
        };
        if d.outcome != Outcome::Reducible {
            return Err(refuse("--planes", format!("\"{name}\" cannot be reduced: {} (allowed here: {allowed_text})", d.describe())));
        }
        if planes.iter().any(|p| p.axis == d.plane.axis) {
            return Err(refuse("--planes", format!("\"{name}\" is listed twice")));
        }
        planes.push(d.plane);
    }
    planes.sort_by_key(|p| p.axis);
    Ok(planes)
}

/// The edited file text (see the module documentation).
fn edit(text: &str, scene: &Scene, planes: &[SymmetryPlane]) -> std::result::Result<String, String> {
    let mut doc: DocumentMut = text.parse().map_err(|e| format!("not valid TOML: {e}"))?;
    let dim = scene.dimension;
    for (i, b) in scene.bodies.iter().enumerate() {
        let shape = &mut doc["bodies"][i]["shape"];
        for pl in planes {
            let (a, p) = (pl.axis, pl.position);
            match b.shape {
                Shape::Box { .. } => set(&mut shape["min"], a, p)?,
                Shape::Cylinder { axis, length, .. } | Shape::Tube { axis, length, .. } if dim == 3 && axis == a => {
                    set(&mut shape["centre"], a, p + 0.25 * length)?;
                    shape["length"] = toml_edit::value(0.5 * length);
                }
                Shape::Tube { .. } | Shape::Shell { .. } => {
                    let item = &mut shape["keep_positive"];
                    if item.is_none() {
                        *item = toml_edit::value(Array::new());
                    }
                    item.as_array_mut().ok_or("bodies.shape.keep_positive is not an array")?.push(AXES[a]);
                }
                _ => return Err(format!("body \"{}\": its shape cannot be cut across its round section", b.name)),
            }
        }
    }
    // Boundaries: the kept particles each selects on the full lattice; none → removed.
    let lattices: Vec<Vec<[f64; 3]>> = scene.bodies.iter().map(|b| lattice::kept(&b.particles(dim), planes)).collect();
    let mut removed = Vec::new();
    for (i, bc) in scene.boundaries.iter().enumerate() {
        if geometry::select(&lattices[bc.body], &bc.region, dim).is_empty() {
            removed.push(i);
            continue;
        }
        let region = &mut doc["boundaries"][i]["region"];
        for pl in planes {
            if bc.region.min[pl.axis] < pl.position {
                set(&mut region["min"], pl.axis, pl.position)?;
            }
        }
    }
    if let Some(aot) = doc.get_mut("boundaries").and_then(Item::as_array_of_tables_mut) {
        for &i in removed.iter().rev() {
            aot.remove(i);
        }
    }
    let mut moved = Vec::new();
    for (i, probe) in scene.probes.iter().enumerate() {
        for pl in planes {
            if probe.point[pl.axis] < pl.position {
                set(&mut doc["probes"][i]["point"], pl.axis, 2.0 * pl.position - probe.point[pl.axis])?;
                moved.push(format!("\"{}\" (to its mirror image in {})", probe.name, super::plane_name(pl)));
            }
        }
    }
    let name = format!("{}_{}", scene.name, fraction_name(planes.len()));
    doc["name"] = toml_edit::value(name);
    if doc.get("symmetry").is_none() {
        doc["symmetry"] = Item::ArrayOfTables(toml_edit::ArrayOfTables::new());
    }
    let aot = doc["symmetry"].as_array_of_tables_mut().ok_or("symmetry is not an array of tables")?;
    for pl in planes {
        let mut t = Table::new();
        t["axis"] = toml_edit::value(AXES[pl.axis]);
        t["position"] = toml_edit::value(pl.position);
        aot.push(t);
    }
    Ok(format!("{}{}", header(scene, planes, &removed, &moved), doc))
}

/// Replaces component `k` of the array `item` (keeping its formatting).
fn set(item: &mut Item, k: usize, x: f64) -> std::result::Result<(), String> {
    let arr = item.as_array_mut().ok_or("expected an array of numbers")?;
    if k >= arr.len() {
        return Err(format!("the array has no component {k}"));
    }
    arr.replace(k, x);
    Ok(())
}

/// The comment block at the top of the reduced file: what was cut, how to scale back (28.7).
fn header(scene: &Scene, planes: &[SymmetryPlane], removed: &[usize], moved: &[String]) -> String {
    let n = planes.len();
    let factor = 1u32 << n;
    let list: Vec<String> = planes.iter().map(super::plane_name).collect();
    let kept: Vec<String> = planes.iter().map(|p| format!("{} > {} m", AXES[p.axis], p.position)).collect();
    let normals: Vec<&str> = planes.iter().map(|p| AXES[p.axis]).collect();
    let mut h = format!(
        "# Reduced model: the {} of scene \"{}\" ({}) kept by `sphsolid reduce`, the part {}, with\n\
         # [[symmetry]] planes {} (mirror particles) in place of the removed part (docs/theory.md §28).\n\
         # Scaling to the full model: masses, energies (energy.csv) and the particle count are {factor} × this\n\
         # model's; a reaction (reactions.csv) of a boundary that is its own mirror image is {factor} × this\n\
         # model's in the components along no plane normal, and 0 in the normal components ({}), which here\n\
         # balance the symmetry planes' forces. Probes read the same values at mirrored points (vector\n\
         # components along a normal flip).\n",
        fraction_name(n),
        scene.name,
        scene.file.display(),
        kept.join(", "),
        list.join(", "),
        normals.join(", ")
    );
    if !removed.is_empty() {
        let r: Vec<String> = removed.iter().map(|i| format!("boundaries[{i}]")).collect();
        h.push_str(&format!("# Removed (no particle on the kept side; the mirror twin of each stays): {}.\n", r.join(", ")));
    }
    if !moved.is_empty() {
        h.push_str(&format!("# Probes moved: {}.\n", moved.join(", ")));
    }
    h.push_str("# The original file's text follows, edited.\n\n");
    h
}

/// `sphsolid reduce`: reads and validates `scene_path`, reduces it by `planes` (axis names;
/// default every reducible plane) and writes `out`, refusing an existing `out` unless `force`.
/// Nothing is written on an error.
pub fn write(scene_path: &Path, out: &Path, planes: Option<&str>, force: bool) -> Result<Reduced> {
    let text = std::fs::read_to_string(scene_path).map_err(|e| Error::io(scene_path, e))?;
    let scene = crate::scene::parse(&text, scene_path)?;
    let detections = super::detect(&scene);
    let chosen = choose(&detections, planes)?;
    if out.exists() && !force {
        return Err(refuse("-o", format!("{} exists; choose another file or pass --force to replace it", out.display())));
    }
    if out.canonicalize().ok().is_some_and(|o| scene_path.canonicalize().ok() == Some(o)) {
        return Err(refuse("-o", format!("{} is the scene file itself; the reduced scene must go to another file", out.display())));
    }
    let reduced = reduce(&text, &scene, &chosen, out)?;
    crate::output::atomic::write_replace(out, |w| std::io::Write::write_all(w, reduced.text.as_bytes()))?;
    Ok(reduced)
}
