//! Calibrating the simulator's white jitter on raw SDK recordings, which have no ground truth.
//!
//! The built-in calibration ([`super::calibrate`]) is fitted on UI-PRMD's pairs, whose Kinect
//! files are a processed, smoothed hierarchy: it finds almost no white jitter (most joints 0).
//! Raw SDK output jitters from frame to frame: on a raw recording a joint that stands still
//! moves 2-5 mm RMS about its mean over half a second. That is what users give the tool, so
//! training input must show it.
//!
//! Without ground truth the noise is read where the truth is known to be constant: the raw
//! recording's still windows (the [`crate::metrics::naturalness`] rule: 0.5 s whose positions
//! all lie within 1 cm of their mean). Per joint, two statistics: the mean square distance from
//! the window mean `V_j` (all the noise a still joint shows within half a second) and the
//! median squared third difference `J_j` (white jitter of σ per axis gives `20 σ² · 2.366`, a
//! smooth wander almost nothing). On the Krajjat Kinect v2 recording white jitter explains 1-9%
//! of `V`: at rest the SDK's error wanders smoothly by 2-4 mm, it does not flicker.
//!
//! Two parameters per joint explain them: the white jitter `σ_j` and the rest drift rate `r_j`
//! ([`SimConfig::rest_drift_rate`]: the calibrated drift, fitted on UI-PRMD's moving subjects,
//! is an error of the pose, and on a still body at its full rate it moves joints by 5-6 mm RMS
//! within half a second). The simulator is run on a still body (the recording's own per-joint
//! median pose, so depth and pose match, simulated at 30 Hz and kept every round(30 dt) frames, dt
//! the recording's median interval: the recording's clock for 30, 15 or 16.7 Hz with dropped
//! frames, only approximately for other rates) and both are found by
//! a fixed point: σ scaled by `sqrt(J_raw / J_sim)`, r by `(V_raw / V_sim)²`, the same seed
//! every round; the 1 cm rule truncates noisy windows alike in the recording and the simulation.
//! A joint with fewer than [`MIN_WINDOWS`] still windows takes the median of the fitted joints.
//! The fit is checked by simulating again with another seed (the check columns), and on what it
//! was not fitted to: the bone-length variation (see `skelfix simulate calibrate-raw`).

use super::kinect::{depth_scale, simulate_on_clock, SimConfig};
use crate::metrics::bone_stats;
use crate::metrics::naturalness::for_each_still_window;
use crate::skeleton::{Frame, JointId, JointMask, Sequence, TrackingState, N_JOINTS};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};

/// Still windows a joint needs before its own jitter is fitted.
pub const MIN_WINDOWS: usize = 20;

/// Rounds of the fixed-point refinement of the jitter.
const FIT_ROUNDS: usize = 8;

/// Seconds of still body simulated per recording.
const STILL_BODY_S: f64 = 30.0;

/// One joint of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawJointNoise {
    pub joint: String,
    /// Still windows found in the raw recordings.
    pub windows: usize,
    /// Mean still-window RMS of the raw joint (mm); `None` without windows.
    pub raw_rms_mm: Option<f64>,
    /// The white jitter the raw third differences imply (per axis, at the joint's depth, mm).
    pub raw_white_mm: f64,
    /// The white jitter fitted (standard deviation per axis at 2.5 m, mm).
    pub jitter_mm: f64,
    /// The rest drift rate fitted ([`SimConfig::rest_drift_rate`]).
    pub rest_drift_rate: f64,
    /// Whether `jitter_mm` was fitted on this joint's own windows.
    pub fitted: bool,
    /// The still-window RMS and white jitter simulated with the fitted parameters (mm).
    pub check_rms_mm: Option<f64>,
    pub check_white_mm: f64,
}

/// What [`fit_raw_jitter`] found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RawNoiseFit {
    pub config: SimConfig,
    pub joints: Vec<RawJointNoise>,
    /// Mean bone-length CV of the raw recordings (motion and noise together).
    pub raw_bone_cv: f64,
    /// Mean bone-length CV of the simulated still body, with the base and the fitted jitter.
    pub base_bone_cv: f64,
    pub fitted_bone_cv: f64,
}

