//! What a Kinect v2 reports for a ground-truth motion: each mechanism below is a parameter of
//! [`SimConfig`], and `skelfix simulate calibrate` fits the measurable ones on real pairs.
//!
//! 1. **Joint definitions differ** (a depth-silhouette skeleton against marker-based joint
//!    centres): a constant offset per joint in the body's frame (right, up, forward), varied per
//!    subject. Evidence: on UI-PRMD the mean Kinect-minus-Vicon offset per joint is tens of mm
//!    and consistent across subjects (ankles and hips largest), which `--joint-offsets` of the
//!    dataset builder already exploits.
//! 2. **Noise that is temporally correlated and shared down the skeleton**: a smooth drift (an
//!    AR(1), coefficient ρ per frame, through a one-pole low-pass) plus white jitter, both scaled
//!    by `(depth / 2.5 m)^depth_exponent` (time-of-flight depth noise
//!    grows with distance; Fankhauser et al. 2015 measured roughly quadratic growth for the
//!    Kinect v2). A joint's drift is its parent's plus its own: the tracker fits a whole
//!    skeleton, so neighbouring joints err together (UI-PRMD: joint errors of about 5 cm, bone
//!    lengths varying by only 3.3%). The fit is in [`super::calibrate`].
//! 3. **Self-occlusion from body geometry**: a joint is `Inferred` when the ray from the sensor
//!    to it passes through the torso (a capsule SpineBase-SpineShoulder), the head, or a limb
//!    segment (capsules) not attached to it, nearer the sensor. Inferred joints then **drift**
//!    (a random walk) and **snap toward the occluder** (pulled part of the way to the nearest
//!    point of the occluding segment), the failure users of the SDK report when an arm crosses
//!    the body. In [`super::occlusion`].
//! 4. **Left/right confusion** when the body is side-on to the sensor (more than 60 degrees) or
//!    the legs cross: with a small probability per frame the tracker swaps the left and right
//!    limb joints for a few frames. In `swaps.rs`.
//! 5. **Brief jumps**: rare single-joint excursions of about 10 cm for one to three frames.
//! 6. **Dropped frames**: the 30 Hz stream occasionally misses one (the timestamps show a gap).
//!
//! Bone lengths vary as a consequence of 1-5 (each joint errs independently). Deterministic for
//! a seed. The body frame of mechanism 1 is [`crate::skeleton::body_frame`]; placing a virtual
//! sensor for a world-frame clip is [`super::placement`].

use super::occlusion::occluded_error;
pub use super::occlusion::occluder;
pub use super::placement::{place_camera, Placement};
use super::swaps::{confusable, Swaps};
use crate::rng::Rng;
pub use crate::skeleton::body_frame;
use crate::skeleton::{Frame, JointId, Sequence, N_JOINTS};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Simulator parameters; `Default` holds values calibrated on UI-PRMD's training subjects
/// (`skelfix simulate calibrate --dataset out/ui-prmd -o sim.json`), joints in Kinect v2 SDK
/// order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimConfig {
    /// Mean Kinect-minus-truth offset per joint in the body frame (right, up, forward), m.
    pub joint_offsets_m: Vec<[f64; 3]>,
    /// Per-subject spread of those offsets (standard deviation per component), m.
    pub offset_spread_m: f64,
    /// White jitter per joint at 2.5 m depth (standard deviation per axis), m.
    pub jitter_m: Vec<f64>,
    /// Each joint's own drift, added to its parent's, at 2.5 m depth (stationary standard
    /// deviation per axis), m.
    pub drift_m: Vec<f64>,
    /// Drift coefficient per frame (0..1).
    pub drift_rho: f64,
    /// A joint's own drift along its bone, as a share of the drift across it (1 = isotropic;
    /// fitted by calibration).
    pub along_bone_share: f64,
    /// The drift then passes a one-pole low-pass `y_t = β y_{t-1} + (1 - β) x_t`: Kinect errors
    /// are smooth from frame to frame (UI-PRMD: median raw jerk 0.0037 m/frame^3, while white
    /// noise of the measured error size would give ten times that), so a plain AR(1), whose
    /// increments are white, is too rough.
    pub drift_smoothing: f64,
    /// The rate the drift evolves at on a joint at rest, as a share of its rate in motion, per
    /// joint (1 = as fast at rest as in motion, the UI-PRMD calibration, which sees moving
    /// subjects). The drift is an error of the pose: a pose that does not change keeps it, so
    /// the AR steps are taken in "pose time" `m = r + (1 - r) min(1, speed / rest_speed)` (an
    /// AR(1) step of `m` frames: `a += m (ρ - 1) a + sqrt(m) sqrt(1 - ρ²) g`, whose stationary
    /// variance is `(1 + ρ) / (2 - m (1 - ρ))` of the full-rate one: 0.95 as m -> 0 at the
    /// calibrated ρ = 0.896). At rest the slow AR also passes the low-pass unattenuated, so a
    /// resting joint's drift is up to 1.2 times `drift_m` (the stationary deviation in motion).
    /// Fitted on raw recordings' still joints by `skelfix simulate calibrate-raw`.
    pub rest_drift_rate: Vec<f64>,
    /// The joint speed (m/s, of the truth) from which the drift runs at its full rate.
    pub rest_speed_m_per_s: f64,
    /// Noise grows as `(depth / 2.5 m)^depth_exponent`.
    pub depth_exponent: f64,
    /// Radii of the occluding volumes (m).
    pub torso_radius_m: f64,
    pub limb_radius_m: f64,
    pub head_radius_m: f64,
    /// Random-walk step of an occluded joint's error (m per frame, per axis).
    pub occluded_drift_m: f64,
    /// Share of the way an occluded joint is pulled toward its occluder each frame.
    pub occluded_snap: f64,
    /// Chance per frame that a side-on or crossed-legs pose starts a left/right swap.
    pub swap_probability: f64,
    /// Frames a swap lasts.
    pub swap_frames: usize,
    /// Chance per joint and frame of a brief jump, and its size (m).
    pub jump_probability: f64,
    pub jump_m: f64,
    /// Chance that a frame is dropped from the stream.
    pub drop_probability: f64,
}

