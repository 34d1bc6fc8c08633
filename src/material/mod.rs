//! Constitutive models: what turns a strain increment into a stress (DESIGN §2, eq. 12–19).
//!
//! The solver calls [`Material::update`] once per particle per step with the strain increment
//! Δε = ε̇·Δt (the Jaumann rotation has already been applied to σ by the caller). Elastic
//! materials carry no per-particle state; plastic ones carry a [`PlasticPoint`] per particle,
//! stored only for the bodies that need it. Adding a material means adding a variant here;
//! the force loops never see it.

pub mod elastic;
pub mod hardening;
pub mod point_driver;
pub mod von_mises;

pub use elastic::Elastic;
pub use hardening::Hardening;
pub use von_mises::{PlasticIntegrator, VonMises};

use crate::math::SymTensor;

/// Per-particle plastic state of a plastic body.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlasticPoint {
    /// Equivalent plastic strain ε̄p (dimensionless).
    pub plastic_strain_eq: f64,
    /// True if the last update was plastic loading ("yielding now").
    pub yielding: bool,
}

/// A constitutive model of one named material of a scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    Elastic(Elastic),
    VonMises(VonMises),
}

impl Material {
    /// The elastic constants (every model has them: the stable time step and contact use them).
    pub fn elastic(&self) -> &Elastic {
        match self {
            Material::Elastic(e) => e,
            Material::VonMises(v) => &v.elastic,
        }
    }

    pub fn is_plastic(&self) -> bool {
        matches!(self, Material::VonMises(_))
    }

    /// Stress update for a strain increment Δε (tensor components). `point` is `None` for
    /// elastic materials.
    #[inline]
    pub fn update(&self, stress: &mut SymTensor, strain_increment: &SymTensor, point: Option<&mut PlasticPoint>) {
        match self {
            Material::Elastic(e) => *stress += e.stress_increment(strain_increment),
            Material::VonMises(v) => {
                let p = point.expect("plastic material needs a PlasticPoint");
                v.update(stress, strain_increment, p)
            }
        }
    }

    /// Plane-stress update: finds Δε_zz so that σ_zz stays zero (the in-plane components of
    /// `strain_increment` are given; its zz, yz and zx entries are ignored). Returns Δε_zz.
    pub fn update_plane_stress(
        &self,
        stress: &mut SymTensor,
        strain_increment: &SymTensor,
        mut point: Option<&mut PlasticPoint>,
    ) -> f64 {
        let e = self.elastic();
        let (lambda, g) = (e.lame_lambda(), e.shear_modulus());
        let mut inc = *strain_increment;
        inc.0[3] = 0.0;
        inc.0[4] = 0.0;
        // Elastic guess, exact for Hooke's law.
        inc.0[2] = -(stress.0[2] + lambda * (inc.0[0] + inc.0[1])) / (lambda + 2.0 * g);
        if !self.is_plastic() {
            self.update(stress, &inc, None);
            stress.0[2] = 0.0;
            return inc.0[2];
        }
        // Plastic: secant iteration on σzz(Δε_zz) = 0 with the update as a black box.
        let start_stress = *stress;
        let start_point = point.as_deref().copied();
        let trial = |dezz: f64, point: &mut Option<&mut PlasticPoint>| -> (SymTensor, Option<PlasticPoint>) {
            let mut s = start_stress;
            let mut p = start_point;
            let mut i = inc;
            i.0[2] = dezz;
            self.update(&mut s, &i, p.as_mut());
            let _ = point;
            (s, p)
        };
        let mut x0 = inc.0[2];
        let (mut s0, mut p0) = trial(x0, &mut point);
        let mut x1 = x0 - s0.0[2] / (lambda + 2.0 * g);
        let scale = e.youngs_modulus * 1e-14 + start_stress.norm() * 1e-14;
        for _ in 0..30 {
            if s0.0[2].abs() <= scale {
                break;
            }
            let (s1, p1) = trial(x1, &mut point);
            let denom = s1.0[2] - s0.0[2];
            let x2 = if denom.abs() > 0.0 { x1 - s1.0[2] * (x1 - x0) / denom } else { x1 };
            x0 = x1;
            s0 = s1;
            p0 = p1;
            x1 = x2;
        }
        *stress = s0;
        stress.0[2] = 0.0;
        if let (Some(dst), Some(src)) = (point, p0) {
            *dst = src;
        }
        x0
    }
}
