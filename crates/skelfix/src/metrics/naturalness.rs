//! Ground-truth-free measures of a refined recording against the raw input it came from, for
//! data no method was trained on (other labs' Kinect recordings). Every measure is time-aware:
//! recordings can be irregular (a 16.7 Hz stream with dropped frames), and the refined output
//! may be on another clock (30 Hz after resampling).
//!
//! - Jerk: per joint, the third derivative estimated from 4 consecutive frames that all have
//!   the joint, by the divided-difference formula for unequal spacing (`6 f[t0, t1, t2, t3]`),
//!   so it is in m/s^3 whatever the rate; for equal spacing dt it is exactly the backward third
//!   difference of [`super::jerk_norms_per_frame3`] divided by dt^3.
//! - Bone-length coefficient of variation: mean over bones of [`super::bone_stats`]' CV.
//! - Still-joint added motion: where the RAW joint is still (a window of 0.5 s, 15 frames at
//!   30 Hz, whose positions all lie within 1 cm of their mean), how much more the refined joint
//!   moves about its own mean over the same time span than the raw one does. A method that keeps
//!   still joints still scores about 0; one that adds oscillation or drift scores its amplitude.

use super::bone_stats;
use crate::skeleton::{JointId, Sequence};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Length of a still window (seconds): 15 frames at 30 Hz.
pub const STILL_WINDOW_S: f64 = 0.5;
/// A raw window is still when every position lies within this distance of the window mean (m).
pub const STILL_RADIUS_M: f64 = 0.01;

/// The ground-truth-free measures of one refined recording (or of several, pooled).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Naturalness {
    /// Frames of the refined recording(s).
    pub frames: usize,
    /// Median and 95th percentile of the jerk norm over joints and 4-frame windows of the
    /// refined recording, m/s^3 (divided differences on the actual frame times). `None` when no
    /// joint has 4 consecutive frames.
    pub jerk_median_m_per_s3: Option<f64>,
    pub jerk_p95_m_per_s3: Option<f64>,
    /// The same two, times the refined recording's median frame interval cubed: m/frame^3, the
    /// unit `skelfix inspect` and the accuracy tables print.
    pub jerk_median_m_per_frame3: Option<f64>,
    pub jerk_p95_m_per_frame3: Option<f64>,
    /// Median frame interval of the refined recording (seconds) used for the per-frame values.
    pub median_frame_interval_s: Option<f64>,
    /// Mean over bones (and recordings) of the bone-length coefficient of variation of the
    /// refined recording (standard deviation / mean, dimensionless). `None` without bones.
    pub bone_length_cv: Option<f64>,
    /// Still windows found on the raw input: one per joint and start frame whose window of
    /// [`STILL_WINDOW_S`] (scaled to the raw rate, at least 4 frames) has every raw position
    /// within [`STILL_RADIUS_M`] of its mean and at least 2 refined frames in its time span.
    /// Windows overlap (every start frame counts), so long still stretches weigh more.
    pub still_windows: usize,
    /// Frames per still window on the raw clock.
    pub still_window_frames: usize,
    /// Mean over still windows of max(0, refined RMS - raw RMS), millimetres; RMS is the
    /// root-mean-square distance of the joint's positions from their own window mean. `None`
    /// when there is no still window.
    pub still_added_motion_mm: Option<f64>,
    /// Mean over still windows of the refined RMS, millimetres.
    pub still_refined_rms_mm: Option<f64>,
    /// Mean over still windows of the raw RMS, millimetres.
    pub still_raw_rms_mm: Option<f64>,
}

/// Pools the measures of several (raw, refined) pairs, e.g. a dataset split.
#[derive(Clone, Debug, Default)]
pub struct NaturalnessAccumulator {
    jerk: Vec<f64>,
    dts: Vec<f64>,
    frames: usize,
    cv_sum: f64,
    cv_n: usize,
    still_n: usize,
    still_frames: usize,
    added_sum: f64,
    refined_sum: f64,
    raw_sum: f64,
}

/// Third-derivative norm from 4 samples at increasing times (m/s^3): 6 times the third divided
/// difference. `None` if two times coincide or go backwards.
fn jerk_of(t: [f64; 4], p: [Vec3; 4]) -> Option<f64> {
    if !(t[0] < t[1] && t[1] < t[2] && t[2] < t[3]) {
        return None;
    }
    let d1 = |a: usize| (p[a + 1] - p[a]) * (1.0 / (t[a + 1] - t[a]));
    let (a, b, c) = (d1(0), d1(1), d1(2));
    let d2a = (b - a) * (1.0 / (t[2] - t[0]));
    let d2b = (c - b) * (1.0 / (t[3] - t[1]));
    let d3 = (d2b - d2a) * (1.0 / (t[3] - t[0]));
    Some((d3 * 6.0).norm())
}

