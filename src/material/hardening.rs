//! Hardening laws of the von Mises material (docs/theory.md (10.4)–(10.6); the paper's eq. 18):
//! flow stress σ_Y(ε̄p) and H' = dσ_Y/dε̄p.
//!
//! Valid inputs (checked by the scene validator, not here): σy > 0, ε̄p ≥ 0, and for the power
//! law C > 0, n ≥ 1; for the linear law H' ≥ 0. For those every function below is finite, σ_Y is
//! non-decreasing and concave in ε̄p, and H' ≥ 0 — the properties the local Newton solvers of
//! the radial return and of the closed forms rely on.

/// Isotropic hardening law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hardening {
    /// The paper's power law (its eq. 18, docs/theory.md (10.6)) integrated from first yield
    /// (10.4): ε̄p = C((σ̄/σy)ⁿ − 1), i.e. σ_Y = σy (1 + ε̄p/C)^(1/n), with C > 0 (dimensionless)
    /// and n ≥ 1.
    Power { c: f64, n: f64 },
    /// Constant hardening modulus H' ≥ 0 (Pa): σ_Y = σy + H' ε̄p.
    Linear { modulus: f64 },
    /// Perfect plasticity, H' = 0: σ_Y = σy.
    Perfect,
}

impl Hardening {
    /// Flow stress σ_Y(ε̄p) (Pa) for initial yield stress σy (Pa).
    #[inline]
    pub fn flow_stress(&self, yield_stress: f64, plastic_strain_eq: f64) -> f64 {
        match *self {
            // Virgin points (most of a body) skip the `powf`.
            Hardening::Power { .. } if plastic_strain_eq == 0.0 => yield_stress,
            Hardening::Power { c, n } => yield_stress * (1.0 + plastic_strain_eq / c).powf(1.0 / n),
            Hardening::Linear { modulus } => yield_stress + modulus * plastic_strain_eq,
            Hardening::Perfect => yield_stress,
        }
    }

    /// Plastic modulus H' = dσ_Y/dε̄p (Pa) at ε̄p (docs/theory.md (10.5)). For the power law this
    /// is (σy/(C n))·(σ_Y/σy)^(1−n), written as σ_Y / (n (C + ε̄p)) so that it costs one `powf`.
    #[inline]
    pub fn hardening_modulus(&self, yield_stress: f64, plastic_strain_eq: f64) -> f64 {
        self.flow_stress_and_modulus(yield_stress, plastic_strain_eq).1
    }

    /// (σ_Y, H') at ε̄p in one evaluation — what the local Newton iterations need.
    #[inline]
    pub fn flow_stress_and_modulus(&self, yield_stress: f64, plastic_strain_eq: f64) -> (f64, f64) {
        match *self {
            Hardening::Power { c, n } => {
                let sy = self.flow_stress(yield_stress, plastic_strain_eq);
                // dσ_Y/dε̄p = σy (1/n)(1 + ε̄p/C)^(1/n − 1) / C = σ_Y / (n (C + ε̄p)).
                (sy, sy / (n * (c + plastic_strain_eq)))
            }
            Hardening::Linear { modulus } => (yield_stress + modulus * plastic_strain_eq, modulus),
            Hardening::Perfect => (yield_stress, 0.0),
        }
    }

    /// H' written as a function of the current equivalent stress σ̄ instead of ε̄p — the form in
    /// which the paper states its eq. 18 (docs/theory.md (10.6)): H' = (σy/(C n)) (σ̄/σy)^(1−n).
    /// Equal to [`hardening_modulus`](Self::hardening_modulus) on the yield surface σ̄ = σ_Y(ε̄p);
    /// off it (the drift of the Dp-matrix integrator) the two differ.
    pub fn hardening_modulus_of_stress(&self, yield_stress: f64, equivalent_stress: f64) -> f64 {
        match *self {
            Hardening::Power { c, n } => yield_stress / (c * n) * (equivalent_stress / yield_stress).powf(1.0 - n),
            Hardening::Linear { modulus } => modulus,
            Hardening::Perfect => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SY: f64 = 100e6;
    const LAWS: [Hardening; 3] = [Hardening::Power { c: 0.002, n: 10.0 }, Hardening::Linear { modulus: 6.86e9 }, Hardening::Perfect];

    /// Finite, monotone, H' ≥ 0 and H' = dσ_Y/dε̄p (central difference, relative 1e-6: the
    /// truncation error of the difference is (h²/6)·σ_Y''' ≪ 1e-6 σ_Y' for h = 1e-4 max(ε̄p, 1e-3)).
    #[test]
    fn finite_monotone_and_derivative_matches() {
        for law in LAWS {
            let mut prev = 0.0;
            for k in -12..=3 {
                let p = if k == -12 { 0.0 } else { 10f64.powi(k) };
                let (s, h) = law.flow_stress_and_modulus(SY, p);
                assert!(s.is_finite() && h.is_finite() && h >= 0.0, "{law:?} at {p}");
                assert!(s >= prev);
                prev = s;
                assert_eq!(s, law.flow_stress(SY, p));
                if p > 0.0 {
                    let d = 1e-4 * p.max(1e-3);
                    let fd = (law.flow_stress(SY, p + d) - law.flow_stress(SY, p - d)) / (2.0 * d);
                    assert!((fd - h).abs() <= 1e-6 * h.max(1.0), "{law:?} at {p}: {fd} vs {h}");
                }
                let h_of_s = law.hardening_modulus_of_stress(SY, s);
                assert!((h_of_s - h).abs() <= 1e-12 * h.max(1.0), "{law:?}: eq. 18 forms differ");
            }
        }
    }
}
