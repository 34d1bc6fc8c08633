//! Von Mises plasticity with isotropic hardening: the paper's Dp matrix (docs/theory.md
//! (10.7)–(10.9), the paper's eqs. 16–19) and radial return (docs/theory.md (10.10)–(10.11)).
//!
//! Notation: G shear modulus, s = dev σ, σ̄ = sqrt(3/2 s:s) (10.2), σ_Y(ε̄p) the flow stress
//! of the hardening law (10.4), H' = dσ_Y/dε̄p (10.5), yield function f = σ̄ − σ_Y(ε̄p). Strain
//! increments are tensor components (the shears of [`SymTensor`] are ε_ij, not γ_ij = 2ε_ij),
//! so the Voigt product sᵀ·Δε of (10.8) with engineering shears is the full contraction s:Δε.
//!
//! Associated flow: Δεp = Δλ n with n = ∂f/∂σ = (3/2) s/σ̄, so that
//! Δε̄p = sqrt(2/3 Δεp:Δεp) = Δλ (because n:n = 3/2). Consistency n:Δσ = H' Δε̄p with
//! Δσ = De:(Δε − Δλ n), n:De:Δε = 2G n:Δε = 3G (s:Δε)/σ̄ and n:De:n = 2G n:n = 3G gives
//!
//! ```text
//!     Δε̄p = Δλ = 3G (s:Δε) / ((H' + 3G) σ̄)                                   (10.8)
//!     Δσ  = De:Δε − 2G Δλ n = De:Δε − 9G² / ((H' + 3G) σ̄²) · s (s:Δε)       (10.8)
//! ```

use super::{failure, Elastic, Hardening, PlasticPoint};
use crate::math::SymTensor;

/// Relative tolerance of "on the yield surface" for the Dp-matrix integrator: a stress with
/// σ̄ ≥ (1 − `YIELD_SURFACE_TOL`)·σ_Y(ε̄p) is on the surface (a stress outside it, f > 0, is the
/// drift of the forward tangent and counts as on it too). 1e-8 is far above the round-off of
/// the elastic-plastic split (≈1e-15 relative), so a point that was split onto the surface is
/// recognised on the next step, and far below any error the Dp integrator makes, so treating a
/// point that close as plastic changes nothing measurable.
pub const YIELD_SURFACE_TOL: f64 = 1e-8;

/// Relative tolerance of the local Newton iteration of the radial return (power law):
/// |f|/σ_Y ≤ this after the return.
pub const RETURN_TOL: f64 = 1e-13;

/// How the elastic-plastic stress update is integrated over a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlasticIntegrator {
    /// The paper's forward tangent Dp = De − 9G²/((H'+3G)σ̄²) s sᵀ (10.8), step split at
    /// first yield, no return to the yield surface (it drifts: first order in the step).
    DpMatrix,
    /// Elastic predictor, return to the yield surface along the deviatoric trial direction
    /// (backward Euler; unconditionally stable, on the surface to round-off).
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
    /// Equivalent plastic strain at failure ε̄f (dimensionless, > 0); `f64::INFINITY` for a
    /// material that never fails (docs/theory.md §26).
    pub failure_strain: f64,
}

impl VonMises {
    /// Flow stress σ_Y(ε̄p) (Pa) of this material.
    #[inline]
    pub fn flow_stress(&self, plastic_strain_eq: f64) -> f64 {
        self.hardening.flow_stress(self.yield_stress, plastic_strain_eq)
    }

    /// Yield function f = σ̄ − σ_Y(ε̄p) (Pa): negative inside, zero on the surface.
    #[inline]
    pub fn yield_function(&self, stress: &SymTensor, point: &PlasticPoint) -> f64 {
        stress.von_mises() - self.flow_stress(point.plastic_strain_eq)
    }

    /// Update `stress` by the strain increment `de` (tensor components), advancing the plastic
    /// state `point`. The caller has already applied the Jaumann rotation to `stress`.
    /// Sets `point.yielding` to "this step had plastic loading". No allocation, no panic.
    /// A point that has failed, or fails in this step (ε̄p ≥ ε̄f), is left with the
    /// compression-only pressure of docs/theory.md (26.1)–(26.2).
    #[inline]
    pub fn update(&self, stress: &mut SymTensor, de: &SymTensor, point: &mut PlasticPoint) {
        if point.failed {
            failure::failed_update(&self.elastic, stress, de);
            point.yielding = false;
            return;
        }
        match self.integrator {
            PlasticIntegrator::DpMatrix => self.update_dp_matrix(stress, de, point),
            PlasticIntegrator::RadialReturn => self.update_radial_return(stress, de, point),
        }
        if point.plastic_strain_eq >= self.failure_strain {
            point.failed = true;
            *stress = failure::compression_only(stress);
        }
    }

