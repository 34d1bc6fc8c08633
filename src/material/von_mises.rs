//! Von Mises plasticity with isotropic hardening: the paper's Dp matrix (eq. 16–19) and radial
//! return. PLACEHOLDER: being written (issue 3).

use super::{Elastic, Hardening, PlasticPoint};
use crate::math::SymTensor;

/// How the elastic-plastic stress update is integrated over a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlasticIntegrator {
    /// The paper's forward tangent Dp = De − 9G²/((H'+3G)σ̄²) s sᵀ, step split at first yield.
    DpMatrix,
    /// Elastic predictor, return to the yield surface (unconditionally stable).
    RadialReturn,
}

/// Von Mises material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VonMises {
    pub elastic: Elastic,
    /// Initial yield stress σy (Pa).
    pub yield_stress: f64,
    pub hardening: Hardening,
    pub integrator: PlasticIntegrator,
}

impl VonMises {
    /// Update `stress` by the strain increment `de`, advancing the plastic state `point`.
    pub fn update(&self, stress: &mut SymTensor, de: &SymTensor, point: &mut PlasticPoint) {
        let _ = (stress, de, point);
        unimplemented!("von Mises update: issue 3")
    }
}
