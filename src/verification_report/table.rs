//! The table "spacing that first reaches 5 %, 2 %, 1 %, its cost, and FEM's cost for the same
//! error": read off the measured levels; where no level reaches a tolerance, extrapolated
//! (labelled so) — SPH with its fitted order e ∝ h^p from the finest level and the study's cost
//! growth wall ∝ (particles × steps)^b with particles × steps ∝ h^−(D+1) (docs/theory.md §22);
//! FEM with e ∝ dofs^−q and wall ∝ dofs^c from its two finest meshes (docs/theory.md (22.6)).

use super::problems::mm;
use super::{FemLevel, ProblemResult, SphLevel};
use serde::Serialize;
use std::fmt::Write as _;

/// The tolerances of the table.
pub const TOLERANCES: [f64; 3] = [0.05, 0.02, 0.01];

/// How an entry was found.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum How {
    Measured,
    Extrapolated,
    /// Not reached and not extrapolated (why).
    NotReached(String),
}

#[derive(Clone, Debug, Serialize)]
pub struct Entry {
    pub how: How,
    /// SPH: spacing (m); FEM: the mesh's name.
    pub at: String,
    /// SPH: particles; FEM: dofs.
    pub size: Option<f64>,
    pub wall_s: Option<f64>,
    /// FEM: the wall time is the committed reference file's, not this run's.
    pub committed_wall: bool,
    /// SPH, measured: the level meets the tolerance by accident of a non-monotone ladder — a
    /// finer level is above the tolerance again, or the signed errors change sign along the
    /// ladder (the levels cross the reference instead of converging to it).
    pub not_kept: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub problem: String,
    pub tolerance: f64,
    pub sph: Entry,
    pub fem: Entry,
}

fn none(why: &str) -> Entry {
    Entry { how: How::NotReached(why.into()), at: "–".into(), size: None, wall_s: None, committed_wall: false, not_kept: false }
}

/// SPH's entry for one tolerance; `crossing`: the signed errors change sign along the ladder.
pub fn sph_entry(levels: &[SphLevel], dimension: usize, order: Option<f64>, cost_exponent: Option<f64>, tol: f64, crossing: bool) -> Entry {
    if let Some(k) = levels.iter().position(|l| l.error <= tol) {
        let l = &levels[k];
        let regressed = levels[k + 1..].iter().any(|f| f.error > tol);
        return Entry {
            how: How::Measured,
            at: mm(l.spacing_m),
            size: Some(l.particles as f64),
            wall_s: Some(l.wall_s),
            committed_wall: false,
            not_kept: regressed || crossing,
        };
    }
    let Some(f) = levels.last() else { return none("no levels") };
    let Some(p) = order.filter(|p| *p > 0.0) else {
        return none("the errors do not fall with refinement: nothing to extrapolate");
    };
    let h = f.spacing_m * (tol / f.error).powf(1.0 / p); // (theory 22.6)
    let ratio = f.spacing_m / h;
    let b = cost_exponent.filter(|b| b.is_finite() && *b > 0.0).unwrap_or(1.0);
    Entry {
        how: How::Extrapolated,
        at: mm(h),
        size: Some(f.particles as f64 * ratio.powi(dimension as i32)),
        wall_s: Some(f.wall_s * ratio.powf((dimension as f64 + 1.0) * b)),
        committed_wall: false,
        not_kept: crossing,
    }
}

/// FEM's entry for one tolerance (meshes sorted by dofs).
pub fn fem_entry(levels: &[FemLevel], tol: f64) -> Entry {
    if let Some(l) = levels.iter().find(|l| l.error <= tol) {
        return Entry {
            how: How::Measured,
            at: l.mesh.clone(),
            size: Some(l.dofs as f64),
            wall_s: Some(l.wall_s),
            committed_wall: !l.timed_here,
            not_kept: false,
        };
    }
    let n = levels.len();
    if n < 2 {
        return none("one mesh");
    }
    let (a, b) = (&levels[n - 2], &levels[n - 1]);
    let span = (b.dofs as f64 / a.dofs as f64).ln();
    let q = (a.error / b.error).ln() / span;
    let c = (b.wall_s / a.wall_s).ln() / span;
    if !(q > 0.0) || !c.is_finite() {
        return none("the finest meshes' errors do not fall");
    }
    let dofs = b.dofs as f64 * (b.error / tol).powf(1.0 / q); // (theory 22.6)
    Entry {
        how: How::Extrapolated,
        at: "finer mesh".into(),
        size: Some(dofs),
        wall_s: Some(b.wall_s * (dofs / b.dofs as f64).powf(c)),
        committed_wall: !(a.timed_here && b.timed_here),
        not_kept: false,
    }
}

pub fn rows(problems: &[ProblemResult]) -> Vec<Row> {
    let mut out = Vec::new();
    for p in problems {
        let signs: Vec<f64> = p.reference_value.map_or(vec![], |r| p.sph.iter().map(|l| (l.value - r).signum()).collect());
        let crossing = signs.windows(2).any(|w| w[0] != w[1]);
        for &tol in &TOLERANCES {
            out.push(Row {
                problem: p.title.clone(),
                tolerance: tol,
                sph: sph_entry(&p.sph, p.dimension, p.sph_order, p.cost_exponent, tol, crossing),
                fem: fem_entry(&p.fem, tol),
            });
        }
    }
    out
}

