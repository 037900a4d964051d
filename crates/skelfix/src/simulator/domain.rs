//! Simulated domain sweeps: the same mocap motion seen by a Kinect v2 set up differently
//! (farther away, pitched, a smaller or larger person, a slower stream, a turned subject), so a
//! learned method can be judged on conditions it was not trained on.
//!
//! [`simulate_pair`] takes a mocap clip whose y axis is vertical: a world-frame clip, or a
//! paired dataset's mocap as it is stored, in the real Kinect's camera space. That is close
//! enough for UI-PRMD: its sensor stood level (the planted feet of all ten subjects, the lowest
//! tenth of foot positions per repetition, fit a floor within 1.5 degrees of camera-level, and
//! the spine leans 1-5 degrees in the standing exercises), so no levelling is applied. The
//! placement ([`place_camera`]) re-centres the clip whatever its origin: the subject's mean
//! root `distance_m` in front of the sensor and the floor (the clip's lowest joint) `height_m`
//! below it; the subject is then turned to face the sensor as in its first frame. So the real
//! recording's viewpoint is not kept: a repetition that starts side-on is seen frontally at
//! `facing_deg` 0.

use crate::math::Mat3;
use crate::simulator::kinect::{place_camera, simulate, Placement, SimConfig};
use crate::skeleton::{body_frame, JointId, ResampleOptions, Sequence};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Rate of the truth and of the simulator's stream (Hz): the Kinect v2 runs at 30 Hz.
pub const TRUTH_RATE_HZ: f64 = 30.0;

/// One simulated recording setup.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DomainSetting {
    /// Horizontal distance from the sensor to the subject's mean root position (m).
    pub distance_m: f64,
    /// Sensor pitch about its own x axis (degrees): positive pitched up, negative pitched down;
    /// the floor is then no longer horizontal in camera space.
    pub tilt_deg: f64,
    /// Sensor height above the floor (the clip's lowest joint), m.
    pub height_m: f64,
    /// Body size factor: every joint's offset from the root (SpineBase, else SpineMid) is
    /// multiplied by it in every frame. A uniform-size approximation: the root's own path, and
    /// so the step length, is kept, and all segments scale alike.
    pub body_scale: f64,
    /// Rate of the simulated Kinect stream (Hz): 30, or 30/k (15 keeps every other frame).
    pub rate_hz: f64,
    /// The subject's heading relative to facing the sensor (degrees about the vertical through
    /// its mean root position): positive turns the subject's front toward the sensor's right
    /// (camera -x); 90 would be side-on.
    pub facing_deg: f64,
}

impl Default for DomainSetting {
    /// The paper's setup (Sec. 6.1): 3 m away, 1.3 m high, level, facing the subject, 30 Hz.
    fn default() -> Self {
        let p = Placement::default();
        DomainSetting {
            distance_m: p.distance_m,
            tilt_deg: 0.0,
            height_m: p.height_m,
            body_scale: 1.0,
            rate_hz: TRUTH_RATE_HZ,
            facing_deg: 0.0,
        }
    }
}

impl DomainSetting {
    /// Frames of the 30 Hz stream per kept frame (1 at 30 Hz, 2 at 15 Hz).
    pub fn decimation(&self) -> Result<usize> {
        let k = (TRUTH_RATE_HZ / self.rate_hz).round();
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0)
            || k < 1.0
            || (TRUTH_RATE_HZ / k - self.rate_hz).abs() > 0.01 * self.rate_hz
        {
            return Err(Error::config(
                "rate_hz",
                self.rate_hz,
                "must be 30 Hz divided by a whole number (30, 15, 10, ...)",
            ));
        }
        Ok(k as usize)
    }

    pub fn validate(&self) -> Result<()> {
        self.decimation()?;
        let check = |field: &'static str, v: f64, ok: bool, why: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(Error::config(field, v, why))
            }
        };
        check(
            "distance_m",
            self.distance_m,
            self.distance_m > 0.0,
            "must be a positive distance in metres",
        )?;
        check(
            "body_scale",
            self.body_scale,
            (0.25..=4.0).contains(&self.body_scale),
            "must be a size factor in [0.25, 4]",
        )?;
        check("height_m", self.height_m, true, "must be finite (metres)")?;
        check(
            "tilt_deg",
            self.tilt_deg,
            self.tilt_deg.abs() < 90.0,
            "must be a pitch within (-90, 90) degrees",
        )?;
        check(
            "facing_deg",
            self.facing_deg,
            true,
            "must be finite (degrees)",
        )
    }
}