/// What the still windows of one joint show, pooled over recordings.
#[derive(Clone, Copy, Debug, Default)]
struct StillStats {
    windows: usize,
    /// Mean squared 3-D distance from the window mean (m²).
    mean_square: f64,
    /// Median squared norm of the third difference of consecutive frames inside still
    /// windows (m²): white noise of σ per axis gives `20 σ² · 2.366` (the median of a χ²
    /// with 3 degrees of freedom), a smooth wander almost nothing.
    jerk_square: f64,
}

impl StillStats {
    fn rms(&self) -> Option<f64> {
        (self.windows > 0).then(|| self.mean_square.sqrt())
    }
    /// The white jitter per axis the third differences imply (m).
    fn white_sd(&self) -> f64 {
        (self.jerk_square / (20.0 * CHI2_3_MEDIAN)).sqrt()
    }
}

/// Median of a χ² with 3 degrees of freedom.
const CHI2_3_MEDIAN: f64 = 2.366;

/// Per joint, the still windows of `seqs` (each on its own clock, the rule of
/// [`for_each_still_window`]).
fn still_stats(seqs: &[&Sequence]) -> Vec<StillStats> {
    JointId::ALL
        .iter()
        .map(|&j| {
            let (mut windows, mut sq) = (0usize, 0.0);
            let mut jerks = Vec::new();
            let mut buf = Vec::new();
            for s in seqs.iter().filter(|s| s.joints.contains(j)) {
                for_each_still_window(s, j, &mut buf, |win| {
                    windows += 1;
                    sq += win.mean_square;
                    // Each window's last third difference only: overlapping windows would
                    // count the same differences many times.
                    let p = &win.points[win.points.len() - 4..];
                    let j3 = p[3] - p[2] * 3.0 + p[1] * 3.0 - p[0];
                    jerks.push(j3.dot(j3));
                });
            }
            StillStats {
                windows,
                mean_square: sq / windows.max(1) as f64,
                jerk_square: crate::math::median(&mut jerks).unwrap_or(0.0),
            }
        })
        .collect()
}

/// The per-joint median position of `seq` over frames where the joint is tracked.
fn median_pose(seq: &Sequence) -> Frame {
    let mut f = Frame::at(0.0);
    for j in seq.joints.iter() {
        let tracked = |axis: fn(Vec3) -> f64| {
            let mut v: Vec<f64> = seq
                .frames
                .iter()
                .filter(|fr| fr.state(j) == TrackingState::Tracked)
                .filter_map(|fr| fr.get(j).map(axis))
                .collect();
            crate::math::median(&mut v)
        };
        if let (Some(x), Some(y), Some(z)) = (tracked(|p| p.x), tracked(|p| p.y), tracked(|p| p.z))
        {
            f.set(j, Vec3::new(x, y, z), TrackingState::Tracked);
        }
    }
    f
}

/// `seq`'s still body: its median pose held for [`STILL_BODY_S`] at 30 Hz.
fn still_body(seq: &Sequence) -> Sequence {
    let pose = median_pose(seq);
    let mut out = Sequence::new(seq.joints, seq.source.clone());
    for i in 0..(STILL_BODY_S * 30.0) as usize {
        let mut f = pose;
        f.time = i as f64 / 30.0;
        out.frames.push(f);
    }
    out.joints = JointMask::of(
        &JointId::ALL
            .into_iter()
            .filter(|j| pose.get(*j).is_some())
            .collect::<Vec<_>>(),
    );
    out
}

/// The noise mechanisms the still windows show: the drift (at its rest rate) and the white
/// jitter. Occlusion, swaps, jumps and drops are fitted elsewhere (or kept from the base) and
/// would only blur them.
fn noise_only(cfg: &SimConfig) -> SimConfig {
    SimConfig {
        offset_spread_m: 0.0,
        occluded_drift_m: 0.0,
        occluded_snap: 0.0,
        swap_probability: 0.0,
        jump_probability: 0.0,
        drop_probability: 0.0,
        // A still body needs no occluders; radii 0 keep every joint visible.
        torso_radius_m: 0.0,
        limb_radius_m: 0.0,
        head_radius_m: 0.0,
        ..cfg.clone()
    }
}

