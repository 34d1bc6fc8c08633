//! Views, cuts and the orthographic projection from the run's coordinates (m) to pixels.
//!
//! Every view keeps z up on the screen except the view along z (a plan: x right, y up):
//!
//! | `--view` | looking from | right | up |
//! | --- | --- | --- | --- |
//! | `iso` | (+1, −1, +1) | (x + y)/√2 | z, tilted |
//! | `x` | +x | y | z |
//! | `y` | −y | x | z |
//! | `z` | +z | x | y |
//!
//! Projection is orthographic (no perspective), so one scale (pixels per metre) holds everywhere
//! and particle discs have one radius.

use crate::error::{Error, Result};
use std::str::FromStr;

/// The direction a picture looks along.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Iso,
    X,
    Y,
    Z,
}

impl View {
    pub const ALLOWED: &'static str = "iso, x, y, z";

    /// Unit vectors (right, up, towards the viewer) of the screen, in run coordinates.
    fn basis(self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        match self {
            View::Iso => {
                let toward = normalise([1.0, -1.0, 1.0]);
                let right = normalise(cross([-toward[0], -toward[1], -toward[2]], [0.0, 0.0, 1.0]));
                (right, cross(toward, right), toward)
            }
            View::X => ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
            View::Y => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
            View::Z => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            View::Iso => "iso",
            View::X => "x",
            View::Y => "y",
            View::Z => "z",
        }
    }
}

impl FromStr for View {
    type Err = Error;
    fn from_str(s: &str) -> Result<View> {
        match s {
            "iso" => Ok(View::Iso),
            "x" => Ok(View::X),
            "y" => Ok(View::Y),
            "z" => Ok(View::Z),
            _ => Err(Error::render("--view", format!("`{s}` is not a view; allowed: {}", View::ALLOWED))),
        }
    }
}

/// A cut `axis=position[,thickness]`: the particles within `thickness`/2 (m) of the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Plane position along the axis (m).
    pub position: f64,
    /// Slab thickness (m); `None`: one particle spacing.
    pub thickness: Option<f64>,
}

impl Slice {
    /// The view that looks straight at the cut.
    pub fn view(&self) -> View {
        [View::X, View::Y, View::Z][self.axis]
    }

    /// Whether `p` lies in the slab of the given thickness (m).
    pub fn contains(&self, p: &[f64; 3], thickness: f64) -> bool {
        (p[self.axis] - self.position).abs() <= 0.5 * thickness
    }
}

impl FromStr for Slice {
    type Err = Error;
    fn from_str(s: &str) -> Result<Slice> {
        let bad = |m: String| {
            Error::render(
                "--slice",
                format!("`{s}`: {m}; expected axis=position[,thickness] in metres, e.g. y=0.005 or y=0.005,0.001 (axis one of x, y, z)"),
            )
        };
        let (axis, rest) = s.split_once('=').ok_or_else(|| bad("no `=`".into()))?;
        let axis = match axis.trim() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => return Err(bad(format!("`{other}` is not an axis"))),
        };
        let (pos, thick) = match rest.split_once(',') {
            Some((p, t)) => (p, Some(t)),
            None => (rest, None),
        };
        let position: f64 = pos.trim().parse().map_err(|_| bad(format!("position `{pos}` is not a number")))?;
        if !position.is_finite() {
            return Err(bad("the position must be finite".into()));
        }
        let thickness = match thick {
            None => None,
            Some(t) => {
                let v: f64 = t.trim().parse().map_err(|_| bad(format!("thickness `{t}` is not a number")))?;
                if !(v > 0.0) || !v.is_finite() {
                    return Err(bad(format!("thickness {t} must be a positive length")));
                }
                Some(v)
            }
        };
        Ok(Slice { axis, position, thickness })
    }
}

