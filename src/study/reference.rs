//! A reference curve for a study (`--reference FILE[:COLUMN]`): a CSV whose `#` lines are a
//! header (as in `reference/`), then a row of column names, then numbers. Its abscissa is the
//! column `time_s` or `depth_m` (depth = the distance a prescribed-velocity boundary has moved,
//! |v| ∫₀ᵗ ramp dt); its ordinate is COLUMN, or the one other column when there is only one.
//! Rows with a non-finite value (e.g. `nan` where the FEM's own Richardson step was not
//! monotone) are skipped.

use crate::scene::{BoundaryKind, Ramp, Scene};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What the reference's abscissa is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Abscissa {
    Time,
    /// Depth of the boundary with this index (m).
    Depth {
        boundary: usize,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reference {
    pub path: PathBuf,
    pub column: String,
    pub abscissa: Abscissa,
    /// Abscissa (s or m), increasing, and values.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Reference {
    /// Reads `arg` = `FILE` or `FILE:COLUMN`. `boundary` is the quantity's boundary when it is a
    /// reaction (used for a depth abscissa), else the scene's only velocity boundary is used.
    pub fn load(arg: &str, scene: &Scene, boundary: Option<usize>) -> Result<Reference, String> {
        let (file, want) = match arg.rsplit_once(':') {
            Some((f, c)) if !Path::new(arg).exists() && !c.contains('/') => (f, Some(c)),
            _ => (arg, None),
        };
        let path = PathBuf::from(file);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("--reference {}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("--reference {}: no row of column names", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let xcol = columns
            .iter()
            .position(|c| c == "time_s" || c == "depth_m")
            .ok_or_else(|| format!("--reference {}: no column `time_s` or `depth_m` (columns: {})", path.display(), columns.join(", ")))?;
        let others: Vec<&String> = columns.iter().enumerate().filter(|(i, _)| *i != xcol).map(|(_, c)| c).collect();
        let ycol = match want {
            Some(w) => columns.iter().position(|c| c == w).filter(|&i| i != xcol).ok_or_else(|| {
                format!(
                    "--reference {}: no column `{w}`; value columns: {}",
                    path.display(),
                    others.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
                )
            })?,
            None if others.len() == 1 => columns.iter().position(|c| c == others[0]).unwrap(),
            None => {
                return Err(format!(
                    "--reference {}: {} value columns; choose one as FILE:COLUMN from: {}",
                    path.display(),
                    others.len(),
                    others.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
                ))
            }
        };
        let abscissa = if columns[xcol] == "time_s" {
            Abscissa::Time
        } else {
            let b = match boundary.filter(|&b| matches!(scene.boundaries[b].kind, BoundaryKind::Velocity { .. })) {
                Some(b) => b,
                None => {
                    let v: Vec<usize> = (0..scene.boundaries.len())
                        .filter(|&i| matches!(scene.boundaries[i].kind, BoundaryKind::Velocity { .. }))
                        .collect();
                    match v.as_slice() {
                        [b] => *b,
                        _ => {
                            return Err(format!(
                                "--reference {}: a `depth_m` abscissa needs one velocity boundary (the quantity's, or the scene's only one); the scene has {}",
                                path.display(),
                                v.len()
                            ))
                        }
                    }
                }
            };
            Abscissa::Depth { boundary: b }
        };
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for (n, l) in lines.enumerate() {
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != columns.len() {
                return Err(format!(
                    "--reference {}: data row {} has {} cells for {} columns",
                    path.display(),
                    n + 1,
                    cells.len(),
                    columns.len()
                ));
            }
            let parse = |s: &str| {
                s.parse::<f64>().map_err(|_| format!("--reference {}: data row {}: `{s}` is not a number", path.display(), n + 1))
            };
            let (a, b) = (parse(cells[xcol])?, parse(cells[ycol])?);
            if a.is_finite() && b.is_finite() {
                x.push(a);
                y.push(b);
            }
        }
        if x.len() < 2 || x.windows(2).any(|w| w[1] <= w[0]) {
            return Err(format!("--reference {}: needs at least two rows with `{}` increasing", path.display(), columns[xcol]));
        }
        Ok(Reference { path, column: columns[ycol].clone(), abscissa, x, y })
    }

    /// The abscissa of output time `t` (s) in this reference's terms.
    pub fn abscissa_at(&self, scene: &Scene, t: f64) -> f64 {
        match self.abscissa {
            Abscissa::Time => t,
            Abscissa::Depth { boundary } => depth(scene, boundary, t),
        }
    }

    /// Linear interpolation at x, `None` outside the reference's range.
    pub fn at(&self, x: f64) -> Option<f64> {
        let tol = 1e-9 * (self.x[self.x.len() - 1] - self.x[0]);
        if x < self.x[0] - tol || x > self.x[self.x.len() - 1] + tol {
            return None;
        }
        let k = self.x.partition_point(|&v| v < x).clamp(1, self.x.len() - 1);
        let (x0, x1, y0, y1) = (self.x[k - 1], self.x[k], self.y[k - 1], self.y[k]);
        Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
    }
}

/// Distance (m) a velocity boundary has moved by time t: |v| ∫₀ᵗ r(s) ds, the ramp integrated in
/// closed form (linear: t²/2d, smoothstep: d(τ³ − τ⁴/2), both t − d/2 after the ramp).
pub fn depth(scene: &Scene, boundary: usize, t: f64) -> f64 {
    let b = &scene.boundaries[boundary];
    let BoundaryKind::Velocity { velocity, components } = b.kind else { return 0.0 };
    let speed = (0..3).filter(|&k| components[k]).map(|k| velocity[k] * velocity[k]).sum::<f64>().sqrt();
    let integral = match b.ramp {
        Ramp::None => t,
        Ramp::Linear { duration: d } => {
            if t < d {
                t * t / (2.0 * d)
            } else {
                t - 0.5 * d
            }
        }
        Ramp::Smooth { duration: d } => {
            if t < d {
                let tau = t / d;
                d * (tau.powi(3) - 0.5 * tau.powi(4))
            } else {
                t - 0.5 * d
            }
        }
    };
    speed * integral
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn shipped_fem_files_load_as_they_are() {
        let s = crate::scene::load(&root().join("scenes/punch_centred_quarter.toml")).unwrap();
        let f = root().join("reference/punch_centred_quarter_force_depth.csv");
        let r = Reference::load(f.to_str().unwrap(), &s, Some(1)).unwrap();
        assert_eq!(r.column, "force_N");
        assert_eq!(r.abscissa, Abscissa::Depth { boundary: 1 });
        // depth 0.1 mm at t = 1e-4 s (1 m/s, no ramp); the file's final force 1.4e3 N (finest mesh).
        assert!((r.abscissa_at(&s, 1e-4) - 1e-4).abs() < 1e-15);
        assert!(r.at(1e-4).unwrap() > 1000.0 && r.at(2e-4).is_none());
        let lv = root().join("reference/punch_centred_quarter_force_depth_levels.csv");
        let e = Reference::load(lv.to_str().unwrap(), &s, Some(1)).unwrap_err();
        assert!(e.contains("force_richardson_N") && e.contains("FILE:COLUMN"), "{e}");
        let r = Reference::load(&format!("{}:force_richardson_N", lv.display()), &s, Some(1)).unwrap();
        // The depth-0 row is nan in richardson_order but 0 here; all rows are finite.
        assert_eq!(r.x.len(), r.y.len());
        let bad = Reference::load(&format!("{}:nope", lv.display()), &s, Some(1)).unwrap_err();
        assert!(bad.contains("no column `nope`"));
        let cube = root().join("reference/uniaxial_cube_power.csv");
        assert!(Reference::load(cube.to_str().unwrap(), &s, None).unwrap_err().contains("time_s"));
    }
}
