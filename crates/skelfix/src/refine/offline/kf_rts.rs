//! `kf-rts` and `kf-lag`: the learned Kalman fusion (`kf`, [`crate::refine::fusion::kalman`]:
//! pDRNN measurement, vDRNN control, `F = G = H = I`, diagonal Q and R) smoothed backward by
//! RTS ([`super::smoother`]), over the whole recording or with a fixed lag of L frames.
//!
//! With the fusion's model, per component: `x-_{k+1} = x_k + v~_{k+1}`, `P-_{k+1} = P_k + Q`,
//! `C_k = P_k / P-_{k+1}`, `x^s_k = x_k + C_k (x^s_{k+1} - x-_{k+1})`. The networks run
//! causally as in `kf`; the 9 joints outside the paper's 16 pass through as `kf` passes them.

use super::smoother::{LagSmoother, Smoothable};
use crate::refine::drnn::{Model, NetworkKind, VdrnnRefiner};
use crate::refine::fusion::{DiagonalKalman, KalmanParams};
use crate::refine::{Lag, Refiner};
use crate::skeleton::relative::from_absolute_vector;
use crate::skeleton::{Frame, PoseVector};
use crate::{Error, Result};

/// One frame of the fusion: the networks' output frame, the filtered (or smoothed) pose, its
/// variances, and the control that predicted it.
#[derive(Clone, Debug)]
pub struct FusionRecord {
    frame: Frame,
    x: PoseVector,
    p: PoseVector,
    control: PoseVector,
    /// The filter started here (no prediction into this frame).
    first: bool,
}

/// The fusion keeping a record per frame.
pub struct FusionRecords {
    id: &'static str,
    nets: VdrnnRefiner,
    filter: DiagonalKalman,
    q: PoseVector,
    started: bool,
}

/// `kf-rts` (lag [`Lag::Whole`]) or `kf-lag` (lag L frames) from the model's networks and
/// Kalman parameters: one smoother per member of the model, averaged.
pub fn kf_smoothed(model: &Model, lag: Lag) -> Result<Box<dyn Refiner>> {
    crate::refine::ensemble::per_member(model, |m| member_smoothed(m, lag))
}

fn member_smoothed(model: &Model, lag: Lag) -> Result<Box<dyn Refiner>> {
    let params: KalmanParams = model
        .kalman
        .clone()
        .ok_or_else(|| Error::model("the model has no Kalman parameters"))?;
    let mut q = [0.0; crate::skeleton::POSE_DIM];
    q.copy_from_slice(&params.q);
    let id = match lag {
        Lag::Whole => "kf-rts",
        Lag::Frames(_) => "kf-lag",
    };
    Ok(Box::new(LagSmoother::new(
        FusionRecords {
            id,
            nets: VdrnnRefiner::new(
                model.network(NetworkKind::Pdrnn)?,
                model.network(NetworkKind::Vdrnn)?,
            )?,
            filter: DiagonalKalman::new(params)?,
            q,
            started: false,
        },
        lag,
    )))
}

/// `first`, then the zero-phase Butterworth at its defaults on every joint, as method `id`.
fn then_butterworth(id: &str, first: Box<dyn Refiner>) -> Result<Box<dyn Refiner>> {
    use crate::refine::baselines::FilterParams;
    let low_pass = super::butterworth::ButterworthParams::default().refiner("butterworth")?;
    Ok(Box::new(super::chain::Chain::new(id, first, low_pass)))
}

/// `kf-rts-butterworth`: `kf-rts`, then the zero-phase Butterworth at its defaults on every
/// joint (the fusion's model trusts the vDRNN velocity, so its smoothed output keeps that
/// velocity's frame-to-frame jitter; the low-pass removes it).
pub fn kf_rts_butterworth(model: &Model, lag: Lag) -> Result<Box<dyn Refiner>> {
    then_butterworth("kf-rts-butterworth", kf_smoothed(model, lag)?)
}

/// `kf-bi`: `kf-rts` run forward and over the recording played backward, averaged
/// ([`super::bidirectional`]), then the zero-phase Butterworth.
pub fn kf_bidirectional(model: &Model, _: Lag) -> Result<Box<dyn Refiner>> {
    let both = super::bidirectional::Bidirectional::new(
        "kf-bi",
        kf_smoothed(model, Lag::Whole)?,
        kf_smoothed(model, Lag::Whole)?,
    );
    then_butterworth("kf-bi", Box::new(both))
}

/// `kf-guarded-butterworth`: the default causal method (`kf-guarded`, safe on recordings it
/// was not trained on), then the zero-phase Butterworth at its defaults: the offline method
/// for users' recordings, where the unguarded `kf-rts-butterworth` and `kf-bi` make raw
/// input from other labs worse (bone lengths, still joints).
pub fn kf_guarded_butterworth(model: &Model, _: Lag) -> Result<Box<dyn Refiner>> {
    then_butterworth(
        "kf-guarded-butterworth",
        crate::refine::guarded::kf_guarded(model)?,
    )
}

/// `kf-guarded-bi`: `kf-guarded` run forward and over the recording played backward,
/// averaged ([`super::bidirectional`]), then the zero-phase Butterworth: both directions'
/// guards keep it from making raw input worse, the average cancels each direction's lag.
pub fn kf_guarded_bidirectional(model: &Model, _: Lag) -> Result<Box<dyn Refiner>> {
    let both = super::bidirectional::Bidirectional::new(
        "kf-guarded-bi",
        crate::refine::guarded::kf_guarded(model)?,
        crate::refine::guarded::kf_guarded(model)?,
    );
    then_butterworth("kf-guarded-bi", Box::new(both))
}

impl Smoothable for FusionRecords {
    type Record = FusionRecord;
    fn name(&self) -> &str {
        self.id
    }
    fn reset(&mut self) {
        self.nets.reset();
        self.filter.reset();
        self.started = false;
    }
    fn forward(&mut self, frame: &Frame) -> Result<FusionRecord> {
        let out = self.nets.step(frame)?;
        let control = *self.nets.velocity();
        let x = *self.filter.step(self.nets.pdrnn_pose(), &control);
        let first = !self.started;
        self.started = true;
        Ok(FusionRecord {
            frame: out,
            x,
            p: *self.filter.variance(),
            control,
            first,
        })
    }
    fn smooth(&self, rec: &mut FusionRecord, next: &FusionRecord, next_s: &FusionRecord) {
        if next.first {
            return;
        }
        for k in 0..rec.x.len() {
            let predicted = rec.x[k] + next.control[k];
            let gain = rec.p[k] / (rec.p[k] + self.q[k]);
            rec.x[k] += gain * (next_s.x[k] - predicted);
        }
    }
    fn frame(&self, rec: &FusionRecord) -> Frame {
        let mut f = rec.frame;
        from_absolute_vector(&rec.x, &mut f);
        f
    }
}
