//! Scene validation: the raw [`schema`] form into the typed [`Scene`], with every number checked
//! against its allowed range and every name resolved.
//!
//! Every error is an [`Error::Scene`] naming the file, the field as a dotted path
//! (`bodies[1].spacing`, `materials.aluminium.poisson_ratio`; array indices count from 0, so
//! the second `[[bodies]]` table is `bodies[1]`) and what is wrong, with the offending value
//! and the allowed range or names. The names of models are serde enums, refused by
//! [`super::read`] if unknown; the checks here are those serde cannot make: ranges, and rules
//! across fields and tables. Checks that need the particles (empty bodies, empty boundary
//! regions, overlapping bodies, probes and symmetry planes away from the model) fill the
//! shapes with [`geometry::fill`], exactly as the solver does.
//!
//! This file checks the top level, `[run]`, `[sph]` and `[contact]` and holds the shared
//! checks (`[stability]` in `stability.rs`); the other tables are checked in the submodules.

mod body;
mod boundary;
mod format;
mod limits;
mod material;
mod overlap;
mod placement;
mod refine;
mod resources;
mod stability;

pub(crate) use format::num;

use super::geometry;
use super::read;
use super::schema::{self, Axis, Kernel, SceneFile};
use super::{
    ArtificialStress, ArtificialViscosity, Body, Contact, ContactModel, DensityRate, Formulation, HourglassScaling, NonlocalPlasticity,
    PlaneMode, Probe, Reorder, RunControl, Scene, SphSettings, StressSmoothing, SymmetryPlane, UlHourglass, Wall,
};
use crate::error::{Error, Result};
use crate::kernel::KernelKind;
use crate::resources::{Budget, Estimate};
use format::{quoted_list, vec_str};
use std::collections::HashMap;
use std::path::Path;

/// Largest total number of particles a scene may ask for (a guard against a spacing typed in
/// the wrong unit, which would otherwise try to allocate without bound).
pub const MAX_PARTICLES: f64 = 1.0e8;

/// Longest scene name (bytes): it names the output folder, and file systems allow 255 bytes.
pub const MAX_NAME_BYTES: usize = 200;

/// Largest relative difference allowed between a body's lattice volume (count · dx^D) and its
/// shape's volume: a shape only a spacing or so across is represented too poorly to simulate.
pub const MAX_VOLUME_ERROR: f64 = 0.5;

/// Reads and validates a scene file. An unreadable file is an [`Error::Io`] naming the path.
pub fn load(path: &Path) -> Result<Scene> {
    load_checked(path, &Budget::unchecked()).map(|(s, _)| s)
}

/// As [`load`], with the scene's resource [`Estimate`]; a scene whose memory estimate exceeds
/// `budget` is refused before any particle is made (docs/theory.md §24).
pub fn load_checked(path: &Path, budget: &Budget) -> Result<(Scene, Estimate)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_bytes_checked(&bytes, path, budget)
}

/// Validates the bytes of a scene file: as [`parse`], after refusing text that is not UTF-8
/// with the byte offset, line and column of the first bad byte.
pub fn parse_bytes(bytes: &[u8], file: &Path) -> Result<Scene> {
    parse_bytes_checked(bytes, file, &Budget::unchecked()).map(|(s, _)| s)
}

fn parse_bytes_checked(bytes: &[u8], file: &Path, budget: &Budget) -> Result<(Scene, Estimate)> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_checked(text, file, budget),
        Err(e) => {
            let offset = e.valid_up_to();
            // The text before the bad byte is valid: count its lines and characters.
            let before = std::str::from_utf8(&bytes[..offset]).unwrap_or_default();
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            Err(Error::scene(
                file,
                "(file encoding)",
                format!(
                    "not UTF-8 text: byte {offset} (line {line}, column {column}) is 0x{:02x}, which cannot start or continue a UTF-8 character; a scene file must be UTF-8 (save it as UTF-8, or remove the character)",
                    bytes[offset]
                ),
            ))
        }
    }
}

/// Validates scene text; `file` is the name used in messages (and stored in [`Scene::file`]).
pub fn parse(text: &str, file: &Path) -> Result<Scene> {
    parse_checked(text, file, &Budget::unchecked()).map(|(s, _)| s)
}