// The built-in calibration: `skelfix simulate calibrate --dataset out/ui-prmd -o sim.json` on
// UI-PRMD's training subjects (1-6), rounded. Joints UI-PRMD's Vicon set lacks (head, hands,
// feet, thumbs, hand tips) have no offset and the mean noise of the others.

/// Mean Kinect-minus-Vicon offset per joint (right, up, forward), m, SDK order.
const DEFAULT_OFFSETS: [[f64; 3]; N_JOINTS] = [
    [-0.000, 0.002, 0.023],   // SpineBase
    [0.000, -0.032, 0.036],   // SpineMid
    [-0.007, -0.023, 0.008],  // Neck
    [0.000, -0.005, 0.027],   // Head
    [-0.004, -0.025, -0.025], // ShoulderLeft
    [-0.018, -0.010, -0.030], // ElbowLeft
    [0.004, 0.004, 0.004],    // WristLeft
    [0.000, 0.000, 0.000],    // HandLeft
    [0.030, -0.014, -0.016],  // ShoulderRight
    [0.027, -0.011, -0.040],  // ElbowRight
    [-0.014, 0.007, 0.004],   // WristRight
    [0.000, 0.000, 0.000],    // HandRight
    [0.030, 0.007, -0.010],   // HipLeft
    [0.005, 0.017, -0.017],   // KneeLeft
    [0.014, 0.056, -0.018],   // AnkleLeft
    [0.019, 0.026, 0.022],    // FootLeft
    [-0.035, 0.005, -0.008],  // HipRight
    [-0.008, 0.018, -0.011],  // KneeRight
    [-0.003, 0.055, -0.019],  // AnkleRight
    [-0.026, 0.017, 0.022],   // FootRight
    [-0.004, -0.026, 0.009],  // SpineShoulder
    [0.000, 0.000, 0.000],    // HandTipLeft
    [0.000, 0.000, 0.000],    // ThumbLeft
    [0.000, 0.000, 0.000],    // HandTipRight
    [0.000, 0.000, 0.000],    // ThumbRight
];
/// White jitter per joint at 2.5 m (m).
const DEFAULT_JITTER: [f64; N_JOINTS] = [
    0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0004, 0.0002, 0.0000, 0.0009, 0.0018, 0.0002,
    0.0000, 0.0000, 0.0000, 0.0008, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0002, 0.0002, 0.0002,
    0.0002,
];
/// Own drift per joint at 2.5 m (m).
const DEFAULT_DRIFT: [f64; N_JOINTS] = [
    0.0105, 0.0086, 0.0041, 0.0057, 0.0095, 0.0119, 0.0108, 0.0124, 0.0106, 0.0127, 0.0144, 0.0124,
    0.0047, 0.0178, 0.0174, 0.0178, 0.0046, 0.0196, 0.0249, 0.0237, 0.0065, 0.0124, 0.0124, 0.0124,
    0.0124,
];

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            joint_offsets_m: DEFAULT_OFFSETS.to_vec(),
            offset_spread_m: 0.0148,
            jitter_m: DEFAULT_JITTER.to_vec(),
            drift_m: DEFAULT_DRIFT.to_vec(),
            drift_rho: 0.896,
            along_bone_share: 0.95,
            drift_smoothing: 0.80,
            depth_exponent: 2.0,
            torso_radius_m: 0.13,
            limb_radius_m: 0.05,
            head_radius_m: 0.10,
            occluded_drift_m: 0.008,
            occluded_snap: 0.15,
            swap_probability: 0.01,
            swap_frames: 8,
            jump_probability: 0.0241,
            jump_m: 0.023,
            drop_probability: 0.005,
            rest_drift_rate: vec![1.0; N_JOINTS],
            rest_speed_m_per_s: 0.1,
        }
    }
}

