//! Loading the FEM references in `reference/` (written by `verification/` only): the `#`
//! provenance header, the `# parameters: {json}` line checked against the scene the test runs,
//! and the data columns. A missing file, a missing header line, or parameters that differ from
//! the scene fail with a message saying which and how to regenerate — never a silent skip.
#![allow(dead_code)]

use sphsolid::material::{Hardening, Material};
use sphsolid::scene::Scene;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

pub struct Reference {
    pub path: PathBuf,
    /// `# key: value` header lines.
    pub header: HashMap<String, String>,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

fn regenerate_hint(path: &Path) -> String {
    format!(
        "regenerate it with `bash verification/setup.sh && bash verification/regenerate.sh` (or the script named in its header); {} is written only by verification/",
        path.display()
    )
}

impl Reference {
    /// Loads `reference/<name>` and checks the provenance lines every reference must carry.
    pub fn load(name: &str) -> Reference {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference").join(name);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("reference {} is missing ({e}); {}", path.display(), regenerate_hint(&path)));
        let mut header = HashMap::new();
        let mut lines = text.lines().peekable();
        while let Some(l) = lines.peek() {
            if let Some(rest) = l.strip_prefix('#') {
                if let Some((k, v)) = rest.split_once(':') {
                    header.entry(k.trim().to_string()).or_insert_with(|| v.trim().to_string());
                }
                lines.next();
            } else {
                break;
            }
        }
        for key in ["script", "scene", "mesh", "element", "tolerances", "scikit-fem", "wall_time_s", "parameters"] {
            assert!(
                header.contains_key(key),
                "reference {} has no `# {key}:` header line (wrong or old format); {}",
                path.display(),
                regenerate_hint(&path)
            );
        }
        let columns: Vec<String> = lines
            .next()
            .unwrap_or_else(|| panic!("reference {} has no column row; {}", path.display(), regenerate_hint(&path)))
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines.filter(|l| !l.trim().is_empty()).map(|l| l.split(',').map(|s| s.trim().to_string()).collect()).collect();
        Reference { path, header, columns, rows }
    }

    pub fn column(&self, name: &str) -> usize {
        self.columns.iter().position(|c| c == name).unwrap_or_else(|| {
            panic!("reference {} has no column `{name}` (has {:?}); {}", self.path.display(), self.columns, regenerate_hint(&self.path))
        })
    }

    pub fn f64s(&self, name: &str) -> Vec<f64> {
        let k = self.column(name);
        self.rows.iter().map(|r| r[k].parse::<f64>().unwrap_or(f64::NAN)).collect()
    }

    pub fn strings(&self, name: &str) -> Vec<String> {
        let k = self.column(name);
        self.rows.iter().map(|r| r[k].clone()).collect()
    }

    /// A JSON-valued header line, e.g. `zone_depths_m`.
    pub fn header_json(&self, key: &str) -> serde_json::Value {
        let v = self
            .header
            .get(key)
            .unwrap_or_else(|| panic!("reference {} has no `# {key}:` line; {}", self.path.display(), regenerate_hint(&self.path)));
        serde_json::from_str(v).unwrap_or_else(|e| panic!("reference {}: `# {key}:` is not JSON ({e})", self.path.display()))
    }

    /// Leading number of a header value ("4.6e3 (observed …)" → 4.6e3).
    pub fn header_f64(&self, key: &str) -> f64 {
        let v = self
            .header
            .get(key)
            .unwrap_or_else(|| panic!("reference {} has no `# {key}:` line; {}", self.path.display(), regenerate_hint(&self.path)));
        v.split_whitespace()
            .next()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("reference {}: `# {key}:` has no number", self.path.display()))
    }

    /// Fails unless the reference was made with the scene's material constants and the given
    /// geometry values.
    pub fn assert_parameters(&self, scene: &Scene, material: usize, geometry: &[(&str, serde_json::Value)]) {
        let p = self.header_json("parameters");
        let m = &scene.materials[material];
        let e = m.elastic();
        let mut expect: Vec<(&str, serde_json::Value)> =
            vec![("density", e.density.into()), ("youngs_modulus", e.youngs_modulus.into()), ("poisson_ratio", e.poisson_ratio.into())];
        if let Material::VonMises(v) = m {
            expect.push(("yield_stress", v.yield_stress.into()));
            match v.hardening {
                Hardening::Power { c, n } => {
                    expect.push(("hardening", "power".into()));
                    expect.push(("hardening_c", c.into()));
                    expect.push(("hardening_n", n.into()));
                }
                Hardening::Linear { modulus } => {
                    expect.push(("hardening", "linear".into()));
                    expect.push(("hardening_modulus", modulus.into()));
                }
                Hardening::Perfect => expect.push(("hardening", "perfect".into())),
            }
        }
        expect.extend(geometry.iter().cloned());
        for (key, want) in expect {
            let got = &p[key];
            let same = match (got.as_f64(), want.as_f64()) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                _ => *got == want,
            };
            assert!(
                same,
                "reference {} was made with {key} = {got}, but {} has {want}; {}",
                self.path.display(),
                scene.file.display(),
                regenerate_hint(&self.path)
            );
        }
    }
}

/// Relative L2 error of `measured` against `reference` sampled at the same points.
pub fn relative_l2(measured: &[f64], reference: &[f64]) -> f64 {
    let num: f64 = measured.iter().zip(reference).map(|(a, b)| (a - b) * (a - b)).sum();
    let den: f64 = reference.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

/// Linear interpolation of (xs, ys) at x (xs increasing).
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return ys[k - 1] + t * (ys[k] - ys[k - 1]);
        }
    }
    *ys.last().unwrap()
}
