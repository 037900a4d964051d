//! Accuracy against ground truth (Sec. 5; units as NOTES.md settles them).
//!
//! - APE: mean over frames and the 16 joints of the Euclidean distance to mocap (m).
//! - Jerk: backward third difference `j_t = x_t - 3x_{t-1} + 3x_{t-2} - x_{t-3}` per component
//!   (48), in m/frame^3 (no division by dt^3); JE = |j_t - j_t^M|; AJE = mean over components
//!   and frames. Reported in m/s^3 too (x 30^3 at 30 Hz).
//! - Jerk-error histogram: 10 bins of width 0.03 m/frame^3, the last open above 0.27; each bin
//!   holds the sum of the jerk errors falling in it divided by the number of terms M (48 x
//!   frames), so the bins add up to the AJE.
//! - SmoothNet's acceleration error: `|(x_{t-1} - 2x_t + x_{t+1}) - (same of mocap)|` per joint
//!   on root-relative (SpineMid) joints, mean over joints then frames, mm/frame^2.
//! - Bone-length coefficient of variation (mean over the 15 bones of the 16-joint tree and
//!   over repetitions), PCK at 5 and 10 cm, and the error on the frames where raw Kinect is
//!   worst (top 10% by its mean joint error).

use crate::skeleton::joints::paper_parent_slots;
use crate::skeleton::relative::to_absolute_vector;
use crate::skeleton::{PoseVector, Sequence, N_PAPER_JOINTS, PAPER_JOINTS, POSE_DIM};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Histogram bin width and count (Sec. 6.2: ten bins, the last above 0.27 m/frame^3).
pub const JERK_BIN: f64 = 0.03;
pub const JERK_BINS: usize = 10;

/// Accumulates the metrics of one method over many repetitions.
#[derive(Clone, Debug, Default)]
pub struct Accumulator {
    pos_sum: f64,
    pos_n: usize,
    pck5: usize,
    pck10: usize,
    je_sum: f64,
    je_n: usize,
    hist: [f64; JERK_BINS],
    acc_sum: f64,
    acc_n: usize,
    cv_sum: f64,
    cv_n: usize,
    joint: [(f64, usize); N_PAPER_JOINTS],
    joint_je: [(f64, usize); N_PAPER_JOINTS],
    worst_pos: (f64, usize),
    worst_je: (f64, usize),
}

/// The numbers of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub ape_m: f64,
    pub aje_m_per_frame3: f64,
    pub aje_m_per_s3: f64,
    /// Bin k covers [0.03 k, 0.03 (k + 1)) m/frame^3, the last is open; they sum to the AJE.
    pub jerk_error_histogram: Vec<f64>,
    pub accel_error_mm_per_frame2: f64,
    pub bone_length_cv: f64,
    pub pck_5cm: f64,
    pub pck_10cm: f64,
    pub per_joint_ape_m: BTreeMap<String, f64>,
    pub per_joint_aje_m_per_frame3: BTreeMap<String, f64>,
    /// On the 10% of frames where raw Kinect is worst.
    pub worst_frames_ape_m: f64,
    pub worst_frames_aje_m_per_frame3: f64,
    pub frames: usize,
}

fn poses(seq: &Sequence) -> Vec<Option<PoseVector>> {
    seq.frames
        .iter()
        .map(|f| {
            PAPER_JOINTS.iter().all(|j| f.get(*j).is_some()).then(|| {
                let mut v = [0.0; POSE_DIM];
                to_absolute_vector(f, &mut v);
                v
            })
        })
        .collect()
}

fn jerk(p: &[Option<PoseVector>], t: usize, k: usize) -> Option<f64> {
    if t < 3 {
        return None;
    }
    let (a, b, c, d) = (p[t]?, p[t - 1]?, p[t - 2]?, p[t - 3]?);
    Some(a[k] - 3.0 * b[k] + 3.0 * c[k] - d[k])
}

/// Mean joint error of each frame of `raw` against `truth` (m), for choosing the worst frames.
pub fn frame_errors(raw: &Sequence, truth: &Sequence) -> Vec<Option<f64>> {
    let (r, m) = (poses(raw), poses(truth));
    r.iter()
        .zip(&m)
        .map(|(a, b)| {
            let (a, b) = (a.as_ref()?, b.as_ref()?);
            Some((0..N_PAPER_JOINTS).map(|s| dist(a, b, s)).sum::<f64>() / N_PAPER_JOINTS as f64)
        })
        .collect()
}