    /// The paper's integrator (docs/theory.md (10.9)), forward Euler on the elastic-plastic
    /// tangent:
    ///
    /// 1. If the stress is inside the surface (σ̄ < (1 − [`YIELD_SURFACE_TOL`]) σ_Y) and the
    ///    elastic trial σ + De:Δε stays inside, the step is elastic.
    /// 2. If the trial crosses the surface, the step is split at the elastic fraction α ∈ (0, 1)
    ///    with f(σ + α De:Δε) = 0. With s(α) = s + α Δs, Δs = 2G dev Δε, this is the quadratic
    ///    (3/2)Δs:Δs α² + 3 s:Δs α + (σ̄² − σ_Y²) = 0, whose constant term is negative, so it has
    ///    exactly one positive root (taken in its cancellation-free form).
    /// 3. On the surface (also after the split) and loading, s:Δε > 0: Δσ = Dp:(1−α)Δε with H'
    ///    at the current ε̄p and σ̄ of the current stress, and
    ///    Δε̄p = 3G s:((1−α)Δε) / ((H' + 3G) σ̄). Unloading or neutral (s:Δε ≤ 0): De.
    ///
    /// No return to the surface: the stress drifts off it by O(Δε) over a path, measured in
    /// `tests/integration/material_point.rs`.
    pub fn update_dp_matrix(&self, stress: &mut SymTensor, de: &SymTensor, point: &mut PlasticPoint) {
        let g = self.elastic.shear_modulus();
        let de_el = self.elastic.stress_increment(de); // De:Δε
        let (sy, h) = self.hardening.flow_stress_and_modulus(self.yield_stress, point.plastic_strain_eq);
        let sy2 = sy * sy;
        let mut s = stress.deviator();
        let mut sbar2 = 1.5 * s.ddot(&s); // σ̄², docs/theory.md (10.2)
        let mut rest = 1.0; // fraction of Δε still to integrate
        let on_surface = sbar2 >= sy2 * (1.0 - YIELD_SURFACE_TOL) * (1.0 - YIELD_SURFACE_TOL);
        if !on_surface {
            let ds = de_el.deviator();
            let st = s + ds;
            let trial2 = 1.5 * st.ddot(&st);
            if trial2 <= sy2 {
                *stress += de_el;
                point.yielding = false;
                return;
            }
            // Elastic fraction α: a α² + b α + c = 0, a > 0, c < 0.
            let a = 1.5 * ds.ddot(&ds);
            let b = 3.0 * s.ddot(&ds);
            let c = sbar2 - sy2;
            let sq = (b * b - 4.0 * a * c).max(0.0).sqrt();
            let alpha = if b >= 0.0 { -2.0 * c / (b + sq) } else { (sq - b) / (2.0 * a) };
            let alpha = alpha.clamp(0.0, 1.0);
            *stress += de_el * alpha;
            rest = 1.0 - alpha;
            s = stress.deviator();
            sbar2 = 1.5 * s.ddot(&s);
        }
        let sde = s.ddot(de) * rest; // s:((1−α)Δε); s is traceless so only dev Δε counts
        if sde <= 0.0 || sbar2 <= 0.0 {
            // Elastic unloading (or neutral loading) from the surface.
            *stress += de_el * rest;
            point.yielding = false;
            return;
        }
        let h3g = h + 3.0 * g;
        // docs/theory.md (10.8) in tensor form: Δσ = De:Δε − 9G²/((H'+3G)σ̄²) s (s:Δε).
        *stress += de_el * rest - s * (9.0 * g * g / (h3g * sbar2) * sde);
        point.plastic_strain_eq += 3.0 * g * sde / (h3g * sbar2.sqrt());
        point.yielding = true;
    }

    /// Radial return (backward Euler, Wilkins / Simo–Hughes; docs/theory.md (10.10)–(10.11)):
    /// elastic trial σ_tr = σ + De:Δε, q_tr = σ̄(σ_tr). If f_tr = q_tr − σ_Y(ε̄p) > 0, find
    /// Δγ = Δε̄p ≥ 0 with
    ///
    /// ```text
    ///     q_tr − 3G Δγ − σ_Y(ε̄p + Δγ) = 0
    /// ```
    ///
    /// (closed form Δγ = f_tr/(3G + H') for linear and perfect hardening; Newton for the power
    /// law) and scale the trial deviator: s = (1 − 3GΔγ/q_tr) s_tr, pressure unchanged.
    pub fn update_radial_return(&self, stress: &mut SymTensor, de: &SymTensor, point: &mut PlasticPoint) {
        let g = self.elastic.shear_modulus();
        let trial = *stress + self.elastic.stress_increment(de);
        let s_tr = trial.deviator();
        let q_tr = (1.5 * s_tr.ddot(&s_tr)).sqrt();
        let p = point.plastic_strain_eq;
        let (sy, h) = self.hardening.flow_stress_and_modulus(self.yield_stress, p);
        let f_tr = q_tr - sy;
        if f_tr <= 0.0 {
            *stress = trial;
            point.yielding = false;
            return;
        }
        let dgamma = match self.hardening {
            Hardening::Linear { modulus } => f_tr / (3.0 * g + modulus),
            Hardening::Perfect => f_tr / (3.0 * g),
            Hardening::Power { .. } => self.power_law_return(q_tr, p, f_tr, h, g),
        };
        *stress = trial - s_tr * (3.0 * g * dgamma / q_tr);
        point.plastic_strain_eq = p + dgamma;
        point.yielding = true;
    }

