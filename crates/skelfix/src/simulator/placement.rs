//! Where a virtual sensor stands for a world-frame mocap clip: re-expressing the clip in the
//! camera space the simulator ([`super::kinect`]) works in.

use crate::skeleton::{body_frame, JointId, Sequence};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Where the virtual sensor stands relative to a mocap clip in its own world frame (y up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Horizontal distance from the subject's mean position (m).
    pub distance_m: f64,
    /// Sensor height above the floor (the clip's lowest joint), m.
    pub height_m: f64,
}

impl Default for Placement {
    /// About 3 m away and 1.3 m high, facing the subject (the paper's setting, Sec. 6.1).
    fn default() -> Self {
        Placement {
            distance_m: 3.0,
            height_m: 1.3,
        }
    }
}

/// Re-expresses a y-up world-frame clip in the camera space of a sensor placed in front of the
/// subject (facing the way the body faces in the first frame that shows it), looking
/// horizontally at the subject's mean position.
pub fn place_camera(world: &Sequence, p: &Placement) -> Result<Sequence> {
    if !(p.distance_m.is_finite() && p.distance_m > 0.0 && p.distance_m <= 100.0) {
        return Err(crate::Error::config(
            "distance",
            p.distance_m,
            "must be in (0, 100] m",
        ));
    }
    if !(p.height_m.is_finite() && p.height_m.abs() <= 100.0) {
        return Err(crate::Error::config(
            "height",
            p.height_m,
            "must be finite, within 100 m",
        ));
    }
    let mut floor = f64::INFINITY;
    let (mut centre, mut n) = (Vec3::ZERO, 0.0);
    for f in &world.frames {
        for j in JointId::ALL {
            if let Some(q) = f.get(j) {
                floor = floor.min(q.y);
            }
        }
        if let Some(q) = f
            .get(JointId::SpineBase)
            .or_else(|| f.get(JointId::SpineMid))
        {
            centre += q;
            n += 1.0;
        }
    }
    if n == 0.0 {
        return Err(Error::Empty {
            context: "placing the sensor",
            what: "frame with SpineBase or SpineMid".into(),
        });
    }
    centre = centre * (1.0 / n);
    let facing = world
        .frames
        .iter()
        .find_map(body_frame)
        .map(|[_, _, fwd]| fwd)
        .unwrap_or(Vec3::new(0.0, 0.0, 1.0));
    let flat = Vec3::new(facing.x, 0.0, facing.z);
    let flat = if flat.norm() < 1e-6 {
        Vec3::new(0.0, 0.0, 1.0)
    } else {
        flat.normalized()
    };
    let sensor = Vec3::new(centre.x, floor + p.height_m, centre.z) + flat * p.distance_m;
    // Camera axes: z from the sensor toward the subject, y up, x = y x z (the sensor's left).
    let z = flat * -1.0;
    let y = Vec3::new(0.0, 1.0, 0.0);
    let x = y.cross(z);
    let mut out = world.clone();
    for f in &mut out.frames {
        for q in f.positions.iter_mut() {
            let d = *q - sensor;
            *q = Vec3::new(d.dot(x), d.dot(y), d.dot(z));
        }
        for j in JointId::ALL {
            if !f.state(j).has_position() {
                f.clear(j);
            }
        }
    }
    Ok(out)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::simulator::body::Body;
    use crate::simulator::motion::perform;

    /// A clip turned away and moved in its world frame lands about 3 m in front of the sensor,
    /// facing it, with the floor 1.3 m below the sensor.
    #[test]
    fn placed_clip_faces_the_sensor_at_three_metres() {
        let clip = perform("bowing", &Body::from_height(1.8), &mut Rng::new(2)).unwrap();
        let mut world = clip.clone();
        // Turn 90 degrees about y and move it.
        world.map_positions(|p| Vec3::new(p.z + 5.0, p.y + 1.3, -p.x - 2.0));
        let cam = place_camera(&world, &Placement::default()).unwrap();
        let f = &cam.frames[0];
        let base = f.position(JointId::SpineBase);
        assert!(
            (base.z - 3.0).abs() < 0.05 && base.x.abs() < 0.05,
            "{base:?}"
        );
        let [_, _, fwd] = body_frame(f).unwrap();
        assert!(fwd.z < -0.95, "faces the sensor: {fwd:?}");
        let low = f
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        assert!((low + 1.3).abs() < 0.05, "floor at {low}");
    }
}
