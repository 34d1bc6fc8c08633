//! Lamé's closed forms for thick-walled vessels under internal pressure (docs/theory.md (19.5)–
//! (19.6)): a cylinder in plane strain and a hollow sphere, linear elastic, small strain.
//! Stresses in Pa (tension positive), displacements in m; `p` > 0 pushes the bore outward.

use crate::material::Elastic;

/// Which vessel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vessel {
    /// A long tube in plane strain (2D ring).
    Cylinder,
    /// A hollow sphere.
    Sphere,
}

/// A thick-walled vessel of inner radius a and outer radius b (m) under internal pressure p (Pa),
/// free outside.
#[derive(Clone, Copy, Debug)]
pub struct Lame {
    pub vessel: Vessel,
    pub inner_radius: f64,
    pub outer_radius: f64,
    pub pressure: f64,
}

impl Lame {
    /// The exponent n of the solution's r^−n terms: 2 (cylinder) or 3 (sphere).
    fn n(&self) -> i32 {
        match self.vessel {
            Vessel::Cylinder => 2,
            Vessel::Sphere => 3,
        }
    }

    /// p aⁿ / (bⁿ − aⁿ) (Pa).
    fn scale(&self) -> f64 {
        let n = self.n();
        let (a, b) = (self.inner_radius.powi(n), self.outer_radius.powi(n));
        self.pressure * a / (b - a)
    }

    /// Radial stress σ_r(r) (Pa) (19.5): −p at r = a, 0 at r = b.
    pub fn radial_stress(&self, r: f64) -> f64 {
        let n = self.n();
        self.scale() * (1.0 - (self.outer_radius / r).powi(n))
    }

    /// Hoop stress σ_θ(r) (Pa) (19.5).
    pub fn hoop_stress(&self, r: f64) -> f64 {
        let n = self.n();
        self.scale() * (1.0 + (self.outer_radius / r).powi(n) / (n - 1) as f64)
    }

    /// Radial displacement u(r) (m) (19.6).
    pub fn radial_displacement(&self, r: f64, e: &Elastic) -> f64 {
        let (big_e, nu) = (e.youngs_modulus, e.poisson_ratio);
        let b = self.outer_radius;
        match self.vessel {
            Vessel::Cylinder => (1.0 + nu) / big_e * self.scale() * ((1.0 - 2.0 * nu) * r + b * b / r),
            Vessel::Sphere => self.scale() / big_e * ((1.0 - 2.0 * nu) * r + (1.0 + nu) * b.powi(3) / (2.0 * r * r)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Elastic {
        Elastic { density: 7850.0, youngs_modulus: 200e9, poisson_ratio: 0.3 }
    }

    /// The closed forms satisfy their boundary conditions, equilibrium dσ_r/dr + (n−1)(σ_r − σ_θ)/r
    /// = 0 (by a central difference) and Hooke's law with the strains of u (ε_r = u', ε_θ = u/r):
    /// checks of the formulas against the governing equations, not against themselves.
    #[test]
    fn lame_solutions_satisfy_the_field_equations() {
        let e = steel();
        let (big_e, nu) = (e.youngs_modulus, e.poisson_ratio);
        for vessel in [Vessel::Cylinder, Vessel::Sphere] {
            let l = Lame { vessel, inner_radius: 0.01, outer_radius: 0.02, pressure: 1e6 };
            assert!((l.radial_stress(0.01) + 1e6).abs() < 1e-6);
            assert!(l.radial_stress(0.02).abs() < 1e-6);
            let m = (l.n() - 1) as f64;
            for r in [0.011, 0.014, 0.019] {
                let h = 1e-6;
                let dsr = (l.radial_stress(r + h) - l.radial_stress(r - h)) / (2.0 * h);
                let eq = dsr + m * (l.radial_stress(r) - l.hoop_stress(r)) / r;
                assert!(eq.abs() < 1e-6 * 1e6 / r, "{vessel:?} equilibrium {eq}");
                let er = (l.radial_displacement(r + h, &e) - l.radial_displacement(r - h, &e)) / (2.0 * h);
                let et = l.radial_displacement(r, &e) / r;
                let (sr, st) = (l.radial_stress(r), l.hoop_stress(r));
                // Hooke: cylinder in plane strain (σ_z = ν(σ_r + σ_θ)), sphere with two hoop directions.
                let (er_h, et_h) = match vessel {
                    Vessel::Cylinder => {
                        let sz = nu * (sr + st);
                        ((sr - nu * (st + sz)) / big_e, (st - nu * (sr + sz)) / big_e)
                    }
                    Vessel::Sphere => ((sr - 2.0 * nu * st) / big_e, (st - nu * (sr + st)) / big_e),
                };
                assert!((er - er_h).abs() < 1e-6 * er_h.abs().max(1e-9), "{vessel:?} ε_r {er} vs {er_h}");
                assert!((et - et_h).abs() < 1e-9 * et_h.abs(), "{vessel:?} ε_θ {et} vs {et_h}");
            }
        }
    }
}
