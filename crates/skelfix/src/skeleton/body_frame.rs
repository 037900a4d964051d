//! The body's own axes, estimated from a frame's joints.

use super::frame::Frame;
use super::joints::JointId;
use crate::math::Vec3;

/// The body frame of a frame's joints, `[right, up, right × up]`, orthonormal and right-handed:
/// `right` from HipLeft to HipRight (else ShoulderLeft to ShoulderRight), `up` from SpineBase
/// to SpineShoulder (else +y), `right` made orthogonal to `up`, the third axis their cross
/// product. `None` without hips or shoulders, or when an axis is not finite.
///
/// Handedness, in Kinect camera space (x to the sensor's left, y up, z away from the sensor):
/// a person facing the sensor has their right at +x, so the axes are +x, +y, +z, and the third
/// axis points away from the sensor, out of the person's back. The simulator and its
/// calibration call that axis "forward" (consistently in both, so the calibrated offsets
/// reproduce); code wanting the anatomical frame (left, up, forward = left × up) negates
/// `right` and takes the cross product, as `dataset::ui_prmd` does.
pub fn body_frame(f: &Frame) -> Option<[Vec3; 3]> {
    use JointId::*;
    let pair = |a, b| Some(f.get(b)? - f.get(a)?);
    let right = pair(HipLeft, HipRight).or_else(|| pair(ShoulderLeft, ShoulderRight))?;
    let up = pair(SpineBase, SpineShoulder).unwrap_or(Vec3::new(0.0, 1.0, 0.0));
    let up = up.normalized();
    let right = (right - up * right.dot(up)).normalized();
    let fwd = right.cross(up).normalized();
    (right.is_finite() && up.is_finite() && fwd.is_finite()).then_some([right, up, fwd])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::TrackingState;

    /// A person 2.5 m in front of the sensor, facing it (Kinect camera space), with a forward
    /// lean so that `up` is not an axis of the camera.
    fn facing_sensor() -> Frame {
        let mut f = Frame::at(0.0);
        for (j, p) in [
            (JointId::SpineBase, Vec3::new(0.0, 0.0, 2.5)),
            (JointId::SpineShoulder, Vec3::new(0.0, 0.5, 2.4)),
            (JointId::HipRight, Vec3::new(0.1, 0.0, 2.5)),
            (JointId::HipLeft, Vec3::new(-0.1, 0.0, 2.5)),
            (JointId::ShoulderRight, Vec3::new(0.2, 0.5, 2.4)),
            (JointId::ShoulderLeft, Vec3::new(-0.2, 0.5, 2.4)),
        ] {
            f.set(j, p, TrackingState::Tracked);
        }
        f
    }

    /// Pins the handedness: right is the person's right (+x when facing the sensor), up is up,
    /// the third axis is `right × up` and points away from the sensor (+z); the frame is
    /// orthonormal with determinant +1.
    #[test]
    fn body_frame_is_right_up_and_their_cross_product() {
        let f = facing_sensor();
        let [right, up, third] = body_frame(&f).unwrap();
        assert!(
            (right - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-15,
            "{right:?}"
        );
        assert!(up.y > 0.9 && up.z < 0.0, "{up:?}");
        assert!(
            third.z > 0.9,
            "right x up points away from the sensor: {third:?}"
        );
        let c = right.cross(up);
        assert!((third - c).norm() < 1e-15);
        assert!(right.dot(up).abs() < 1e-15 && (up.norm() - 1.0).abs() < 1e-15);
        assert!(
            (right.cross(up).dot(third) - 1.0).abs() < 1e-12,
            "determinant +1"
        );
    }

    /// Without hips the shoulders give `right`; without hips and shoulders there is no frame.
    #[test]
    fn shoulders_stand_in_for_the_hips() {
        let mut f = facing_sensor();
        let both = body_frame(&f).unwrap();
        f.clear(JointId::HipLeft);
        let [right, ..] = body_frame(&f).unwrap();
        assert!((right - both[0]).norm() < 1e-12, "{right:?}");
        f.clear(JointId::ShoulderLeft);
        assert!(body_frame(&f).is_none());
    }
}