/// Simulates each recording's still body with `cfg` (seeded from `seed`), keeping the frames
/// nearest the recording's own median interval so windows hold as many frames as the raw ones.
fn simulate_still(
    bodies: &[(Sequence, usize)],
    cfg: &SimConfig,
    seed: u64,
) -> Result<Vec<Sequence>> {
    bodies
        .iter()
        .enumerate()
        .map(|(i, (body, every))| {
            let mut s = simulate_on_clock(body, cfg, seed.wrapping_add(i as u64 * 104_729))?;
            s.frames = s.frames.into_iter().step_by(*every).collect();
            Ok(s)
        })
        .collect()
}

fn mean_bone_cv(seqs: &[&Sequence]) -> f64 {
    let cvs: Vec<f64> = seqs
        .iter()
        .flat_map(|s| bone_stats(s).into_iter().map(|b| b.cv))
        .filter(|c| c.is_finite())
        .collect();
    cvs.iter().sum::<f64>() / cvs.len().max(1) as f64
}

/// Fits `base`'s white jitter and rest drift rate per joint on raw recordings (see the module
/// doc); every other parameter stays `base`'s.
pub fn fit_raw_jitter(
    recordings: &[&Sequence],
    base: &SimConfig,
    seed: u64,
) -> Result<RawNoiseFit> {
    base.validate()?;
    if recordings.is_empty() {
        return Err(Error::Empty {
            context: "raw-noise calibration",
            what: "recordings".into(),
        });
    }
    let targets = still_stats(recordings);
    let bodies: Vec<(Sequence, usize)> = recordings
        .iter()
        .map(|r| {
            let every = r
                .median_frame_time()
                .map_or(1, |dt| ((dt * 30.0).round() as usize).max(1));
            (still_body(r), every)
        })
        .collect();
    // The depth scale at each joint's place in the still bodies.
    let scale: Vec<f64> = JointId::ALL
        .iter()
        .map(|&j| {
            let mut v: Vec<f64> = bodies
                .iter()
                .filter_map(|(b, _)| b.frames.first()?.get(j))
                .map(|p| depth_scale(p, base.depth_exponent))
                .collect();
            crate::math::median(&mut v).unwrap_or(1.0)
        })
        .collect();
    let mut jitter = base.jitter_m.clone();
    let mut rest = base.rest_drift_rate.clone();
    let fitted: Vec<bool> = targets.iter().map(|t| t.windows >= MIN_WINDOWS).collect();
    for j in (0..N_JOINTS).filter(|j| fitted[*j]) {
        // Start: the third differences' white jitter, a slow rest drift.
        jitter[j] = (targets[j].white_sd() / scale[j]).max(1e-5);
        rest[j] = 0.1;
    }
    // Fixed point: simulate the still bodies (the same seed every round, so the statistics
    // are smooth functions of the parameters), then scale each joint's jitter by the ratio of
    // the third differences and its rest rate by the squared ratio of the RMS, capped a round.
    // The 1 cm rule truncates noisy windows alike in the recordings and the simulation.
    for _ in 0..FIT_ROUNDS {
        let cfg = SimConfig {
            jitter_m: jitter.clone(),
            rest_drift_rate: rest.clone(),
            ..noise_only(base)
        };
        let sims = simulate_still(&bodies, &cfg, seed.wrapping_add(1))?;
        let refs: Vec<&Sequence> = sims.iter().collect();
        let simulated = still_stats(&refs);
        for j in (0..N_JOINTS).filter(|j| fitted[*j]) {
            let (t, m) = (targets[j], simulated[j]);
            if m.windows == 0 {
                // No window passes the rule: far too noisy.
                jitter[j] *= 0.5;
                rest[j] = (rest[j] * 0.25).max(1e-4);
                continue;
            }
            if m.jerk_square > 0.0 {
                jitter[j] *= (t.jerk_square / m.jerk_square).sqrt().clamp(0.5, 2.0);
            }
            if m.mean_square > 0.0 {
                let f = (t.mean_square / m.mean_square).powi(2).clamp(0.25, 4.0);
                rest[j] = (rest[j] * f).clamp(1e-4, 1.0);
            }
        }
    }
    let median_of = |v: &[f64]| {
        let mut own: Vec<f64> = (0..N_JOINTS).filter(|j| fitted[*j]).map(|j| v[j]).collect();
        crate::math::median(&mut own)
    };
    let (typical_jitter, typical_rest) = (median_of(&jitter), median_of(&rest));
    for j in (0..N_JOINTS).filter(|j| !fitted[*j]) {
        jitter[j] = base.jitter_m[j].max(typical_jitter.unwrap_or(0.0));
        rest[j] = typical_rest.unwrap_or(base.rest_drift_rate[j]);
    }
    let config = SimConfig {
        jitter_m: jitter.clone(),
        rest_drift_rate: rest.clone(),
        ..base.clone()
    };
    let check = simulate_still(&bodies, &noise_only(&config), seed.wrapping_add(3))?;
    let check_refs: Vec<&Sequence> = check.iter().collect();
    let checked = still_stats(&check_refs);
    let base_still = simulate_still(&bodies, &noise_only(base), seed.wrapping_add(2))?;
    let base_refs: Vec<&Sequence> = base_still.iter().collect();
    let mm = |v: Option<f64>| v.map(|m| m * 1000.0);
    let joints = JointId::ALL
        .iter()
        .map(|j| {
            let i = j.index();
            RawJointNoise {
                joint: j.name().to_string(),
                windows: targets[i].windows,
                raw_rms_mm: mm(targets[i].rms()),
                raw_white_mm: targets[i].white_sd() * 1000.0,
                jitter_mm: jitter[i] * 1000.0,
                rest_drift_rate: rest[i],
                fitted: fitted[i],
                check_rms_mm: mm(checked[i].rms()),
                check_white_mm: checked[i].white_sd() * 1000.0,
            }
        })
        .collect();
    Ok(RawNoiseFit {
        config,
        joints,
        raw_bone_cv: mean_bone_cv(recordings),
        base_bone_cv: mean_bone_cv(&base_refs),
        fitted_bone_cv: mean_bone_cv(&check_refs),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recording made by the simulator itself with a known jitter and rest drift rate: the
    /// fit recovers both from the still windows alone (jitter within 20%, rate within a factor
    /// 1.6) and its check reproduces the raw statistics.
    #[test]
    fn the_fit_recovers_a_known_jitter_and_rest_drift() {
        use crate::simulator::body::{pose_frame, Body, Pose};
        let (truth_jitter, truth_rest) = (0.0015, 0.05);
        let known = SimConfig {
            jitter_m: vec![truth_jitter; N_JOINTS],
            rest_drift_rate: vec![truth_rest; N_JOINTS],
            ..noise_only(&SimConfig::default())
        };
        let mut rng = crate::rng::Rng::new(3);
        let standing = Pose {
            pelvis: [0.0, 0.0, 2.5],
            ..Default::default()
        };
        let pose = pose_frame(&Body::random(&mut rng), &standing, 0.0);
        let mut truth = Sequence::new(JointMask::ALL, Default::default());
        for i in 0..3600 {
            let mut f = pose;
            f.time = i as f64 / 30.0;
            truth.frames.push(f);
        }
        let raw = simulate_on_clock(&truth, &known, 11).unwrap();
        let fit = fit_raw_jitter(&[&raw], &SimConfig::default(), 5).unwrap();
        let (mut jitters, mut rates) = (Vec::new(), Vec::new());
        for (j, row) in fit.joints.iter().enumerate() {
            if !row.fitted {
                continue;
            }
            jitters.push(fit.config.jitter_m[j] / truth_jitter);
            rates.push(fit.config.rest_drift_rate[j] / truth_rest);
            let (a, b) = (row.raw_rms_mm.unwrap(), row.check_rms_mm.unwrap());
            assert!((a - b).abs() < 0.2 * a, "{}: {a} vs {b}", row.joint);
        }
        assert!(jitters.len() > 10, "{} joints fitted", jitters.len());
        let j = crate::math::median(&mut jitters).unwrap();
        let r = crate::math::median(&mut rates).unwrap();
        assert!((0.8..1.2).contains(&j), "jitter ratio {j}");
        assert!((1.0 / 1.6..1.6).contains(&r), "rest rate ratio {r}");
    }

    #[test]
    fn no_recordings_is_an_error() {
        assert!(fit_raw_jitter(&[], &SimConfig::default(), 1).is_err());
    }
}
