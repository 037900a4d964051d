//! The latency-accuracy curve: every fixed-lag method of the registry
//! ([`methods::fixed_lag`]) evaluated at a list of look-aheads on one split, APE and AJE at
//! each. At lag 0 a fixed-lag smoother is its causal filter (kf-lag is kf, rts-lag is
//! kalman-cv), so the curve's first point is the causal method's number.

use super::evaluate_at_lag;
use crate::dataset::{PairedDataset, Split};
use crate::refine::drnn::Model;
use crate::refine::fusion::{FusionData, SoftKnnConfig};
use crate::refine::methods;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The look-aheads the report's curve is drawn at (frames at 30 Hz: 0 to 1 s).
pub const LAG_CURVE_FRAMES: [usize; 10] = [0, 1, 2, 3, 5, 8, 10, 15, 20, 30];

/// The longest look-ahead a curve may ask for (frames): a fixed-lag smoother redoes its
/// backward pass over the lag at every frame, so its cost grows with it.
pub const MAX_LAG_FRAMES: usize = 300;

/// One method's numbers at one lag.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LagPoint {
    pub lag_frames: usize,
    pub ape_m: f64,
    pub aje_m_per_frame3: f64,
}

/// One fixed-lag method's curve, by increasing lag.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LagCurveMethod {
    pub method: String,
    pub points: Vec<LagPoint>,
}

/// The curve of every fixed-lag method on one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LagCurve {
    pub split: String,
    /// The lags evaluated, frames, increasing.
    pub lags: Vec<usize>,
    pub methods: Vec<LagCurveMethod>,
}

/// Evaluates every fixed-lag method of the registry at each of `lags` (frames, increasing,
/// at most [`MAX_LAG_FRAMES`]) on `split`. `progress` gets the method, lag and steps done of
/// the total.
#[allow(clippy::too_many_arguments)]
pub fn lag_curve(
    ds: &PairedDataset,
    model: &Model,
    fusion_data: Option<&FusionData>,
    split: Split,
    knn: &SoftKnnConfig,
    lags: &[usize],
    progress: &mut dyn FnMut(&str, usize, usize, usize),
) -> Result<LagCurve> {
    if let Some(w) = lags.windows(2).find(|w| w[0] >= w[1]) {
        return Err(Error::config(
            "lags",
            format!("{:?}", lags),
            format!("the lags must increase ({} is followed by {})", w[0], w[1]),
        ));
    }
    if let Some(l) = lags.iter().find(|l| **l > MAX_LAG_FRAMES) {
        return Err(Error::config(
            "lags",
            l,
            format!("a lag of at most {MAX_LAG_FRAMES} frames"),
        ));
    }
    let ids: Vec<&str> = methods::fixed_lag().map(|m| m.id).collect();
    let mut curves: Vec<LagCurveMethod> = ids
        .iter()
        .map(|id| LagCurveMethod {
            method: id.to_string(),
            points: Vec::with_capacity(lags.len()),
        })
        .collect();
    for (li, &lag) in lags.iter().enumerate() {
        let report = evaluate_at_lag(
            ds,
            model,
            fusion_data,
            &ids,
            split,
            knn,
            Some(lag),
            &mut |m, d, t| progress(m, lag, li * t + d, lags.len() * t),
        )?;
        for (curve, r) in curves.iter_mut().zip(&report.methods) {
            curve.points.push(LagPoint {
                lag_frames: lag,
                ape_m: r.metrics.ape_m,
                aje_m_per_frame3: r.metrics.aje_m_per_frame3,
            });
        }
    }
    Ok(LagCurve {
        split: split.name().to_string(),
        lags: lags.to_vec(),
        methods: curves,
    })
}
