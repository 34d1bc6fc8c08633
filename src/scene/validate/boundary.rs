//! `[[boundaries]]`: the body, region, kind and ramp of each boundary condition, and that no
//! two of them prescribe the same velocity component of a particle.

use super::format::{num, point_str, quoted_list};
use super::overlap::BoundingBox;
use super::{Checker, AXES};
use crate::error::Result;
use crate::scene::schema::{self, BoundaryType, RampShape};
use crate::scene::{geometry, Body, Boundary, BoundaryKind, Ramp, Region, Within};
use std::collections::HashMap;

impl Checker<'_> {
    /// `body_index` maps body names to indices; `boxes` are the bodies' particle bounding boxes.
    pub(super) fn boundary(
        &self,
        i: usize,
        bc: &schema::BoundaryFile,
        bodies: &[Body],
        body_index: &HashMap<&str, usize>,
        particles: &[Vec<[f64; 3]>],
        boxes: &[BoundingBox],
    ) -> Result<Boundary> {
        let at = format!("boundaries[{i}]");
        let f = |k: &str| format!("{at}.{k}");
        let body = body_index.get(bc.body.as_str()).copied().ok_or_else(|| {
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
        let kind = match bc.kind {
            BoundaryType::Fixed => {
                let why = "a \"fixed\" boundary holds the whole velocity at zero";
                self.not_allowed(&f("velocity"), &bc.velocity, why)?;
                self.not_allowed(&f("components"), &bc.components, why)?;
                self.not_allowed(&f("traction"), &bc.traction, why)?;
                self.not_allowed(&f("pressure"), &bc.pressure, why)?;
                self.not_allowed(&f("ramp"), &bc.ramp, why)?;
                BoundaryKind::Fixed
            }
            BoundaryType::Velocity => {
                self.not_allowed(&f("traction"), &bc.traction, "`traction` belongs to type = \"traction\"")?;
                self.not_allowed(&f("pressure"), &bc.pressure, "`pressure` belongs to type = \"pressure\"")?;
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
                        for (n, &axis) in list.iter().enumerate() {
                            let k = self.axis(&format!("{at}.components[{n}]"), axis)?;
                            if c[k] {
                                return Err(self.err(format!("{at}.components[{n}]"), format!("\"{}\" is listed twice", AXES[k])));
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
            BoundaryType::Traction => {
                let why = "`velocity` and `components` belong to type = \"velocity\"";
                self.not_allowed(&f("velocity"), &bc.velocity, why)?;
                self.not_allowed(&f("components"), &bc.components, why)?;
                self.not_allowed(&f("pressure"), &bc.pressure, "`pressure` belongs to type = \"pressure\"")?;
                let tr = self.required_ref(&f("traction"), &bc.traction, "type = \"traction\" needs traction")?;
                BoundaryKind::Traction { traction: self.physical(&f("traction"), tr)? }
            }
            BoundaryType::Pressure => {
                let why = "`velocity` and `components` belong to type = \"velocity\"";
                self.not_allowed(&f("velocity"), &bc.velocity, why)?;
                self.not_allowed(&f("components"), &bc.components, why)?;
                self.not_allowed(
                    &f("traction"),
                    &bc.traction,
                    "`traction` belongs to type = \"traction\"; a pressure acts along the surface normal",
                )?;
                let p = self.required(&f("pressure"), bc.pressure, "type = \"pressure\" needs pressure (Pa)")?;
                let within = match &bc.within {
                    None => None,
                    Some(w) => {
                        let centre = self.point(&f("within.centre"), &w.centre)?;
                        let radius = self.positive(&f("within.radius"), w.radius)?;
                        let axis = match w.axis {
                            None => 3,
                            Some(a) if self.dim == 3 => self.axis(&f("within.axis"), a)?,
                            Some(_) => return Err(self.err(f("within.axis"), "3D only (in 2D `within` is a disc)")),
                        };
                        Some(Within { centre, radius, axis })
                    }
                };
                BoundaryKind::Pressure { pressure: self.finite(&f("pressure"), p)?, within }
            }
        };
        if bc.kind != BoundaryType::Pressure {
            self.not_allowed(&f("within"), &bc.within, "`within` belongs to type = \"pressure\"")?;
        }
        let ramp = match &bc.ramp {
            None => Ramp::None,
            Some(r) => match r.shape {
                RampShape::None => {
                    if let Some(d) = r.duration {
                        self.non_negative(&f("ramp.duration"), d)?;
                    }
                    Ramp::None
                }
                RampShape::Linear | RampShape::Smooth => {
                    let d = self.required(&f("ramp.duration"), r.duration, "a \"linear\" or \"smooth\" ramp needs its duration")?;
                    let duration = self.positive(&f("ramp.duration"), d)?;
                    if r.shape == RampShape::Linear {
                        Ramp::Linear { duration }
                    } else {
                        Ramp::Smooth { duration }
                    }
                }
            },
        };
        let mut selected = geometry::select(&particles[body], &region, self.dim);
        if let BoundaryKind::Pressure { within: Some(w), .. } = &kind {
            selected.retain(|&n| w.contains(&particles[body][n], self.dim));
        }
        if selected.is_empty() {
            let (lo, hi) = boxes[body];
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
    pub(super) fn boundary_conflicts(&self, boundaries: &[Boundary], bodies: &[Body], particles: &[Vec<[f64; 3]>]) -> Result<()> {
        let mask = |b: &Boundary| -> [bool; 3] {
            match b.kind {
                BoundaryKind::Fixed => [true; 3],
                BoundaryKind::Velocity { components, .. } => components,
                BoundaryKind::Traction { .. } | BoundaryKind::Pressure { .. } => [false; 3],
            }
        };
        // The boundaries of each body, in file order (O(bodies + boundaries)).
        let mut of_body: Vec<Vec<usize>> = vec![Vec::new(); bodies.len()];
        for (i, bc) in boundaries.iter().enumerate() {
            of_body[bc.body].push(i);
        }
        for body in 0..bodies.len() {
            let mut owner: Vec<[Option<usize>; 3]> = Vec::new();
            for (i, bc) in of_body[body].iter().map(|&i| (i, &boundaries[i])) {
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
}
