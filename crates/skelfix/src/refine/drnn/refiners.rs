//! The networks as causal refiners (Sec. 3.2).
//!
//! - `pdrnn`: each Kinect frame -> the paper's relative coordinates (48) -> pDRNN over the last
//!   7 frames -> back to absolute positions for the 16 joints. Lost joints are held
//!   ([`JointHold`]). Other joints pass through.
//! - `vdrnn`: pDRNN first, then `v_t = z~_t - z~_{t-1}` (absolute, 48; `v_0 = 0`) through the
//!   vDRNN over the last 20 frames -> `v~_t`. As a pose refiner it emits `z~_{t-1} + v~_t`, the
//!   pose the refined velocity implies; the fusion methods take `v~_t` itself from
//!   [`VdrnnRefiner::velocity`].

use super::encoding::Encoder;
use super::model::TrainedNet;
use super::runner::NetRunner;
use crate::refine::Refiner;
use crate::skeleton::relative::{from_absolute_vector, to_absolute_vector, velocity};
use crate::skeleton::{from_relative, Frame, PoseVector, TrackingState, PAPER_JOINTS, POSE_DIM};
use crate::Result;

/// Keeps the 16 refinement joints filled when the sensor loses some: a lost joint keeps its
/// last offset from the root (SpineMid) when the root is there; one never seen sits on its
/// parent. Training inputs go through the same hold, so train and run time agree.
#[derive(Clone, Debug, Default)]
pub struct JointHold {
    held: Frame,
    seen: [bool; POSE_DIM / 3],
}

impl JointHold {
    pub fn reset(&mut self) {
        *self = JointHold::default();
    }
    /// The frame with every refinement joint given a position.
    pub fn apply(&mut self, frame: &Frame) -> &Frame {
        let root = crate::JointId::SpineMid;
        let prev_root = self.held.position(root);
        let new_root = frame.get(root).unwrap_or(prev_root);
        for (slot, j) in PAPER_JOINTS.iter().enumerate() {
            match frame.get(*j) {
                Some(p) => {
                    self.held.set(*j, p, frame.state(*j));
                    self.seen[slot] = true;
                }
                None if self.seen[slot] => {
                    let p = self.held.position(*j) - prev_root + new_root;
                    self.held.set(*j, p, TrackingState::Inferred);
                }
                None => {
                    let parent = crate::skeleton::joints::paper_parent(*j)
                        .map_or(new_root, |pj| self.held.position(pj));
                    self.held.set(*j, parent, TrackingState::Inferred);
                }
            }
        }
        self.held.time = frame.time;
        &self.held
    }
}

/// pDRNN behind the refiner interface.
pub struct PdrnnRefiner {
    net: NetRunner,
    hold: JointHold,
    encoder: Encoder,
    rel: PoseVector,
    out: PoseVector,
}

impl PdrnnRefiner {
    pub fn new(net: &TrainedNet) -> Result<Self> {
        Ok(PdrnnRefiner {
            net: NetRunner::new(net)?,
            hold: JointHold::default(),
            encoder: Encoder::new(net.root_encoding),
            rel: [0.0; POSE_DIM],
            out: [0.0; POSE_DIM],
        })
    }
}

impl Refiner for PdrnnRefiner {
    fn name(&self) -> &str {
        "pdrnn"
    }
    fn reset(&mut self) {
        self.net.reset();
        self.hold.reset();
        self.encoder.reset();
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        let held = self.hold.apply(frame);
        self.encoder.input(held, &mut self.rel);
        self.net.push(&self.rel, &mut self.out);
        self.encoder.decode(held, &mut self.out);
        let mut f = *frame;
        from_relative(&self.out, &mut f, TrackingState::Tracked);
        for j in PAPER_JOINTS {
            let s = frame.state(j);
            f.states[j.index()] = if s == TrackingState::NotTracked {
                TrackingState::Inferred
            } else {
                s
            };
        }
        Ok(f)
    }
}

/// pDRNN then vDRNN.
pub struct VdrnnRefiner {
    pdrnn: PdrnnRefiner,
    vnet: NetRunner,
    prev: Option<PoseVector>,
    abs: PoseVector,
    v: PoseVector,
    vel: PoseVector,
    implied: PoseVector,
}

impl VdrnnRefiner {
    pub fn new(pdrnn: &TrainedNet, vdrnn: &TrainedNet) -> Result<Self> {
        Ok(VdrnnRefiner {
            pdrnn: PdrnnRefiner::new(pdrnn)?,
            vnet: NetRunner::new(vdrnn)?,
            prev: None,
            abs: [0.0; POSE_DIM],
            v: [0.0; POSE_DIM],
            vel: [0.0; POSE_DIM],
            implied: [0.0; POSE_DIM],
        })
    }
    /// `v~_t` of the last step (m/frame, 48, PAPER_JOINTS order).
    pub fn velocity(&self) -> &PoseVector {
        &self.vel
    }
    /// `z~_t` of the last step (absolute, 48).
    pub fn pdrnn_pose(&self) -> &PoseVector {
        &self.abs
    }
}

impl Refiner for VdrnnRefiner {
    fn name(&self) -> &str {
        "vdrnn"
    }
    fn reset(&mut self) {
        self.pdrnn.reset();
        self.vnet.reset();
        self.prev = None;
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        let z = self.pdrnn.step(frame)?;
        to_absolute_vector(&z, &mut self.abs);
        velocity(&self.abs, self.prev.as_ref(), &mut self.v);
        self.vnet.push(&self.v, &mut self.vel);
        let mut out = z;
        if let Some(p) = &self.prev {
            // The pose the refined velocity implies: z~_{t-1} + v~_t.
            for k in 0..POSE_DIM {
                self.implied[k] = p[k] + self.vel[k];
            }
            from_absolute_vector(&self.implied, &mut out);
        }
        self.prev = Some(self.abs);
        Ok(out)
    }
}
