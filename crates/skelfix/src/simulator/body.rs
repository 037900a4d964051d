//! A parametric human body: segment lengths from body height by the anthropometric proportions
//! of Drillis & Contini (1966), as tabulated in Winter, *Biomechanics and Motor Control of Human
//! Movement* (4th ed., 2009, Fig. 4.1), varied per synthetic subject; and forward kinematics from
//! a handful of joint angles to the 25 Kinect v2 joints.
//!
//! Coordinates are the sensor's camera space (metres): x to the sensor's left (the right side of a
//! person facing it), y up, z away from the sensor. A person with yaw 0 faces the sensor (-z).

use crate::rng::Rng;
use crate::skeleton::{Frame, JointId, TrackingState};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Height of the Kinect SpineBase above the hip joint centres (m).
pub const HIP_DROP: f64 = 0.06;

/// Segment lengths (m) of one synthetic subject.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    pub height: f64,
    /// SpineBase to SpineMid, SpineMid to SpineShoulder, SpineShoulder to Neck, Neck to Head.
    pub spine: [f64; 4],
    pub shoulder_width: f64,
    pub hip_width: f64,
    pub upper_arm: f64,
    pub forearm: f64,
    /// Wrist to the Kinect hand joint (mid-palm).
    pub hand: f64,
    pub thigh: f64,
    pub shank: f64,
    pub foot: f64,
    /// Ankle centre above the floor.
    pub ankle_height: f64,
}

impl Body {
    /// Winter's proportions of height H: shoulder height 0.818 H, hip (greater trochanter)
    /// 0.530 H, knee 0.285 H, ankle 0.039 H; upper arm 0.186 H, forearm 0.146 H, hand 0.108 H
    /// (the Kinect hand joint sits about half-way: 0.05 H); shoulder width 0.259 H, hip width
    /// 0.191 H; foot 0.152 H; chin to crown 0.130 H, so the head centre about 0.93 H.
    pub fn from_height(height: f64) -> Body {
        let h = height;
        // SpineBase sits HIP_DROP above the hip joints; SpineShoulder on the shoulder line.
        let trunk = (0.818 - 0.530) * h - HIP_DROP;
        Body {
            height: h,
            spine: [0.45 * trunk, 0.55 * trunk, 0.045 * h, 0.07 * h],
            shoulder_width: 0.259 * h * 0.8, // joint centres sit inside the acromia
            hip_width: 0.191 * h * 0.9,
            upper_arm: 0.186 * h,
            forearm: 0.146 * h,
            hand: 0.05 * h,
            thigh: (0.530 - 0.285) * h,
            shank: (0.285 - 0.039) * h,
            foot: 0.152 * h * 0.6,
            ankle_height: 0.039 * h,
        }
    }

    /// A random adult: height N(1.72, 0.09) m clamped to 1.50-1.95 m, then every segment scaled
    /// by N(1, 0.03): proportions vary between people as well as size.
    pub fn random(rng: &mut Rng) -> Body {
        let h = (1.72 + 0.09 * rng.normal()).clamp(1.50, 1.95);
        let mut b = Body::from_height(h);
        let mut s = |v: &mut f64| *v *= 1.0 + 0.03 * rng.normal();
        for v in b.spine.iter_mut() {
            s(v);
        }
        for v in [
            &mut b.shoulder_width,
            &mut b.hip_width,
            &mut b.upper_arm,
            &mut b.forearm,
            &mut b.hand,
            &mut b.thigh,
            &mut b.shank,
            &mut b.foot,
        ] {
            s(v);
        }
        b
    }
}

/// One limb's angles (radians): `elevation` from hanging straight down (0) to straight up (pi);
/// `azimuth` of the raised limb, 0 = forward, +pi/2 = out to its own side, negative = across the
/// body; `bend` at the elbow or knee (0 = straight); `bend_roll` turns the plane of an arm's
/// bend about the upper arm, from forward-up (0) toward the body's midline (+pi/2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Limb {
    pub elevation: f64,
    pub azimuth: f64,
    pub bend: f64,
    #[serde(default)]
    pub bend_roll: f64,
}

/// A whole-body pose: pelvis position (m) and yaw, trunk flexion (forward bend) and lean
/// (sideways, + toward the right), and the four limbs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub pelvis: [f64; 3],
    pub yaw: f64,
    pub trunk_flexion: f64,
    pub trunk_lean: f64,
    pub left_arm: Limb,
    pub right_arm: Limb,
    pub left_leg: Limb,
    pub right_leg: Limb,
}

