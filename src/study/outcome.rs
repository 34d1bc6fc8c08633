//! From finished levels to the study's answer ([`analyse`]): per quantity and output time the
//! convergence estimate (§22), each level's error against the extrapolation and the reference,
//! and the spacing a target tolerance needs, with its predicted cost.

use super::analysis::{Convergence, Estimate, Level};
use super::quantity::History;
use super::*;

/// The analysis of finished levels (their outputs on disk).
pub fn analyse(p: &Plan, runs: Vec<LevelRun>) -> Result<StudyReport> {
    let mut quantities = Vec::new();
    let finest = runs.len() - 1;
    for (qi, q) in p.quantities.iter().enumerate() {
        let histories: Vec<History> =
            runs.iter().zip(&p.scenes).map(|(r, sc)| quantity::read(q, &r.out_dir, sc).map_err(Error::Output)).collect::<Result<_>>()?;
        let times = &histories[finest].time;
        let interval = p.scene.run.output_interval;
        for (h, r) in histories.iter().zip(&runs) {
            if h.time.len() != times.len() || h.time.iter().zip(times).any(|(a, b)| (a - b).abs() > 1e-6 * interval) {
                return Err(Error::Output(format!(
                    "{}: `{}` has {} output times, the finest level {}: the levels do not share output times",
                    r.out_dir.display(),
                    q.spec,
                    h.time.len(),
                    times.len()
                )));
            }
        }
        let per_time: Vec<AtTime> = (0..times.len())
            .map(|k| {
                let values: Vec<f64> = histories.iter().map(|h| h.value[k]).collect();
                let levels: Vec<Level> = p.spacings.iter().zip(&values).map(|(&spacing, &value)| Level { spacing, value }).collect();
                let estimate = analysis::analyse(&levels, ASSUMED_ORDER).map_err(Error::Output)?;
                Ok(AtTime { time_s: times[k], values, estimate })
            })
            .collect::<Result<_>>()?;
        let final_time = per_time.last().unwrap().clone();
        let reference = if qi == 0 { p.reference.clone() } else { None };
        let abscissa: Vec<f64> = times.iter().map(|&t| reference.as_ref().map_or(t, |r| r.abscissa_at(&p.scene, t))).collect();
        let abscissa_label = match reference.as_ref().map(|r| r.abscissa) {
            Some(reference::Abscissa::Depth { boundary }) => format!("depth of boundary {boundary} (m)"),
            _ => "time (s)".into(),
        };
        let reference_at_times: Vec<Option<f64>> = abscissa.iter().map(|&x| reference.as_ref().and_then(|r| r.at(x))).collect();
        let mut notes = Vec::new();
        let ext: Vec<Option<f64>> = per_time.iter().map(|a| a.estimate.extrapolated).collect();
        let errors: Vec<LevelError> = (0..runs.len())
            .map(|l| {
                let f = histories[l].value[times.len() - 1];
                let fe = final_time.estimate.extrapolated;
                let pairs: Vec<(f64, f64)> = (0..times.len()).filter_map(|k| ext[k].map(|e| (histories[l].value[k], e))).collect();
                let rpairs: Vec<(f64, f64)> =
                    (0..times.len()).filter_map(|k| reference_at_times[k].map(|r| (histories[l].value[k], r))).collect();
                let (a, b): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
                let (ra, rb): (Vec<f64>, Vec<f64>) = rpairs.into_iter().unzip();
                LevelError {
                    spacing_m: p.spacings[l],
                    final_vs_extrapolated: fe.filter(|e| *e != 0.0).map(|e| ((f - e) / e).abs()),
                    history_vs_extrapolated: relative_l2(&a, &b),
                    final_vs_reference: reference_at_times[times.len() - 1].filter(|r| *r != 0.0).map(|r| ((f - r) / r).abs()),
                    history_vs_reference: relative_l2(&ra, &rb),
                }
            })
            .collect();
        if !final_time.estimate.convergence.fitted() {
            notes.push(format!(
                "at the final time the levels show {:?} behaviour (difference ratio {}): no order, extrapolation or GCI is fitted",
                final_time.estimate.convergence,
                final_time.estimate.difference_ratio.map_or("–".into(), |r| format!("{r:.3}"))
            ));
        }
        let not_monotone = per_time.iter().filter(|a| !a.estimate.convergence.fitted()).count();
        if not_monotone > 0 {
            notes.push(format!("{not_monotone} of {} output times are not monotone (not fitted)", per_time.len()));
        }
        if let Some(r) = &reference {
            let f = histories[finest].value[times.len() - 1];
            if let Some(rv) = reference_at_times[times.len() - 1] {
                if f * rv < 0.0 {
                    notes.push(format!(
                        "the quantity ({f:.4e}) and the reference `{}` ({rv:.4e}) have opposite signs: a negated component (e.g. reaction:B:-z) compares like with like",
                        r.column
                    ));
                }
            } else {
                notes.push("the reference does not cover the final output time".into());
            }
        }
        let spac: Vec<f64> = p.spacings.clone();
        let ev: Vec<f64> = errors.iter().map(|e| e.final_vs_extrapolated.unwrap_or(0.0)).collect();
        let fitted_order_vs_extrapolated = analysis::fitted_order(&spac, &ev);
        let er: Vec<f64> = errors.iter().map(|e| e.final_vs_reference.unwrap_or(0.0)).collect();
        let fitted_order_vs_reference = analysis::fitted_order(&spac, &er);
        let target = p.target.map(|tol| predict(p, &runs, &final_time.estimate, &errors, tol));
        quantities.push(QuantityReport {
            quantity: q.clone(),
            histories,
            per_time,
            final_time,
            fitted_order_vs_extrapolated,
            fitted_order_vs_reference,
            errors,
            reference,
            reference_at_times,
            abscissa,
            abscissa_label,
            target,
            notes,
        });
    }
    let cost_exponent = if runs.len() >= 2 {
        let (a, b) = (&runs[finest - 1], &runs[finest]);
        let (wa, wb) = (a.particles as f64 * a.steps as f64, b.particles as f64 * b.steps as f64);
        (wb > wa && a.wall_s > 0.0).then(|| (b.wall_s / a.wall_s).ln() / (wb / wa).ln())
    } else {
        None
    };
    let layer_bounds = p
        .layers
        .iter()
        .map(|l| {
            format!(
                "boundaries[{}].region.{}[{}]: {} layer(s) at the body's {} face",
                l.boundary,
                if l.upper { "max" } else { "min" },
                ["x", "y", "z"][l.axis],
                l.layers,
                if l.upper { "min" } else { "max" }
            )
        })
        .collect();
    Ok(StudyReport {
        scene: p.scene.name.clone(),
        scene_file: p.scene.file.clone(),
        dimension: p.scene.dimension,
        version: env!("CARGO_PKG_VERSION").into(),
        threads: rayon::current_num_threads(),
        levels: runs,
        layer_bounds,
        quantities,
        cost_exponent,
        headline_time: "the final output time; per-time values and relative L2 norms over the history are in `per_time` and `errors`"
            .into(),
    })
}