impl SimConfig {
    pub fn validate(&self) -> Result<()> {
        let n = |name: &'static str, len: usize| {
            if len == N_JOINTS {
                Ok(())
            } else {
                Err(Error::config(
                    name,
                    len,
                    "needs one value per Kinect v2 joint (25)",
                ))
            }
        };
        n("joint_offsets_m", self.joint_offsets_m.len())?;
        n("jitter_m", self.jitter_m.len())?;
        n("drift_m", self.drift_m.len())?;
        n("rest_drift_rate", self.rest_drift_rate.len())?;
        for (j, r) in self.rest_drift_rate.iter().enumerate() {
            if !(0.0..=1.0).contains(r) {
                return Err(Error::config(
                    "rest_drift_rate",
                    format!("{r} (joint {j})"),
                    "a share in [0, 1]",
                ));
            }
        }
        if !(self.rest_speed_m_per_s.is_finite() && self.rest_speed_m_per_s > 0.0) {
            return Err(Error::config(
                "rest_speed_m_per_s",
                self.rest_speed_m_per_s,
                "must be > 0",
            ));
        }
        let p = |name: &'static str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::config(name, v, "a probability or gain in [0, 1]"))
            }
        };
        p("drift_rho", self.drift_rho)?;
        p("along_bone_share", self.along_bone_share)?;
        if !(0.0..1.0).contains(&self.drift_smoothing) {
            return Err(Error::config(
                "drift_smoothing",
                self.drift_smoothing,
                "a low-pass coefficient in [0, 1)",
            ));
        }
        p("occluded_snap", self.occluded_snap)?;
        p("swap_probability", self.swap_probability)?;
        p("jump_probability", self.jump_probability)?;
        p("drop_probability", self.drop_probability)?;
        for (name, v) in [
            ("offset_spread_m", self.offset_spread_m),
            ("torso_radius_m", self.torso_radius_m),
            ("limb_radius_m", self.limb_radius_m),
            ("occluded_drift_m", self.occluded_drift_m),
            ("jump_m", self.jump_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(name, v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// Simulates the Kinect stream of `truth` (camera space, metres; any joint subset).
/// Returns one output frame per input frame, `None` where the frame was dropped.
pub fn simulate(truth: &Sequence, cfg: &SimConfig, seed: u64) -> Result<Vec<Option<Frame>>> {
    cfg.validate()?;
    let mut rng = Rng::new(seed);
    // This subject's offsets: the calibrated mean plus a per-subject deviation.
    let offsets: Vec<Vec3> = cfg
        .joint_offsets_m
        .iter()
        .map(|o| {
            Vec3::from_array(*o)
                + Vec3::new(rng.normal(), rng.normal(), rng.normal()) * cfg.offset_spread_m
        })
        .collect();
    let rho = cfg.drift_rho;
    let beta = cfg.drift_smoothing;
    let innov = (1.0 - rho * rho).sqrt();
    // Unit-variance AR(1) states and their low-passed drift, started near stationarity.
    let mut ar = [Vec3::ZERO; N_JOINTS];
    for a in ar.iter_mut() {
        *a = Vec3::new(rng.normal(), rng.normal(), rng.normal());
    }
    let mut drift = ar;
    let drift_unit_sd = smoothed_ar_variance(rho, beta).sqrt();
    let order = parents_first();
    let mut chain = [Vec3::ZERO; N_JOINTS];
    let mut occl_err = [Vec3::ZERO; N_JOINTS];
    let mut jump = [(0usize, Vec3::ZERO); N_JOINTS];
    let mut swaps = Swaps::default();
    let mut out = Vec::with_capacity(truth.len());
    let mut frame_axes = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, -1.0),
    ];
    let mut prev: Option<&Frame> = None;
    for f in &truth.frames {
        if let Some(ax) = body_frame(f) {
            frame_axes = ax;
        }
        // Each joint's pose-time step (see `rest_drift_rate`): 1 in motion, r at rest.
        let mut pose_step = [1.0; N_JOINTS];
        for j in JointId::ALL {
            let i = j.index();
            let r = cfg.rest_drift_rate[i];
            if r >= 1.0 {
                continue;
            }
            let speed = match (prev.and_then(|p| Some((p.get(j)?, p.time))), f.get(j)) {
                (Some((a, t0)), Some(b)) if f.time > t0 => (b - a).norm() / (f.time - t0),
                _ => 0.0,
            };
            pose_step[i] = r + (1.0 - r) * (speed / cfg.rest_speed_m_per_s).min(1.0);
        }
        prev = Some(f);
        let [right, up, fwd] = frame_axes;
        let mut k = Frame::at(f.time);
        // Mechanism 2: each joint's own smooth drift, summed down the tree (parents first).
        for j in order {
            let i = j.index();
            let g = Vec3::new(rng.normal(), rng.normal(), rng.normal());
            let m = pose_step[i];
            ar[i] = if m >= 1.0 {
                ar[i] * rho + g * innov
            } else {
                ar[i] + ar[i] * (m * (rho - 1.0)) + g * (m.sqrt() * innov)
            };
            drift[i] = drift[i] * beta + ar[i] * (1.0 - beta);
            let mut own = drift[i] * (cfg.drift_m[i] / drift_unit_sd);
            if let (Some(p), Some(pos)) = (j.parent(), f.get(j)) {
                if let Some(pp) = f.get(p) {
                    let b = (pos - pp).normalized();
                    if b.is_finite() {
                        own -= b * ((1.0 - cfg.along_bone_share) * own.dot(b));
                    }
                }
            }
            chain[i] = own + j.parent().map_or(Vec3::ZERO, |p| chain[p.index()]);
        }
        for j in JointId::ALL {
            let Some(p) = f.get(j) else { continue };
            let i = j.index();
            let depth_scale = depth_scale(p, cfg.depth_exponent);
            let white = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * cfg.jitter_m[i];
            // Mechanism 1: the joint-definition offset in the body frame.
            let o = offsets[i];
            let offset = right * o.x + up * o.y + fwd * o.z;
            let mut q = p + offset + (chain[i] + white) * depth_scale;
            // Mechanism 3: occlusion.
            let state = occluded_error(f, j, p, cfg, &mut rng, &mut occl_err[i]);
            q += occl_err[i];
            // Mechanism 5: brief jumps.
            if jump[i].0 == 0 && rng.uniform() < cfg.jump_probability {
                let dir = Vec3::new(rng.normal(), rng.normal(), rng.normal()).normalized();
                jump[i] = (1 + (rng.uniform() * 3.0) as usize, dir * cfg.jump_m);
            }
            if jump[i].0 > 0 {
                q += jump[i].1;
                jump[i].0 -= 1;
            }
            k.set(j, q, state);
        }
        // Mechanism 4: left/right confusion when side-on or the knees cross.
        swaps.apply(confusable(f, right, fwd), &mut k, cfg, &mut rng);
        // Mechanism 6: dropped frames.
        if rng.uniform() < cfg.drop_probability {
            out.push(None);
        } else {
            out.push(Some(k));
        }
    }
    Ok(out)
}

/// The 25 joints ordered so that every parent precedes its children.
pub fn parents_first() -> [JointId; N_JOINTS] {
    let depth = |j: JointId| {
        let mut d = 0;
        let mut p = j.parent();
        while let Some(q) = p {
            d += 1;
            p = q.parent();
        }
        d
    };
    let mut all = JointId::ALL;
    all.sort_by_key(|j| depth(*j));
    all
}

/// Noise growth with depth: `(z / 2.5 m)^exponent`, z floored at 0.5 m.
pub fn depth_scale(p: Vec3, exponent: f64) -> f64 {
    (p.z.abs().max(0.5) / 2.5).powf(exponent)
}

/// Stationary variance of a unit-variance AR(1) (coefficient ρ) after the one-pole low-pass
/// with coefficient β: `(1 - β)/(1 + β) (1 + ρβ)/(1 - ρβ)`.
pub fn smoothed_ar_variance(rho: f64, beta: f64) -> f64 {
    (1.0 - beta) / (1.0 + beta) * (1.0 + rho * beta) / (1.0 - rho * beta)
}

/// The simulated stream on the truth's own clock, for training pairs: a dropped frame is
/// filled by linear interpolation between its kept neighbours (what resampling the real stream
/// to 30 Hz does), held at the ends.
pub fn simulate_on_clock(truth: &Sequence, cfg: &SimConfig, seed: u64) -> Result<Sequence> {
    let frames = simulate(truth, cfg, seed)?;
    let mut out = Sequence::new(truth.joints, truth.source.clone());
    out.source.format = "skelfix-simulated-kinect".into();
    let kept: Vec<usize> = (0..frames.len()).filter(|i| frames[*i].is_some()).collect();
    if kept.is_empty() {
        return Err(Error::Empty {
            context: "simulation",
            what: "frame kept (it dropped every frame)".into(),
        });
    }
    for (i, f) in frames.iter().enumerate() {
        let frame = match f {
            Some(f) => *f,
            None => {
                let after = kept.iter().position(|&k| k > i);
                let (a, b) = match after {
                    Some(0) => (kept[0], kept[0]),
                    Some(p) => (kept[p - 1], kept[p]),
                    None => (kept[kept.len() - 1], kept[kept.len() - 1]),
                };
                let (fa, fb) = (frames[a].unwrap_or_default(), frames[b].unwrap_or_default());
                let w = if b > a {
                    (i - a) as f64 / (b - a) as f64
                } else {
                    0.0
                };
                let mut g = fa;
                g.time = truth.frames[i].time;
                for j in 0..N_JOINTS {
                    g.positions[j] = fa.positions[j].lerp(fb.positions[j], w);
                }
                g
            }
        };
        out.frames.push(frame);
    }
    Ok(out)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulator::body::Body;
    use crate::simulator::motion::perform;

    fn clip() -> Sequence {
        perform("crossing-arms", &Body::from_height(1.75), &mut Rng::new(3)).unwrap()
    }

    /// Deterministic for a seed, different across seeds, and the error is of Kinect size: a few
    /// centimetres on average, not millimetres and not decimetres.
    #[test]
    fn simulation_is_seeded_and_kinect_sized() {
        let truth = clip();
        let cfg = SimConfig::default();
        let a = simulate(&truth, &cfg, 1).unwrap();
        assert_eq!(a, simulate(&truth, &cfg, 1).unwrap());
        assert_ne!(a, simulate(&truth, &cfg, 2).unwrap());
        let (mut sum, mut n) = (0.0, 0);
        for (t, f) in truth.frames.iter().zip(&a) {
            if let Some(k) = f {
                for j in JointId::ALL {
                    sum += (k.position(j) - t.position(j)).norm();
                    n += 1;
                }
            }
        }
        let mean = sum / n as f64;
        assert!((0.01..0.12).contains(&mean), "mean error {mean} m");
    }

    /// Dropped frames are `None` in the stream and interpolated on the clock.
    #[test]
    fn dropped_frames_are_gaps_then_filled() {
        let truth = clip();
        let cfg = SimConfig {
            drop_probability: 0.2,
            ..Default::default()
        };
        let s = simulate(&truth, &cfg, 9).unwrap();
        assert!(s.iter().any(|f| f.is_none()));
        let c = simulate_on_clock(&truth, &cfg, 9).unwrap();
        assert_eq!(c.len(), truth.len());
        assert!(c.frames.windows(2).all(|w| w[1].time > w[0].time));
    }

    /// The closed-form variance of the low-passed AR(1) matches a long seeded run (2%).
    #[test]
    fn smoothed_drift_variance_matches_a_run() {
        let (rho, beta): (f64, f64) = (0.9, 0.7);
        let mut rng = Rng::new(3);
        let (mut x, mut y, mut s, mut n) = (0.0, 0.0, 0.0, 0.0);
        for t in 0..200_000 {
            x = rho * x + (1.0 - rho * rho).sqrt() * rng.normal();
            y = beta * y + (1.0 - beta) * x;
            if t > 1000 {
                s += y * y;
                n += 1.0;
            }
        }
        let want = smoothed_ar_variance(rho, beta);
        assert!((s / n / want - 1.0).abs() < 0.02, "{} vs {want}", s / n);
    }

    #[test]
    fn bad_config_is_named() {
        let cfg = SimConfig {
            drift_rho: 1.5,
            ..Default::default()
        };
        let e = simulate(&clip(), &cfg, 1).unwrap_err().to_string();
        assert!(e.contains("drift_rho") && e.contains("1.5"), "{e}");
    }
}
