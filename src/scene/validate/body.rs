//! `[[bodies]]`: the material, the spacing, the initial velocity and the shape of each body,
//! and whether its lattice represents the shape.

use super::format::{num, quoted_list};
use super::{Checker, AXES, MAX_VOLUME_ERROR};
use crate::error::Result;
use crate::scene::schema::{self, ShapeFile};
use crate::scene::{geometry, read, Body, InitialVelocity, Shape};
use std::collections::HashMap;

impl Checker<'_> {
    /// `materials` and `earlier` map the names of the materials and of the bodies before this
    /// one to their indices.
    pub(super) fn body(
        &self,
        i: usize,
        b: &schema::BodyFile,
        material_names: &[String],
        materials: &HashMap<&str, usize>,
        earlier: &HashMap<&str, usize>,
    ) -> Result<Body> {
        let at = format!("bodies[{i}]");
        if b.name.trim().is_empty() {
            return Err(self.err(format!("{at}.name"), "must not be empty"));
        }
        if let Some(j) = earlier.get(b.name.as_str()) {
            return Err(
                self.err(format!("{at}.name"), format!("duplicate body name \"{}\" (also bodies[{j}]); body names must be unique", b.name))
            );
        }
        let material = materials.get(b.material.as_str()).copied().ok_or_else(|| {
            let known: Vec<&str> = material_names.iter().map(String::as_str).collect();
            self.err(
                format!("{at}.material"),
                format!(
                    "no material named \"{}\"; known materials: {}",
                    b.material,
                    if known.is_empty() { "(none)".to_string() } else { quoted_list(&known) }
                ),
            )
        })?;
        let spacing = self.positive(&format!("{at}.spacing"), b.spacing)?;
        let shape = self.shape(&at, &b.shape, spacing)?;
        let initial_velocity = match (&b.velocity, &b.initial_velocity) {
            (Some(_), Some(_)) => {
                return Err(
                    self.err(format!("{at}.initial_velocity"), "give either `velocity` (uniform) or an [initial_velocity] table, not both")
                )
            }
            (Some(v), None) => InitialVelocity::Uniform(self.physical(&format!("{at}.velocity"), v)?),
            (None, None) => InitialVelocity::Uniform([0.0; 3]),
            (None, Some(iv)) => {
                let f = format!("{at}.initial_velocity");
                if b.rigid {
                    return Err(self.err(&f, "a rigid body moves with a uniform prescribed `velocity`; [initial_velocity] is not allowed"));
                }
                let schema::InitialVelocityKind::CantileverMode = iv.kind;
                let why = "type = \"cantilever_mode\" needs amplitude, clamp_x and length";
                let amplitude = self.finite(&format!("{f}.amplitude"), self.required(&format!("{f}.amplitude"), iv.amplitude, why)?)?;
                let clamp_x = self.finite(&format!("{f}.clamp_x"), self.required(&format!("{f}.clamp_x"), iv.clamp_x, why)?)?;
                let length = self.positive(&format!("{f}.length"), self.required(&format!("{f}.length"), iv.length, why)?)?;
                InitialVelocity::CantileverMode { amplitude, clamp_x, length }
            }
        };
        let refine = self.refine(&at, b, &shape, spacing)?;
        Ok(Body { name: b.name.clone(), material, spacing, shape, rigid: b.rigid, initial_velocity, refine })
    }

    /// The shape of the body at `at` (`bodies[1]`): its table read by its type, then the keys
    /// that depend on the dimension, the ranges and the lattice.
    fn shape(&self, at: &str, table: &schema::ShapeTable, spacing: f64) -> Result<Shape> {
        let file = read::shape(table, at, self.text, self.file)?;
        let at = format!("{at}.shape");
        let is3 = self.dim == 3;
        let f = |k: &str| format!("{at}.{k}");
        // Keys the type takes in this dimension (a 2D cylinder or tube lies in the x-y plane).
        let kind = file.kind().name();
        let allowed: &[&str] = match (kind, is3) {
            ("box", _) => &["type", "min", "max"],
            ("cylinder", true) => &["type", "centre", "axis", "radius", "length"],
            ("cylinder", false) => &["type", "centre", "radius"],
            ("tube", true) => &["type", "centre", "axis", "inner_radius", "outer_radius", "length", "keep_positive"],
            ("tube", false) => &["type", "centre", "inner_radius", "outer_radius", "keep_positive"],
            ("shell", _) => &["type", "centre", "inner_radius", "outer_radius", "keep_positive"],
            _ => &["type", "centre", "radius"],
        };
        let required: Vec<&str> = allowed[1..].iter().copied().filter(|&k| k != "keep_positive").collect();
        let why = format!("type = \"{kind}\" needs {}", required.join(", "));
        let (axis, length) = match &file {
            ShapeFile::Cylinder(c) => (c.axis, c.length),
            ShapeFile::Tube(t) => (t.axis, t.length),
            ShapeFile::Box(_) | ShapeFile::Sphere(_) | ShapeFile::Shell(_) => (None, None),
        };
        if !is3 {
            let given = [("axis", axis.is_some()), ("length", length.is_some())];
            if let Some((k, _)) = given.into_iter().find(|(_, g)| *g) {
                return Err(self.err(
                    f(k),
                    format!(
                        "not used by type = \"{kind}\" in 2D (in 2D a {kind} is a {} in the x-y plane); allowed keys: {}",
                        if kind == "tube" { "ring" } else { "disc" },
                        allowed.join(", ")
                    ),
                ));
            }
        }
        // Axis and length of a 3D cylinder or tube; (2, 0) in 2D.
        let axis_length = |axis: Option<schema::Axis>, length: Option<f64>| -> Result<(usize, f64)> {
            if !is3 {
                return Ok((2, 0.0));
            }
            let axis = self.axis(&f("axis"), self.required(&f("axis"), axis, &why)?)?;
            let length = self.positive(&f("length"), self.required(&f("length"), length, &why)?)?;
            self.whole(&f("length"), AXES[axis], length, spacing, "length")?;
            Ok((axis, length))
        };
        let shape = match &file {
            ShapeFile::Box(b) => {
                let min = self.point(&f("min"), &b.min)?;
                let max = self.point(&f("max"), &b.max)?;
                for k in 0..self.dim {
                    if max[k] <= min[k] {
                        return Err(
                            self.err(f("max"), format!("max[{k}] = {} must be > min[{k}] = {} (box min < max)", num(max[k]), num(min[k])))
                        );
                    }
                }
                for k in 0..self.dim {
                    self.whole(&f("max"), AXES[k], max[k] - min[k], spacing, "box side (max - min)")?;
                }
                Shape::Box { min, max }
            }
            ShapeFile::Cylinder(c) => {
                let centre = self.point(&f("centre"), &c.centre)?;
                let (axis, length) = axis_length(c.axis, c.length)?;
                let radius = self.positive(&f("radius"), c.radius)?;
                Shape::Cylinder { centre, axis, radius, length }
            }
            ShapeFile::Tube(t) => {
                let centre = self.point(&f("centre"), &t.centre)?;
                let (axis, length) = axis_length(t.axis, t.length)?;
                let inner = self.positive(&f("inner_radius"), t.inner_radius)?;
                let outer = self.positive(&f("outer_radius"), t.outer_radius)?;
                if inner >= outer {
                    return Err(
                        self.err(f("outer_radius"), format!("got {}; must be > inner_radius = {} (inner < outer)", num(outer), num(inner)))
                    );
                }
                let keep_positive = self.keep_positive(&f("keep_positive"), &t.keep_positive, is3.then_some(axis))?;
                Shape::Tube { centre, axis, inner_radius: inner, outer_radius: outer, length, keep_positive }
            }
            ShapeFile::Shell(t) => {
                let centre = self.point(&f("centre"), &t.centre)?;
                let inner = self.positive(&f("inner_radius"), t.inner_radius)?;
                let outer = self.positive(&f("outer_radius"), t.outer_radius)?;
                if inner >= outer {
                    return Err(
                        self.err(f("outer_radius"), format!("got {}; must be > inner_radius = {} (inner < outer)", num(outer), num(inner)))
                    );
                }
                let keep_positive = self.keep_positive(&f("keep_positive"), &t.keep_positive, None)?;
                Shape::Shell { centre, inner_radius: inner, outer_radius: outer, keep_positive }
            }
            ShapeFile::Sphere(s) => {
                let centre = self.point(&f("centre"), &s.centre)?;
                let radius = self.positive(&f("radius"), s.radius)?;
                Shape::Sphere { centre, radius }
            }
        };
        Ok(shape)
    }

    /// `keep_positive`: axes of this dimension, each once, never a tube's own axis (the cut is
    /// across the section).
    fn keep_positive(&self, field: &str, list: &Option<Vec<schema::Axis>>, tube_axis: Option<usize>) -> Result<[bool; 3]> {
        let mut keep = [false; 3];
        for (n, &a) in list.iter().flatten().enumerate() {
            let at = format!("{field}[{n}]");
            let k = self.axis(&at, a)?;
            if Some(k) == tube_axis {
                return Err(self.err(&at, format!("\"{}\" is the tube's axis; keep_positive cuts across the section only", AXES[k])));
            }
            if keep[k] {
                return Err(self.err(&at, format!("\"{}\" is listed twice", AXES[k])));
            }
            keep[k] = true;
        }
        Ok(keep)
    }

    /// A flat extent must be a whole number of spacings (the lattice's cells fill it exactly).
    fn whole(&self, field: &str, axis: &str, extent: f64, spacing: f64, what: &str) -> Result<usize> {
        geometry::whole_spacings(extent, spacing).map_err(|ratio| {
            self.err(
                field,
                format!(
                    "{what} along {axis} is {} m = {} spacings (spacing = {} m); it must be a whole number of spacings (within {:e})",
                    num(extent),
                    num(ratio),
                    num(spacing),
                    geometry::WHOLE_SPACINGS_TOLERANCE
                ),
            )
        })
    }

    /// A body must hold particles, and enough of them to represent its volume.
    /// `s`: each particle's lattice spacing.
    pub(super) fn resolution(&self, i: usize, b: &Body, p: &[[f64; 3]], s: &[f64]) -> Result<()> {
        let volume = geometry::estimated_count(&b.shape, b.spacing, self.dim);
        if p.is_empty() {
            return Err(self.err(
                format!("bodies[{i}].shape"),
                format!(
                    "body \"{}\" is empty: its shape holds no particle at spacing {} m (the shape is too small or thin for the spacing); use a smaller spacing or a larger shape",
                    b.name,
                    num(b.spacing)
                ),
            ));
        }
        // The lattice's volume in cells of the body's spacing (refined zones: Σ (dx_I/dx)^D, (27.3)).
        let cells = if b.refine.is_empty() { p.len() as f64 } else { s.iter().map(|s| (s / b.spacing).powi(self.dim as i32)).sum() };
        let error = (cells - volume).abs() / volume;
        if error > MAX_VOLUME_ERROR {
            return Err(self.err(
                format!("bodies[{i}].spacing"),
                format!(
                    "body \"{}\": {} particle(s) of {} m represent the shape's volume with a {:.0} % error (allowed {:.0} %): the shape is only a spacing or so across; use a smaller spacing",
                    b.name,
                    p.len(),
                    num(b.spacing),
                    100.0 * error,
                    100.0 * MAX_VOLUME_ERROR
                ),
            ));
        }
        Ok(())
    }
}
