//! Scene validation: the raw [`schema`] form into the typed [`Scene`], with every number checked
//! against its allowed range and every name resolved.
//!
//! Every error is an [`Error::Scene`] naming the file, the field as a dotted path
//! (`bodies[1].spacing`, `materials.aluminium.poisson_ratio`; array indices count from 0, so
//! the second `[[bodies]]` table is `bodies[1]`) and what is wrong, with the offending value
//! and the allowed range or names. Checks that need the particles (empty bodies, empty
//! boundary regions, overlapping bodies, probes and symmetry planes away from the model) fill
//! the shapes with [`geometry::fill`], exactly as the solver does.

use super::geometry;
use super::schema::{self, SceneFile};
use super::{
    ArtificialStress, ArtificialViscosity, Body, Boundary, BoundaryKind, Contact, ContactModel, Formulation, InitialVelocity, PlaneMode,
    Probe, Ramp, Region, Reorder, RunControl, Scene, Shape, SphSettings, SymmetryPlane,
};
use crate::error::{Error, Result};
use crate::kernel::KernelKind;
use crate::material::{Elastic, Hardening, Material, PlasticIntegrator, VonMises};
use std::collections::HashMap;
use std::path::Path;

/// Largest total number of particles a scene may ask for (a guard against a spacing typed in
/// the wrong unit, which would otherwise try to allocate without bound).
pub const MAX_PARTICLES: f64 = 1.0e8;

/// Largest relative difference allowed between a body's lattice volume (count · dx^D) and its
/// shape's volume: a shape only a spacing or so across is represented too poorly to simulate.
pub const MAX_VOLUME_ERROR: f64 = 0.5;

/// Reads and validates a scene file. An unreadable file is an [`Error::Io`] naming the path.
pub fn load(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path)
}

/// Validates scene text; `file` is the name used in messages (and stored in [`Scene::file`]).
pub fn parse(text: &str, file: &Path) -> Result<Scene> {
    let raw = schema::from_str(text).map_err(|e| schema_error(file, e))?;
    Checker { file, dim: 2 }.scene(raw)
}

/// Turns a serde / TOML error into a user's message.
fn schema_error(file: &Path, e: schema::SchemaError) -> Error {
    let at = match e.location {
        Some((line, column)) => format!(" (line {line}, column {column})"),
        None => String::new(),
    };
    let flat = e.message.replace('\n', "; ");
    if e.syntax {
        return Error::scene(file, "(TOML syntax)", format!("not valid TOML{at}: {flat}"));
    }
    let field = if e.path.is_empty() { "(top level)".to_string() } else { e.path };
    let message = if flat.starts_with("missing field") {
        // The location is that of the table lacking the key (none for the top level).
        match e.location {
            Some((line, _)) if field.contains(['.', '[']) => {
                format!("required key is missing (in the table at line {line})")
            }
            _ => "required key is missing".to_string(),
        }
    } else if flat.starts_with("unknown field") {
        // serde: "unknown field `x`, expected one of `a`, `b`" / "expected `a` or `b`" /
        // "there are no fields".
        flat.replacen("unknown field", "unknown key", 1)
            .replacen(", expected one of ", "; allowed keys: ", 1)
            .replacen(", expected ", "; allowed keys: ", 1)
            .replacen(", there are no fields", "; this table takes no keys", 1)
            + &at
    } else {
        user_type_names(&flat) + &at
    };
    Error::scene(file, field, message)
}

/// serde's Rust-flavoured type names in TOML terms.
fn user_type_names(message: &str) -> String {
    let mut m = message
        .replace("expected i64", "expected an integer")
        .replace("expected f64", "expected a number")
        .replace("expected a sequence", "expected an array")
        .replace("expected a map", "expected a table")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
        .replace("floating point", "number");
    // "expected struct RunFile" → "expected a table"
    while let Some(i) = m.find("expected struct ") {
        let rest = &m[i + "expected struct ".len()..];
        let end = rest.find(|c: char| !c.is_alphanumeric()).unwrap_or(rest.len());
        m = format!("{}expected a table{}", &m[..i], &rest[end..]);
    }
    m
}

/// A number as a user writes it: plain in [1e-3, 1e6), else in exponent form.
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn vec_str(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", parts.join(", "))
}

/// A computed number (a lattice coordinate, a distance) to 7 significant digits, so round-off
/// does not show (0.006500000000000001 → 0.0065).
fn short(x: f64) -> String {
    if !x.is_finite() {
        return num(x);
    }
    num(format!("{x:.6e}").parse().unwrap_or(x))
}

fn point_str(p: &[f64; 3], dim: usize) -> String {
    let parts: Vec<String> = p[..dim].iter().map(|&x| short(x)).collect();
    format!("[{}]", parts.join(", "))
}

fn quoted_list(names: &[&str]) -> String {
    names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
}

use schema::key_segment as key;

const AXES: [&str; 3] = ["x", "y", "z"];

