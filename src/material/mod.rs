//! Constitutive models: what turns a strain increment into a stress (docs/theory.md §9–§11).
//!
//! The solver calls [`Material::update`] once per particle per step with the strain increment
//! Δε = ε̇·Δt (the Jaumann rotation has already been applied to σ by the caller). Elastic
//! materials carry no per-particle state; plastic ones carry a [`PlasticPoint`] per particle,
//! stored only for the bodies that need it. Adding a material means adding a variant here;
//! the force loops never see it.

pub mod elastic;
pub mod failure;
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
    /// True once ε̄p has reached the material's failure strain (docs/theory.md §26): from then
    /// on the particle carries pressure in compression only.
    pub failed: bool,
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

    /// E_t/E, the uniaxial elastic-plastic tangent over Young's modulus of yielded material
    /// (ε̄p > 0), H'(ε̄p)/(E + H') (docs/theory.md (12.9)); 1 for an elastic material or a
    /// point that has not yielded.
    pub fn tangent_ratio(&self, point: &PlasticPoint) -> f64 {
        match self {
            Material::VonMises(v) if point.plastic_strain_eq > 0.0 => {
                let h = v.hardening.hardening_modulus(v.yield_stress, point.plastic_strain_eq);
                h / (v.elastic.youngs_modulus + h)
            }
            _ => 1.0,
        }
    }

    /// True for a material with a failure strain (docs/theory.md §26).
    pub fn can_fail(&self) -> bool {
        matches!(self, Material::VonMises(v) if v.failure_strain.is_finite())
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

    /// Plane-stress update (docs/theory.md (11.2)): finds Δε_zz so that σ_zz after the step is zero
    /// (the in-plane components xx, yy, xy of `strain_increment` are given; its zz, yz and zx
    /// entries are ignored, Δε_yz = Δε_zx = 0). Returns Δε_zz.
    ///
    /// Elastic materials: the closed form Δε_zz = −(σ_zz + λ(Δε_xx + Δε_yy))/(λ + 2G).
    /// Plastic materials: secant iteration on σ_zz(Δε_zz) = 0 with the 3D update as a black box
    /// (either integrator), started from the elastic value and the elastic tangent λ + 2G, to
    /// |σ_zz| ≤ 1e-13·(|σ|∞ + |De:Δε|∞) (at most 50 iterations; the tangent dσ_zz/dΔε_zz
    /// lies in (0, λ + 2G], so the iteration converges). σ_zz is left as computed, not forced
    /// to zero, so the residual stays visible.
    ///
    /// # Panics
    /// If the material is plastic and `point` is `None` (a programming error, as in `update`).
    pub fn update_plane_stress(&self, stress: &mut SymTensor, strain_increment: &SymTensor, point: Option<&mut PlasticPoint>) -> f64 {
        let e = self.elastic();
        let (lambda, m) = (e.lame_lambda(), e.p_wave_modulus());
        let mut inc = *strain_increment;
        inc.0[3] = 0.0;
        inc.0[4] = 0.0;
        // Elastic value, exact for Hooke's law.
        inc.0[2] = -(stress.0[2] + lambda * (inc.0[0] + inc.0[1])) / m;
        let point = match (self, point) {
            (Material::Elastic(_), _) => {
                self.update(stress, &inc, None);
                return inc.0[2];
            }
            (Material::VonMises(_), p) => p.expect("plastic material needs a PlasticPoint"),
        };
        let start_stress = *stress;
        let start_point = *point;
        let trial = |dezz: f64| -> (SymTensor, PlasticPoint) {
            let mut s = start_stress;
            let mut p = start_point;
            let mut i = inc;
            i.0[2] = dezz;
            self.update(&mut s, &i, Some(&mut p));
            (s, p)
        };
        let amax = |t: &SymTensor| t.0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-13 * (amax(&start_stress) + amax(&e.stress_increment(&inc))) + f64::MIN_POSITIVE;
        let mut x0 = inc.0[2];
        let (mut s0, mut p0) = trial(x0);
        let mut x1 = x0 - s0.0[2] / m;
        for _ in 0..50 {
            if s0.0[2].abs() <= tol {
                break;
            }
            let (s1, p1) = trial(x1);
            let denom = s1.0[2] - s0.0[2];
            let secant = x1 - s1.0[2] * (x1 - x0) / denom;
            // Fall back to the elastic tangent where the secant is undefined.
            let x2 = if secant.is_finite() { secant } else { x1 - s1.0[2] / m };
            if s1.0[2].abs() <= s0.0[2].abs() {
                (x0, s0, p0) = (x1, s1, p1);
                x1 = x2;
            } else {
                // Keep the best iterate as x0; try from the secant point again.
                x1 = x2;
            }
            if x1 == x0 {
                break;
            }
        }
        *stress = s0;
        *point = p0;
        x0
    }
}