impl Pose {
    /// `self + w (other - self)` component-wise.
    pub fn lerp(&self, other: &Pose, w: f64) -> Pose {
        let l = |a: f64, b: f64| a + w * (b - a);
        let limb = |a: &Limb, b: &Limb| Limb {
            elevation: l(a.elevation, b.elevation),
            azimuth: l(a.azimuth, b.azimuth),
            bend: l(a.bend, b.bend),
            bend_roll: l(a.bend_roll, b.bend_roll),
        };
        Pose {
            pelvis: [
                l(self.pelvis[0], other.pelvis[0]),
                l(self.pelvis[1], other.pelvis[1]),
                l(self.pelvis[2], other.pelvis[2]),
            ],
            yaw: l(self.yaw, other.yaw),
            trunk_flexion: l(self.trunk_flexion, other.trunk_flexion),
            trunk_lean: l(self.trunk_lean, other.trunk_lean),
            left_arm: limb(&self.left_arm, &other.left_arm),
            right_arm: limb(&self.right_arm, &other.right_arm),
            left_leg: limb(&self.left_leg, &other.left_leg),
            right_leg: limb(&self.right_leg, &other.right_leg),
        }
    }
}

fn unit(v: Vec3) -> Vec3 {
    v.normalized()
}

/// Direction of a limb segment: `down` the hanging direction, `fwd` forward, `side` outward.
fn limb_dir(l: &Limb, down: Vec3, fwd: Vec3, side: Vec3) -> Vec3 {
    let (se, ce) = l.elevation.sin_cos();
    let (sa, ca) = l.azimuth.sin_cos();
    unit(down * ce + (fwd * ca + side * sa) * se)
}

/// The distal segment bent by `bend` toward `toward` (made perpendicular to `dir`).
fn bent(dir: Vec3, toward: Vec3, bend: f64) -> Vec3 {
    let t = toward - dir * toward.dot(dir);
    let t = if t.norm() < 1e-9 { toward } else { unit(t) };
    unit(dir * bend.cos() + t * bend.sin())
}

