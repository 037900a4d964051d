//! The nine trackers of Sec. 6.2, each a causal refiner with a stable CLI id.
//!
//! | id | what |
//! |---|---|
//! | `kinect` | raw Kinect |
//! | `pdrnn` | pDRNN alone |
//! | `sknn` | soft-KNN: neighbours of z~_t in S, gating by vDRNN's v~_t (Sec. 4.1) |
//! | `kf` | Kalman: pDRNN measurement, vDRNN control (Sec. 4.2) |
//! | `sknnkf` | Kalman, then soft-KNN on its output in S+ gated by vDRNN+ (Sec. 4.3) |
//! | `sknn-pdrnn` | soft-KNN without pDRNN: neighbours of the raw z_t in S- |
//! | `sknn-vdrnn` | soft-KNN without vDRNN: gating by the raw velocity z_t - z_{t-1} |
//! | `naive-sknn` | soft-KNN with z~_{t-1} instead of ẑ_{t-1} in Eq. 5 |
//! | `kf-pdrnn` | Kalman with the raw velocity as control, Q fitted from it (NOTES.md) |

use super::data::FusionData;
use super::kalman::{DiagonalKalman, KalmanFusion};
use super::soft_knn::{SoftKnn, SoftKnnConfig};
use crate::refine::drnn::{JointHold, Model, NetRunner, PdrnnRefiner, VdrnnRefiner};
use crate::refine::{PassThrough, Refiner};
use crate::skeleton::relative::{from_absolute_vector, to_absolute_vector, velocity};
use crate::skeleton::{Frame, PoseVector, POSE_DIM};
use crate::{Error, Result};

/// The trackers, in the paper's order.
pub const TRACKERS: [&str; 9] = [
    "kinect",
    "pdrnn",
    "sknn",
    "kf",
    "sknnkf",
    "sknn-pdrnn",
    "sknn-vdrnn",
    "naive-sknn",
    "kf-pdrnn",
];

fn sigma(v: &[f64]) -> Result<PoseVector> {
    v.try_into().map_err(|_| {
        Error::Data(format!(
            "fusion: {} variances, expected {POSE_DIM}",
            v.len()
        ))
    })
}

