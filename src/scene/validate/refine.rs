//! `[[bodies.refine]]` (docs/theory.md §27): each zone a box inside its body's box (any shape),
//! faces on the cell faces of the lattice around it, spacing that lattice's divided by a whole number from 2
//! to [`MAX_REFINEMENT_RATIO`]; zones of different spacings disjoint or nested (the finer
//! inside). Together these make the lattices tile the body (27.3).

use super::format::num;
use super::Checker;
use crate::error::Result;
use crate::scene::refine::{Refine, MAX_REFINEMENT_RATIO};
use crate::scene::{geometry, schema, Shape};

/// Relative tolerance of "a whole number of cells" (the lattice's own, `geometry`).
const WHOLE: f64 = 1e-6;

const AXIS: [&str; 3] = ["x", "y", "z"];

impl Checker<'_> {
    /// The refined zones of body `at` (`bodies[0]`) of `shape` and `spacing`.
    pub(super) fn refine(&self, at: &str, b: &schema::BodyFile, shape: &Shape, spacing: f64) -> Result<Vec<Refine>> {
        if b.refine.is_empty() {
            return Ok(Vec::new());
        }
        // The body's lattice cells: a box's own, a round shape's cells about it.
        let (body_min, body_max) = geometry::cell_box(shape, spacing, self.dim);
        let d = self.dim;
        let mut zones = Vec::with_capacity(b.refine.len());
        for (k, z) in b.refine.iter().enumerate() {
            let f = format!("{at}.refine[{k}]");
            let min = self.physical(&format!("{f}.region.min"), &z.region.min)?;
            let max = self.physical(&format!("{f}.region.max"), &z.region.max)?;
            let s = self.positive(&format!("{f}.spacing"), z.spacing)?;
            for a in 0..d {
                if !(min[a] < max[a]) {
                    return Err(
                        self.err(format!("{f}.region"), format!("min[{}] = {} must be below max = {}", AXIS[a], num(min[a]), num(max[a])))
                    );
                }
                let tol = 1e-9 * spacing;
                if min[a] < body_min[a] - tol || max[a] > body_max[a] + tol {
                    return Err(self.err(
                        format!("{f}.region"),
                        format!(
                            "{} ∈ [{}, {}] lies outside body \"{}\" ({} ∈ [{}, {}]); a refined region must lie within its body's lattice",
                            AXIS[a],
                            num(min[a]),
                            num(max[a]),
                            b.name,
                            AXIS[a],
                            num(body_min[a]),
                            num(body_max[a])
                        ),
                    ));
                }
            }
            zones.push(Refine { min, max, spacing: s });
        }
        for (k, z) in zones.iter().enumerate() {
            let f = format!("{at}.refine[{k}]");
            // The lattice around zone k: the finest coarser zone holding it, else the body.
            let mut parent: Option<usize> = None;
            for (j, o) in zones.iter().enumerate() {
                if j == k || !overlaps(z, o, d) || o.spacing == z.spacing {
                    continue;
                }
                if o.spacing > z.spacing && contains(o, z, d) {
                    if parent.is_none_or(|p| o.spacing < zones[p].spacing) {
                        parent = Some(j);
                    }
                    continue;
                }
                if o.spacing < z.spacing && contains(z, o, d) {
                    continue; // a finer zone nested in this one: checked as its own
                }
                let how = if contains(o, z, d) {
                    "lies inside it, which is finer (a nested region must be finer than the one around it)"
                } else if contains(z, o, d) {
                    "holds it, which is coarser (a nested region must be finer than the one around it)"
                } else {
                    "neither holds the other"
                };
                return Err(self.err(
                    format!("{f}.region"),
                    format!(
                        "overlaps {at}.refine[{j}] (spacing {} m, this one {} m) and {how}; regions of different spacings must be disjoint or nested",
                        num(o.spacing),
                        num(z.spacing)
                    ),
                ));
            }
            let (origin, around) = parent.map_or((body_min, spacing), |p| (zones[p].min, zones[p].spacing));
            let ratio = around / z.spacing;
            let whole = ratio.round();
            if (ratio - whole).abs() > WHOLE * ratio || whole < 2.0 || whole > MAX_REFINEMENT_RATIO as f64 {
                let choices: Vec<String> = (2..=MAX_REFINEMENT_RATIO).map(|n| num(around / n as f64)).collect();
                return Err(self.err(
                    format!("{f}.spacing"),
                    format!(
                        "got {} m; must be the spacing around it ({} m) divided by a whole number from 2 to {MAX_REFINEMENT_RATIO} (the maximum refinement ratio): one of {} m",
                        num(z.spacing),
                        num(around),
                        choices.join(", ")
                    ),
                ));
            }
            for a in 0..d {
                for (end, v) in [("min", z.min[a]), ("max", z.max[a])] {
                    let cells = (v - origin[a]) / around;
                    if (cells - cells.round()).abs() > WHOLE {
                        return Err(self.err(
                            format!("{f}.region.{end}"),
                            format!(
                                "{}[{}] = {} m is not on a cell face of the lattice around it ({} + k·{} m); put it on one, so that the lattices join without gap or overlap",
                                end,
                                AXIS[a],
                                num(v),
                                num(origin[a]),
                                num(around)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(zones)
    }
}

fn overlaps(a: &Refine, b: &Refine, d: usize) -> bool {
    (0..d).all(|k| a.min[k] < b.max[k] && b.min[k] < a.max[k])
}

/// Whether `outer` holds `inner` (to the lattice tolerance).
fn contains(outer: &Refine, inner: &Refine, d: usize) -> bool {
    let tol = 1e-9 * outer.spacing;
    (0..d).all(|k| inner.min[k] >= outer.min[k] - tol && inner.max[k] <= outer.max[k] + tol)
}