/// One-at-a-time variations around [`DomainSetting::default`]: distance 1.5 / 4.5 m, tilt
/// -15 / +15 degrees, body size 0.85 / 1.15, a 15 Hz stream, facing 30 / 60 degrees; the
/// default itself comes first.
pub fn standard_sweep() -> Vec<(String, DomainSetting)> {
    let d = DomainSetting::default();
    let mut out = vec![("default".to_string(), d)];
    for m in [1.5, 4.5] {
        out.push((
            format!("distance-{m}m"),
            DomainSetting { distance_m: m, ..d },
        ));
    }
    for t in [-15.0, 15.0] {
        let name = if t < 0.0 { "down" } else { "up" };
        out.push((
            format!("tilt-{name}-{}deg", f64::abs(t)),
            DomainSetting { tilt_deg: t, ..d },
        ));
    }
    for s in [0.85, 1.15] {
        out.push((format!("scale-{s}"), DomainSetting { body_scale: s, ..d }));
    }
    out.push((
        "rate-15hz".to_string(),
        DomainSetting { rate_hz: 15.0, ..d },
    ));
    for f in [30.0, 60.0] {
        out.push((
            format!("facing-{f}deg"),
            DomainSetting { facing_deg: f, ..d },
        ));
    }
    out
}

/// Each frame's root (SpineBase, else SpineMid); a frame without one borrows the nearest
/// earlier root (the first one before any).
fn roots(seq: &Sequence) -> Result<Vec<Vec3>> {
    let own: Vec<Option<Vec3>> = seq
        .frames
        .iter()
        .map(|f| {
            f.get(JointId::SpineBase)
                .or_else(|| f.get(JointId::SpineMid))
        })
        .collect();
    let first = own
        .iter()
        .flatten()
        .next()
        .copied()
        .ok_or_else(|| Error::Empty {
            context: "scaling the body",
            what: "frame with SpineBase or SpineMid".into(),
        })?;
    let mut last = first;
    Ok(own
        .iter()
        .map(|r| {
            if let Some(r) = r {
                last = *r;
            }
            last
        })
        .collect())
}

/// Multiplies every joint's offset from its frame's root by `s` (see
/// [`DomainSetting::body_scale`]).
pub fn scale_body(seq: &mut Sequence, s: f64) -> Result<()> {
    let roots = roots(seq)?;
    for (f, root) in seq.frames.iter_mut().zip(roots) {
        for j in JointId::ALL {
            if let Some(p) = f.get(j) {
                f.set(j, root + (p - root) * s, f.state(j));
            }
        }
    }
    Ok(())
}

/// The mean root position over the clip (m), or `None` without any root.
fn mean_root(seq: &Sequence) -> Option<Vec3> {
    let (mut sum, mut n) = (Vec3::ZERO, 0.0);
    for f in &seq.frames {
        if let Some(r) = f
            .get(JointId::SpineBase)
            .or_else(|| f.get(JointId::SpineMid))
        {
            sum += r;
            n += 1.0;
        }
    }
    (n > 0.0).then(|| sum * (1.0 / n))
}