/// Builds tracker `id` from a trained model and its fusion data.
pub fn build(
    id: &str,
    model: &Model,
    fusion: &FusionData,
    knn: &SoftKnnConfig,
) -> Result<Box<dyn Refiner>> {
    let p = || model.network("pdrnn");
    let v = || model.network("vdrnn");
    let kalman = || {
        model
            .kalman
            .clone()
            .ok_or_else(|| Error::Data("the model has no Kalman parameters".into()))
    };
    let params = &fusion.params;
    Ok(match id {
        "kinect" => Box::new(PassThrough),
        "pdrnn" => Box::new(PdrnnRefiner::new(p()?)?),
        "kf" => Box::new(KalmanFusion::new(p()?, v()?, kalman()?)?),
        "sknn" | "sknn-pdrnn" | "sknn-vdrnn" | "naive-sknn" => {
            let (keys, gate, variant) = match id {
                "sknn" => (&fusion.keys_pdrnn, &params.sigma2_vdrnn, Variant::Standard),
                "sknn-pdrnn" => (&fusion.keys_raw, &params.sigma2_vdrnn, Variant::RawQuery),
                "sknn-vdrnn" => (&fusion.keys_pdrnn, &params.sigma2_raw, Variant::RawGate),
                _ => (&fusion.keys_pdrnn, &params.sigma2_vdrnn, Variant::Naive),
            };
            Box::new(SknnTracker {
                id: id.to_string(),
                nets: VdrnnRefiner::new(p()?, v()?)?,
                knn: SoftKnn::new(knn.clone(), keys, &fusion.targets, &sigma(gate)?)?,
                variant,
                hold: JointHold::default(),
                prev_out: None,
                prev_query: [0.0; POSE_DIM],
                prev_raw: None,
                query: [0.0; POSE_DIM],
                gate: [0.0; POSE_DIM],
                out: [0.0; POSE_DIM],
                raw: [0.0; POSE_DIM],
            })
        }
        "sknnkf" => Box::new(SknnKfTracker {
            kf: KalmanFusion::new(p()?, v()?, kalman()?)?,
            vplus: NetRunner::new(model.network("vdrnnplus")?)?,
            knn: SoftKnn::new(
                knn.clone(),
                &fusion.keys_kalman,
                &fusion.targets,
                &sigma(&params.sigma2_vdrnnplus)?,
            )?,
            prev_x: None,
            prev_out: [0.0; POSE_DIM],
            vin: [0.0; POSE_DIM],
            vplus_out: [0.0; POSE_DIM],
            out: [0.0; POSE_DIM],
        }),
        "kf-pdrnn" => Box::new(KfRawControl {
            pdrnn: PdrnnRefiner::new(p()?)?,
            filter: DiagonalKalman::new(params.kalman_raw_control.clone())?,
            hold: JointHold::default(),
            prev_raw: None,
            z: [0.0; POSE_DIM],
            raw: [0.0; POSE_DIM],
            control: [0.0; POSE_DIM],
        }),
        other => {
            return Err(Error::config(
                "method",
                other,
                format!("known trackers: {}", TRACKERS.join(", ")),
            ));
        }
    })
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Variant {
    Standard,
    RawQuery,
    RawGate,
    Naive,
}

struct SknnTracker {
    id: String,
    nets: VdrnnRefiner,
    knn: SoftKnn,
    variant: Variant,
    hold: JointHold,
    prev_out: Option<PoseVector>,
    prev_query: PoseVector,
    prev_raw: Option<PoseVector>,
    query: PoseVector,
    gate: PoseVector,
    out: PoseVector,
    raw: PoseVector,
}

impl Refiner for SknnTracker {
    fn name(&self) -> &str {
        &self.id
    }
    fn reset(&mut self) {
        self.nets.reset();
        self.hold.reset();
        self.knn.reset();
        self.prev_out = None;
        self.prev_raw = None;
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        let mut f = self.nets.step(frame)?;
        to_absolute_vector(self.hold.apply(frame), &mut self.raw);
        self.query = if self.variant == Variant::RawQuery {
            self.raw
        } else {
            *self.nets.pdrnn_pose()
        };
        match self.variant {
            Variant::RawGate => velocity(&self.raw, self.prev_raw.as_ref(), &mut self.gate),
            _ => self.gate = *self.nets.velocity(),
        }
        match self.prev_out {
            // ẑ_0 = q_0.
            None => self.out = self.query,
            Some(prev_out) => {
                let prev = if self.variant == Variant::Naive {
                    self.prev_query
                } else {
                    prev_out
                };
                self.knn
                    .estimate(&self.query, &prev, &self.gate, &mut self.out);
            }
        }
        self.prev_out = Some(self.out);
        self.prev_query = self.query;
        self.prev_raw = Some(self.raw);
        from_absolute_vector(&self.out, &mut f);
        Ok(f)
    }
}

struct SknnKfTracker {
    kf: KalmanFusion,
    vplus: NetRunner,
    knn: SoftKnn,
    prev_x: Option<PoseVector>,
    prev_out: PoseVector,
    vin: PoseVector,
    vplus_out: PoseVector,
    out: PoseVector,
}

impl Refiner for SknnKfTracker {
    fn name(&self) -> &str {
        "sknnkf"
    }
    fn reset(&mut self) {
        self.kf.reset();
        self.vplus.reset();
        self.knn.reset();
        self.prev_x = None;
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        let mut f = self.kf.step(frame)?;
        let x = *self.kf.state();
        // v+_t = x_t - x_{t-1} (0 at the start) through vDRNN+.
        velocity(&x, self.prev_x.as_ref(), &mut self.vin);
        self.vplus.push(&self.vin, &mut self.vplus_out);
        if self.prev_x.is_none() {
            self.out = x; // ẑ+_0 = x_0
        } else {
            self.knn
                .estimate(&x, &self.prev_out, &self.vplus_out, &mut self.out);
        }
        self.prev_x = Some(x);
        self.prev_out = self.out;
        from_absolute_vector(&self.out, &mut f);
        Ok(f)
    }
}

struct KfRawControl {
    pdrnn: PdrnnRefiner,
    filter: DiagonalKalman,
    hold: JointHold,
    prev_raw: Option<PoseVector>,
    z: PoseVector,
    raw: PoseVector,
    control: PoseVector,
}

impl Refiner for KfRawControl {
    fn name(&self) -> &str {
        "kf-pdrnn"
    }
    fn reset(&mut self) {
        self.pdrnn.reset();
        self.filter.reset();
        self.hold.reset();
        self.prev_raw = None;
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        let mut f = self.pdrnn.step(frame)?;
        to_absolute_vector(&f, &mut self.z);
        to_absolute_vector(self.hold.apply(frame), &mut self.raw);
        velocity(&self.raw, self.prev_raw.as_ref(), &mut self.control);
        self.prev_raw = Some(self.raw);
        let x = self.filter.step(&self.z, &self.control);
        from_absolute_vector(x, &mut f);
        Ok(f)
    }
}