/// Per repetition, the frames among the worst 10% by raw error over all repetitions together
/// (at or above the 90th percentile of their [`frame_errors`]).
pub fn worst_frames(errors: &[Vec<Option<f64>>]) -> Vec<Vec<bool>> {
    let mut all: Vec<f64> = errors.iter().flatten().flatten().copied().collect();
    let cut = crate::math::percentile(&mut all, 90.0).unwrap_or(f64::INFINITY);
    errors
        .iter()
        .map(|e| e.iter().map(|v| v.is_some_and(|v| v >= cut)).collect())
        .collect()
}

/// The metrics of one estimate against its reference, frame by frame (both must have the same
/// number of frames), with the worst-frame measures on the 10% of frames where `raw` (the input
/// the estimate was refined from, same frames) is worst; on the estimate's own worst frames
/// when `raw` is `None`.
pub fn compare(est: &Sequence, truth: &Sequence, raw: Option<&Sequence>) -> crate::Result<Metrics> {
    for (what, s) in [("reference", truth), ("raw input", raw.unwrap_or(est))] {
        if s.len() != est.len() {
            return Err(crate::Error::Degenerate {
                context: "comparing recordings",
                message: format!(
                    "the estimate has {} frames, the {what} {}: give the same frames",
                    est.len(),
                    s.len()
                ),
            });
        }
    }
    let worst = worst_frames(&[frame_errors(raw.unwrap_or(est), truth)]);
    let mut acc = Accumulator::default();
    acc.add(est, truth, &worst[0]);
    Ok(acc.finish())
}

/// Adds the Euclidean errors (m) of `est` against `truth` to `acc` (sum, count): frame by frame
/// as far as the shorter goes, over the 16 paper joints, wherever both have the joint. Unlike
/// [`Accumulator`], which takes only frames where all 16 are present on both sides. Several
/// pairs added to one `acc` pool into one mean ([`mean_error`]).
pub fn add_joint_errors(acc: &mut (f64, usize), est: &Sequence, truth: &Sequence) {
    for (fa, fb) in est.frames.iter().zip(&truth.frames) {
        for j in PAPER_JOINTS {
            if let (Some(p), Some(q)) = (fa.get(j), fb.get(j)) {
                acc.0 += (p - q).norm();
                acc.1 += 1;
            }
        }
    }
}

/// The mean of errors summed by [`add_joint_errors`]; NaN for none.
pub fn mean_error((sum, n): (f64, usize)) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// APE over the paper joints wherever both sequences have them (m; NaN for no pair): the
/// dataset builder's per-repetition error and the refiners' test score.
pub fn ape_where_present(est: &Sequence, truth: &Sequence) -> f64 {
    let mut acc = (0.0, 0);
    add_joint_errors(&mut acc, est, truth);
    mean_error(acc)
}

fn dist(a: &PoseVector, b: &PoseVector, slot: usize) -> f64 {
    let d = |k: usize| a[3 * slot + k] - b[3 * slot + k];
    (d(0) * d(0) + d(1) * d(1) + d(2) * d(2)).sqrt()
}

