//! Tuning a baseline on the validation split: a deterministic pattern search over its
//! parameters (log-scaled for rates and variances, integer for windows) that minimises
//!
//! `J = APE (m) + w * AJE (m/frame^3)`, w = [`Objective::DEFAULT_JERK_WEIGHT`] = 8,
//!
//! chosen so that on raw UI-PRMD validation Kinect the two terms are about equal (48.8 mm and
//! 8 x 6.4 mm/frame^3): a filter must buy smoothness with accuracy at a stated exchange rate,
//! not maximise one. The search starts from the family's default and accepts only
//! improvements, so the tuned form is never worse than the default on J; it stops after a
//! fixed number of rounds or when the steps become negligible.

use super::knobs::{BaselineConfig, Scale};
use crate::dataset::PairedRep;
use crate::metrics::accuracy::{Accumulator, Metrics};
use crate::refine::run;
use crate::Result;
use serde::{Deserialize, Serialize};

/// The tuning objective.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    /// Metres of APE one m/frame^3 of AJE is worth.
    pub jerk_weight: f64,
}

impl Objective {
    pub const DEFAULT_JERK_WEIGHT: f64 = 8.0;
    pub fn value(&self, m: &Metrics) -> f64 {
        m.ape_m + self.jerk_weight * m.aje_m_per_frame3
    }
}

impl Default for Objective {
    fn default() -> Self {
        Objective {
            jerk_weight: Self::DEFAULT_JERK_WEIGHT,
        }
    }
}

/// What a tuning run found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuning {
    pub start: BaselineConfig,
    pub config: BaselineConfig,
    pub objective: Objective,
    /// J of the default and of the tuned parameters on the validation split.
    pub objective_start: f64,
    pub objective_tuned: f64,
    pub evaluations: usize,
}

/// One move of a parameter by `step` (a factor for Log, an amount for Lin and Int) in
/// direction `dir` (+1 or -1), clamped to its range.
fn moved(v: f64, s: Scale, step: f64, dir: f64) -> f64 {
    match s {
        Scale::Lin(lo, hi) => (v + dir * step).clamp(lo, hi),
        Scale::Log { lo, hi, zero } => {
            if v == 0.0 {
                if dir > 0.0 {
                    lo
                } else {
                    0.0
                }
            } else {
                let w = if dir > 0.0 { v * step } else { v / step };
                if w < lo {
                    if zero {
                        0.0
                    } else {
                        lo
                    }
                } else {
                    w.min(hi)
                }
            }
        }
        Scale::Int(lo, hi) => (v + dir * step).round().clamp(lo as f64, hi as f64),
    }
}

fn initial_step(s: Scale) -> f64 {
    match s {
        Scale::Lin(lo, hi) => (hi - lo) / 4.0,
        Scale::Log { .. } => 4.0,
        Scale::Int(lo, hi) => ((hi - lo) as f64 / 8.0).round().max(1.0),
    }
}

fn shrink(s: Scale, step: f64) -> Option<f64> {
    match s {
        Scale::Lin(lo, hi) => (step / 2.0 > (hi - lo) / 200.0).then_some(step / 2.0),
        Scale::Log { .. } => (step.sqrt() > 1.03).then(|| step.sqrt()),
        Scale::Int(..) => (step > 1.0).then(|| (step / 2.0).floor().max(1.0)),
    }
}

/// Metrics of `config` over `reps` (each run from a reset state).
pub fn evaluate(config: &BaselineConfig, reps: &[&PairedRep]) -> Result<Metrics> {
    let mut r = config.build("tuning")?;
    let mut acc = Accumulator::default();
    for rep in reps {
        let est = run(r.as_mut(), &rep.kinect)?;
        acc.add(&est, &rep.mocap, &[]);
    }
    Ok(acc.finish())
}

/// Tunes the family of `start` on `reps` (the validation split), at most `max_evaluations`
/// runs of the filter over them.
pub fn tune(
    start: &BaselineConfig,
    reps: &[&PairedRep],
    objective: &Objective,
    max_evaluations: usize,
) -> Result<Tuning> {
    let spec: Vec<(f64, Scale)> = start
        .values()
        .iter()
        .zip(start.family().knobs)
        .map(|(v, k)| (*v, k.scale))
        .collect();
    let mut best_v: Vec<f64> = start.values().to_vec();
    let j0 = objective.value(&evaluate(start, reps)?);
    let mut best = j0;
    let mut evals = 1;
    let mut steps: Vec<Option<f64>> = spec.iter().map(|p| Some(initial_step(p.1))).collect();
    'search: while steps.iter().any(Option::is_some) {
        let mut improved = false;
        for i in 0..spec.len() {
            let Some(step) = steps[i] else { continue };
            for dir in [1.0, -1.0] {
                // Keep moving while it pays (a pattern move along one axis).
                loop {
                    let mut v = best_v.clone();
                    v[i] = moved(best_v[i], spec[i].1, step, dir);
                    if v[i] == best_v[i] {
                        break;
                    }
                    if evals >= max_evaluations {
                        break 'search;
                    }
                    evals += 1;
                    let cfg = start.with_values(v.clone());
                    // Parameter combinations the filter rejects (order >= window) are skipped.
                    let Ok(m) = evaluate(&cfg, reps) else { break };
                    let j = objective.value(&m);
                    if j.is_finite() && j < best - 1e-12 {
                        best = j;
                        best_v = v;
                        improved = true;
                    } else {
                        break;
                    }
                }
            }
        }
        if !improved {
            for (s, p) in steps.iter_mut().zip(&spec) {
                *s = s.and_then(|st| shrink(p.1, st));
            }
        }
    }
    Ok(Tuning {
        start: start.clone(),
        config: start.with_values(best_v),
        objective: *objective,
        objective_start: j0,
        objective_tuned: best,
        evaluations: evals,
    })
}
