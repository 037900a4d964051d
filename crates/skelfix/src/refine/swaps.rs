//! Left/right swap detection and correction, causal, as a pre-pass any method can run behind
//! (`swap-fix` alone; [`with_swap_fix`] in front of another method).
//!
//! Kinect-style trackers swap a body's left and right limbs for a few frames when it is side-on
//! or the knees cross ([`crate::simulator`] simulates it). A swap is a jump of every limb joint
//! to where its twin was, so it is judged by temporal consistency, per limb pair (arms:
//! shoulder to thumb; legs: hip to foot): against the previous corrected frame, the mean joint
//! displacement as given (`keep`) and with the two sides exchanged (`swap`). The pair is
//! swapped back when `swap < ratio keep` and `keep - swap > margin_m`, so a body with its
//! hands or knees together (both costs alike) is left alone. A swap that the sensor ends is
//! followed: the corrected previous frame then matches the raw one again. Bone lengths are
//! symmetric, so they cannot tell a whole-limb swap apart and are not used.
//!
//! It acts only where the evidence is good: when the body faces the sensor within
//! [`SwapConfig::max_facing_deg`] (its body frame, [`crate::skeleton::body_frame`], turned
//! about the vertical by at most that much from the camera's z axis). Side-on, the sensor
//! confuses near and far limbs without exchanging them cleanly, and exchanging them back made
//! the simulated 60° facing sweep worse than raw. The facing is averaged over the corrected
//! frames before this one (an exponential average over
//! [`SwapConfig::facing_smoothing_frames`]): one frame's hips are too noisy (a body turned 60°
//! reads 30-50° in a third of the simulated frames), and a swapped frame's own hips point
//! backward. Without hips or shoulders there is no body frame and nothing is exchanged; a
//! swap the detector missed (its output then faces backward) keeps it off until the average
//! comes back, so the swap's end is not taken for a new one.

use crate::refine::{Lag, Refiner};
use crate::skeleton::{Frame, JointId};
use crate::Result;

/// The arm joints of the left side (each with its right twin, [`JointId::mirror`]).
const ARM: [JointId; 6] = [
    JointId::ShoulderLeft,
    JointId::ElbowLeft,
    JointId::WristLeft,
    JointId::HandLeft,
    JointId::HandTipLeft,
    JointId::ThumbLeft,
];
/// The leg joints of the left side.
const LEG: [JointId; 4] = [
    JointId::HipLeft,
    JointId::KneeLeft,
    JointId::AnkleLeft,
    JointId::FootLeft,
];

/// Detector thresholds. Defaults: a swap must halve the mean displacement and save 4 cm per
/// joint, and the body must face the sensor within 45° on average over about 15 frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwapConfig {
    pub ratio: f64,
    pub margin_m: f64,
    /// The largest turn of the body about the vertical, away from facing the sensor, at which
    /// swaps are corrected (degrees).
    pub max_facing_deg: f64,
    /// Frames the facing is averaged over (the time constant of its exponential average, at
    /// least 1).
    pub facing_smoothing_frames: f64,
    /// The longest run of frames a limb pair stays exchanged back (frames): a false start
    /// would otherwise keep the output swapped for the rest of the track, each frame judged
    /// against the swapped one before it. The sensor's own swaps are brief (a few to 30
    /// frames); after the cap the raw input is trusted again.
    pub max_swap_frames: usize,
}

impl Default for SwapConfig {
    fn default() -> Self {
        SwapConfig {
            ratio: 0.5,
            margin_m: 0.04,
            max_facing_deg: 45.0,
            facing_smoothing_frames: 15.0,
            max_swap_frames: 45,
        }
    }
}

/// How far the body of `f` is turned about the vertical from facing the sensor (degrees, 0 to
/// 180: 90 side-on, 180 its back to the sensor); `None` without a body frame.
pub fn facing_deg(f: &Frame) -> Option<f64> {
    let [_, _, back] = crate::skeleton::body_frame(f)?;
    // The body frame's third axis points out of the back: +z when facing the sensor.
    let a = back.x.atan2(back.z).to_degrees().abs();
    a.is_finite().then_some(a)
}

/// The causal detector: frame in, frame out with swapped limb pairs exchanged back.
#[derive(Clone, Debug, Default)]
pub struct SwapDetector {
    config: SwapConfig,
    prev: Option<Frame>,
    /// The facing (degrees) averaged over the corrected frames so far.
    facing: Option<f64>,
    /// Whether the last frame had arms / legs exchanged back.
    pub last_flags: [bool; 2],
    /// Consecutive frames arms / legs have been exchanged back.
    run: [usize; 2],
}

