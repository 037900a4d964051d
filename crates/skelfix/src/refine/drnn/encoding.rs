//! How a pose becomes the pDRNN's 48-vector (Sec. 3.2; NOTES.md "Joints").
//!
//! Both encodings give every non-root refinement joint as `p_j - p_parent(j)` (world frame, no
//! rotation), the paper's choice. They differ in the root, SpineMid:
//! - `absolute` (the paper's): the root's absolute position in, the mocap root's out.
//! - `motion`: the root's motion since the previous frame in (`0` at the first), and the offset
//!   of the mocap root from this frame's Kinect root out; the refined root is the Kinect root
//!   plus that offset. UI-PRMD's camera moved between exercises, so an absolute position names
//!   the recording: with `absolute`, a network fits each training recording's own alignment
//!   and does not carry over to new subjects (measured: test APE 92 mm against raw Kinect's
//!   49.5 mm, where the same network with `motion` improves on the raw Kinect; see the README).
//!   The paper's data came from one fixed sensor placement, where the two agree.
//! - `correction`: `motion` in, and every output a correction: the mocap vector minus this
//!   frame's Kinect vector, for the root and for each bone. With `motion`, torso joints
//!   improved on new subjects but the arms did not (each bone vector regressed from scratch,
//!   errors adding down the chain: wrists 44 -> 138 mm on the validation subject); as a
//!   correction the identity is the zero output. Same network, same loss: the output is only
//!   re-expressed, linearly.

use crate::skeleton::{to_relative, Frame, PoseVector};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum RootEncoding {
    Absolute,
    Motion,
    /// `motion` in, and for every joint the offset of the mocap vector from this frame's
    /// Kinect vector out (the root's as in `motion`, each bone's likewise).
    #[default]
    Correction,
}

/// Encodes successive Kinect frames (causal: it remembers the previous root).
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    pub root: RootEncoding,
    prev_root: Option<[f64; 3]>,
}

impl Encoder {
    pub fn new(root: RootEncoding) -> Self {
        Encoder {
            root,
            prev_root: None,
        }
    }
    pub fn reset(&mut self) {
        self.prev_root = None;
    }
    /// The network input for `frame` (all 16 joints must have positions: apply a
    /// [`super::JointHold`] first).
    pub fn input(&mut self, frame: &Frame, out: &mut PoseVector) {
        to_relative(frame, out);
        if self.root != RootEncoding::Absolute {
            let r = [out[0], out[1], out[2]];
            let prev = self.prev_root.unwrap_or(r);
            for k in 0..3 {
                out[k] = r[k] - prev[k];
            }
            self.prev_root = Some(r);
        }
    }
    /// The training target for mocap `target` given this frame's Kinect `kinect` (held).
    pub fn target(&self, kinect: &Frame, target: &Frame, out: &mut PoseVector) {
        to_relative(target, out);
        let n = self.corrected_dims();
        if n > 0 {
            let mut k = [0.0; crate::skeleton::POSE_DIM];
            to_relative(kinect, &mut k);
            for d in 0..n {
                out[d] -= k[d];
            }
        }
    }

    /// How many leading dimensions are corrections of the Kinect vector.
    fn corrected_dims(&self) -> usize {
        match self.root {
            RootEncoding::Absolute => 0,
            RootEncoding::Motion => 3,
            RootEncoding::Correction => crate::skeleton::POSE_DIM,
        }
    }
    /// Turns a network output back into relative coordinates with an absolute root.
    pub fn decode(&self, kinect: &Frame, out: &mut PoseVector) {
        let n = self.corrected_dims();
        if n > 0 {
            let mut k = [0.0; crate::skeleton::POSE_DIM];
            to_relative(kinect, &mut k);
            for d in 0..n {
                out[d] += k[d];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{from_relative, TrackingState, PAPER_JOINTS};
    use crate::{JointId, Vec3};

    #[test]
    fn target_decodes_to_the_target_and_motion_ignores_position() {
        let mut k = Frame::at(0.0);
        let mut m = Frame::at(0.0);
        for (i, j) in PAPER_JOINTS.iter().enumerate() {
            k.set(
                *j,
                Vec3::new(i as f64 * 0.1, 1.0, 2.5),
                TrackingState::Tracked,
            );
            m.set(
                *j,
                Vec3::new(i as f64 * 0.1 + 0.02, 1.01, 2.45),
                TrackingState::Tracked,
            );
        }
        for root in [
            RootEncoding::Absolute,
            RootEncoding::Motion,
            RootEncoding::Correction,
        ] {
            let e = Encoder::new(root);
            let mut v = [0.0; 48];
            e.target(&k, &m, &mut v);
            e.decode(&k, &mut v);
            let mut back = Frame::at(0.0);
            from_relative(&v, &mut back, TrackingState::Tracked);
            for j in PAPER_JOINTS {
                assert!((back.position(j) - m.position(j)).norm() < 1e-12);
            }
        }
        // Motion: the same pose 1 m to the side encodes identically (after the first frame).
        let mut e = Encoder::new(RootEncoding::Motion);
        let (mut a, mut b) = ([0.0; 48], [0.0; 48]);
        e.input(&k, &mut a);
        e.input(&k, &mut a);
        let mut shifted = k;
        for p in shifted.positions.iter_mut() {
            *p += Vec3::new(1.0, 0.0, 0.0);
        }
        let mut e2 = Encoder::new(RootEncoding::Motion);
        e2.input(&shifted, &mut b);
        e2.input(&shifted, &mut b);
        // Equal up to rounding of the 1 m shift (1e-12 m).
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12),
            "{a:?} vs {b:?}"
        );
        assert_eq!(k.position(JointId::SpineMid).y, 1.0);
    }
}
