//! Helpers shared by the format tests.
#![allow(dead_code)]

use skelfix::Vec3;
use std::path::PathBuf;

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skelfix-formats-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

pub fn data(rel: &str) -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel);
    assert!(
        p.exists(),
        "{} not found: these tests need the real data in ../shared/data",
        p.display()
    );
    p
}

pub fn close(a: Vec3, b: Vec3, tol: f64) -> bool {
    (a - b).norm() <= tol
}

/// Every prefix and a few byte flips of `text` must give Ok or Err, never a panic.
pub fn no_panic(text: &str, parse: impl Fn(&str)) {
    let b = text.as_bytes();
    for cut in (0..b.len()).step_by((b.len() / 60).max(1)) {
        if let Ok(s) = std::str::from_utf8(&b[..cut]) {
            parse(s);
        }
    }
    for (k, rep) in [b'9', b';', b'\t', b'-', b'e', b'{', b'"', b'\n']
        .iter()
        .enumerate()
    {
        let mut m = b.to_vec();
        let at = (k * 7919 + 13) % m.len().max(1);
        if !m.is_empty() {
            m[at] = *rep;
        }
        if let Ok(s) = std::str::from_utf8(&m) {
            parse(s);
        }
    }
}

/// A body that moves with fixed bone lengths (every Kinect v2 joint, metres, Kinect camera
/// axes: y up, facing the sensor at -z): a T-pose whose joints turn by smooth, different
/// sinusoids (up to about 40 degrees) while the root walks and turns, built by forward
/// kinematics on the SDK tree. Frame `missing` (if any) lacks WristLeft.
pub fn fixed_bone_motion(frames: usize, rate: f64, missing: Option<usize>) -> skelfix::Sequence {
    use skelfix::math::Mat3;
    use skelfix::skeleton::{JointMask, SourceInfo};
    use skelfix::{Frame, JointId, TrackingState};
    use JointId::*;
    // Rest offsets from the parent (m): the subject's left is -x when facing the sensor.
    let rest = |j: JointId| -> Vec3 {
        let s = if j.name().ends_with("Left") {
            -1.0
        } else {
            1.0
        };
        match j {
            SpineBase => Vec3::ZERO,
            SpineMid => Vec3::new(0.0, 0.28, 0.0),
            SpineShoulder => Vec3::new(0.0, 0.22, 0.0),
            Neck => Vec3::new(0.0, 0.06, 0.0),
            Head => Vec3::new(0.0, 0.14, 0.0),
            HipLeft | HipRight => Vec3::new(0.08 * s, -0.06, 0.0),
            KneeLeft | KneeRight => Vec3::new(0.0, -0.42, 0.0),
            AnkleLeft | AnkleRight => Vec3::new(0.0, -0.40, 0.0),
            FootLeft | FootRight => Vec3::new(0.0, -0.04, -0.12),
            ShoulderLeft | ShoulderRight => Vec3::new(0.17 * s, -0.03, 0.0),
            ElbowLeft | ElbowRight => Vec3::new(0.28 * s, 0.0, 0.0),
            WristLeft | WristRight => Vec3::new(0.25 * s, 0.0, 0.0),
            HandLeft | HandRight => Vec3::new(0.07 * s, 0.0, 0.0),
            HandTipLeft | HandTipRight => Vec3::new(0.08 * s, 0.0, 0.0),
            ThumbLeft | ThumbRight => Vec3::new(0.04 * s, 0.0, -0.04),
        }
    };
    // Parents precede children in this order.
    let order = [
        SpineBase,
        SpineMid,
        SpineShoulder,
        Neck,
        Head,
        ShoulderLeft,
        ElbowLeft,
        WristLeft,
        HandLeft,
        HandTipLeft,
        ThumbLeft,
        ShoulderRight,
        ElbowRight,
        WristRight,
        HandRight,
        HandTipRight,
        ThumbRight,
        HipLeft,
        KneeLeft,
        AnkleLeft,
        FootLeft,
        HipRight,
        KneeRight,
        AnkleRight,
        FootRight,
    ];
    let mut seq = skelfix::Sequence::new(
        JointMask::ALL,
        SourceInfo {
            format: "test".into(),
            joint_set: "kinect-v2".into(),
        },
    );
    for i in 0..frames {
        let t = i as f64 / rate;
        let mut f = Frame::at(t);
        let mut global = [Mat3::IDENTITY; 25];
        for j in order {
            let k = j.index() as f64;
            let local = Mat3::rot_z(40.0 * (1.3 * t + k).sin())
                * Mat3::rot_x(30.0 * (0.7 * t + 2.0 * k).sin())
                * Mat3::rot_y(if j == SpineBase {
                    60.0 * (0.2 * t).sin()
                } else {
                    20.0 * (t + k).cos()
                });
            let (p, g) = match j.parent() {
                None => (
                    Vec3::new(0.3 * (0.5 * t).sin(), 0.9, 2.5 + 0.2 * t.cos()),
                    local,
                ),
                Some(q) => (
                    f.position(q) + global[q.index()].mul_vec(rest(j)),
                    global[q.index()] * local,
                ),
            };
            global[j.index()] = g;
            f.set(j, p, TrackingState::Tracked);
        }
        if missing == Some(i) {
            f.clear(WristLeft);
        }
        seq.frames.push(f);
    }
    seq
}
