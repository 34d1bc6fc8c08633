//! The map's rows: each method is one entry of [`METHODS`], a name and an edit of a case's
//! scene that switches the method on. An edit that cannot apply to a case (total-Lagrangian sums
//! with contact, an integrator choice in an elastic case) returns the reason, which the map
//! shows as "n/a". Adding a method is adding one entry.

use crate::material::{Material, PlasticIntegrator};
use crate::scene::{ArtificialStress, ContactModel, Formulation, HourglassScaling, Reorder, Scene, UlHourglass};

/// One row of the map.
#[derive(Clone, Copy, Debug)]
pub struct Method {
    /// Short key (CSV, file names).
    pub key: &'static str,
    /// Row label of the table.
    pub label: &'static str,
    /// Switches the method on in a case's scene, or says why it does not apply.
    pub apply: fn(&mut Scene) -> Result<(), String>,
}

/// The rows, in table order.
pub const METHODS: &[Method] = &[
    Method { key: "ul_plain", label: "updated-Lagrangian, plain", apply: ul_plain },
    Method { key: "ul_artificial_stress", label: "updated-Lagrangian + artificial stress", apply: ul_artificial_stress },
    Method { key: "ul_corrected", label: "updated-Lagrangian + kernel correction", apply: ul_corrected },
    Method {
        key: "ul_corrected_artificial_stress",
        label: "updated-Lagrangian + kernel correction + artificial stress",
        apply: |s| {
            ul_corrected(s)?;
            s.sph.artificial_stress = Some(ARTIFICIAL_STRESS);
            Ok(())
        },
    },
    Method {
        key: "ul_corrected_hourglass_1",
        label: "updated-Lagrangian + kernel correction + hourglass α = 1 tangent-scaled (23.5)",
        apply: |s| {
            ul_corrected(s)?;
            s.sph.ul_hourglass = Some(UlHourglass { alpha: 1.0, scaling: HourglassScaling::Tangent });
            Ok(())
        },
    },
    Method { key: "tl_hourglass_0", label: "total-Lagrangian, hourglass α = 0", apply: |s| total_lagrangian(s, 0.0) },
    Method { key: "tl_hourglass_1", label: "total-Lagrangian, hourglass α = 1", apply: |s| total_lagrangian(s, 1.0) },
    Method {
        key: "tl_hourglass_1_tangent",
        label: "total-Lagrangian, hourglass α = 1 tangent-scaled",
        apply: |s| {
            total_lagrangian(s, 1.0)?;
            s.sph.hourglass_scaling = HourglassScaling::Tangent;
            Ok(())
        },
    },
    Method { key: "dp_matrix", label: "Dp matrix (case's SPH settings)", apply: |s| integrator(s, PlasticIntegrator::DpMatrix) },
    Method {
        key: "radial_return",
        label: "radial return (case's SPH settings)",
        apply: |s| integrator(s, PlasticIntegrator::RadialReturn),
    },
];

/// The artificial stress of the shipped updated-Lagrangian plate (Gray–Monaghan–Swift ε = 0.3,
/// n = 4; docs/theory.md (7.3)).
pub const ARTIFICIAL_STRESS: ArtificialStress = ArtificialStress { epsilon: 0.3, exponent: 4.0 };

/// The paper's sums: current configuration, uncorrected kernel gradient, no artificial stress.
/// The case's artificial viscosity is kept (the impacts need it; it is a case setting).
fn ul_plain(s: &mut Scene) -> Result<(), String> {
    s.sph.formulation = Formulation::UpdatedLagrangian;
    s.sph.gradient_correction = false;
    s.sph.artificial_stress = None;
    s.sph.hourglass_control = 0.0;
    s.sph.ul_hourglass = None;
    Ok(())
}

fn ul_artificial_stress(s: &mut Scene) -> Result<(), String> {
    ul_plain(s)?;
    s.sph.artificial_stress = Some(ARTIFICIAL_STRESS);
    Ok(())
}

fn ul_corrected(s: &mut Scene) -> Result<(), String> {
    ul_plain(s)?;
    s.sph.gradient_correction = true;
    Ok(())
}

/// Total-Lagrangian sums with the corrected reference gradient (the validator's rule) and
/// Ganzenmüller hourglass control α (docs/theory.md (12.8)).
fn total_lagrangian(s: &mut Scene, alpha: f64) -> Result<(), String> {
    if s.contact.model != ContactModel::None && s.bodies.len() > 1 {
        return Err("total-Lagrangian sums take no contact (fixed reference neighbours)".into());
    }
    s.sph.formulation = Formulation::TotalLagrangian;
    s.sph.gradient_correction = true;
    s.sph.artificial_stress = None;
    s.sph.hourglass_control = alpha;
    if s.sph.reorder == Reorder::Always {
        s.sph.reorder = Reorder::Auto;
    }
    Ok(())
}

/// Every von Mises material of the case integrated by `which`.
fn integrator(s: &mut Scene, which: PlasticIntegrator) -> Result<(), String> {
    let mut any = false;
    for m in &mut s.materials {
        if let Material::VonMises(v) = m {
            v.integrator = which;
            any = true;
        }
    }
    if any {
        Ok(())
    } else {
        Err("elastic case (no plastic material)".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique() {
        for (i, a) in METHODS.iter().enumerate() {
            assert!(METHODS[i + 1..].iter().all(|b| b.key != a.key), "{}", a.key);
        }
    }
}
