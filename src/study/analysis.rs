//! Richardson extrapolation and the grid convergence index (GCI) of a quantity computed at a
//! ladder of spacings (docs/theory.md §22). Pure numbers in, pure numbers out: no I/O.
//!
//! Levels are numbered as in Roache: 1 the finest spacing h₁, 2 the next, 3 the next; the
//! refinement ratios are r₂₁ = h₂/h₁ and r₃₂ = h₃/h₂ (> 1), the differences ε₂₁ = f₂ − f₁ and
//! ε₃₂ = f₃ − f₂. Their ratio R = ε₂₁/ε₃₂ classifies the levels before anything is fitted
//! (uniform ratio; non-uniform: 1 replaced by ln r₂₁/ln r₃₂): 0 < R < 1 monotone convergence
//! (fitted), −1 < R < 0 oscillatory convergence, |R| ≥ 1 divergence (never fitted: reported as
//! such).

use serde::Serialize;

/// One level of a study: a spacing (m) and the value of the quantity there (its own unit).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Level {
    pub spacing: f64,
    pub value: f64,
}

/// How the finest three (or two) levels behave.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Convergence {
    /// 0 < R < 1: the differences shrink with the same sign; order, extrapolation and GCI fitted.
    Monotone,
    /// −1 < R < 0: the differences shrink but alternate in sign; not fitted.
    Oscillatory,
    /// R ≥ 1: the differences grow with refinement, same sign; not fitted.
    MonotoneDivergence,
    /// R ≤ −1: the differences grow and alternate; not fitted.
    OscillatoryDivergence,
    /// All levels agree to round-off: the value is converged (GCI 0).
    Identical,
    /// The finer difference vanishes but the coarser does not (R = 0 exactly): no order can be
    /// fitted.
    Degenerate,
    /// Two levels only: the order is the assumed one, safety factor 3 (Roache).
    TwoLevels,
    /// Monotone differences but no positive order solves the non-uniform-ratio equation.
    NoOrder,
}

impl Convergence {
    /// True when an order, an extrapolation and a GCI were computed.
    pub fn fitted(self) -> bool {
        matches!(self, Convergence::Monotone | Convergence::TwoLevels | Convergence::Identical)
    }
}

/// Roache's safety factor with three or more levels (observed order).
pub const SAFETY_FACTOR_THREE: f64 = 1.25;
/// Roache's safety factor with two levels (assumed order).
pub const SAFETY_FACTOR_TWO: f64 = 3.0;
/// |GCI₂₃ / (r₂₁^p GCI₁₂) − 1| at or below this counts as the asymptotic range.
pub const ASYMPTOTIC_TOLERANCE: f64 = 0.1;

/// The analysis of one quantity at one time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    pub convergence: Convergence,
    /// Refinement ratios r₂₁ and (three levels) r₃₂.
    pub refinement: Vec<f64>,
    /// R = ε₂₁ / ε₃₂ (three levels).
    pub difference_ratio: Option<f64>,
    /// The order p: observed (three levels) or assumed (two levels).
    pub order: Option<f64>,
    pub order_assumed: bool,
    /// Richardson-extrapolated value f₁ + (f₁ − f₂)/(r₂₁^p − 1).
    pub extrapolated: Option<f64>,
    /// Relative GCI of the finest level, Fs |ε₂₁/f₁| / (r₂₁^p − 1): the error band is
    /// f₁ (1 ± GCI₁₂).
    pub gci_fine: Option<f64>,
    /// Relative GCI of the middle level, Fs |ε₃₂/f₂| / (r₃₂^p − 1).
    pub gci_coarse: Option<f64>,
    pub safety_factor: f64,
    /// GCI₂₃ / (r₂₁^p GCI₁₂) with p from the next-coarser triplet when there are four or more
    /// levels, else with the observed p (then it equals |f₁/f₂| by construction).
    pub asymptotic_ratio: Option<f64>,
    /// The order used in `asymptotic_ratio`.
    pub asymptotic_order: Option<f64>,
    /// |asymptotic_ratio − 1| ≤ [`ASYMPTOTIC_TOLERANCE`].
    pub asymptotic: Option<bool>,
    /// False when the asymptotic check could only use the triplet's own order (three levels):
    /// a necessary condition, not a test.
    pub asymptotic_independent: bool,
}

/// Relative scale below which two values count as equal (round-off of the outputs).
const ROUND_OFF: f64 = 1e-12;

