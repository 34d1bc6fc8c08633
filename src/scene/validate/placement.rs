//! `[[symmetry]]` and `[[probes]]`: where each plane and probe point sits relative to the
//! model's particles.

use super::format::{num, point_str, short};
use super::overlap::BoundingBox;
use super::{Checker, AXES};
use crate::error::Result;
use crate::scene::schema;
use crate::scene::{Body, Probe, SphSettings, SymmetryPlane};
use std::collections::HashMap;

impl Checker<'_> {
    pub(super) fn symmetry(
        &self,
        i: usize,
        s: &schema::SymmetryFile,
        bodies: &[Body],
        boxes: &[BoundingBox],
        sph: &SphSettings,
    ) -> Result<SymmetryPlane> {
        let at = format!("symmetry[{i}]");
        let axis = self.axis(&format!("{at}.axis"), s.axis)?;
        let position = self.finite(&format!("{at}.position"), s.position)?;
        let a = AXES[axis];
        // The model must lie on one side of the plane (ghosts are its mirror image) …
        let mut side = 0.0f64;
        let mut nearest = f64::INFINITY;
        let mut reach = 0.0f64;
        for (b, &(lo, hi)) in bodies.iter().zip(boxes) {
            let tol = 1e-9 * b.spacing;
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

    pub(super) fn probe(
        &self,
        i: usize,
        p: &schema::ProbeFile,
        bodies: &[Body],
        boxes: &[BoundingBox],
        earlier: &HashMap<&str, usize>,
    ) -> Result<Probe> {
        let at = format!("probes[{i}]");
        if p.name.trim().is_empty() {
            return Err(self.err(format!("{at}.name"), "must not be empty"));
        }
        if let Some(j) = earlier.get(p.name.as_str()) {
            return Err(self
                .err(format!("{at}.name"), format!("duplicate probe name \"{}\" (also probes[{j}]); probe names must be unique", p.name)));
        }
        let point = self.point(&format!("{at}.point"), &p.point)?;
        let inside = bodies
            .iter()
            .zip(boxes)
            .any(|(b, (lo, hi))| (0..self.dim).all(|k| point[k] >= lo[k] - b.spacing && point[k] <= hi[k] + b.spacing));
        if !inside {
            let boxes: Vec<String> = bodies
                .iter()
                .zip(boxes)
                .map(|(b, (lo, hi))| format!("\"{}\" {} to {}", b.name, point_str(lo, self.dim), point_str(hi, self.dim)))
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
