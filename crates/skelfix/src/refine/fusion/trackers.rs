//! The paper's trackers (Sec. 6.2), each a causal refiner with a stable CLI id and one builder
//! function; the method registry ([`crate::refine::methods`]) lists them.

use super::data::FusionData;
use super::kalman::{DiagonalKalman, KalmanFusion};
use super::soft_knn::{SoftKnn, SoftKnnConfig};
use crate::refine::drnn::NetworkKind;
use crate::refine::drnn::{JointHold, Model, NetRunner, PdrnnRefiner, VdrnnRefiner};
use crate::refine::ensemble::per_member;
use crate::refine::Refiner;
use crate::skeleton::relative::{from_absolute_vector, to_absolute_vector, velocity};
use crate::skeleton::{Frame, PoseVector, POSE_DIM};
use crate::{Error, Result};

fn sigma(v: &[f64]) -> Result<PoseVector> {
    v.try_into().map_err(|_| {
        Error::model(format!(
            "fusion: {} variances, expected {POSE_DIM}",
            v.len()
        ))
    })
}

fn kalman_params(model: &Model) -> Result<super::KalmanParams> {
    model
        .kalman
        .clone()
        .ok_or_else(|| Error::model("the model has no Kalman parameters"))
}

/// What every tracker builder takes: the trained model, its fusion data and the soft-KNN
/// settings.
pub type TrackerBuilder = fn(&Model, &FusionData, &SoftKnnConfig) -> Result<Box<dyn Refiner>>;

/// `pdrnn`: pDRNN alone (Sec. 3), averaged over the model's members.
pub fn pdrnn(model: &Model) -> Result<Box<dyn Refiner>> {
    per_member(model, |m| {
        Ok(Box::new(PdrnnRefiner::new(m.network(NetworkKind::Pdrnn)?)?))
    })
}

/// `kf`: Kalman fusion, pDRNN measurement and vDRNN control (Sec. 4.2), one filter per
/// member of the model, averaged.
pub fn kf(model: &Model) -> Result<Box<dyn Refiner>> {
    per_member(model, |m| {
        Ok(Box::new(KalmanFusion::new(
            m.network(NetworkKind::Pdrnn)?,
            m.network(NetworkKind::Vdrnn)?,
            kalman_params(m)?,
        )?))
    })
}

fn soft_knn_tracker(
    id: &str,
    variant: Variant,
    model: &Model,
    fusion: &FusionData,
    knn: &SoftKnnConfig,
) -> Result<Box<dyn Refiner>> {
    let params = &fusion.params;
    let (keys, gate) = match variant {
        Variant::Standard | Variant::Naive => (&fusion.keys_pdrnn, &params.sigma2_vdrnn),
        Variant::RawQuery => (&fusion.keys_raw, &params.sigma2_vdrnn),
        Variant::RawGate => (&fusion.keys_pdrnn, &params.sigma2_raw),
    };
    Ok(Box::new(SknnTracker {
        id: id.to_string(),
        nets: VdrnnRefiner::new(
            model.network(NetworkKind::Pdrnn)?,
            model.network(NetworkKind::Vdrnn)?,
        )?,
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
    }))
}

/// `sknn`: soft-KNN, neighbours of z~_t in S gated by vDRNN's v~_t (Sec. 4.1).
pub fn sknn(m: &Model, f: &FusionData, k: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    soft_knn_tracker("sknn", Variant::Standard, m, f, k)
}

/// `sknn-pdrnn`: soft-KNN without pDRNN, neighbours of the raw z_t in S-.
pub fn sknn_pdrnn(m: &Model, f: &FusionData, k: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    soft_knn_tracker("sknn-pdrnn", Variant::RawQuery, m, f, k)
}

/// `sknn-vdrnn`: soft-KNN without vDRNN, gated by the raw velocity z_t - z_{t-1}.
pub fn sknn_vdrnn(m: &Model, f: &FusionData, k: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    soft_knn_tracker("sknn-vdrnn", Variant::RawGate, m, f, k)
}

/// `naive-sknn`: soft-KNN with z~_{t-1} instead of ẑ_{t-1} in Eq. 5.
pub fn naive_sknn(m: &Model, f: &FusionData, k: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    soft_knn_tracker("naive-sknn", Variant::Naive, m, f, k)
}

/// `sknnkf`: Kalman fusion, then soft-KNN on its output in S+ gated by vDRNN+ (Sec. 4.3).
pub fn sknnkf(model: &Model, fusion: &FusionData, knn: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    Ok(Box::new(SknnKfTracker {
        kf: KalmanFusion::new(
            model.network(NetworkKind::Pdrnn)?,
            model.network(NetworkKind::Vdrnn)?,
            kalman_params(model)?,
        )?,
        vplus: NetRunner::new(model.network(NetworkKind::VdrnnPlus)?)?,
        knn: SoftKnn::new(
            knn.clone(),
            &fusion.keys_kalman,
            &fusion.targets,
            &sigma(&fusion.params.sigma2_vdrnnplus)?,
        )?,
        prev_x: None,
        prev_out: [0.0; POSE_DIM],
        vin: [0.0; POSE_DIM],
        vplus_out: [0.0; POSE_DIM],
        out: [0.0; POSE_DIM],
    }))
}

/// `kf-pdrnn`: Kalman with the raw velocity as control, Q fitted from it (NOTES.md).
pub fn kf_pdrnn(model: &Model, fusion: &FusionData, _: &SoftKnnConfig) -> Result<Box<dyn Refiner>> {
    Ok(Box::new(KfRawControl {
        pdrnn: PdrnnRefiner::new(model.network(NetworkKind::Pdrnn)?)?,
        filter: DiagonalKalman::new(fusion.params.kalman_raw_control.clone())?,
        hold: JointHold::default(),
        prev_raw: None,
        z: [0.0; POSE_DIM],
        raw: [0.0; POSE_DIM],
        control: [0.0; POSE_DIM],
    }))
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