/// Analyses levels given in any order (sorted here, finest first). Two levels use the
/// `assumed_order` and safety factor 3; three or more use the finest three, safety factor 1.25,
/// and a fourth level (if any) for the asymptotic check. Fewer than two levels, repeated
/// spacings or non-finite values are refused with a message.
pub fn analyse(levels: &[Level], assumed_order: f64) -> Result<Estimate, String> {
    if levels.len() < 2 {
        return Err(format!("{} level(s): a study needs at least two", levels.len()));
    }
    let mut l: Vec<Level> = levels.to_vec();
    if l.iter().any(|v| !(v.spacing > 0.0) || !v.spacing.is_finite() || !v.value.is_finite()) {
        return Err("a level has a non-positive or non-finite spacing or a non-finite value".into());
    }
    l.sort_by(|a, b| a.spacing.partial_cmp(&b.spacing).unwrap());
    for w in l.windows(2) {
        if w[1].spacing / w[0].spacing < 1.0 + 1e-9 {
            return Err(format!("spacing {:e} m appears twice: refinement ratios must exceed 1", w[0].spacing));
        }
    }
    let (f1, f2) = (l[0].value, l[1].value);
    let r21 = l[1].spacing / l[0].spacing;
    let scale = l.iter().map(|v| v.value.abs()).fold(0.0, f64::max);
    let same = |a: f64, b: f64| (a - b).abs() <= ROUND_OFF * scale;
    let mut e = Estimate {
        convergence: Convergence::TwoLevels,
        refinement: vec![r21],
        difference_ratio: None,
        order: None,
        order_assumed: false,
        extrapolated: None,
        gci_fine: None,
        gci_coarse: None,
        safety_factor: SAFETY_FACTOR_TWO,
        asymptotic_ratio: None,
        asymptotic_order: None,
        asymptotic: None,
        asymptotic_independent: false,
    };
    if l.len() == 2 {
        // Roache's two-level GCI: the order cannot be observed, so it is assumed, with Fs = 3.
        e.order = Some(assumed_order);
        e.order_assumed = true;
        if same(f1, f2) {
            e.convergence = Convergence::Identical;
            e.extrapolated = Some(f1);
            e.gci_fine = Some(0.0);
        } else {
            e.extrapolated = Some(extrapolate(f1, f2, r21, assumed_order));
            e.gci_fine = Some(gci(SAFETY_FACTOR_TWO, f1, f2, r21, assumed_order));
        }
        return Ok(e);
    }
    e.safety_factor = SAFETY_FACTOR_THREE;
    let f3 = l[2].value;
    let r32 = l[2].spacing / l[1].spacing;
    e.refinement.push(r32);
    if same(f1, f2) && same(f2, f3) {
        e.convergence = Convergence::Identical;
        e.extrapolated = Some(f1);
        e.gci_fine = Some(0.0);
        e.gci_coarse = Some(0.0);
        return Ok(e);
    }
    match triplet_order(f1, f2, f3, r21, r32) {
        Err(c) => {
            e.convergence = c;
            e.difference_ratio = if same(f2, f3) { None } else { Some((f2 - f1) / (f3 - f2)) };
            Ok(e)
        }
        Ok((p, ratio)) => {
            e.convergence = Convergence::Monotone;
            e.difference_ratio = Some(ratio);
            e.order = Some(p);
            e.extrapolated = Some(extrapolate(f1, f2, r21, p));
            e.gci_fine = Some(gci(SAFETY_FACTOR_THREE, f1, f2, r21, p));
            e.gci_coarse = Some(gci(SAFETY_FACTOR_THREE, f2, f3, r32, p));
            // The check needs an order not taken from this very triplet: from levels 2–4 when
            // there is a fourth level. With the triplet's own p the ratio is |f₁/f₂| identically.
            let (q, independent) = match l.get(3) {
                Some(l4) => match triplet_order(f2, f3, l4.value, r32, l4.spacing / l[2].spacing) {
                    Ok((q, _)) => (Some(q), true),
                    Err(_) => (None, true),
                },
                None => (Some(p), false),
            };
            e.asymptotic_independent = independent;
            if let Some(q) = q {
                let ratio = gci(SAFETY_FACTOR_THREE, f2, f3, r32, q) / (r21.powf(q) * gci(SAFETY_FACTOR_THREE, f1, f2, r21, q));
                e.asymptotic_ratio = Some(ratio);
                e.asymptotic_order = Some(q);
                e.asymptotic = Some((ratio - 1.0).abs() <= ASYMPTOTIC_TOLERANCE);
            } else {
                // The coarser triplet is not monotone: the levels are not all in the range.
                e.asymptotic = Some(false);
            }
            Ok(e)
        }
    }
}

