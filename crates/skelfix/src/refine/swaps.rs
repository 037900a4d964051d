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
/// joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwapConfig {
    pub ratio: f64,
    pub margin_m: f64,
}

impl Default for SwapConfig {
    fn default() -> Self {
        SwapConfig {
            ratio: 0.5,
            margin_m: 0.04,
        }
    }
}

/// The causal detector: frame in, frame out with swapped limb pairs exchanged back.
#[derive(Clone, Debug, Default)]
pub struct SwapDetector {
    config: SwapConfig,
    prev: Option<Frame>,
    /// Whether the last frame had arms / legs exchanged back.
    pub last_flags: [bool; 2],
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
        self.last_flags = [false; 2];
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
        if let Some(prev) = &self.prev {
            for (k, limb) in [&ARM[..], &LEG[..]].into_iter().enumerate() {
                let Some((keep, swap)) = Self::costs(prev, frame, limb) else {
                    continue;
                };
                if swap < self.config.ratio * keep && keep - swap > self.config.margin_m {
                    self.last_flags[k] = true;
                    for &l in limb {
                        let r = l.mirror();
                        out.set(r, frame.position(l), frame.state(l));
                        out.set(l, frame.position(r), frame.state(r));
                    }
                }
            }
        }
        self.prev = Some(out);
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

    /// A body walking sideways, left limbs at -x, right at +x (0.2 m apart at the hips, 0.4 m
    /// at the shoulders and beyond).
    fn body(t: usize) -> Frame {
        let mut f = Frame::at(t as f64 / 30.0);
        let dx = 0.005 * t as f64;
        for j in JointId::ALL {
            let i = j.index() as f64;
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
            f.set(
                j,
                Vec3::new(dx + side * half, 1.5 - 0.05 * i, 2.5),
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

    /// Hands and knees together (sides nearly at the same place) are never swapped.
    #[test]
    fn limbs_together_are_left_alone() {
        let mut d = SwapDetector::default();
        let mut rng = crate::rng::Rng::new(3);
        for t in 0..100 {
            let mut f = Frame::at(t as f64 / 30.0);
            for j in JointId::ALL {
                let p = Vec3::new(0.01 * rng.normal(), 1.0 - 0.04 * j.index() as f64, 2.5);
                f.set(j, p, TrackingState::Tracked);
            }
            d.check(&f);
            assert_eq!(d.last_flags, [false; 2], "frame {t}");
        }
    }
}
