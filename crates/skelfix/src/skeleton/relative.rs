//! The paper's pose parameterisation (Sec. 3.2, NOTES.md): the root SpineMid is absolute, every
//! other refinement joint is `p_j - p_parent(j)` in the world frame (no rotation). Vectors are
//! 48 long, joints in [`PAPER_JOINTS`] order, x y z per joint, metres.

use super::frame::{Frame, TrackingState};
use super::joints::{paper_parent_slots, N_PAPER_JOINTS, PAPER_JOINTS, POSE_DIM};
use crate::math::Vec3;

/// A pose in relative coordinates.
pub type PoseVector = [f64; POSE_DIM];

/// Relative coordinates of the 16 paper joints of `frame`. A joint without a position takes
/// its last known position from the frame as stored (callers fill gaps before this when it
/// matters); the transform itself is pure arithmetic.
pub fn to_relative(frame: &Frame, out: &mut PoseVector) {
    let parents = paper_parent_slots();
    for (slot, j) in PAPER_JOINTS.iter().enumerate() {
        let p = frame.position(*j);
        let rel = match parents[slot] {
            None => p,
            Some(ps) => p - frame.position(PAPER_JOINTS[ps]),
        };
        out[3 * slot..3 * slot + 3].copy_from_slice(&rel.to_array());
    }
}

/// Inverse of [`to_relative`]: sums down the tree (parents come first in `PAPER_JOINTS`).
/// Writes the 16 joints of `frame` as `state`; other joints are left as they were.
pub fn from_relative(v: &PoseVector, frame: &mut Frame, state: TrackingState) {
    let parents = paper_parent_slots();
    let mut abs = [Vec3::ZERO; N_PAPER_JOINTS];
    for slot in 0..N_PAPER_JOINTS {
        let rel = Vec3::new(v[3 * slot], v[3 * slot + 1], v[3 * slot + 2]);
        abs[slot] = match parents[slot] {
            None => rel,
            Some(ps) => abs[ps] + rel,
        };
        frame.set(PAPER_JOINTS[slot], abs[slot], state);
    }
}

/// Inverse of [`to_absolute_vector`]: writes the 16 joints' positions from an absolute
/// 48-vector (states are left as they were).
pub fn from_absolute_vector(v: &PoseVector, frame: &mut Frame) {
    for (slot, j) in PAPER_JOINTS.iter().enumerate() {
        frame.positions[j.index()] = Vec3::new(v[3 * slot], v[3 * slot + 1], v[3 * slot + 2]);
    }
}

/// Frame-to-frame velocity `cur - prev` (m/frame), zero when there is no previous pose: the
/// input of vDRNN, vDRNN+ and the raw-velocity ablations.
pub fn velocity(cur: &PoseVector, prev: Option<&PoseVector>, out: &mut PoseVector) {
    match prev {
        Some(p) => {
            for k in 0..POSE_DIM {
                out[k] = cur[k] - p[k];
            }
        }
        None => *out = [0.0; POSE_DIM],
    }
}

/// Absolute positions of the 16 paper joints as one 48-vector (same order, metres).
pub fn to_absolute_vector(frame: &Frame, out: &mut PoseVector) {
    for (slot, j) in PAPER_JOINTS.iter().enumerate() {
        out[3 * slot..3 * slot + 3].copy_from_slice(&frame.position(*j).to_array());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::skeleton::joints::JointId;

    /// Property: from_relative(to_relative(f)) == f for random skeletons (1e-12 m).
    #[test]
    fn relative_round_trip() {
        let mut rng = Rng::new(7);
        for _ in 0..200 {
            let mut f = Frame::at(0.0);
            for j in JointId::ALL {
                let p = Vec3::new(rng.normal(), rng.normal(), rng.normal() + 2.5);
                f.set(j, p, TrackingState::Tracked);
            }
            let mut v = [0.0; POSE_DIM];
            to_relative(&f, &mut v);
            let mut g = Frame::at(0.0);
            from_relative(&v, &mut g, TrackingState::Tracked);
            for j in PAPER_JOINTS {
                assert!((f.position(j) - g.position(j)).norm() < 1e-12, "{j:?}");
            }
        }
    }

    #[test]
    fn relative_is_translation_invariant_except_root() {
        let mut f = Frame::at(0.0);
        for (i, j) in JointId::ALL.iter().enumerate() {
            f.set(
                *j,
                Vec3::new(i as f64, 0.5 * i as f64, 1.0),
                TrackingState::Tracked,
            );
        }
        let mut a = [0.0; POSE_DIM];
        to_relative(&f, &mut a);
        for p in f.positions.iter_mut() {
            *p += Vec3::new(1.0, -2.0, 3.0);
        }
        let mut b = [0.0; POSE_DIM];
        to_relative(&f, &mut b);
        assert!((b[0] - a[0] - 1.0).abs() < 1e-12);
        for k in 3..POSE_DIM {
            assert!((a[k] - b[k]).abs() < 1e-12);
        }
    }
}