/// Richardson extrapolation from the two finest levels with order p: f₁ + (f₁ − f₂)/(r^p − 1).
pub fn extrapolate(f1: f64, f2: f64, r21: f64, p: f64) -> f64 {
    f1 + (f1 - f2) / (r21.powf(p) - 1.0)
}

/// Relative GCI of the finer of two levels: Fs |(f₂ − f₁)/f₁| / (r^p − 1).
pub fn gci(safety: f64, f1: f64, f2: f64, r21: f64, p: f64) -> f64 {
    safety * ((f2 - f1) / f1).abs() / (r21.powf(p) - 1.0)
}

/// The observed order of a triplet (finest first) and R = ε₂₁/ε₃₂, or the reason none exists.
/// Uniform ratio: p = ln(1/R)/ln r. Non-uniform: the root of
/// φ(p) = r₂₁^p (r₃₂^p − 1)/(r₂₁^p − 1) = 1/R (docs/theory.md (22.2)), found by bisection on
/// p ∈ (0, 50]; φ increases with p, so the root is unique.
fn triplet_order(f1: f64, f2: f64, f3: f64, r21: f64, r32: f64) -> Result<(f64, f64), Convergence> {
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e32 == 0.0 {
        // Coarse pair equal, fine pair not: the differences grow from nothing.
        return Err(Convergence::MonotoneDivergence);
    }
    let ratio = e21 / e32;
    if ratio == 0.0 {
        return Err(Convergence::Degenerate);
    }
    // Differences shrink when |R| < ln r₂₁ / ln r₃₂ (= 1 for a uniform ratio): the limit of
    // 1/φ(p) as p → 0, so below it the order is positive.
    let threshold = r21.ln() / r32.ln();
    if ratio < 0.0 {
        return Err(if -ratio < threshold { Convergence::Oscillatory } else { Convergence::OscillatoryDivergence });
    }
    if ratio >= threshold {
        return Err(Convergence::MonotoneDivergence);
    }
    let target = 1.0 / ratio;
    if (r21 / r32 - 1.0).abs() <= 1e-9 {
        return Ok((target.ln() / r21.ln(), ratio));
    }
    let phi = |p: f64| r21.powf(p) * (r32.powf(p) - 1.0) / (r21.powf(p) - 1.0);
    let (mut lo, mut hi) = (1e-9, 50.0);
    if !(phi(lo) < target && phi(hi) > target) {
        return Err(Convergence::NoOrder);
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if phi(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    Ok((0.5 * (lo + hi), ratio))
}

/// Least-squares slope of ln(error) against ln(spacing) (errors > 0): the fitted order of a
/// set of errors, as `tests/integration/long/verification.rs` measures it. `None` with fewer than two positive
/// errors.
pub fn fitted_order(spacing: &[f64], error: &[f64]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = spacing.iter().zip(error).filter(|(_, e)| **e > 0.0).map(|(h, e)| (h.ln(), e.ln())).collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f_h = f₀ + C h^p.
    fn manufactured(f0: f64, c: f64, p: f64, h: &[f64]) -> Vec<Level> {
        h.iter().map(|&h| Level { spacing: h, value: f0 + c * h.powf(p) }).collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn three_levels_uniform_ratio_recover_order_and_limit() {
        for &(f0, c, p) in &[(1414.0, 3.0e5, 1.0), (2.5, -4.0e6, 2.0), (-7.0, 1.0e5, 1.63)] {
            let levels = manufactured(f0, c, p, &[0.5e-3, 0.25e-3, 0.125e-3]);
            let e = analyse(&levels, 1.0).unwrap();
            assert_eq!(e.convergence, Convergence::Monotone);
            assert!(close(e.order.unwrap(), p, 1e-10), "order {} vs {p}", e.order.unwrap());
            assert!(close(e.extrapolated.unwrap(), f0, 1e-12), "limit {} vs {f0}", e.extrapolated.unwrap());
            // GCI₁₂ = 1.25 |f₁ − f₀| / |f₁| exactly when the sequence is exactly C h^p.
            let f1 = f0 + c * 0.125e-3f64.powf(p);
            let want = 1.25 * (f1 - f0).abs() / f1.abs();
            assert!(close(e.gci_fine.unwrap(), want, 1e-10), "gci {} vs {want}", e.gci_fine.unwrap());
            assert_eq!(e.safety_factor, 1.25);
            // Three levels: the check uses the triplet's own order and equals |f₁/f₂|.
            let f2 = f0 + c * 0.25e-3f64.powf(p);
            assert!(close(e.asymptotic_ratio.unwrap(), (f1 / f2).abs(), 1e-10));
            assert!(!e.asymptotic_independent);
        }
    }

    #[test]
    fn four_levels_give_an_independent_asymptotic_ratio_of_one() {
        let levels = manufactured(10.0, 2.0, 1.5, &[0.8, 0.4, 0.2, 0.1]);
        let e = analyse(&levels, 1.0).unwrap();
        assert!(e.asymptotic_independent);
        assert!(close(e.asymptotic_order.unwrap(), 1.5, 1e-10));
        // Relative GCIs: GCI₂₃/(r^p GCI₁₂) = |f₁/f₂| for an exact sequence.
        let f = |h: f64| 10.0 + 2.0 * h.powf(1.5);
        assert!(close(e.asymptotic_ratio.unwrap(), f(0.1) / f(0.2), 1e-10));
        assert_eq!(e.asymptotic, Some(true));
        // A fourth level off the power law (the coarse pair 6× the next, order 2.58) fails the check.
        let mut bent = levels.clone();
        bent[0].value = f(0.4) + 6.0 * (f(0.4) - f(0.2));
        let e = analyse(&bent, 1.0).unwrap();
        assert_eq!(e.asymptotic, Some(false), "{e:?}");
    }

    #[test]
    fn non_uniform_ratio_recovers_the_order() {
        for &p in &[0.7, 1.0, 2.3] {
            let levels = manufactured(3.0, 5.0, p, &[1.0, 0.6, 0.25]);
            let e = analyse(&levels, 1.0).unwrap();
            assert_eq!(e.convergence, Convergence::Monotone);
            assert!(close(e.order.unwrap(), p, 1e-10), "order {} vs {p}", e.order.unwrap());
            assert!(close(e.extrapolated.unwrap(), 3.0, 1e-12));
        }
    }

    #[test]
    fn two_levels_use_the_assumed_order_and_safety_factor_three() {
        let levels = manufactured(100.0, 50.0, 1.0, &[0.2, 0.1]);
        let e = analyse(&levels, 1.0).unwrap();
        assert_eq!(e.convergence, Convergence::TwoLevels);
        assert!(e.order_assumed);
        assert!(close(e.extrapolated.unwrap(), 100.0, 1e-13));
        let f1 = 105.0;
        assert!(close(e.gci_fine.unwrap(), 3.0 * 5.0 / f1, 1e-13));
        assert_eq!(e.asymptotic, None);
    }

    #[test]
    fn oscillatory_and_divergent_levels_are_not_fitted() {
        // Finest first by spacing: 0.25 → 1.0, 0.5 → 1.2, 1.0 → 0.7 (signs alternate, shrinking).
        let osc = [Level { spacing: 1.0, value: 0.7 }, Level { spacing: 0.5, value: 1.2 }, Level { spacing: 0.25, value: 1.0 }];
        let e = analyse(&osc, 1.0).unwrap();
        assert_eq!(e.convergence, Convergence::Oscillatory);
        assert!(e.order.is_none() && e.extrapolated.is_none() && e.gci_fine.is_none());
        let grow = manufactured(1.0, 1.0, -1.0, &[1.0, 0.5, 0.25]);
        assert_eq!(analyse(&grow, 1.0).unwrap().convergence, Convergence::MonotoneDivergence);
        let osc_grow = [Level { spacing: 1.0, value: 1.0 }, Level { spacing: 0.5, value: 1.1 }, Level { spacing: 0.25, value: 0.8 }];
        assert_eq!(analyse(&osc_grow, 1.0).unwrap().convergence, Convergence::OscillatoryDivergence);
        let flat = manufactured(4.0, 0.0, 1.0, &[1.0, 0.5, 0.25]);
        let e = analyse(&flat, 1.0).unwrap();
        assert_eq!(e.convergence, Convergence::Identical);
        assert_eq!(e.gci_fine, Some(0.0));
    }

    #[test]
    fn bad_ladders_are_refused() {
        assert!(analyse(&[Level { spacing: 1.0, value: 1.0 }], 1.0).is_err());
        let dup = [Level { spacing: 1.0, value: 1.0 }, Level { spacing: 1.0, value: 2.0 }];
        assert!(analyse(&dup, 1.0).unwrap_err().contains("twice"));
        let nan = [Level { spacing: 1.0, value: f64::NAN }, Level { spacing: 0.5, value: 2.0 }];
        assert!(analyse(&nan, 1.0).is_err());
    }

    #[test]
    fn fitted_order_of_a_power_law() {
        let h = [1.0, 0.5, 0.25];
        let e: Vec<f64> = h.iter().map(|h: &f64| 0.3 * h.powf(1.2)).collect();
        assert!(close(fitted_order(&h, &e).unwrap(), 1.2, 1e-12));
    }
}