struct Checker<'a> {
    file: &'a Path,
    dim: usize,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> Error {
        Error::scene(self.file, field, message)
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("got {}; must be a finite number", num(v))))
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("got {}; must be > 0", num(v))))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64> {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("got {}; must be >= 0", num(v))))
        }
    }

    /// `v` in the interval written `interval` (e.g. "(0, 1]"), given as a predicate.
    fn interval(&self, field: &str, v: f64, ok: bool, interval: &str) -> Result<f64> {
        if ok && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("got {}; must be in {interval}", num(v))))
        }
    }

    /// Index of `value` in `allowed` (plus `aliases`: (alias, index)).
    fn one_of(&self, field: &str, value: &str, allowed: &[&str], aliases: &[(&str, usize)]) -> Result<usize> {
        if let Some(i) = allowed.iter().position(|a| *a == value) {
            return Ok(i);
        }
        if let Some((_, i)) = aliases.iter().find(|(a, _)| *a == value) {
            return Ok(*i);
        }
        Err(self.err(field, format!("got \"{value}\"; must be one of {}", quoted_list(allowed))))
    }

    fn required<T: Copy>(&self, field: &str, v: Option<T>, why: &str) -> Result<T> {
        v.ok_or_else(|| self.err(field, format!("required key is missing ({why})")))
    }

    fn required_ref<'v, T>(&self, field: &str, v: &'v Option<T>, why: &str) -> Result<&'v T> {
        v.as_ref().ok_or_else(|| self.err(field, format!("required key is missing ({why})")))
    }

    fn not_allowed<T>(&self, field: &str, v: &Option<T>, why: &str) -> Result<()> {
        match v {
            Some(_) => Err(self.err(field, format!("not allowed here: {why}"))),
            None => Ok(()),
        }
    }

    /// Axis name → index; "z" only in 3D.
    fn axis(&self, field: &str, value: &str) -> Result<usize> {
        self.one_of(field, value, &AXES[..self.dim], &[])
    }

    /// A position-like vector: 2D takes 2 components (a third, if given, is ignored), 3D
    /// exactly 3; every component finite.
    fn point(&self, field: &str, v: &[f64]) -> Result<[f64; 3]> {
        self.vector(field, v, false)
    }

    /// A physical vector (velocity, traction): as [`Self::point`], but in 2D a third
    /// component, if given, must be 0 (it cannot act).
    fn physical(&self, field: &str, v: &[f64]) -> Result<[f64; 3]> {
        self.vector(field, v, true)
    }

    fn vector(&self, field: &str, v: &[f64], physical: bool) -> Result<[f64; 3]> {
        let ok_len = if self.dim == 2 { v.len() == 2 || v.len() == 3 } else { v.len() == 3 };
        if !ok_len {
            let want = if self.dim == 2 { "2 components (or 3 with the third ignored)" } else { "3 components" };
            return Err(self.err(field, format!("got {} with {} components; a {}D scene needs {want}", vec_str(v), v.len(), self.dim)));
        }
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(self.err(field, format!("component {k} is {}; must be a finite number", num(v[k]))));
        }
        if physical && self.dim == 2 && v.len() == 3 && v[2] != 0.0 {
            return Err(self.err(field, format!("got {}: the z component of a 2D scene must be 0 (or omitted)", vec_str(v))));
        }
        let mut out = [0.0; 3];
        out[..self.dim].copy_from_slice(&v[..self.dim]);
        Ok(out)
    }

    fn scene(mut self, raw: SceneFile) -> Result<Scene> {
        // Top level.
        let name = raw.name.trim();
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(self.err(
                "name",
                format!("got \"{}\"; must be a non-empty name usable as a folder (no '/' or '\\', not starting with '.')", raw.name),
            ));
        }
        if raw.dimension != 2 && raw.dimension != 3 {
            return Err(self.err("dimension", format!("got {}; must be 2 or 3", raw.dimension)));
        }
        self.dim = raw.dimension as usize;
        let plane = match (&raw.plane, self.dim) {
            (Some(_), 3) => return Err(self.err("plane", "applies to 2D scenes only; remove it (dimension = 3)")),
            (p, _) => {
                let p = p.as_deref().unwrap_or(schema::DEFAULT_PLANE);
                match self.one_of("plane", p, &["strain", "stress"], &[])? {
                    0 => PlaneMode::Strain,
                    _ => PlaneMode::Stress,
                }
            }
        };

        let run = self.run(&raw.run)?;
        let sph = self.sph(&raw.sph)?;
        let contact = self.contact(&raw.contact)?;

        // Materials, in file order.
        let mut material_names = Vec::new();
        let mut materials = Vec::new();
        for (mname, m) in &raw.materials.0 {
            materials.push(self.material(mname, m)?);
            material_names.push(mname.clone());
        }

        // Bodies and their particles.
        if raw.bodies.is_empty() {
            return Err(self.err("bodies", "the scene has no body; add at least one [[bodies]] table"));
        }
        let mut bodies: Vec<Body> = Vec::new();
        for (i, b) in raw.bodies.iter().enumerate() {
            let body = self.body(i, b, &material_names, &bodies)?;
            bodies.push(body);
        }
        if sph.formulation == Formulation::TotalLagrangian {
            if let Some(i) = bodies.iter().position(|b| b.rigid) {
                return Err(self.err(
                    format!("bodies[{i}].rigid"),
                    "a rigid body acts only through contact, which the total-Lagrangian formulation does not have; use formulation = \"updated_lagrangian\"",
                ));
            }
            if bodies.len() > 1 && contact.model != ContactModel::None {
                return Err(self.err(
                    "contact.model",
                    "must be \"none\" with formulation = \"total_lagrangian\" (its reference neighbours never change, so bodies cannot meet); use formulation = \"updated_lagrangian\" for contact",
                ));
            }
        }
        let mut total = 0.0;
        for (i, b) in bodies.iter().enumerate() {
            total += geometry::estimated_count(&b.shape, b.spacing, self.dim);
            if total > MAX_PARTICLES {
                return Err(self.err(
                    format!("bodies[{i}].spacing"),
                    format!(
                        "spacing {} m would make about {:.3e} particles in the scene, more than the limit {:.0e}; check the spacing's unit (m)",
                        num(b.spacing),
                        total,
                        MAX_PARTICLES
                    ),
                ));
            }
        }
        let particles: Vec<Vec<[f64; 3]>> = bodies.iter().map(|b| geometry::fill(&b.shape, b.spacing, self.dim)).collect();
        for (i, (b, p)) in bodies.iter().zip(&particles).enumerate() {
            self.resolution(i, b, p)?;
        }
        self.overlaps(&bodies, &particles)?;

        // Boundaries.
        let mut boundaries = Vec::new();
        for (i, bc) in raw.boundaries.iter().enumerate() {
            boundaries.push(self.boundary(i, bc, &bodies, &particles)?);
        }
        self.boundary_conflicts(&boundaries, &bodies, &particles)?;

        // Symmetry planes.
        let mut symmetry: Vec<SymmetryPlane> = Vec::new();
        for (i, s) in raw.symmetry.iter().enumerate() {
            let plane = self.symmetry(i, s, &bodies, &particles, &sph)?;
            if let Some(j) = symmetry.iter().position(|o| *o == plane) {
                return Err(self.err(
                    format!("symmetry[{i}]"),
                    format!("the same plane {} = {} m as symmetry[{j}]", AXES[plane.axis], num(plane.position)),
                ));
            }
            symmetry.push(plane);
        }

        // Probes.
        let mut probes: Vec<Probe> = Vec::new();
        for (i, p) in raw.probes.iter().enumerate() {
            let probe = self.probe(i, p, &bodies, &particles, &probes)?;
            probes.push(probe);
        }

        Ok(Scene {
            file: self.file.to_path_buf(),
            name: name.to_string(),
            dimension: self.dim,
            plane,
            run,
            sph,
            contact,
            material_names,
            materials,
            bodies,
            boundaries,
            symmetry,
            probes,
        })
    }

    fn run(&self, r: &schema::RunFile) -> Result<RunControl> {
        let end_time = self.positive("run.end_time", r.end_time)?;
        let output_interval = self.positive("run.output_interval", r.output_interval)?;
        let cfl = self.interval("run.cfl", r.cfl, r.cfl > 0.0 && r.cfl <= 1.0, "(0, 1]")?;
        let dt = match r.dt {
            Some(dt) => Some(self.positive("run.dt", dt)?),
            None => None,
        };
        let damping = self.non_negative("run.damping", r.damping)?;
        if r.max_steps < 1 {
            return Err(self.err("run.max_steps", format!("got {}; must be >= 1", r.max_steps)));
        }
        Ok(RunControl {
            end_time,
            output_interval,
            cfl,
            dt,
            allow_unstable_dt: r.allow_unstable_dt,
            damping,
            max_steps: r.max_steps as u64,
        })
    }

    fn sph(&self, s: &schema::SphFile) -> Result<SphSettings> {
        let kernel = match self.one_of("sph.kernel", &s.kernel, &["cubic_spline", "wendland_c2"], &[])? {
            0 => KernelKind::CubicSpline,
            _ => KernelKind::WendlandC2,
        };
        let q = s.support_ratio;
        let support_ratio = self.interval("sph.support_ratio", q, (1.2..=4.0).contains(&q), "[1.2, 4]")?;
        let skin = self.interval("sph.skin", s.skin, (0.0..=1.0).contains(&s.skin), "[0, 1]")?;
        let artificial_viscosity = match &s.artificial_viscosity {
            Some(av) => Some(ArtificialViscosity {
                alpha: self.non_negative("sph.artificial_viscosity.alpha", av.alpha)?,
                beta: self.non_negative("sph.artificial_viscosity.beta", av.beta)?,
            }),
            None => None,
        };
        let artificial_stress = match &s.artificial_stress {
            Some(a) => Some(ArtificialStress {
                epsilon: self.interval("sph.artificial_stress.epsilon", a.epsilon, (0.0..=1.0).contains(&a.epsilon), "[0, 1]")?,
                exponent: self.positive("sph.artificial_stress.exponent", a.exponent)?,
            }),
            None => None,
        };
        let formulation = match self.one_of("sph.formulation", &s.formulation, &["updated_lagrangian", "total_lagrangian"], &[])? {
            0 => Formulation::UpdatedLagrangian,
            _ => Formulation::TotalLagrangian,
        };
        let hg = s.hourglass_control;
        let hourglass_control = self.interval("sph.hourglass_control", hg, (0.0..=100.0).contains(&hg), "[0, 100]")?;
        if formulation == Formulation::TotalLagrangian {
            if !s.gradient_correction {
                return Err(self.err("sph.gradient_correction", "must be true with formulation = \"total_lagrangian\" (the deformation gradient needs the corrected reference gradient)"));
            }
            if artificial_stress.is_some() {
                return Err(self.err(
                    "sph.artificial_stress",
                    "is for the tensile instability of the updated-Lagrangian sums; the total-Lagrangian formulation has none: remove it",
                ));
            }
        } else if hourglass_control != 0.0 {
            return Err(self.err(
                "sph.hourglass_control",
                format!(
                    "got {}; hourglass control acts only with formulation = \"total_lagrangian\": remove it or set the formulation",
                    num(hg)
                ),
            ));
        }
        let reorder = match self.one_of("sph.reorder", &s.reorder, &["auto", "off", "always"], &[])? {
            0 => Reorder::Auto,
            1 => Reorder::Off,
            _ => Reorder::Always,
        };
        if reorder == Reorder::Always && formulation == Formulation::TotalLagrangian {
            return Err(self.err("sph.reorder", "got \"always\"; the total-Lagrangian formulation keeps its reference neighbours by index and never re-sorts: use \"auto\" or \"off\" (both keep the set-up order there)"));
        }
        Ok(SphSettings {
            kernel,
            support_ratio,
            gradient_correction: s.gradient_correction,
            skin,
            artificial_viscosity,
            artificial_stress,
            formulation,
            hourglass_control,
            reorder,
        })
    }

    fn contact(&self, c: &schema::ContactFile) -> Result<Contact> {
        let model = match self.one_of("contact.model", &c.model, &["penalty", "sph", "none"], &[])? {
            0 => ContactModel::Penalty,
            1 => ContactModel::Sph,
            _ => ContactModel::None,
        };
        let stiffness = self.positive("contact.stiffness", c.stiffness)?;
        Ok(Contact { model, stiffness })
    }

    fn material(&self, name: &str, m: &schema::MaterialFile) -> Result<Material> {
        let at = format!("materials.{}", key(name));
        let elastic = Elastic {
            density: self.positive(&format!("{at}.density"), m.density)?,
            youngs_modulus: self.positive(&format!("{at}.youngs_modulus"), m.youngs_modulus)?,
            poisson_ratio: self.interval(
                &format!("{at}.poisson_ratio"),
                m.poisson_ratio,
                m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5,
                "(-1, 0.5)",
            )?,
        };
        let Some(p) = &m.plasticity else {
            return Ok(Material::Elastic(elastic));
        };
        let at = format!("{at}.plasticity");
        let yield_stress = self.positive(&format!("{at}.yield_stress"), p.yield_stress)?;
        let f_c = format!("{at}.hardening_c");
        let f_n = format!("{at}.hardening_n");
        let f_h = format!("{at}.hardening_modulus");
        let hardening = match self.one_of(&format!("{at}.hardening"), &p.hardening, &["power", "linear", "perfect"], &[])? {
            0 => {
                let why = "hardening = \"power\" needs hardening_c and hardening_n";
                let c = self.positive(&f_c, self.required(&f_c, p.hardening_c, why)?)?;
                let n = self.required(&f_n, p.hardening_n, why)?;
                if !(n >= 1.0 && n.is_finite()) {
                    return Err(self.err(&f_n, format!("got {}; must be >= 1", num(n))));
                }
                self.not_allowed(&f_h, &p.hardening_modulus, "hardening_modulus belongs to hardening = \"linear\"")?;
                Hardening::Power { c, n }
            }
            1 => {
                let h = self.required(&f_h, p.hardening_modulus, "hardening = \"linear\" needs hardening_modulus")?;
                if !(h >= 0.0 && h.is_finite()) {
                    return Err(self.err(&f_h, format!("got {}; must be >= 0 (softening is not supported)", num(h))));
                }
                let why = "hardening_c and hardening_n belong to hardening = \"power\"";
                self.not_allowed(&f_c, &p.hardening_c, why)?;
                self.not_allowed(&f_n, &p.hardening_n, why)?;
                Hardening::Linear { modulus: h }
            }
            _ => {
                let why = "hardening = \"perfect\" takes no hardening parameters";
                self.not_allowed(&f_c, &p.hardening_c, why)?;
                self.not_allowed(&f_n, &p.hardening_n, why)?;
                self.not_allowed(&f_h, &p.hardening_modulus, why)?;
                Hardening::Perfect
            }
        };
        let integrator = p.integrator.as_deref().unwrap_or(schema::DEFAULT_INTEGRATOR);
        let integrator = match self.one_of(
            &format!("{at}.integrator"),
            integrator,
            &["radial-return", "dp-matrix"],
            &[("radial_return", 0), ("dp_matrix", 1)],
        )? {
            0 => PlasticIntegrator::RadialReturn,
            _ => PlasticIntegrator::DpMatrix,
        };
        Ok(Material::VonMises(VonMises { elastic, yield_stress, hardening, integrator }))
    }

    fn body(&self, i: usize, b: &schema::BodyFile, material_names: &[String], earlier: &[Body]) -> Result<Body> {
        let at = format!("bodies[{i}]");
        if b.name.trim().is_empty() {
            return Err(self.err(format!("{at}.name"), "must not be empty"));
        }
        if let Some(j) = earlier.iter().position(|o| o.name == b.name) {
            return Err(
                self.err(format!("{at}.name"), format!("duplicate body name \"{}\" (also bodies[{j}]); body names must be unique", b.name))
            );
        }
        let material = material_names.iter().position(|m| *m == b.material).ok_or_else(|| {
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
        let shape = self.shape(&format!("{at}.shape"), &b.shape, spacing)?;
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
                self.one_of(&format!("{f}.type"), &iv.kind, &["cantilever_mode"], &[])?;
                let why = "type = \"cantilever_mode\" needs amplitude, clamp_x and length";
                let amplitude = self.finite(&format!("{f}.amplitude"), self.required(&format!("{f}.amplitude"), iv.amplitude, why)?)?;
                let clamp_x = self.finite(&format!("{f}.clamp_x"), self.required(&format!("{f}.clamp_x"), iv.clamp_x, why)?)?;
                let length = self.positive(&format!("{f}.length"), self.required(&format!("{f}.length"), iv.length, why)?)?;
                InitialVelocity::CantileverMode { amplitude, clamp_x, length }
            }
        };
        Ok(Body { name: b.name.clone(), material, spacing, shape, rigid: b.rigid, initial_velocity })
    }

    fn shape(&self, at: &str, s: &schema::ShapeFile, spacing: f64) -> Result<Shape> {
        const TYPES: [&str; 4] = ["box", "cylinder", "tube", "sphere"];
        let t = self.one_of(&format!("{at}.type"), &s.kind, &TYPES, &[])?;
        let kind = TYPES[t];
        let is3 = self.dim == 3;
        // Keys each type takes (in this dimension).
        let allowed: &[&str] = match (kind, is3) {
            ("box", _) => &["type", "min", "max"],
            ("cylinder", true) => &["type", "centre", "axis", "radius", "length"],
            ("cylinder", false) => &["type", "centre", "radius"],
            ("tube", true) => &["type", "centre", "axis", "inner_radius", "outer_radius", "length"],
            ("tube", false) => &["type", "centre", "inner_radius", "outer_radius"],
            _ => &["type", "centre", "radius"],
        };
        let present: [(&str, bool); 8] = [
            ("min", s.min.is_some()),
            ("max", s.max.is_some()),
            ("centre", s.centre.is_some()),
            ("axis", s.axis.is_some()),
            ("radius", s.radius.is_some()),
            ("inner_radius", s.inner_radius.is_some()),
            ("outer_radius", s.outer_radius.is_some()),
            ("length", s.length.is_some()),
        ];
        for (k, given) in present {
            if given && !allowed.contains(&k) {
                let note = if !is3 && (k == "axis" || k == "length") && (kind == "cylinder" || kind == "tube") {
                    format!(" (in 2D a {kind} is a {} in the x-y plane)", if kind == "tube" { "ring" } else { "disc" })
                } else {
                    String::new()
                };
                return Err(self.err(
                    format!("{at}.{k}"),
                    format!("not used by type = \"{kind}\" in {}D{note}; allowed keys: {}", self.dim, allowed.join(", ")),
                ));
            }
        }
        let why = format!("type = \"{kind}\" needs {}", allowed[1..].join(", "));
        let f = |k: &str| format!("{at}.{k}");
        let shape = match kind {
            "box" => {
                let min = self.point(&f("min"), self.required_ref(&f("min"), &s.min, &why)?)?;
                let max = self.point(&f("max"), self.required_ref(&f("max"), &s.max, &why)?)?;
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
            "cylinder" | "tube" | "sphere" => {
                let centre = self.point(&f("centre"), self.required_ref(&f("centre"), &s.centre, &why)?)?;
                let (axis, length) = if is3 && kind != "sphere" {
                    let axis = self.axis(&f("axis"), self.required_ref(&f("axis"), &s.axis, &why)?)?;
                    let length = self.positive(&f("length"), self.required(&f("length"), s.length, &why)?)?;
                    self.whole(&f("length"), AXES[axis], length, spacing, "length")?;
                    (axis, length)
                } else {
                    (2, 0.0)
                };
                if kind == "tube" {
                    let inner = self.positive(&f("inner_radius"), self.required(&f("inner_radius"), s.inner_radius, &why)?)?;
                    let outer = self.positive(&f("outer_radius"), self.required(&f("outer_radius"), s.outer_radius, &why)?)?;
                    if inner >= outer {
                        return Err(self.err(
                            f("outer_radius"),
                            format!("got {}; must be > inner_radius = {} (inner < outer)", num(outer), num(inner)),
                        ));
                    }
                    Shape::Tube { centre, axis, inner_radius: inner, outer_radius: outer, length }
                } else {
                    let radius = self.positive(&f("radius"), self.required(&f("radius"), s.radius, &why)?)?;
                    if kind == "sphere" {
                        Shape::Sphere { centre, radius }
                    } else {
                        Shape::Cylinder { centre, axis, radius, length }
                    }
                }
            }
            _ => unreachable!(),
        };
        Ok(shape)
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
    fn resolution(&self, i: usize, b: &Body, p: &[[f64; 3]]) -> Result<()> {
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
        let error = (p.len() as f64 - volume).abs() / volume;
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

    /// Bodies may touch but not overlap (rigid bodies may overlap each other, not deformable
    /// ones). Two particles of different bodies overlap if they are closer than half the smaller
    /// spacing, or — for different spacings, where that alone could miss a fine body buried in a
    /// coarse one — if the finer particle lies inside the coarser particle's cell shrunk by the
    /// finer half-spacing (|Δx_k| < ½(dx_coarse − dx_fine) on every axis). Face-to-face contact
    /// (|Δx| = ½(dx_a + dx_b) along the normal) is not an overlap. A hash grid keeps this O(N).
    fn overlaps(&self, bodies: &[Body], particles: &[Vec<[f64; 3]>]) -> Result<()> {
        let boxes: Vec<_> = particles.iter().map(|p| geometry::points_bounding_box(p, self.dim)).collect();
        for a in 0..bodies.len() {
            for b in a + 1..bodies.len() {
                if bodies[a].rigid && bodies[b].rigid {
                    continue;
                }
                let (fine, coarse) = {
                    let (sa, sb) = (bodies[a].spacing, bodies[b].spacing);
                    (sa.min(sb), sa.max(sb))
                };
                let distance_limit = 0.5 * fine;
                let cell_limit = 0.5 * (coarse - fine);
                let reach = distance_limit.max(cell_limit);
                let (lo_a, hi_a) = boxes[a];
                let (lo_b, hi_b) = boxes[b];
                if (0..self.dim).any(|k| lo_a[k] > hi_b[k] + reach || lo_b[k] > hi_a[k] + reach) {
                    continue;
                }
                // Grid the larger body, query with the smaller.
                let (big, small) = if particles[a].len() >= particles[b].len() { (a, b) } else { (b, a) };
                let cell = reach;
                let dim = self.dim;
                let idx = |p: &[f64; 3]| -> [i64; 3] {
                    let mut c = [0i64; 3];
                    for k in 0..dim {
                        c[k] = (p[k] / cell).floor() as i64;
                    }
                    c
                };
                let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
                for (n, p) in particles[big].iter().enumerate() {
                    grid.entry(idx(p)).or_default().push(n as u32);
                }
                let zr: i64 = if dim == 3 { 1 } else { 0 };
                let shrink = 1.0 - 1e-9;
                for q in &particles[small] {
                    let c = idx(q);
                    for dz in -zr..=zr {
                        for dy in -1..=1i64 {
                            for dx in -1..=1i64 {
                                let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                                    continue;
                                };
                                for &n in list {
                                    let p = &particles[big][n as usize];
                                    let d2: f64 = (0..dim).map(|k| (p[k] - q[k]).powi(2)).sum();
                                    let close = d2 < (distance_limit * shrink).powi(2);
                                    let buried = cell_limit > 0.0 && (0..dim).all(|k| (p[k] - q[k]).abs() < cell_limit * shrink);
                                    if close || buried {
                                        let (pa, pb) = if big == a { (p, q) } else { (q, p) };
                                        let why = if close {
                                            format!("less than half the smaller spacing ({} m)", num(distance_limit))
                                        } else {
                                            format!(
                                                "so the finer particle lies inside the coarser one's cell (spacings {} and {} m)",
                                                num(fine),
                                                num(coarse)
                                            )
                                        };
                                        return Err(self.err(
                                            format!("bodies[{b}].shape"),
                                            format!(
                                                "body \"{}\" overlaps body \"{}\" (bodies[{a}]): particles at {} and {} are {} m apart, {why}; move the shapes apart (touching is fine)",
                                                bodies[b].name,
                                                bodies[a].name,
                                                point_str(pb, dim),
                                                point_str(pa, dim),
                                                short(d2.sqrt()),
                                            ),
                                        ));
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn boundary(&self, i: usize, bc: &schema::BoundaryFile, bodies: &[Body], particles: &[Vec<[f64; 3]>]) -> Result<Boundary> {
        let at = format!("boundaries[{i}]");
        let f = |k: &str| format!("{at}.{k}");
        const TYPES: [&str; 3] = ["fixed", "velocity", "traction"];
        let t = self.one_of(&f("type"), &bc.kind, &TYPES, &[])?;
        let body = bodies.iter().position(|b| b.name == bc.body).ok_or_else(|| {
            let known: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
            self.err(f("body"), format!("no body named \"{}\"; known bodies: {}", bc.body, quoted_list(&known)))
        })?;
        if bodies[body].rigid {
            return Err(self.err(
                f("body"),
                format!(
                    "body \"{}\" is rigid: its motion is prescribed by its `velocity`; boundaries apply to deformable bodies only",
                    bc.body
                ),
            ));
        }
        let min = self.point(&f("region.min"), &bc.region.min)?;
        let max = self.point(&f("region.max"), &bc.region.max)?;
        for k in 0..self.dim {
            if max[k] <= min[k] {
                return Err(self
                    .err(f("region.max"), format!("max[{k}] = {} must be > min[{k}] = {} (region min < max)", num(max[k]), num(min[k]))));
            }
        }
        let region = Region { min, max };
        let kind = match TYPES[t] {
            "fixed" => {
                let why = "a \"fixed\" boundary holds the whole velocity at zero";
                self.not_allowed(&f("velocity"), &bc.velocity, why)?;
                self.not_allowed(&f("components"), &bc.components, why)?;
                self.not_allowed(&f("traction"), &bc.traction, why)?;
                self.not_allowed(&f("ramp"), &bc.ramp, why)?;
                BoundaryKind::Fixed
            }
            "velocity" => {
                self.not_allowed(&f("traction"), &bc.traction, "`traction` belongs to type = \"traction\"")?;
                let v = self.required_ref(&f("velocity"), &bc.velocity, "type = \"velocity\" needs velocity")?;
                let velocity = self.physical(&f("velocity"), v)?;
                let components = match &bc.components {
                    None => {
                        let mut c = [false; 3];
                        c[..self.dim].iter_mut().for_each(|x| *x = true);
                        c
                    }
                    Some(list) => {
                        if list.is_empty() {
                            return Err(self.err(
                                f("components"),
                                format!("is empty; list the prescribed components from {}", quoted_list(&AXES[..self.dim])),
                            ));
                        }
                        let mut c = [false; 3];
                        for (n, name) in list.iter().enumerate() {
                            let k = self.axis(&format!("{at}.components[{n}]"), name)?;
                            if c[k] {
                                return Err(self.err(format!("{at}.components[{n}]"), format!("\"{name}\" is listed twice")));
                            }
                            c[k] = true;
                        }
                        c
                    }
                };
                if let Some(k) = (0..self.dim).find(|&k| !components[k] && velocity[k] != 0.0) {
                    return Err(self.err(
                        f("velocity"),
                        format!(
                            "velocity[{k}] = {} but the {} component is not prescribed (components = [{}]); set it to 0 or add \"{}\" to `components`",
                            num(velocity[k]),
                            AXES[k],
                            quoted_list(&(0..3).filter(|&j| components[j]).map(|j| AXES[j]).collect::<Vec<_>>()),
                            AXES[k]
                        ),
                    ));
                }
                BoundaryKind::Velocity { velocity, components }
            }
            _ => {
                let why = "`velocity` and `components` belong to type = \"velocity\"";
                self.not_allowed(&f("velocity"), &bc.velocity, why)?;
                self.not_allowed(&f("components"), &bc.components, why)?;
                let tr = self.required_ref(&f("traction"), &bc.traction, "type = \"traction\" needs traction")?;
                BoundaryKind::Traction { traction: self.physical(&f("traction"), tr)? }
            }
        };
        let ramp = match &bc.ramp {
            None => Ramp::None,
            Some(r) => {
                let shape = self.one_of(&f("ramp.shape"), &r.shape, &["none", "linear", "smooth"], &[])?;
                if shape == 0 {
                    if let Some(d) = r.duration {
                        self.non_negative(&f("ramp.duration"), d)?;
                    }
                    Ramp::None
                } else {
                    let d = self.required(&f("ramp.duration"), r.duration, "a \"linear\" or \"smooth\" ramp needs its duration")?;
                    let duration = self.positive(&f("ramp.duration"), d)?;
                    if shape == 1 {
                        Ramp::Linear { duration }
                    } else {
                        Ramp::Smooth { duration }
                    }
                }
            }
        };
        let selected = geometry::select(&particles[body], &region, self.dim);
        if selected.is_empty() {
            let (lo, hi) = geometry::points_bounding_box(&particles[body], self.dim);
            return Err(self.err(
                f("region"),
                format!(
                    "selects no particle of body \"{}\" (region {} to {}; the body's particles span {} to {})",
                    bc.body,
                    point_str(&min, self.dim),
                    point_str(&max, self.dim),
                    point_str(&lo, self.dim),
                    point_str(&hi, self.dim)
                ),
            ));
        }
        Ok(Boundary { kind, body, region, ramp })
    }

    /// Two boundaries may not prescribe the same velocity component of the same particle
    /// (`fixed` prescribes every component).
    fn boundary_conflicts(&self, boundaries: &[Boundary], bodies: &[Body], particles: &[Vec<[f64; 3]>]) -> Result<()> {
        let mask = |b: &Boundary| -> [bool; 3] {
            match b.kind {
                BoundaryKind::Fixed => [true; 3],
                BoundaryKind::Velocity { components, .. } => components,
                BoundaryKind::Traction { .. } => [false; 3],
            }
        };
        for body in 0..bodies.len() {
            let mut owner: Vec<[Option<usize>; 3]> = Vec::new();
            for (i, bc) in boundaries.iter().enumerate().filter(|(_, b)| b.body == body) {
                let m = mask(bc);
                if !m.iter().any(|&x| x) {
                    continue;
                }
                if owner.is_empty() {
                    owner = vec![[None; 3]; particles[body].len()];
                }
                for n in geometry::select(&particles[body], &bc.region, self.dim) {
                    for k in 0..self.dim {
                        if !m[k] {
                            continue;
                        }
                        if let Some(j) = owner[n][k] {
                            return Err(self.err(
                                format!("boundaries[{i}].region"),
                                format!(
                                    "prescribes the {} velocity of the particle at {} of body \"{}\", which boundaries[{j}] prescribes already; make the regions disjoint (or select other components)",
                                    AXES[k],
                                    point_str(&particles[body][n], self.dim),
                                    bodies[body].name
                                ),
                            ));
                        }
                        owner[n][k] = Some(i);
                    }
                }
            }
        }
        Ok(())
    }

    fn symmetry(
        &self,
        i: usize,
        s: &schema::SymmetryFile,
        bodies: &[Body],
        particles: &[Vec<[f64; 3]>],
        sph: &SphSettings,
    ) -> Result<SymmetryPlane> {
        let at = format!("symmetry[{i}]");
        let axis = self.axis(&format!("{at}.axis"), &s.axis)?;
        let position = self.finite(&format!("{at}.position"), s.position)?;
        let a = AXES[axis];
        // The model must lie on one side of the plane (ghosts are its mirror image) …
        let mut side = 0.0f64;
        let mut nearest = f64::INFINITY;
        let mut reach = 0.0f64;
        for (b, p) in bodies.iter().zip(particles) {
            let tol = 1e-9 * b.spacing;
            let (lo, hi) = geometry::points_bounding_box(p, self.dim);
            let below = lo[axis] < position - tol;
            let above = hi[axis] > position + tol;
            let s_b = if above { 1.0 } else { -1.0 };
            if (below && above) || (side != 0.0 && s_b != side) {
                return Err(self.err(
                    format!("{at}.position"),
                    format!(
                        "the plane {a} = {} m cuts the model: body \"{}\" has particles at {a} from {} to {} m; a symmetry plane must bound the model, with every body on one side",
                        num(position),
                        b.name,
                        short(lo[axis]),
                        short(hi[axis])
                    ),
                ));
            }
            side = s_b;
            let d = if above { lo[axis] - position } else { position - hi[axis] };
            if d < nearest {
                nearest = d;
                reach = sph.support_ratio * b.spacing;
            }
        }
        // … and touch it: a plane beyond the kernel support of every particle does nothing.
        if nearest >= reach {
            return Err(self.err(
                format!("{at}.position"),
                format!(
                    "the plane {a} = {} m is {} m from the nearest particle, beyond the kernel support ({} m): it would have no effect; put it on a face of the model",
                    num(position),
                    short(nearest),
                    short(reach)
                ),
            ));
        }
        Ok(SymmetryPlane { axis, position })
    }

    fn probe(&self, i: usize, p: &schema::ProbeFile, bodies: &[Body], particles: &[Vec<[f64; 3]>], earlier: &[Probe]) -> Result<Probe> {
        let at = format!("probes[{i}]");
        if p.name.trim().is_empty() {
            return Err(self.err(format!("{at}.name"), "must not be empty"));
        }
        if let Some(j) = earlier.iter().position(|o| o.name == p.name) {
            return Err(self
                .err(format!("{at}.name"), format!("duplicate probe name \"{}\" (also probes[{j}]); probe names must be unique", p.name)));
        }
        let point = self.point(&format!("{at}.point"), &p.point)?;
        let inside = bodies.iter().zip(particles).any(|(b, ps)| {
            let (lo, hi) = geometry::points_bounding_box(ps, self.dim);
            (0..self.dim).all(|k| point[k] >= lo[k] - b.spacing && point[k] <= hi[k] + b.spacing)
        });
        if !inside {
            let boxes: Vec<String> = bodies
                .iter()
                .zip(particles)
                .map(|(b, ps)| {
                    let (lo, hi) = geometry::points_bounding_box(ps, self.dim);
                    format!("\"{}\" {} to {}", b.name, point_str(&lo, self.dim), point_str(&hi, self.dim))
                })
                .collect();
            return Err(self.err(
                format!("{at}.point"),
                format!(
                    "{} is outside every body (particle bounding boxes, with a margin of one spacing): {}",
                    point_str(&point, self.dim),
                    boxes.join("; ")
                ),
            ));
        }
        Ok(Probe { name: p.name.clone(), point })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_as_written() {
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(-1.0), "-1");
        assert_eq!(num(6.86e9), "6.86e9");
        assert_eq!(num(1e-5), "1e-5");
        assert_eq!(num(0.0), "0");
    }

    #[test]
    fn keys_are_quoted_when_needed() {
        assert_eq!(key("steel"), "steel");
        assert_eq!(key("mild steel"), "\"mild steel\"");
    }
}