fn seconds(v: f64) -> String {
    if v < 10.0 {
        format!("{v:.2}")
    } else if v < 1000.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.0}")
    }
}

fn count(v: f64) -> String {
    if v < 1e6 {
        format!("{v:.0}")
    } else {
        format!("{v:.2e}")
    }
}

fn cells(e: &Entry) -> [String; 3] {
    let mark = |s: String| match e.how {
        How::Extrapolated => format!("≈ {s}"),
        _ => s,
    };
    match &e.how {
        How::NotReached(why) => [format!("not reached ({why})"), "–".into(), "–".into()],
        How::Measured | How::Extrapolated => [
            format!(
                "{}{}",
                match e.how {
                    How::Extrapolated => format!("*extrapolated*: {}", e.at),
                    _ => e.at.clone(),
                },
                if e.not_kept { " ‡" } else { "" }
            ),
            e.size.map_or("–".into(), |v| mark(count(v))),
            e.wall_s.map_or("–".into(), |v| format!("{}{}", mark(seconds(v)), if e.committed_wall { " †" } else { "" })),
        ],
    }
}

/// `table.md`: the table and its legend (the README's verification table is this file).
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    s.push_str("| problem | error | SPH: first spacing | particles | SPH wall (s) | FEM: first mesh | dofs | FEM wall (s) |\n");
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for r in rows {
        let [a, b, c] = cells(&r.sph);
        let [d, e, f] = cells(&r.fem);
        let _ = writeln!(s, "| {} | {:.0} % | {a} | {b} | {c} | {d} | {e} | {f} |", r.problem, 100.0 * r.tolerance);
    }
    s.push_str(
        "\n*extrapolated*, ≈: no level of the run reaches the error; SPH from its fitted order e ∝ h^p through the finest level and the measured cost growth wall ∝ (particles × steps)^b, FEM from e ∝ dofs^−q and wall ∝ dofs^c of its two finest meshes. † the FEM wall time recorded in the committed `reference/` file (that mesh was not solved in this run). ‡ not converged there: a finer level of the run is above the error again, or the levels' errors change sign along the ladder (they cross the FEM value rather than converge to it), so the level meets the error by accident of a non-monotone ladder.\n",
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sph(h: f64, n: usize, w: f64, e: f64) -> SphLevel {
        SphLevel { spacing_m: h, particles: n, steps: (1.0 / h) as u64, wall_s: w, cpu_s: None, value: 0.0, error: e }
    }

    #[test]
    fn measured_level_is_the_first_below_the_tolerance() {
        let l = [sph(1e-3, 125, 1.0, 0.2), sph(0.5e-3, 1000, 16.0, 0.04), sph(0.25e-3, 8000, 256.0, 0.01)];
        let e = sph_entry(&l, 3, Some(2.0), Some(1.0), 0.05, false);
        assert_eq!(e.how, How::Measured);
        assert!(!e.not_kept);
        // A finer level above the tolerance again, or a sign change, flags the level.
        let r = [sph(1e-3, 125, 1.0, 0.2), sph(0.5e-3, 1000, 16.0, 0.04), sph(0.25e-3, 8000, 256.0, 0.06)];
        assert!(sph_entry(&r, 3, None, None, 0.05, false).not_kept);
        assert!(sph_entry(&l, 3, None, None, 0.05, true).not_kept);
        assert_eq!(e.size, Some(1000.0));
        assert_eq!(e.wall_s, Some(16.0));
    }

    #[test]
    fn extrapolation_follows_the_order_and_the_cost_growth() {
        // e = 0.04 at h = 0.5 mm, order 1: 1 % at h = 0.125 mm, (4^3 particles, 4^4 work).
        let l = [sph(1e-3, 125, 1.0, 0.08), sph(0.5e-3, 1000, 16.0, 0.04)];
        let e = sph_entry(&l, 3, Some(1.0), Some(1.0), 0.01, false);
        assert_eq!(e.how, How::Extrapolated);
        assert!((e.size.unwrap() - 64_000.0).abs() < 1e-6);
        assert!((e.wall_s.unwrap() - 16.0 * 256.0).abs() < 1e-9);
        assert_eq!(e.at, "0.125 mm");
        assert!(matches!(sph_entry(&l, 3, Some(-0.3), None, 0.01, false).how, How::NotReached(_)));
    }

    #[test]
    fn fem_extrapolates_in_dofs() {
        let f = |d: usize, w: f64, e: f64| FemLevel { mesh: format!("m{d}"), dofs: d, wall_s: w, value: 0.0, error: e, timed_here: true };
        // e ∝ dofs^-1, wall ∝ dofs^2: 1 % needs 4 × the finest dofs and 16 × its time.
        let l = [f(1000, 1.0, 0.08), f(2000, 4.0, 0.04)];
        let e = fem_entry(&l, 0.01);
        assert_eq!(e.how, How::Extrapolated);
        assert!((e.size.unwrap() - 8000.0).abs() < 1e-6);
        assert!((e.wall_s.unwrap() - 64.0).abs() < 1e-9);
        assert_eq!(fem_entry(&l, 0.05).at, "m2000");
    }
}