impl Accumulator {
    /// Adds one repetition: `est` against `truth` (same frames), with `worst[t]` marking the
    /// frames in the worst-10% set.
    pub fn add(&mut self, est: &Sequence, truth: &Sequence, worst: &[bool]) {
        let (e, m) = (poses(est), poses(truth));
        let n = e.len().min(m.len());
        let parents = paper_parent_slots();
        for t in 0..n {
            let (Some(a), Some(b)) = (&e[t], &m[t]) else {
                continue;
            };
            for s in 0..N_PAPER_JOINTS {
                let d = dist(a, b, s);
                self.pos_sum += d;
                self.pos_n += 1;
                self.pck5 += (d < 0.05) as usize;
                self.pck10 += (d < 0.10) as usize;
                self.joint[s].0 += d;
                self.joint[s].1 += 1;
                if worst.get(t).copied().unwrap_or(false) {
                    self.worst_pos.0 += d;
                    self.worst_pos.1 += 1;
                }
            }
            for k in 0..POSE_DIM {
                if let (Some(je), Some(jm)) = (jerk(&e, t, k), jerk(&m, t, k)) {
                    let err = (je - jm).abs();
                    self.je_sum += err;
                    self.je_n += 1;
                    let bin = ((err / JERK_BIN) as usize).min(JERK_BINS - 1);
                    self.hist[bin] += err;
                    self.joint_je[k / 3].0 += err;
                    self.joint_je[k / 3].1 += 1;
                    if worst.get(t).copied().unwrap_or(false) {
                        self.worst_je.0 += err;
                        self.worst_je.1 += 1;
                    }
                }
            }
            // SmoothNet acceleration error on root-relative joints (needs t-1 and t+1).
            if t >= 1 && t + 1 < n {
                if let (Some(ep), Some(en), Some(mp), Some(mn)) =
                    (&e[t - 1], &e[t + 1], &m[t - 1], &m[t + 1])
                {
                    for s in 0..N_PAPER_JOINTS {
                        let mut sq = 0.0;
                        for k in 0..3 {
                            let rel = |p: &PoseVector| p[3 * s + k] - p[k];
                            let ae = rel(ep) - 2.0 * rel(a) + rel(en);
                            let am = rel(mp) - 2.0 * rel(b) + rel(mn);
                            sq += (ae - am).powi(2);
                        }
                        self.acc_sum += sq.sqrt();
                        self.acc_n += 1;
                    }
                }
            }
        }
        // Bone-length CV over this repetition, per bone of the 16-joint tree.
        for (s, parent) in parents.iter().enumerate() {
            let Some(p) = parent else { continue };
            let lens: Vec<f64> = e
                .iter()
                .flatten()
                .map(|v| dist(v, &shift(v, *p, s), s))
                .collect();
            if lens.len() < 2 {
                continue;
            }
            let mean = lens.iter().sum::<f64>() / lens.len() as f64;
            let var = lens.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lens.len() as f64;
            if mean > 0.0 {
                self.cv_sum += var.sqrt() / mean;
                self.cv_n += 1;
            }
        }
    }

    pub fn finish(&self) -> Metrics {
        let div = |s: f64, n: usize| if n == 0 { f64::NAN } else { s / n as f64 };
        let aje = div(self.je_sum, self.je_n);
        let names = |v: &[(f64, usize); N_PAPER_JOINTS]| -> BTreeMap<String, f64> {
            PAPER_JOINTS
                .iter()
                .zip(v)
                .map(|(j, (s, n))| (j.name().to_string(), div(*s, *n)))
                .collect()
        };
        Metrics {
            ape_m: div(self.pos_sum, self.pos_n),
            aje_m_per_frame3: aje,
            aje_m_per_s3: aje * 30f64.powi(3),
            jerk_error_histogram: self.hist.iter().map(|h| div(*h, self.je_n)).collect(),
            accel_error_mm_per_frame2: 1000.0 * div(self.acc_sum, self.acc_n),
            bone_length_cv: div(self.cv_sum, self.cv_n),
            pck_5cm: div(self.pck5 as f64, self.pos_n),
            pck_10cm: div(self.pck10 as f64, self.pos_n),
            per_joint_ape_m: names(&self.joint),
            per_joint_aje_m_per_frame3: names(&self.joint_je),
            worst_frames_ape_m: div(self.worst_pos.0, self.worst_pos.1),
            worst_frames_aje_m_per_frame3: div(self.worst_je.0, self.worst_je.1),
            frames: self.pos_n / N_PAPER_JOINTS,
        }
    }
}