impl SwapDetector {
    pub fn new(config: SwapConfig) -> Self {
        SwapDetector {
            config,
            ..Default::default()
        }
    }
    pub fn reset(&mut self) {
        self.prev = None;
        self.facing = None;
        self.last_flags = [false; 2];
        self.run = [0; 2];
    }

    /// Mean displacement of a limb pair from `prev`, as given and exchanged, over the joint
    /// twins present in both frames (a recording without hand tips still has arms); `None`
    /// with fewer than two twins.
    fn costs(prev: &Frame, f: &Frame, limb: &[JointId]) -> Option<(f64, f64)> {
        let (mut keep, mut swap, mut n) = (0.0, 0.0, 0.0);
        for &l in limb {
            let r = l.mirror();
            let (Some(pl), Some(pr), Some(fl), Some(fr)) =
                (prev.get(l), prev.get(r), f.get(l), f.get(r))
            else {
                continue;
            };
            keep += (fl - pl).norm() + (fr - pr).norm();
            swap += (fr - pl).norm() + (fl - pr).norm();
            n += 2.0;
        }
        (n >= 4.0).then(|| (keep / n, swap / n))
    }

    /// Checks one frame; returns it with swapped limb pairs exchanged back.
    pub fn check(&mut self, frame: &Frame) -> Frame {
        let mut out = *frame;
        self.last_flags = [false; 2];
        let frontal = self.facing.is_some_and(|a| a <= self.config.max_facing_deg);
        if let Some(prev) = self.prev.as_ref().filter(|_| frontal) {
            for (k, limb) in [&ARM[..], &LEG[..]].into_iter().enumerate() {
                let Some((keep, swap)) = Self::costs(prev, frame, limb) else {
                    continue;
                };
                let capped = self.run[k] >= self.config.max_swap_frames;
                if !capped && swap < self.config.ratio * keep && keep - swap > self.config.margin_m
                {
                    self.last_flags[k] = true;
                    for &l in limb {
                        let r = l.mirror();
                        out.set(r, frame.position(l), frame.state(l));
                        out.set(l, frame.position(r), frame.state(r));
                    }
                }
            }
        }
        for k in 0..2 {
            self.run[k] = if self.last_flags[k] {
                self.run[k] + 1
            } else {
                0
            };
        }
        self.prev = Some(out);
        if let Some(a) = facing_deg(&out) {
            let k = 1.0 / self.config.facing_smoothing_frames.max(1.0);
            self.facing = Some(self.facing.map_or(a, |m| m + k * (a - m)));
        }
        out
    }
}

/// `swap-fix`: the detector alone (the corrected raw input).
pub struct SwapFix {
    detector: SwapDetector,
}

impl SwapFix {
    pub fn new(config: SwapConfig) -> Self {
        SwapFix {
            detector: SwapDetector::new(config),
        }
    }
}

impl Refiner for SwapFix {
    fn name(&self) -> &str {
        "swap-fix"
    }
    fn reset(&mut self) {
        self.detector.reset();
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        Ok(self.detector.check(frame))
    }
}

/// `method` behind the swap correction (lag unchanged: the detector is causal).
pub fn with_swap_fix(id: &str, method: Box<dyn Refiner>) -> Box<dyn Refiner> {
    let fix: Box<dyn Refiner> = Box::new(SwapFix::new(SwapConfig::default()));
    debug_assert_eq!(fix.lag(), Lag::CAUSAL);
    Box::new(crate::refine::offline::chain::Chain::new(id, fix, method))
}