/// The coarsest spacing predicted to meet `tol` from the final-time estimate:
/// e(h) = e₁ (h/h₁)^p with e₁ = |f₁ − f_ext|/|f_ext| (docs/theory.md (22.5)).
fn predict(p: &Plan, runs: &[LevelRun], e: &Estimate, errors: &[LevelError], tol: f64) -> TargetPrediction {
    let fin = runs.last().unwrap();
    let h1 = fin.spacing_m;
    let finest_meets_reference = errors.last().unwrap().final_vs_reference.map(|r| r <= tol);
    let mut t = TargetPrediction {
        tolerance: tol,
        spacing_exact_m: None,
        spacing_m: None,
        particles: None,
        steps: None,
        predicted_wall_s: None,
        finest_meets_reference,
        note: String::new(),
    };
    let (Some(order), Some(e1)) = (e.order, errors.last().unwrap().final_vs_extrapolated) else {
        t.note = match e.convergence {
            Convergence::Identical => "the levels agree to round-off: every level meets the tolerance".into(),
            c => format!("no prediction: the levels are {c:?} at the final time (no fitted order)"),
        };
        return t;
    };
    if e1 == 0.0 || !(order > 0.0) {
        t.note = "no prediction: zero error or non-positive order".into();
        return t;
    }
    let h = h1 * (tol / e1).powf(1.0 / order);
    t.spacing_exact_m = Some(h);
    let h0 = ladder::scene_spacing(&p.scene);
    let k = (h0 / h).ceil().max(1.0);
    let hs = h0 / k;
    t.spacing_m = Some(hs);
    let particles = ladder::estimated_particles(&p.scene, ladder::particles(&p.scene), hs);
    let steps = fin.steps as f64 * h1 / hs;
    let rate = fin.particles as f64 * fin.steps as f64 / fin.wall_s.max(1e-9);
    t.particles = Some(particles.round());
    t.steps = Some(steps.round());
    t.predicted_wall_s = Some(particles * steps / rate);
    t.note = format!(
        "error model e(h) = {e1:.4} (h / {h1:.4e} m)^{order:.3}, the estimated discretisation error against the extrapolation (without the GCI safety factor); {}",
        if h >= h0 {
            "the scene's own spacing already meets it (the ladder does not go coarser than the scene)".to_string()
        } else {
            format!("dx rounded down to the scene's spacing / {k:.0}")
        }
    );
    if h >= h0 {
        t.spacing_m = Some(h0);
        let particles = ladder::particles(&p.scene) as f64;
        let steps = fin.steps as f64 * h1 / h0;
        t.particles = Some(particles);
        t.steps = Some(steps.round());
        t.predicted_wall_s = Some(particles * steps / rate);
    }
    t
}