/// A vector whose slot `s` holds the position of slot `parent` (so `dist(v, shift, s)` is the
/// bone length between the two).
fn shift(v: &PoseVector, parent: usize, s: usize) -> PoseVector {
    let mut w = *v;
    for k in 0..3 {
        w[3 * s + k] = v[3 * parent + k];
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{Frame, JointMask, SourceInfo, TrackingState};
    use crate::Vec3;

    fn seq(f: impl Fn(usize, usize) -> Vec3, n: usize) -> Sequence {
        let mut s = Sequence::new(JointMask::of(&PAPER_JOINTS), SourceInfo::default());
        for t in 0..n {
            let mut fr = Frame::at(t as f64 / 30.0);
            for (i, j) in PAPER_JOINTS.iter().enumerate() {
                fr.set(*j, f(t, i), TrackingState::Tracked);
            }
            s.frames.push(fr);
        }
        s
    }

    #[test]
    fn identical_inputs_score_zero() {
        let a = seq(
            |t, i| {
                Vec3::new(
                    (t as f64 * 0.3 + i as f64).sin(),
                    0.1 * i as f64,
                    2.0 + (t as f64 * 0.1).cos(),
                )
            },
            40,
        );
        let mut acc = Accumulator::default();
        acc.add(&a, &a, &[true; 40]);
        let m = acc.finish();
        assert_eq!(m.ape_m, 0.0);
        assert_eq!(m.aje_m_per_frame3, 0.0);
        assert_eq!(m.accel_error_mm_per_frame2, 0.0);
        assert_eq!(m.pck_5cm, 1.0);
        assert!(m.jerk_error_histogram.iter().all(|h| *h == 0.0));
    }

    /// `compare` picks the worst frames from the raw input: an estimate wrong by 5 cm on the
    /// last 10 frames only scores 5 cm there when raw is worst there too, 0 when raw is worst
    /// elsewhere; mismatched frame counts are refused.
    #[test]
    fn compare_takes_the_worst_frames_from_raw() {
        let truth = seq(|t, i| Vec3::new(0.01 * t as f64, 0.1 * i as f64, 2.0), 100);
        let off = |from: usize, to: usize| {
            seq(
                move |t, i| {
                    let e = if (from..to).contains(&t) { 0.05 } else { 0.0 };
                    Vec3::new(0.01 * t as f64 + e, 0.1 * i as f64, 2.0)
                },
                100,
            )
        };
        let est = off(90, 100);
        let m = compare(&est, &truth, Some(&off(90, 100))).unwrap();
        assert!((m.worst_frames_ape_m - 0.05).abs() < 1e-12, "{m:?}");
        assert!((m.ape_m - 0.005).abs() < 1e-12);
        let m = compare(&est, &truth, Some(&off(0, 10))).unwrap();
        assert!(m.worst_frames_ape_m.abs() < 1e-12, "{m:?}");
        let m = compare(&est, &truth, None).unwrap();
        assert!((m.worst_frames_ape_m - 0.05).abs() < 1e-12, "{m:?}");
        let e = compare(&est, &seq(|_, _| Vec3::ZERO, 99), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("100") && e.contains("99"), "{e}");
    }

    #[test]
    fn constant_velocity_has_zero_jerk_and_histogram_sums_to_aje() {
        let truth = seq(|t, i| Vec3::new(0.01 * t as f64, 0.1 * i as f64, 2.0), 30);
        // An estimate offset by 2 cm, moving at the same constant velocity: APE 0.02, AJE 0.
        let est = seq(
            |t, i| Vec3::new(0.01 * t as f64 + 0.02, 0.1 * i as f64, 2.0),
            30,
        );
        let mut acc = Accumulator::default();
        acc.add(&est, &truth, &[]);
        let m = acc.finish();
        assert!((m.ape_m - 0.02).abs() < 1e-12);
        assert!(m.aje_m_per_frame3.abs() < 1e-12);
        // Jittery estimate: the histogram's bins add up to the AJE (1e-12).
        let jitter = seq(
            |t, i| {
                Vec3::new(
                    0.01 * t as f64 + if (t + i) % 3 == 0 { 0.1 } else { 0.0 },
                    0.1 * i as f64,
                    2.0,
                )
            },
            30,
        );
        let mut acc = Accumulator::default();
        acc.add(&jitter, &truth, &[]);
        let m = acc.finish();
        assert!(m.aje_m_per_frame3 > 0.0);
        assert!((m.jerk_error_histogram.iter().sum::<f64>() - m.aje_m_per_frame3).abs() < 1e-12);
        assert!(
            m.jerk_error_histogram[JERK_BINS - 1] > 0.0,
            "spikes of 0.1 m give jerk errors of 0.3: the open bin"
        );
    }
}