/// Rotates a level camera-space clip about the vertical through its mean root so that the
/// first frame with a body frame faces the sensor, then by `facing_deg` more.
///
/// Why not rely on the placement alone: [`body_frame`]'s third axis points out of the person's
/// back, so the heading a placement takes from it is checked here rather than assumed; the
/// subject ends up facing the sensor (its right at camera +x, the Kinect convention) whichever
/// way the placement left it.
fn face_sensor(seq: &mut Sequence, facing_deg: f64) {
    let Some(centre) = mean_root(seq) else { return };
    // Heading of the body's back axis in the horizontal plane; facing the sensor it is +z.
    let back = seq
        .frames
        .iter()
        .find_map(body_frame)
        .map(|[_, _, b]| b)
        .unwrap_or(Vec3::new(0.0, 0.0, 1.0));
    let now_deg = if back.x.abs() + back.z.abs() < 1e-9 {
        0.0
    } else {
        back.x.atan2(back.z).to_degrees()
    };
    // rot_y(a) turns +z toward +x by a: undo the current heading, then turn by facing_deg
    // (the front, -z, turns toward -x).
    let rot = Mat3::rot_y(facing_deg - now_deg);
    seq.map_positions(|p| centre + rot.mul_vec(p - centre));
}

/// Simulates one recording setup for a mocap clip with a vertical y axis (see the module doc).
/// Returns the simulated Kinect stream at `setting.rate_hz` (dropped frames are gaps in its
/// timestamps, as in a real stream) and the truth in the same camera space at 30 Hz.
///
/// Steps: resample the clip to 30 Hz if needed; scale the body about its root; place the
/// sensor ([`place_camera`]); turn the subject to face it, then by `facing_deg`; pitch the
/// sensor (rotate camera space about x by `tilt_deg`); simulate the Kinect's errors on that
/// truth ([`simulate`], seeded); for 15 Hz keep every other frame of the stream.
pub fn simulate_pair(
    mocap_world: &Sequence,
    setting: &DomainSetting,
    sim: &SimConfig,
    seed: u64,
) -> Result<(Sequence, Sequence)> {
    setting.validate()?;
    let keep_every = setting.decimation()?;
    if mocap_world.len() < 2 {
        return Err(Error::too_few(
            "mocap frames for a domain simulation",
            mocap_world.len(),
            2,
        ));
    }
    let mut world = match mocap_world.rate() {
        Some(r) if (r - TRUTH_RATE_HZ).abs() <= 0.05 * TRUTH_RATE_HZ => mocap_world.clone(),
        _ => crate::skeleton::resample(
            mocap_world,
            &ResampleOptions {
                rate: TRUTH_RATE_HZ,
                ..Default::default()
            },
        )?,
    };
    scale_body(&mut world, setting.body_scale)?;
    let placement = Placement {
        distance_m: setting.distance_m,
        height_m: setting.height_m,
    };
    let mut truth = place_camera(&world, &placement)?;
    face_sensor(&mut truth, setting.facing_deg);
    let tilt = Mat3::rot_x(setting.tilt_deg);
    truth.map_positions(|p| tilt.mul_vec(p));
    let stream = simulate(&truth, sim, seed)?;
    let mut kinect = Sequence::new(truth.joints, truth.source.clone());
    kinect.source.format = "skelfix-simulated-kinect".into();
    kinect.frames = stream.into_iter().step_by(keep_every).flatten().collect();
    if kinect.len() < 2 {
        return Err(Error::too_few(
            format!("frames kept in the simulated stream (of {})", truth.len()),
            kinect.len(),
            2,
        ));
    }
    Ok((kinect, truth))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::simulator::body::Body;
    use crate::simulator::motion::perform;

    fn clip() -> Sequence {
        perform("bowing", &Body::from_height(1.75), &mut Rng::new(5)).unwrap()
    }

    fn mean_of(seq: &Sequence, j: JointId) -> Vec3 {
        let pts: Vec<Vec3> = seq.frames.iter().filter_map(|f| f.get(j)).collect();
        pts.iter().fold(Vec3::ZERO, |a, p| a + *p) * (1.0 / pts.len() as f64)
    }

    #[test]
    fn the_sweep_varies_one_thing_at_a_time() {
        let sweep = standard_sweep();
        assert_eq!(sweep.len(), 10);
        assert_eq!(sweep[0].1, DomainSetting::default());
        let d = DomainSetting::default();
        for (name, s) in &sweep[1..] {
            s.validate().unwrap();
            let differs = [
                s.distance_m != d.distance_m,
                s.tilt_deg != d.tilt_deg,
                s.height_m != d.height_m,
                s.body_scale != d.body_scale,
                s.rate_hz != d.rate_hz,
                s.facing_deg != d.facing_deg,
            ];
            assert_eq!(differs.iter().filter(|x| **x).count(), 1, "{name}");
        }
        let names: std::collections::BTreeSet<_> = sweep.iter().map(|s| &s.0).collect();
        assert_eq!(names.len(), sweep.len());
    }

    /// The default setup: subject 3 m away, facing the sensor (right at +x, back axis +z),
    /// Kinect at 30 Hz on the truth's clock, seeded.
    #[test]
    fn default_pair_faces_the_sensor_at_the_distance() {
        let sim = SimConfig::default();
        let (k, t) = simulate_pair(&clip(), &DomainSetting::default(), &sim, 3).unwrap();
        assert_eq!(t.len(), clip().len());
        assert!(k.len() as f64 > 0.9 * t.len() as f64);
        let base = mean_of(&t, JointId::SpineBase);
        assert!(
            (base.z - 3.0).abs() < 0.05 && base.x.abs() < 0.05,
            "{base:?}"
        );
        let [right, _, back] = body_frame(&t.frames[0]).unwrap();
        assert!(right.x > 0.95 && back.z > 0.95, "{right:?} {back:?}");
        let again = simulate_pair(&clip(), &DomainSetting::default(), &sim, 3).unwrap();
        assert_eq!((k, t), again);
    }

    #[test]
    fn scale_facing_tilt_and_rate_do_what_they_say() {
        let sim = SimConfig::default();
        let d = DomainSetting::default();
        let (_, t0) = simulate_pair(&clip(), &d, &sim, 1).unwrap();
        let bone = |s: &Sequence| {
            let f = &s.frames[0];
            (f.position(JointId::Head) - f.position(JointId::SpineBase)).norm()
        };
        let big = DomainSetting {
            body_scale: 1.15,
            ..d
        };
        let (_, t1) = simulate_pair(&clip(), &big, &sim, 1).unwrap();
        assert!((bone(&t1) / bone(&t0) - 1.15).abs() < 1e-9);
        let turned = DomainSetting {
            facing_deg: 60.0,
            ..d
        };
        let (_, t2) = simulate_pair(&clip(), &turned, &sim, 1).unwrap();
        let [_, _, back] = body_frame(&t2.frames[0]).unwrap();
        assert!((back.z - 0.5).abs() < 0.02, "60 degrees: {back:?}");
        let down = DomainSetting {
            tilt_deg: -15.0,
            ..d
        };
        let (_, t3) = simulate_pair(&clip(), &down, &sim, 1).unwrap();
        // Pitched down, the subject appears higher in camera space (the optical axis meets the
        // floor plane in front of it); a rotation keeps distances to the sensor.
        let (a, b) = (
            mean_of(&t0, JointId::SpineMid),
            mean_of(&t3, JointId::SpineMid),
        );
        assert!(
            b.y > a.y + 0.5 && (a.norm() - b.norm()).abs() < 1e-9,
            "{a:?} {b:?}"
        );
        let slow = DomainSetting { rate_hz: 15.0, ..d };
        let (k4, t4) = simulate_pair(&clip(), &slow, &sim, 1).unwrap();
        assert!((k4.rate().unwrap() - 15.0).abs() < 0.5, "{:?}", k4.rate());
        assert_eq!(t4.len(), t0.len());
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = DomainSetting {
            rate_hz: 20.0,
            ..Default::default()
        };
        let e = simulate_pair(&clip(), &bad, &SimConfig::default(), 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rate_hz") && e.contains("20"), "{e}");
        let bad = DomainSetting {
            distance_m: -1.0,
            ..Default::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("distance_m"));
    }
}