/// Orthographic camera: run coordinates (m) to pixel coordinates (x right, y down) and depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub view: View,
    right: [f64; 3],
    up: [f64; 3],
    toward: [f64; 3],
    /// Pixels per metre.
    pub scale: f64,
    /// Screen coordinates (m) of the pixel centre `(cx, cy)`.
    centre: (f64, f64),
    cx: f64,
    cy: f64,
}

impl Camera {
    /// The camera that fits `points`, each padded by `margin` (m), into the pixel rectangle
    /// `(x0, y0, width, height)`, centred.
    pub fn fit(view: View, points: &[[f64; 3]], margin: f64, rect: (f64, f64, f64, f64)) -> Camera {
        let (right, up, toward) = view.basis();
        let (mut umin, mut umax, mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            let (u, v) = (dot(*p, right), dot(*p, up));
            (umin, umax, vmin, vmax) = (umin.min(u), umax.max(u), vmin.min(v), vmax.max(v));
        }
        if umin > umax {
            (umin, umax, vmin, vmax) = (-1.0, 1.0, -1.0, 1.0);
        }
        let (w, h) = ((umax - umin + 2.0 * margin).max(1e-12), (vmax - vmin + 2.0 * margin).max(1e-12));
        let scale = (rect.2 / w).min(rect.3 / h);
        Camera {
            view,
            right,
            up,
            toward,
            scale,
            centre: (0.5 * (umin + umax), 0.5 * (vmin + vmax)),
            cx: rect.0 + 0.5 * rect.2,
            cy: rect.1 + 0.5 * rect.3,
        }
    }

    /// Pixel coordinates (x right, y down) and depth (m, larger is nearer the viewer) of `p`.
    pub fn project(&self, p: &[f64; 3]) -> (f64, f64, f64) {
        let (u, v) = (dot(*p, self.right), dot(*p, self.up));
        (self.cx + self.scale * (u - self.centre.0), self.cy - self.scale * (v - self.centre.1), dot(*p, self.toward))
    }

    /// Screen direction (x right, y down, unit length or zero) of the run's axis `k`.
    pub fn axis_direction(&self, k: usize) -> (f64, f64) {
        (self.right[k], -self.up[k])
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn normalise(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z points up the screen (pixel y decreases) in every view but the plan, where y does.
    #[test]
    fn up_is_up() {
        let rect = (0.0, 0.0, 100.0, 100.0);
        let pts = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
        for view in [View::Iso, View::X, View::Y] {
            let c = Camera::fit(view, &pts, 0.0, rect);
            assert!(c.project(&[0.0, 0.0, 1.0]).1 < c.project(&[0.0, 0.0, 0.0]).1, "{view:?}");
        }
        let plan = Camera::fit(View::Z, &pts, 0.0, rect);
        assert!(plan.project(&[0.0, 1.0, 0.0]).1 < plan.project(&[0.0, 0.0, 0.0]).1);
        assert!(plan.project(&[1.0, 0.0, 0.0]).0 > plan.project(&[0.0, 0.0, 0.0]).0);
        // Iso looks from (+x, −y, +z): that corner is nearest.
        let iso = Camera::fit(View::Iso, &pts, 0.0, rect);
        assert!(iso.project(&[1.0, 0.0, 1.0]).2 > iso.project(&[0.0, 1.0, 0.0]).2);
    }

    #[test]
    fn slices_parse_and_refuse() {
        assert_eq!("y=0.005".parse::<Slice>().unwrap(), Slice { axis: 1, position: 0.005, thickness: None });
        assert_eq!("z=1e-3,2e-4".parse::<Slice>().unwrap().thickness, Some(2e-4));
        for bad in ["q=1", "y", "y=abc", "y=1,0", "y=1,-2"] {
            let e = bad.parse::<Slice>().unwrap_err().to_string();
            assert!(e.starts_with("--slice") && e.contains("axis=position"), "{e}");
        }
        let e = "side".parse::<View>().unwrap_err().to_string();
        assert!(e.contains("--view") && e.contains("iso, x, y, z"), "{e}");
    }
}
