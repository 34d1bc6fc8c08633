//! Which scalar a picture is coloured by, and in what unit its colour bar is labelled.
//!
//! Every point array of the snapshots offers scalars: a scalar array by its name (`eqps`,
//! `von_mises`, `pressure`, `plastic`, `body`, …), a vector array by its name for the magnitude
//! (`displacement`, `velocity`) and `NAME_x|_y|_z` for a component, a tensor array (9 components,
//! row-major) as `NAME_xx|_yy|_zz|_xy|_yz|_xz`.

use super::snapshot::{PointArray, Snapshot};
use crate::error::{Error, Result};

const VECTOR_SUFFIXES: [(&str, usize); 3] = [("x", 0), ("y", 1), ("z", 2)];
/// Row-major indices of the six independent tensor components.
const TENSOR_SUFFIXES: [(&str, usize); 6] = [("xx", 0), ("yy", 4), ("zz", 8), ("xy", 1), ("yz", 5), ("xz", 2)];

/// Every scalar name the snapshot offers, in the order of its arrays.
pub fn scalar_names(snap: &Snapshot) -> Vec<String> {
    let mut names = Vec::new();
    for a in &snap.arrays {
        match a.components {
            1 => names.push(a.name.clone()),
            3 => {
                names.push(a.name.clone());
                names.extend(VECTOR_SUFFIXES.iter().map(|(s, _)| format!("{}_{s}", a.name)));
            }
            9 => names.extend(TENSOR_SUFFIXES.iter().map(|(s, _)| format!("{}_{s}", a.name))),
            _ => {}
        }
    }
    names
}

/// The values (one per particle) of scalar `name`, or `None` if the snapshot has no such scalar.
pub fn scalar(snap: &Snapshot, name: &str) -> Option<Vec<f64>> {
    let component = |a: &PointArray, k: usize| a.values.chunks_exact(a.components).map(|c| c[k]).collect();
    if let Some(a) = snap.array(name) {
        return match a.components {
            1 => Some(a.values.clone()),
            3 => Some(a.values.chunks_exact(3).map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()).collect()),
            _ => None,
        };
    }
    let (base, suffix) = name.rsplit_once('_')?;
    let a = snap.array(base)?;
    let table: &[(&str, usize)] = match a.components {
        3 => &VECTOR_SUFFIXES,
        9 => &TENSOR_SUFFIXES,
        _ => return None,
    };
    table.iter().find(|(s, _)| *s == suffix).map(|&(_, k)| component(a, k))
}

/// [`scalar`], or an [`Error::Render`] for `--color` that lists the scalars the snapshot has.
pub fn require(snap: &Snapshot, name: &str) -> Result<Vec<f64>> {
    scalar(snap, name).ok_or_else(|| {
        Error::render("--color", format!("the snapshots have no field `{name}`; they have: {}", scalar_names(snap).join(", ")))
    })
}

/// How a field's values are shown on the colour bar: divided by `scale` and followed by `unit`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub scale: f64,
    /// Printed after the numbers; `"-"` for a dimensionless field.
    pub unit: &'static str,
}

/// The unit of field `name`, from the quantity its array holds (the solver writes SI).
pub fn unit_of(name: &str) -> Unit {
    let base = name.split('_').next().unwrap_or(name);
    let (scale, unit) = match name {
        "von_mises" | "pressure" => (1e6, "MPa"),
        "eqps" | "plastic" | "yielding" => (1.0, "-"),
        "body" => (1.0, "index"),
        "particle_id" => (1.0, "id"),
        _ => match base {
            "stress" => (1e6, "MPa"),
            "strain" => (1.0, "-"),
            "displacement" => (1.0, "m"),
            "velocity" => (1.0, "m/s"),
            "density" => (1.0, "kg/m^3"),
            _ => (1.0, ""),
        },
    };
    Unit { scale, unit }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap() -> Snapshot {
        Snapshot {
            points: vec![[0.0; 3]; 2],
            arrays: vec![
                PointArray { name: "eqps".into(), components: 1, values: vec![0.0, 0.5] },
                PointArray { name: "displacement".into(), components: 3, values: vec![3.0, 4.0, 0.0, 0.0, 0.0, -2.0] },
                PointArray { name: "stress".into(), components: 9, values: (0..18).map(f64::from).collect() },
            ],
        }
    }

    #[test]
    fn magnitudes_components_and_refusals() {
        let s = snap();
        assert_eq!(scalar(&s, "eqps").unwrap(), [0.0, 0.5]);
        assert_eq!(scalar(&s, "displacement").unwrap(), [5.0, 2.0]);
        assert_eq!(scalar(&s, "displacement_z").unwrap(), [0.0, -2.0]);
        assert_eq!(scalar(&s, "stress_yz").unwrap(), [5.0, 14.0]);
        assert_eq!(scalar(&s, "stress"), None);
        let err = require(&s, "temperature").unwrap_err().to_string();
        assert!(err.contains("--color") && err.contains("`temperature`") && err.contains("eqps, displacement, displacement_x"), "{err}");
        assert!(err.contains("stress_xz"), "{err}");
    }

    #[test]
    fn units_follow_the_quantity() {
        assert_eq!(unit_of("von_mises"), Unit { scale: 1e6, unit: "MPa" });
        assert_eq!(unit_of("stress_xy").unit, "MPa");
        assert_eq!(unit_of("displacement").unit, "m");
        assert_eq!(unit_of("eqps").unit, "-");
    }
}
