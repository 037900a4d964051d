//! The guard's bone-length pass ([`super::guarded`], step 5): each bone's length learned from
//! the recording itself, then imposed on the blended skeleton without moving still joints.
//!
//! Raw skeletons stretch and shrink their bones from frame to frame (bone-length coefficient of
//! variation 0.06-0.09 in raw Kinect v2 recordings, 0.11-0.24 in raw Kinect v1 ones). Making
//! the lengths consistent means moving joints, and which joint moves decides whether motion is
//! added where the person stood still. Three passes, in [`BonePass`]:
//! - `Local`: each bone's child is pulled along the bone to within tolerance of the blended
//!   parent. One joint moves per clamp, but the final bone hangs from the parent as *it* was
//!   clamped, so the lengths stay only roughly consistent.
//! - `Chained`: rebuilt from SpineBase down, every bone exact, but a clamp high in the chain
//!   moves the whole subtree below it: still hands and feet move whenever a spine bone is
//!   clamped.
//! - `Relaxed`: distance constraints solved by position-based relaxation (Müller et al., 2007,
//!   "Position based dynamics", eq. 10-11: each end moves by its inverse mass's share of the
//!   length error), with a joint's inverse mass its *mobility*: 0 for a joint the safe filter
//!   holds still, 1 for one moving at `still_speed_m_per_s` or faster. A still joint is an
//!   anchor, the moving end of its bone takes the correction, and a bone with both ends still
//!   keeps the length it has (its raw length is not changing either).

use crate::skeleton::{Frame, JointId, TrackingState, N_JOINTS};
use serde::{Deserialize, Serialize};

/// How bone lengths are imposed (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum BonePass {
    /// Each clamp moves its child from the blended parent.
    Local,
    /// Rebuilt from SpineBase: exact lengths, subtrees move with their bones.
    Chained,
    /// Position-based relaxation with still joints as anchors.
    Relaxed,
}

/// Relaxation sweeps over the bones per frame. One, in parent-first order: measured on UI-PRMD's
/// test split and the raw recordings with `examples/guard_probe`, 2, 4 and 8 sweeps converge
/// further on the lengths but add jerk (more worse-than-raw jerk checks, AJE 0.00198 with one
/// sweep, 0.00203 with four), and the lengths are already within the raw recordings' CV.
const RELAX_SWEEPS: usize = 1;

/// Running mean bone lengths and the pass that imposes them.
#[derive(Clone, Debug)]
pub struct BoneLengths {
    /// Running mean length (m) from each joint to its parent, and frames counted.
    mean: [(f64, usize); N_JOINTS],
    window: usize,
    tolerance: f64,
    pass: BonePass,
}

impl BoneLengths {
    /// `window`: frames averaged (cumulative until then, a moving average after);
    /// `tolerance`: relative deviation from the mean a bone may keep.
    pub fn new(window: usize, tolerance: f64, pass: BonePass) -> Self {
        BoneLengths {
            mean: [(0.0, 0); N_JOINTS],
            window: window.max(1),
            tolerance,
            pass,
        }
    }

    pub fn reset(&mut self) {
        self.mean = [(0.0, 0); N_JOINTS];
    }

    /// The length bone `j` (to its parent) is held to from its length `len` now (m), or
    /// `None` before its first tracked frame.
    fn target(&self, j: JointId, len: f64) -> Option<f64> {
        let (mean, n) = self.mean[j.index()];
        let tol = self.tolerance;
        // `clamp` would panic on a NaN bound; a length that is not finite is not held.
        (n > 0 && mean.is_finite() && len.is_finite())
            .then(|| len.clamp(mean * (1.0 - tol), mean * (1.0 + tol)))
    }