/// Jerk norms per joint and 4-frame window, m/s^3, in the order of
/// [`super::jerk_norms_per_frame3`] (joints outer, windows inner).
pub fn jerk_norms_m_per_s3(seq: &Sequence) -> Vec<f64> {
    let mut out = Vec::new();
    for j in seq.joints.iter() {
        for w in seq.frames.windows(4) {
            if let (Some(a), Some(b), Some(c), Some(d)) =
                (w[0].get(j), w[1].get(j), w[2].get(j), w[3].get(j))
            {
                let t = [w[0].time, w[1].time, w[2].time, w[3].time];
                if let Some(v) = jerk_of(t, [a, b, c, d]) {
                    out.push(v);
                }
            }
        }
    }
    out
}

/// Frames per still window at the raw sequence's median interval: [`STILL_WINDOW_S`] of frames,
/// rounded, at least 4 (15 at 30 Hz, 8 at 16.7 Hz or 15 Hz).
pub fn still_window_frames(raw: &Sequence) -> usize {
    match raw.median_frame_time().filter(|dt| *dt > 0.0) {
        Some(dt) => ((STILL_WINDOW_S / dt).round() as usize).max(4),
        None => 15,
    }
}

/// RMS distance of points from their mean (m), and the largest distance from it (m).
fn spread(points: &[Vec3]) -> (f64, f64) {
    let (mean_square, max) = mean_square_and_max(points);
    (mean_square.sqrt(), max)
}

/// Mean square distance of points from their mean (m²), and the largest distance (m).
fn mean_square_and_max(points: &[Vec3]) -> (f64, f64) {
    let n = points.len() as f64;
    let mean = points.iter().fold(Vec3::ZERO, |a, p| a + *p) * (1.0 / n);
    let (mut sq, mut max) = (0.0, 0.0f64);
    for p in points {
        let d = (*p - mean).norm();
        sq += d * d;
        max = max.max(d);
    }
    (sq / n, max)
}

/// One still window of a joint ([`for_each_still_window`]).
pub struct StillWindow<'a> {
    /// Times of its first and last frame (s).
    pub t0: f64,
    pub t1: f64,
    /// The joint's positions in its frames, in order (m).
    pub points: &'a [Vec3],
    /// Their mean square distance from their mean (m²).
    pub mean_square: f64,
}