    /// Δγ of the radial return for a general (concave, non-decreasing) hardening law.
    /// r(Δγ) = q_tr − 3GΔγ − σ_Y(ε̄p + Δγ) is decreasing and convex with r(0) = f_tr > 0 and
    /// r(f_tr/3G) ≤ 0, so Newton from 0 increases monotonically onto the root without
    /// overshoot; the bracket [0, f_tr/3G] with bisection guards against round-off anyway.
    /// The first Newton step, f_tr/(3G + H'(ε̄p)), uses the H' the caller already has.
    fn power_law_return(&self, q_tr: f64, p: f64, f_tr: f64, h0: f64, g: f64) -> f64 {
        let g3 = 3.0 * g;
        let (mut lo, mut hi) = (0.0, f_tr / g3);
        let mut x = f_tr / (g3 + h0);
        for _ in 0..60 {
            let (sy, h) = self.hardening.flow_stress_and_modulus(self.yield_stress, p + x);
            let r = q_tr - g3 * x - sy;
            if r.abs() <= RETURN_TOL * sy {
                break;
            }
            if r > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let mut next = x + r / (g3 + h);
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if next == x {
                break;
            }
            x = next;
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    fn aluminium(hardening: Hardening, integrator: PlasticIntegrator) -> VonMises {
        VonMises {
            elastic: Elastic { density: 2700.0, youngs_modulus: 68.6e9, poisson_ratio: 0.3 },
            yield_stress: 100e6,
            hardening,
            integrator,
            failure_strain: f64::INFINITY,
        }
    }

    /// The tensor form used in `update_dp_matrix` equals (10.8) (the paper's eq. 16) written as a
    /// 6×6 Voigt matrix acting on engineering shear strains (γ = 2ε), to round-off.
    #[test]
    fn dp_tensor_form_equals_voigt_matrix_of_eq16() {
        let m = aluminium(Hardening::Power { c: 0.002, n: 10.0 }, PlasticIntegrator::DpMatrix);
        let (l, g) = (m.elastic.lame_lambda(), m.elastic.shear_modulus());
        // A stress on the yield surface with all six components non-zero.
        let dir = SymTensor::new(1.0, -0.3, 0.2, 0.4, -0.5, 0.7);
        let mut point = PlasticPoint { plastic_strain_eq: 0.01, ..Default::default() };
        let sy = m.flow_stress(point.plastic_strain_eq);
        let sigma = dir * (sy / dir.von_mises()) + SymTensor::IDENTITY * 3e7;
        let h = m.hardening.hardening_modulus(m.yield_stress, point.plastic_strain_eq);
        let s = sigma.deviator();
        let sbar = sigma.von_mises();
        let mut de_m = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            for j in 0..3 {
                de_m[(i, j)] = l;
            }
            de_m[(i, i)] += 2.0 * g;
            de_m[(i + 3, i + 3)] = g;
        }
        let sv = SVector::<f64, 6>::from_row_slice(&s.0);
        let dp = de_m - sv * sv.transpose() * (9.0 * g * g / ((h + 3.0 * g) * sbar * sbar));
        let de = SymTensor::new(2e-6, -1e-6, 0.5e-6, 0.3e-6, 0.1e-6, -0.2e-6);
        assert!(s.ddot(&de) > 0.0);
        let mut gamma = de.0;
        for v in &mut gamma[3..] {
            *v *= 2.0;
        }
        let expected = dp * SVector::<f64, 6>::from_row_slice(&gamma);
        let mut stress = sigma;
        m.update(&mut stress, &de, &mut point);
        assert!(point.yielding);
        for k in 0..6 {
            let got = stress.0[k] - sigma.0[k];
            assert!((got - expected[k]).abs() < 1e-9 * expected.amax(), "component {k}");
        }
    }

    /// The elastic-plastic split puts the stress on the surface: a step that ends exactly at
    /// the crossing (α = 1) leaves f = 0 to round-off, and both integrators agree with Hooke's
    /// law below yield.
    #[test]
    fn split_lands_on_surface_and_elastic_steps_are_hooke() {
        for integrator in [PlasticIntegrator::DpMatrix, PlasticIntegrator::RadialReturn] {
            let m = aluminium(Hardening::Linear { modulus: 6.86e9 }, integrator);
            let de = SymTensor::new(1.0, -0.2, 0.1, 0.3, 0.0, 0.5);
            let scale = m.yield_stress / m.elastic.stress_increment(&de).von_mises();
            let mut s = SymTensor::IDENTITY * 1e7;
            let mut p = PlasticPoint::default();
            m.update(&mut s, &(de * (0.5 * scale)), &mut p);
            let hooke = SymTensor::IDENTITY * 1e7 + m.elastic.stress_increment(&(de * (0.5 * scale)));
            assert!((s - hooke).norm() < 1e-6 && !p.yielding);
            m.update(&mut s, &(de * scale), &mut p);
            assert!(p.yielding && p.plastic_strain_eq > 0.0);
            let f = m.yield_function(&s, &p);
            assert!(f.abs() < 1e-10 * m.yield_stress, "{integrator:?}: f = {f}");
        }
    }
}