    /// Learns from `placed` (the blended skeleton) where the raw `frame` tracks both ends of a
    /// bone, then returns `placed` with the lengths imposed. `order` lists parents before
    /// children; `mobility[i]` in [0, 1] is joint i's inverse mass for the relaxed pass.
    pub fn impose(
        &mut self,
        frame: &Frame,
        placed: &Frame,
        order: &[JointId; N_JOINTS],
        mobility: &[f64; N_JOINTS],
    ) -> Frame {
        let both = |f: &Frame, j: JointId, p: JointId| {
            f.state(j).has_position() && f.state(p).has_position()
        };
        for &j in order {
            let Some(p) = j.parent() else { continue };
            if both(placed, j, p)
                && frame.state(j) == TrackingState::Tracked
                && frame.state(p) == TrackingState::Tracked
            {
                let len = (placed.positions[j.index()] - placed.positions[p.index()]).norm();
                let (mean, n) = &mut self.mean[j.index()];
                *n += 1;
                *mean += (len - *mean) / (*n).min(self.window) as f64;
            }
        }
        let mut out = *placed;
        match self.pass {
            BonePass::Local | BonePass::Chained => {
                for &j in order {
                    let Some(p) = j.parent() else { continue };
                    if !both(placed, j, p) {
                        continue;
                    }
                    // From the parent as blended (local) or as corrected (chained).
                    let base = match self.pass {
                        BonePass::Chained => out.positions[p.index()],
                        _ => placed.positions[p.index()],
                    };
                    let v = placed.positions[j.index()] - placed.positions[p.index()];
                    let len = v.norm();
                    let dir = match self.target(j, len) {
                        Some(t) if len > 1e-9 => v * (t / len),
                        _ => v,
                    };
                    out.positions[j.index()] = base + dir;
                }
            }
            BonePass::Relaxed => {
                for _ in 0..RELAX_SWEEPS {
                    for &j in order {
                        let Some(p) = j.parent() else { continue };
                        if !both(&out, j, p) {
                            continue;
                        }
                        let (wj, wp) = (mobility[j.index()], mobility[p.index()]);
                        // Both ends still: the bone keeps its length (no motion added).
                        let w = wj + wp;
                        if w <= 1e-12 {
                            continue;
                        }
                        let v = out.positions[j.index()] - out.positions[p.index()];
                        let len = v.norm();
                        let Some(t) = self.target(j, len) else {
                            continue;
                        };
                        if len <= 1e-9 {
                            continue;
                        }
                        // The length error along the bone, shared by inverse mass (PBD eq. 10-11)
                        // and scaled by the more mobile end, so a nearly still pair moves little.
                        let err = v * ((len - t) / len) * wj.max(wp);
                        out.positions[j.index()] -= err * (wj / w);
                        out.positions[p.index()] += err * (wp / w);
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    /// Two frames of an arm (ShoulderLeft -> ElbowLeft -> WristLeft) and the rest of the body
    /// untracked: the first at its true lengths, the second with the forearm stretched 20%.
    fn arm(forearm: f64) -> Frame {
        let mut f = Frame::at(0.0);
        f.set(
            JointId::ShoulderLeft,
            Vec3::new(0.0, 0.0, 2.0),
            TrackingState::Tracked,
        );
        f.set(
            JointId::ElbowLeft,
            Vec3::new(0.3, 0.0, 2.0),
            TrackingState::Tracked,
        );
        f.set(
            JointId::WristLeft,
            Vec3::new(0.3 + forearm, 0.0, 2.0),
            TrackingState::Tracked,
        );
        f
    }

    fn order() -> [JointId; N_JOINTS] {
        let mut order = JointId::ALL;
        order.sort_by_key(|j| {
            let mut d = 0;
            let mut p = j.parent();
            while let Some(q) = p {
                d += 1;
                p = q.parent();
            }
            (d, j.index())
        });
        order
    }

    /// Learns the lengths from `arm(0.25)` for a few frames, then imposes them on a stretched
    /// forearm with the given mobilities.
    fn stretched(pass: BonePass, mobility: &[f64; N_JOINTS]) -> (Frame, Frame) {
        let mut b = BoneLengths::new(10, 0.05, pass);
        let order = order();
        for _ in 0..5 {
            let f = arm(0.25);
            b.impose(&f, &f, &order, mobility);
        }
        // The stretched frame is inferred, so it does not teach its length.
        let mut f = arm(0.30);
        f.states[JointId::WristLeft.index()] = TrackingState::Inferred;
        let out = b.impose(&f, &f, &order, mobility);
        (f, out)
    }

    fn len(f: &Frame, a: JointId, b: JointId) -> f64 {
        (f.position(a) - f.position(b)).norm()
    }

    #[test]
    fn relaxed_moves_the_moving_end_and_keeps_still_joints() {
        // The elbow still, the wrist moving: the wrist takes the whole correction, to the
        // tolerance bound 0.25 * 1.05.
        let mut m = [0.0; N_JOINTS];
        m[JointId::WristLeft.index()] = 1.0;
        let (f, out) = stretched(BonePass::Relaxed, &m);
        assert_eq!(
            out.position(JointId::ElbowLeft),
            f.position(JointId::ElbowLeft)
        );
        assert_eq!(
            out.position(JointId::ShoulderLeft),
            f.position(JointId::ShoulderLeft)
        );
        let l = len(&out, JointId::WristLeft, JointId::ElbowLeft);
        assert!((l - 0.25 * 1.05).abs() < 1e-12, "{l}");
        // Both moving: the ends share it, the length is the same.
        let (_, out) = stretched(BonePass::Relaxed, &[1.0; N_JOINTS]);
        let l = len(&out, JointId::WristLeft, JointId::ElbowLeft);
        assert!((l - 0.25 * 1.05).abs() < 1e-12, "{l}");
        assert!(out.position(JointId::ElbowLeft).x > 0.3);
        // Both still: nothing moves (raw's length is not changing either).
        let (f, out) = stretched(BonePass::Relaxed, &[0.0; N_JOINTS]);
        assert_eq!(out, f);
    }

    #[test]
    fn local_and_chained_clamp_the_child() {
        for pass in [BonePass::Local, BonePass::Chained] {
            let (f, out) = stretched(pass, &[0.0; N_JOINTS]);
            assert_eq!(
                out.position(JointId::ElbowLeft),
                f.position(JointId::ElbowLeft)
            );
            let l = len(&out, JointId::WristLeft, JointId::ElbowLeft);
            assert!((l - 0.25 * 1.05).abs() < 1e-12, "{pass:?}: {l}");
        }
    }

    #[test]
    fn a_length_within_tolerance_is_left_alone() {
        let mut b = BoneLengths::new(10, 0.05, BonePass::Relaxed);
        let order = order();
        for _ in 0..5 {
            let f = arm(0.25);
            b.impose(&f, &f, &order, &[1.0; N_JOINTS]);
        }
        let f = arm(0.26);
        assert_eq!(b.impose(&f, &f, &order, &[1.0; N_JOINTS]), f);
    }
}