/// `swap-fix` as the registry builds it.
pub fn swap_fix() -> Result<Box<dyn Refiner>> {
    Ok(Box::new(SwapFix::new(SwapConfig::default())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::TrackingState;
    use crate::Vec3;

    /// A body walking sideways, facing the sensor: left limbs at -x, right at +x (0.2 m apart
    /// at the hips, 0.4 m at the shoulders and beyond), SpineShoulder above SpineBase.
    fn body(t: usize) -> Frame {
        turned(t, 0.0)
    }

    /// [`body`] turned about the vertical through x = 0, z = 2.5 by `deg` degrees.
    fn turned(t: usize, deg: f64) -> Frame {
        let (sin, cos) = deg.to_radians().sin_cos();
        let mut f = Frame::at(t as f64 / 30.0);
        let dx = 0.005 * t as f64;
        for j in JointId::ALL {
            // Twins at the same height and depth: the body is neither tilted nor turned by them.
            let i = j.index().min(j.mirror().index()) as f64;
            let side = match j.mirror() {
                m if m == j => 0.0,
                _ if j.name().contains("Left") => -1.0,
                _ => 1.0,
            };
            let half = if LEG.contains(&j) || LEG.contains(&j.mirror()) {
                0.1
            } else {
                0.2
            };
            let x = dx + side * half;
            let z = 0.01 * (i % 3.0);
            f.set(
                j,
                Vec3::new(cos * x + sin * z, 0.5 + 0.05 * i, 2.5 - sin * x + cos * z),
                TrackingState::Tracked,
            );
        }
        f
    }

    fn swapped(f: &Frame) -> Frame {
        let mut g = *f;
        for j in JointId::ALL {
            g.set(j, f.position(j.mirror()), f.state(j.mirror()));
        }
        g
    }

    /// A 10-frame swap is found on every frame and undone exactly; no frame of the unswapped
    /// walk is flagged.
    #[test]
    fn finds_and_undoes_a_swap_without_false_alarms() {
        let mut d = SwapDetector::default();
        for t in 0..60 {
            let truth = body(t);
            let input = if (20..30).contains(&t) {
                swapped(&truth)
            } else {
                truth
            };
            let out = d.check(&input);
            assert_eq!(d.last_flags, [(20..30).contains(&t); 2], "frame {t}");
            assert_eq!(out.positions, truth.positions, "frame {t}");
        }
    }

    /// The facing guard: the same 10-frame swap is undone with the body turned 30° from the
    /// sensor, and left alone (the input passed through) turned 60° or 90° (side-on); the
    /// facing angle is the turn. (A body with its back to the sensor is not a case: the
    /// sensor reports it as facing, sides exchanged.)
    #[test]
    fn swaps_are_corrected_only_facing_the_sensor() {
        for (deg, corrected) in [
            (0.0, true),
            (30.0, true),
            (-30.0, true),
            (60.0, false),
            (-90.0, false),
        ] {
            let facing = facing_deg(&turned(0, deg)).unwrap();
            assert!((facing - f64::abs(deg)).abs() < 1e-6, "{deg}: {facing}");
            let mut d = SwapDetector::default();
            for t in 0..60 {
                let truth = turned(t, deg);
                let in_swap = (20..30).contains(&t);
                let input = if in_swap { swapped(&truth) } else { truth };
                let out = d.check(&input);
                assert_eq!(d.last_flags, [in_swap && corrected; 2], "{deg}°, frame {t}");
                let want = if corrected { truth } else { input };
                assert_eq!(out.positions, want.positions, "{deg}°, frame {t}");
            }
        }
    }

    /// Hands and knees together (each joint 0.5 mm from its twin, 1 mm of jitter a frame) are
    /// never swapped: as given and exchanged cost alike, and a chance halving of the cost
    /// saves millimetres, far below the 4 cm margin.
    #[test]
    fn limbs_together_are_left_alone() {
        let mut d = SwapDetector::default();
        let mut rng = crate::rng::Rng::new(3);
        for t in 0..100 {
            let mut f = body(0);
            f.time = t as f64 / 30.0;
            for j in JointId::ALL {
                if j.mirror() == j || HIPS_AND_SHOULDERS.contains(&j) {
                    continue;
                }
                let side = if j.name().contains("Left") { -1.0 } else { 1.0 };
                let p = Vec3::new(
                    side * 0.00025 + 0.001 * rng.normal(),
                    0.5 + 0.05 * j.index().min(j.mirror().index()) as f64,
                    2.5 + 0.001 * rng.normal(),
                );
                f.set(j, p, TrackingState::Tracked);
            }
            d.check(&f);
            assert_eq!(d.last_flags, [false; 2], "frame {t}");
        }
    }

    /// The joints whose sides give the body frame (kept apart so the body faces the sensor).
    const HIPS_AND_SHOULDERS: [JointId; 4] = [
        JointId::HipLeft,
        JointId::HipRight,
        JointId::ShoulderLeft,
        JointId::ShoulderRight,
    ];

    /// A swap that never ends in the input (what a false start looks like to the detector:
    /// every later frame agrees with the exchanged one) is undone for at most
    /// `max_swap_frames`, then the input is trusted again and stays trusted.
    #[test]
    fn an_endless_swap_is_undone_only_up_to_the_cap() {
        let cap = SwapConfig::default().max_swap_frames;
        let mut d = SwapDetector::default();
        for t in 0..150 {
            let truth = body(t);
            let input = if t >= 20 { swapped(&truth) } else { truth };
            let out = d.check(&input);
            let corrected = (20..20 + cap).contains(&t);
            assert_eq!(d.last_flags, [corrected; 2], "frame {t}");
            let want = if corrected { truth } else { input };
            assert_eq!(out.positions, want.positions, "frame {t}");
        }
    }
}