/// Forward kinematics: every Kinect v2 joint, all tracked, at `time` seconds.
pub fn pose_frame(body: &Body, p: &Pose, time: f64) -> Frame {
    let mut f = Frame::at(time);
    let (sy, cy) = p.yaw.sin_cos();
    // Facing -z at yaw 0; the person's right is +x.
    let fwd = Vec3::new(-sy, 0.0, -cy);
    let right = Vec3::new(cy, 0.0, -sy);
    let up = Vec3::new(0.0, 1.0, 0.0);
    let root = Vec3::from_array(p.pelvis);
    // Trunk axis: bent forward by the flexion, sideways by the lean.
    let trunk = unit(
        up * (p.trunk_flexion.cos() * p.trunk_lean.cos())
            + fwd * p.trunk_flexion.sin()
            + right * p.trunk_lean.sin(),
    );
    let t_fwd = unit(fwd - trunk * fwd.dot(trunk));
    let t_right = unit(t_fwd.cross(trunk));
    let mut put = |j: JointId, v: Vec3| f.set(j, v, TrackingState::Tracked);
    let s = &body.spine;
    let spine_mid = root + trunk * s[0];
    let spine_sh = spine_mid + trunk * s[1];
    let neck = spine_sh + trunk * s[2];
    put(JointId::SpineBase, root);
    put(JointId::SpineMid, spine_mid);
    put(JointId::SpineShoulder, spine_sh);
    put(JointId::Neck, neck);
    put(JointId::Head, neck + trunk * s[3]);
    for (sign, arm, [sh, el, wr, ha, tip, th]) in [
        (
            1.0,
            &p.right_arm,
            [
                JointId::ShoulderRight,
                JointId::ElbowRight,
                JointId::WristRight,
                JointId::HandRight,
                JointId::HandTipRight,
                JointId::ThumbRight,
            ],
        ),
        (
            -1.0,
            &p.left_arm,
            [
                JointId::ShoulderLeft,
                JointId::ElbowLeft,
                JointId::WristLeft,
                JointId::HandLeft,
                JointId::HandTipLeft,
                JointId::ThumbLeft,
            ],
        ),
    ] {
        let side = t_right * sign;
        let shoulder = spine_sh + side * (body.shoulder_width / 2.0) - trunk * 0.02;
        let upper = limb_dir(arm, trunk * -1.0, t_fwd, side);
        let elbow = shoulder + upper * body.upper_arm;
        // The elbow bends the forearm forward-up (toward the face), or turned toward the
        // midline by the roll (across the chest).
        let (sr, cr) = arm.bend_roll.sin_cos();
        let fore = bent(upper, (t_fwd + trunk) * cr - side * (1.5 * sr), arm.bend);
        let wrist = elbow + fore * body.forearm;
        let hand = wrist + fore * body.hand;
        put(sh, shoulder);
        put(el, elbow);
        put(wr, wrist);
        put(ha, hand);
        put(tip, hand + fore * (body.hand * 0.9));
        put(th, hand + side.cross(fore) * (0.03 * sign) + side * -0.02);
    }
    for (sign, leg, [hip_j, knee_j, ankle_j, foot_j]) in [
        (
            1.0,
            &p.right_leg,
            [
                JointId::HipRight,
                JointId::KneeRight,
                JointId::AnkleRight,
                JointId::FootRight,
            ],
        ),
        (
            -1.0,
            &p.left_leg,
            [
                JointId::HipLeft,
                JointId::KneeLeft,
                JointId::AnkleLeft,
                JointId::FootLeft,
            ],
        ),
    ] {
        let side = right * sign;
        let hip = root + side * (body.hip_width / 2.0) - up * HIP_DROP;
        let thigh = limb_dir(leg, up * -1.0, fwd, side);
        let knee = hip + thigh * body.thigh;
        // The knee bends the shank backward.
        let shank = bent(thigh, fwd * -1.0, leg.bend);
        let ankle = knee + shank * body.shank;
        put(hip_j, hip);
        put(knee_j, knee);
        put(ankle_j, ankle);
        put(
            foot_j,
            ankle + fwd * body.foot - up * (body.ankle_height * 0.6),
        );
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standing straight, the forward kinematics reproduce the proportions it was built from:
    /// ankles at ankle height above the floor when the pelvis is at hip height, arm and leg
    /// lengths as given, left and right mirror images, and the right side at +x.
    #[test]
    fn standing_pose_has_the_bodys_proportions() {
        let b = Body::from_height(1.75);
        let hip_h = b.ankle_height + b.shank + b.thigh + 0.06;
        let p = Pose {
            pelvis: [0.0, hip_h, 3.0],
            ..Default::default()
        };
        let f = pose_frame(&b, &p, 0.0);
        let y = |j| f.position(j).y;
        assert!((y(JointId::AnkleLeft) - b.ankle_height).abs() < 1e-9);
        let arm = (f.position(JointId::WristRight) - f.position(JointId::ShoulderRight)).norm();
        assert!((arm - b.upper_arm - b.forearm).abs() < 1e-9);
        assert!(f.position(JointId::HandRight).x > 0.0 && f.position(JointId::HandLeft).x < 0.0);
        assert!((f.position(JointId::KneeRight).x + f.position(JointId::KneeLeft).x).abs() < 1e-9);
        // Head near 0.93 H.
        assert!(
            (y(JointId::Head) / 1.75 - 0.93).abs() < 0.03,
            "{}",
            y(JointId::Head)
        );
    }

    /// Raising an arm forward by 90 degrees points it at the sensor (-z) from a facing person.
    #[test]
    fn limb_angles_point_where_they_say() {
        let b = Body::from_height(1.7);
        let mut p = Pose {
            pelvis: [0.0, 1.0, 3.0],
            ..Default::default()
        };
        p.right_arm.elevation = std::f64::consts::FRAC_PI_2;
        let f = pose_frame(&b, &p, 0.0);
        let d = f.position(JointId::WristRight) - f.position(JointId::ShoulderRight);
        assert!(d.z < -0.99 * d.norm(), "{d:?}");
        p.right_arm.azimuth = std::f64::consts::FRAC_PI_2;
        let f = pose_frame(&b, &p, 0.0);
        let d = f.position(JointId::WristRight) - f.position(JointId::ShoulderRight);
        assert!(d.x > 0.99 * d.norm(), "abducted to the right: {d:?}");
    }
}