/// As [`parse`], with the resource estimate and the memory check of [`load_checked`].
pub fn parse_checked(text: &str, file: &Path, budget: &Budget) -> Result<(Scene, Estimate)> {
    let raw = read::scene_file(text, file)?;
    Checker { file, text, dim: 2 }.scene(raw, budget)
}

const AXES: [&str; 3] = ["x", "y", "z"];

struct Checker<'a> {
    file: &'a Path,
    /// The scene text (for the line of a shape table).
    text: &'a str,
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

    /// Axis → index; "z" only in 3D.
    fn axis(&self, field: &str, axis: Axis) -> Result<usize> {
        let k = axis.index();
        if k < self.dim {
            Ok(k)
        } else {
            Err(self.err(field, format!("got \"{}\"; must be one of {}", AXES[k], quoted_list(&AXES[..self.dim]))))
        }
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

    fn scene(mut self, raw: SceneFile, budget: &Budget) -> Result<(Scene, Estimate)> {
        // Top level.
        let name = raw.name.trim();
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(self.err(
                "name",
                format!("got \"{}\"; must be a non-empty name usable as a folder (no '/' or '\\', not starting with '.')", raw.name),
            ));
        }
        if name.len() > MAX_NAME_BYTES {
            return Err(self.err(
                "name",
                format!("is {} bytes long; it names the output folder, so it may have at most {MAX_NAME_BYTES} bytes", name.len()),
            ));
        }
        if raw.dimension != 2 && raw.dimension != 3 {
            return Err(self.err("dimension", format!("got {}; must be 2 or 3", raw.dimension)));
        }
        self.dim = raw.dimension as usize;
        let plane: PlaneMode = match (raw.plane, self.dim) {
            (Some(_), 3) => return Err(self.err("plane", "applies to 2D scenes only; remove it (dimension = 3)")),
            (p, _) => p.unwrap_or(schema::DEFAULT_PLANE),
        };

        let run = self.run(&raw.run)?;
        self.snapshot_count(&run, raw.run.max_snapshots)?;
        let sph = self.sph(&raw.sph)?;
        let contact = self.contact(&raw.contact)?;
        let stability = self.stability(&raw.stability)?;

        // Materials, in file order.
        let mut material_names = Vec::new();
        let mut materials = Vec::new();
        for (mname, m) in &raw.materials {
            materials.push(self.material(mname, m)?);
            material_names.push(mname.clone());
        }
        if sph.nonlocal_plasticity.is_some() {
            self.nonlocal_plasticity_fits(&material_names, &materials, plane)?;
        }

        // Bodies and their particles.
        if raw.bodies.is_empty() {
            return Err(self.err("bodies", "the scene has no body; add at least one [[bodies]] table"));
        }
        // Names to indices, so that each look-up is O(1) however many bodies and materials.
        let material_index: HashMap<&str, usize> = material_names.iter().enumerate().map(|(i, m)| (m.as_str(), i)).collect();
        let mut bodies: Vec<Body> = Vec::new();
        let mut body_index: HashMap<&str, usize> = HashMap::new();
        for (i, b) in raw.bodies.iter().enumerate() {
            let body = self.body(i, b, &material_names, &material_index, &body_index)?;
            body_index.insert(&b.name, i);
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
            // Refined zones counted at their own spacings (docs/theory.md (24.1)).
            total += b.estimated_counts(self.dim).iter().map(|(_, n)| n).sum::<f64>();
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
        // Before the lattices are filled: a scene that would hang the solver is refused at once.
        self.neighbour_estimate(&bodies, &sph, raw.sph.max_neighbours)?;
        let neighbours = self.memory_estimate(&bodies, &sph, budget)?;
        // Each particle's lattice spacing beside its position (refined zones, docs/theory.md §27).
        let (particles, spacings): (Vec<Vec<[f64; 3]>>, Vec<Vec<f64>>) = bodies.iter().map(|b| b.lattice(self.dim)).unzip();
        for (i, ((b, p), s)) in bodies.iter().zip(&particles).zip(&spacings).enumerate() {
            self.resolution(i, b, p, s)?;
        }
        let boxes: Vec<_> = particles.iter().map(|p| geometry::points_bounding_box(p, self.dim)).collect();
        self.overlaps(&bodies, &particles, &spacings, &boxes)?;

        // Boundaries.
        let mut boundaries = Vec::new();
        for (i, bc) in raw.boundaries.iter().enumerate() {
            boundaries.push(self.boundary(i, bc, &bodies, &body_index, &particles, &boxes)?);
        }
        self.boundary_conflicts(&boundaries, &bodies, &particles)?;
        let elastic: Vec<_> = bodies.iter().map(|b| *materials[b.material].elastic()).collect();
        let sound_speed: Vec<f64> = elastic.iter().map(|e| e.sound_speed()).collect();
        let stable_step = self.fixed_time_step(&run, &bodies, &particles, &spacings, &boundaries, &sound_speed, &elastic)?;
        let count = particles.iter().map(Vec::len).sum();
        let estimate =
            self.output_estimate(&run, raw.run.max_output_bytes, &sph, count, neighbours, stable_step, raw.probes.len(), boundaries.len())?;

        // Symmetry planes.
        let mut symmetry: Vec<SymmetryPlane> = Vec::new();
        let mut plane_index: HashMap<(usize, u64), usize> = HashMap::new();
        for (i, s) in raw.symmetry.iter().enumerate() {
            let plane = self.symmetry(i, s, &bodies, &boxes, &sph)?;
            // The position as written (+0.0 for -0.0, so that the two are one plane).
            let key = (plane.axis, (plane.position + 0.0).to_bits());
            if let Some(&j) = plane_index.get(&key) {
                return Err(self.err(
                    format!("symmetry[{i}]"),
                    format!("the same plane {} = {} m as symmetry[{j}]", AXES[plane.axis], num(plane.position)),
                ));
            }
            plane_index.insert(key, i);
            symmetry.push(plane);
        }

        // Probes.
        let mut probes: Vec<Probe> = Vec::new();
        let mut probe_index: HashMap<&str, usize> = HashMap::new();
        for (i, p) in raw.probes.iter().enumerate() {
            let probe = self.probe(i, p, &bodies, &boxes, &probe_index)?;
            probe_index.insert(&p.name, i);
            probes.push(probe);
        }

        // Walls: a unit normal, µ ≥ 0, and no particle behind one at the start.
        let mut walls = Vec::new();
        for (i, w) in raw.walls.iter().enumerate() {
            let f = |k: &str| format!("walls[{i}].{k}");
            let point = self.point(&f("point"), &w.point)?;
            let mut normal = self.physical(&f("normal"), &w.normal)?;
            let len = normal.iter().map(|x| x * x).sum::<f64>().sqrt();
            if len <= 0.0 {
                return Err(self.err(f("normal"), "must not be zero"));
            }
            normal.iter_mut().for_each(|x| *x /= len);
            let friction = self.non_negative(&f("friction"), w.friction)?;
            for (b, pts) in bodies.iter().zip(&particles) {
                if let Some(p) =
                    pts.iter().find(|p| (0..self.dim).map(|k| (p[k] - point[k]) * normal[k]).sum::<f64>() < 0.5 * b.spacing * (1.0 - 1e-6))
                {
                    return Err(self.err(
                        f("point"),
                        format!("body \"{}\" has a particle at {} less than half a spacing in front of the wall (or behind it); move the wall or the body", b.name, format::point_str(p, self.dim)),
                    ));
                }
            }
            walls.push(Wall { point, normal, friction });
        }
        drop(particles);
        let scene = Scene {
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
            stability,
            walls,
        };
        Ok((scene, estimate))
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
        let kernel = match s.kernel {
            Kernel::CubicSpline => KernelKind::CubicSpline,
            Kernel::WendlandC2 => KernelKind::WendlandC2,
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
        let formulation = s.formulation;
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
        let reorder = s.reorder;
        if reorder == Reorder::Always && formulation == Formulation::TotalLagrangian {
            return Err(self.err("sph.reorder", "got \"always\"; the total-Lagrangian formulation keeps its reference neighbours by index and never re-sorts: use \"auto\" or \"off\" (both keep the set-up order there)"));
        }
        let total = formulation == Formulation::TotalLagrangian;
        if s.hourglass_scaling == HourglassScaling::Tangent && !total {
            return Err(self.err("sph.hourglass_scaling", "got \"tangent\"; the hourglass force exists only with formulation = \"total_lagrangian\": remove it or set the formulation"));
        }
        if s.density_rate == DensityRate::StrainRate && total {
            return Err(self.err("sph.density_rate", "got \"strain_rate\"; the total-Lagrangian formulation takes ρ = ρ₀/det F: use \"continuity\" (the default) or the updated-Lagrangian formulation"));
        }
        let stress_smoothing = match &s.stress_smoothing {
            Some(sm) => {
                if total {
                    return Err(self.err("sph.stress_smoothing", "acts on the updated-Lagrangian sums' odd-even modes; the total-Lagrangian formulation has hourglass control instead: remove it"));
                }
                let weight = self.interval("sph.stress_smoothing.weight", sm.weight, sm.weight > 0.0 && sm.weight <= 1.0, "(0, 1]")?;
                if sm.interval < 1 {
                    return Err(self.err("sph.stress_smoothing.interval", format!("got {}; must be >= 1 (steps)", sm.interval)));
                }
                Some(StressSmoothing { weight, interval: sm.interval as u64 })
            }
            None => None,
        };
        let ul_hourglass = match &s.ul_hourglass {
            Some(u) => {
                if total {
                    return Err(self.err("sph.ul_hourglass", "is the hourglass control of the updated-Lagrangian sums; the total-Lagrangian formulation has its own (`sph.hourglass_control`): remove it"));
                }
                if !s.gradient_correction {
                    return Err(self.err(
                        "sph.ul_hourglass",
                        "needs gradient_correction = true (F is integrated from the corrected velocity gradient)",
                    ));
                }
                let alpha = self.interval("sph.ul_hourglass.alpha", u.alpha, u.alpha > 0.0 && u.alpha <= 100.0, "(0, 100]")?;
                Some(UlHourglass { alpha, scaling: u.scaling })
            }
            None => None,
        };
        let nonlocal_plasticity = match &s.nonlocal_plasticity {
            Some(nl) => {
                if total {
                    return Err(self.err("sph.nonlocal_plasticity", "acts on the updated-Lagrangian stress update; the total-Lagrangian formulation has hourglass control instead: remove it"));
                }
                let weight = self.interval("sph.nonlocal_plasticity.weight", nl.weight, nl.weight > 0.0 && nl.weight <= 1.0, "(0, 1]")?;
                Some(NonlocalPlasticity { weight })
            }
            None => None,
        };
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
            hourglass_scaling: s.hourglass_scaling,
            density_rate: s.density_rate,
            stress_smoothing,
            ul_hourglass,
            graded_support: s.graded_support,
            nonlocal_plasticity,
        })
    }

    /// The non-local return (23.8)–(23.10) replaces the radial return's local multiplier: it needs
    /// that integrator, and neither a failure strain (26.1) nor the plane-stress solve (11.2),
    /// which iterate the local update.
    fn nonlocal_plasticity_fits(&self, names: &[String], materials: &[crate::material::Material], plane: PlaneMode) -> Result<()> {
        use crate::material::{Material, PlasticIntegrator};
        if self.dim == 2 && plane == PlaneMode::Stress {
            return Err(self.err("sph.nonlocal_plasticity", "cannot be combined with plane = \"stress\" (the plane-stress solve iterates the local return): remove it or use plane strain"));
        }
        for (name, m) in names.iter().zip(materials) {
            if let Material::VonMises(v) = m {
                if v.integrator != PlasticIntegrator::RadialReturn {
                    return Err(self.err(
                        format!("materials.{name}.plasticity.integrator"),
                        "must be \"radial-return\" with [sph.nonlocal_plasticity] (the non-local multiplier replaces the radial return's)",
                    ));
                }
                if v.failure_strain.is_finite() {
                    return Err(self.err(
                        format!("materials.{name}.plasticity.failure_strain"),
                        "cannot be combined with [sph.nonlocal_plasticity]: remove one of them",
                    ));
                }
            }
        }
        Ok(())
    }

    fn contact(&self, c: &schema::ContactFile) -> Result<Contact> {
        let stiffness = self.positive("contact.stiffness", c.stiffness)?;
        let friction = c.friction.map(|f| self.non_negative("contact.friction", f)).transpose()?;
        Ok(Contact { model: c.model, stiffness, friction })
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
}