/// Calls `f` with each still window of joint `j` in `raw`: [`still_window_frames`] frames that
/// all have the joint, spanning at most 1.5 times the nominal time (a window across a long gap,
/// tracking lost or frames dropped, is not "still for 0.5 s"), every position within
/// [`STILL_RADIUS_M`] of their mean. Windows overlap: every start frame counts. `buf` holds the
/// points between calls.
pub fn for_each_still_window(
    raw: &Sequence,
    j: JointId,
    buf: &mut Vec<Vec3>,
    mut f: impl FnMut(StillWindow<'_>),
) {
    let w = still_window_frames(raw);
    let max_span = raw
        .median_frame_time()
        .map_or(f64::INFINITY, |dt| 1.5 * dt * (w - 1) as f64);
    for win in raw.frames.windows(w) {
        let (t0, t1) = (win[0].time, win[w - 1].time);
        if (t1 - t0).is_nan() || t1 - t0 > max_span {
            continue;
        }
        buf.clear();
        buf.extend(win.iter().filter_map(|f| f.get(j)));
        if buf.len() < w {
            continue;
        }
        let (mean_square, max) = mean_square_and_max(buf);
        if max > STILL_RADIUS_M {
            continue;
        }
        f(StillWindow {
            t0,
            t1,
            points: buf,
            mean_square,
        });
    }
}

impl NaturalnessAccumulator {
    /// Adds one recording: `refined` is the output of a method run on `raw` (any clock).
    pub fn add(&mut self, raw: &Sequence, refined: &Sequence) {
        self.jerk.extend(jerk_norms_m_per_s3(refined));
        self.dts
            .extend(refined.frames.windows(2).map(|w| w[1].time - w[0].time));
        self.frames += refined.len();
        let bones = bone_stats(refined);
        for b in &bones {
            self.cv_sum += b.cv;
            self.cv_n += 1;
        }
        self.add_still(raw, refined);
    }

    fn add_still(&mut self, raw: &Sequence, refined: &Sequence) {
        self.still_frames = still_window_frames(raw);
        let times: Vec<f64> = refined.frames.iter().map(|f| f.time).collect();
        let mut raw_pts = Vec::with_capacity(self.still_frames);
        let mut ref_pts = Vec::new();
        for j in raw.joints.intersect(refined.joints).iter() {
            for_each_still_window(raw, j, &mut raw_pts, |win| {
                // The refined frames whose times fall in the window's span (1 ns slack for
                // times carried through arithmetic).
                let lo = times.partition_point(|t| *t < win.t0 - 1e-9);
                let hi = times.partition_point(|t| *t <= win.t1 + 1e-9);
                ref_pts.clear();
                ref_pts.extend(refined.frames[lo..hi].iter().filter_map(|f| f.get(j)));
                if ref_pts.len() < 2 {
                    return;
                }
                let (ref_rms, _) = spread(&ref_pts);
                let raw_rms = win.mean_square.sqrt();
                self.still_n += 1;
                self.added_sum += (ref_rms - raw_rms).max(0.0);
                self.refined_sum += ref_rms;
                self.raw_sum += raw_rms;
            });
        }
    }

    pub fn finish(&self) -> Naturalness {
        let mut jerk = self.jerk.clone();
        let med = crate::math::median(&mut jerk);
        let p95 = crate::math::percentile(&mut jerk, 95.0);
        let mut dts: Vec<f64> = self.dts.iter().copied().filter(|d| *d > 0.0).collect();
        let dt = crate::math::median(&mut dts);
        let per_frame = |v: Option<f64>| v.zip(dt).map(|(v, dt)| v * dt.powi(3));
        let mm = |s: f64| (self.still_n > 0).then(|| 1000.0 * s / self.still_n as f64);
        Naturalness {
            frames: self.frames,
            jerk_median_m_per_s3: med,
            jerk_p95_m_per_s3: p95,
            jerk_median_m_per_frame3: per_frame(med),
            jerk_p95_m_per_frame3: per_frame(p95),
            median_frame_interval_s: dt,
            bone_length_cv: (self.cv_n > 0).then(|| self.cv_sum / self.cv_n as f64),
            still_windows: self.still_n,
            still_window_frames: self.still_frames,
            still_added_motion_mm: mm(self.added_sum),
            still_refined_rms_mm: mm(self.refined_sum),
            still_raw_rms_mm: mm(self.raw_sum),
        }
    }
}

/// The measures of `refined` (a method's output, on any clock) against the `raw` input it came
/// from. Still windows are found on `raw` and looked up in `refined` by time.
pub fn naturalness(raw: &Sequence, refined: &Sequence) -> Naturalness {
    let mut acc = NaturalnessAccumulator::default();
    acc.add(raw, refined);
    acc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::jerk_norms_per_frame3;
    use crate::rng::Rng;
    use crate::skeleton::{Frame, JointId, JointMask, SourceInfo, TrackingState};

    /// Two joints 0.3 m apart following `f(t)`, at the given frame times (s).
    fn track(times: &[f64], f: impl Fn(f64) -> Vec3) -> Sequence {
        let mut s = Sequence::new(
            JointMask::of(&[JointId::SpineBase, JointId::SpineMid]),
            SourceInfo::default(),
        );
        for &t in times {
            let mut fr = Frame::at(t);
            fr.set(JointId::SpineBase, f(t), TrackingState::Tracked);
            fr.set(
                JointId::SpineMid,
                f(t) + Vec3::new(0.0, 0.3, 0.0),
                TrackingState::Tracked,
            );
            s.frames.push(fr);
        }
        s
    }

    fn regular(n: usize, rate: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 / rate).collect()
    }

    #[test]
    fn equal_spacing_matches_the_per_frame_jerk() {
        let dt: f64 = 1.0 / 30.0;
        let s = track(&regular(40, 30.0), |t| {
            Vec3::new((3.0 * t).sin(), 0.2 * t * t, (5.0 * t).cos())
        });
        let a = jerk_norms_m_per_s3(&s);
        let b = jerk_norms_per_frame3(&s);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y / dt.powi(3)).abs() <= 1e-6 * x.abs().max(1.0),
                "{x} {y}"
            );
        }
        let n = naturalness(&s, &s);
        let ins = crate::metrics::inspect(&s);
        let (m, i) = (
            n.jerk_median_m_per_frame3.unwrap(),
            ins.median_jerk_m_per_frame3,
        );
        assert!((m - i.unwrap()).abs() < 1e-12, "{m} vs {i:?}");
    }

    /// x = t^3 has third derivative 6 m/s^3 everywhere; divided differences are exact for a
    /// cubic whatever the spacing (16.7 Hz with dropped frames here).
    #[test]
    fn unequal_spacing_jerk_of_a_cubic_is_six() {
        let mut times = Vec::new();
        let mut t = 0.0;
        for i in 0..60 {
            t += if i % 7 == 3 { 0.12 } else { 0.06 } + 0.001 * (i % 3) as f64;
            times.push(t);
        }
        let s = track(&times, |t| Vec3::new(t * t * t, 0.0, 0.0));
        let j = jerk_norms_m_per_s3(&s);
        assert_eq!(j.len(), 2 * 57);
        for v in j {
            assert!((v - 6.0).abs() < 1e-6, "{v}");
        }
        let n = naturalness(&s, &s);
        assert!((n.jerk_median_m_per_s3.unwrap() - 6.0).abs() < 1e-6);
        assert!((n.jerk_p95_m_per_s3.unwrap() - 6.0).abs() < 1e-6);
    }

    #[test]
    fn constant_input_adds_no_motion() {
        let s = track(&regular(90, 30.0), |_| Vec3::new(0.1, 0.2, 2.5));
        let n = naturalness(&s, &s);
        assert_eq!(n.still_window_frames, 15);
        assert_eq!(n.still_windows, 2 * (90 - 14));
        // Zero up to the rounding of the window mean (m -> mm).
        assert!(n.still_added_motion_mm.unwrap() < 1e-9);
        assert!(n.still_raw_rms_mm.unwrap() < 1e-9);
        assert!(n.bone_length_cv.unwrap() < 1e-12);
        assert!(n.jerk_median_m_per_s3.unwrap() < 1e-9);
    }

    /// A still raw joint (sub-millimetre noise) whose "refined" output shakes by 5 mm: the
    /// added motion is about the shake's RMS; the other way round adds nothing.
    #[test]
    fn jitter_on_a_still_joint_is_added_motion() {
        let times = regular(120, 30.0);
        let mut rng = Rng::new(4);
        let noise: Vec<f64> = (0..times.len()).map(|_| rng.normal()).collect();
        let raw = track(&times, |_| Vec3::new(0.0, 0.0, 2.0));
        let mut shaky = raw.clone();
        for (f, e) in shaky.frames.iter_mut().zip(&noise) {
            let p = f.position(JointId::SpineBase) + Vec3::new(0.005 * e, 0.0, 0.0);
            f.set(JointId::SpineBase, p, TrackingState::Tracked);
        }
        let n = naturalness(&raw, &shaky);
        let added = n.still_added_motion_mm.unwrap();
        // Half the windows (SpineMid) add nothing; SpineBase adds about 5 mm RMS.
        assert!((1.5..3.5).contains(&added), "{added} mm");
        assert!(n.still_refined_rms_mm.unwrap() > n.still_raw_rms_mm.unwrap());
        // Stillness is decided on the raw side only: the shaky joint still counts.
        assert_eq!(n.still_windows, 2 * (120 - 14));
    }

    /// Still windows are looked up by time: a 30 Hz refined output of a 15 Hz raw input.
    #[test]
    fn still_windows_are_matched_by_time_across_rates() {
        let raw = track(&regular(60, 15.0), |_| Vec3::new(0.0, 1.0, 2.0));
        let refined = track(&regular(120, 30.0), |t| {
            Vec3::new(0.0, 1.0, 2.0) + Vec3::new(0.004 * (40.0 * t).sin(), 0.0, 0.0)
        });
        let n = naturalness(&raw, &refined);
        assert_eq!(n.still_window_frames, 8);
        assert_eq!(n.still_windows, 2 * (60 - 7));
        let added = n.still_added_motion_mm.unwrap();
        assert!((2.0..3.5).contains(&added), "about 4/sqrt(2) mm: {added}");
        let dt = n.median_frame_interval_s.unwrap();
        assert!((dt - 1.0 / 30.0).abs() < 1e-9);
    }

    #[test]
    fn moving_joints_have_no_still_windows() {
        let s = track(&regular(60, 30.0), |t| Vec3::new(0.5 * t, 0.0, 2.0));
        let n = naturalness(&s, &s);
        assert_eq!(n.still_windows, 0);
        assert_eq!(n.still_added_motion_mm, None);
    }
}
