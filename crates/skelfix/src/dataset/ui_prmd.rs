//! Building the paired dataset from UI-PRMD (`skelfix dataset ui-prmd`).
//!
//! Per recording (one subject doing one exercise, ten repetitions):
//! 1. Kinect: forward kinematics to camera space. Vicon: marker gaps filled from rigid clusters
//!    (shapes taken from any repetition of the recording), then joint centres.
//! 2. Time: per repetition, `t_vicon = a t_kinect + b` by grid + pattern search on features that
//!    no rigid transform changes (distances between joints, mean removed). Tried for the
//!    recording as recorded and mirrored (x negated, left/right swapped): SOURCE.md reports one
//!    mirrored Kinect recording (m03 s01); the better hypothesis wins and is reported.
//! 3. Space: one rigid transform per recording, Vicon -> Kinect camera space (trimmed Horn fit
//!    over every paired joint of every repetition; SOURCE.md: one per recording is as good as
//!    one per repetition, one per subject is not).
//! 4. Refinement: each repetition's (a, b) re-searched on the 3-D error after the transform, then
//!    the transform refitted (twice).
//! 5. Mocap joints sampled at the mapped Kinect times with anti-aliasing (100 Hz -> 30 Hz),
//!    trimmed to the overlap, put in Kinect space.
//! 6. Each repetition is kept, or excluded with a reason (no Vicon file, unreadable file, too
//!    little overlap, mean error above the threshold); kept ones may carry flags (mirrored and
//!    corrected, duration mismatch, turned to the camera, marker gaps filled).
//! 7. Optionally, per-joint offsets (mocap joint definition -> Kinect's, in a body frame) learned
//!    on the training subjects only and applied to every mocap pose.

use super::store::{self, Header, RepInfo, Split};
use crate::io::ui_prmd::{self as fmt, ViconMarkers};
use crate::math::{Mat3, Vec3};
use crate::skeleton::resample::interpolate_joint;
use crate::skeleton::time_align::refine_time_map;
use crate::skeleton::{
    fit_rigid_trimmed, sample_at, search_time_map, JointId, ResampleOptions, RigidTransform,
    Sequence, TimeMap, TimeSearch, PAPER_JOINTS,
};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Builder configuration. Defaults are the documented ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct UiPrmdConfig {
    /// Subjects (1-10) in each split. Default: 1-6 train, 7 validation, 8-10 test.
    pub train_subjects: Vec<u32>,
    pub valid_subjects: Vec<u32>,
    pub test_subjects: Vec<u32>,
    /// A repetition whose raw Kinect APE after alignment exceeds this (m) is excluded. 0.10.
    pub max_rep_error_m: f64,
    /// Least share of a repetition's Kinect frames that must overlap the Vicon take. 0.6.
    pub min_overlap: f64,
    /// Vicon/Kinect duration ratios outside this range are flagged. (0.7, 1.4).
    pub duration_ratio_range: (f64, f64),
    /// Learn per-joint offsets on the training subjects and apply them to the mocap. false.
    pub joint_offsets: bool,
    pub time_search: TimeSearch,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    /// Only these exercises (empty = all); for quick runs and tests.
    pub exercises: Vec<u32>,
}

impl Default for UiPrmdConfig {
    fn default() -> Self {
        UiPrmdConfig {
            train_subjects: (1..=6).collect(),
            valid_subjects: vec![7],
            test_subjects: vec![8, 9, 10],
            max_rep_error_m: 0.10,
            min_overlap: 0.6,
            duration_ratio_range: (0.7, 1.4),
            joint_offsets: false,
            time_search: TimeSearch::default(),
            threads: 0,
            exercises: Vec::new(),
        }
    }
}

impl UiPrmdConfig {
    /// Checks ranges and that no subject sits in two splits.
    pub fn validate(&self) -> Result<()> {
        let mut seen = BTreeMap::new();
        for (split, subjects) in [
            ("train", &self.train_subjects),
            ("valid", &self.valid_subjects),
            ("test", &self.test_subjects),
        ] {
            for s in subjects {
                if let Some(other) = seen.insert(*s, split) {
                    return Err(Error::config(
                        "split",
                        format!("subject {s}"),
                        format!("is in both {other} and {split}"),
                    ));
                }
            }
        }
        if self.train_subjects.is_empty() {
            return Err(Error::config(
                "train_subjects",
                "[]",
                "needs at least one subject",
            ));
        }
        if self.max_rep_error_m.is_nan() || self.max_rep_error_m <= 0.0 {
            return Err(Error::config(
                "max_rep_error_m",
                self.max_rep_error_m,
                "must be > 0 m",
            ));
        }
        if !(0.0..=1.0).contains(&self.min_overlap) {
            return Err(Error::config(
                "min_overlap",
                self.min_overlap,
                "must be in [0, 1]",
            ));
        }
        Ok(())
    }
    fn split_of(&self, subject: u32) -> Option<Split> {
        if self.train_subjects.contains(&subject) {
            Some(Split::Train)
        } else if self.valid_subjects.contains(&subject) {
            Some(Split::Valid)
        } else if self.test_subjects.contains(&subject) {
            Some(Split::Test)
        } else {
            None
        }
    }
}

/// A repetition left out, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excluded {
    pub rep: String,
    pub reason: String,
}

/// A kept repetition's note (a defect that was handled).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flag {
    pub rep: String,
    pub flag: String,
}

/// One recording's alignment, for the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingAlignment {
    pub recording: String,
    pub mirrored: bool,
    pub rotation_deg: f64,
    pub translation_m: [f64; 3],
    pub reps_kept: usize,
    pub median_time_scale: f64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SplitSummary {
    pub subjects: Vec<u32>,
    pub reps: usize,
    pub frames: usize,
    pub raw_kinect_ape_m: f64,
}

/// `OUT/report.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BuildReport {
    pub source_dir: String,
    /// Repetition ids found on either side.
    pub reps_total: usize,
    pub reps_with_both_sides: usize,
    pub reps_paired: usize,
    pub excluded: Vec<Excluded>,
    pub flags: Vec<Flag>,
    pub splits: BTreeMap<String, SplitSummary>,
    /// Mean Euclidean error of the aligned raw Kinect over the 16 paper joints, kept reps (m).
    pub raw_kinect_ape_m: f64,
    pub raw_kinect_median_error_m: f64,
    /// Share of joint-frames more than 10 cm off.
    pub share_joint_frames_over_10cm: f64,
    pub raw_kinect_ape_per_joint_m: BTreeMap<String, f64>,
    pub raw_kinect_ape_per_exercise_m: BTreeMap<String, f64>,
    /// Offsets (m, body frame: x left, y up, z forward) added to mocap joints, when learned.
    pub joint_offsets_m: Option<BTreeMap<String, [f64; 3]>>,
    pub recordings: Vec<RecordingAlignment>,
    pub fingerprint: String,
    pub config: UiPrmdConfig,
}

struct KeptRep {
    info: RepInfo,
    kinect: Sequence,
    mocap: Sequence,
}

struct RecordingOutcome {
    kept: Vec<KeptRep>,
    excluded: Vec<Excluded>,
    flags: Vec<Flag>,
    alignment: Option<RecordingAlignment>,
}

fn rep_name(m: u32, s: u32, e: u32) -> String {
    format!("m{m:02}_s{s:02}_e{e:02}")
}

fn kinect_paths(dir: &Path, id: &str) -> (PathBuf, PathBuf) {
    (
        dir.join("kinect/positions")
            .join(format!("{id}_positions.txt.gz")),
        dir.join("kinect/angles")
            .join(format!("{id}_angles.txt.gz")),
    )
}

fn vicon_path(dir: &Path, id: &str) -> PathBuf {
    dir.join("vicon/positions")
        .join(format!("{id}_positions.txt.gz"))
}

/// Rep ids present in a folder (`kinect/positions` and `vicon/positions`).
fn scan(dir: &Path, sub: &str) -> Result<Vec<(u32, u32, u32)>> {
    let d = dir.join(sub);
    let rd = std::fs::read_dir(&d).map_err(|e| Error::io(&d, e))?;
    let mut ids: Vec<_> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| fmt::parse_rep_id(&e.path()))
        .collect();
    ids.sort();
    ids.dedup();
    Ok(ids)
}

/// Rigid-invariant features: distances between joint pairs (Sec. "time" above).
const FEATURE_PAIRS: [(JointId, JointId); 10] = {
    use JointId::*;
    [
        (SpineBase, WristLeft),
        (SpineBase, WristRight),
        (SpineBase, AnkleLeft),
        (SpineBase, AnkleRight),
        (SpineShoulder, KneeLeft),
        (SpineShoulder, KneeRight),
        (WristLeft, WristRight),
        (AnkleLeft, AnkleRight),
        (WristLeft, AnkleLeft),
        (WristRight, AnkleRight),
    ]
};

fn features(f: &crate::Frame) -> Option<[f64; 10]> {
    let mut out = [0.0; 10];
    for (k, (a, b)) in FEATURE_PAIRS.iter().enumerate() {
        out[k] = (f.get(*a)? - f.get(*b)?).norm();
    }
    Some(out)
}

/// Cost of a time map on features: mean squared difference after removing each side's mean.
fn feature_cost(
    kf: &[[f64; 10]],
    kt: &[f64],
    vf: &[Option<[f64; 10]>],
    a: f64,
    b: f64,
    min_overlap: f64,
) -> f64 {
    let n = kf.len();
    let mut pairs: Vec<(usize, [f64; 10])> = Vec::with_capacity(n);
    for (i, &t) in kt.iter().enumerate().take(n) {
        let tv = (a * t + b) * fmt::VICON_RATE;
        if tv < 0.0 {
            continue;
        }
        let lo = tv.floor() as usize;
        if lo + 1 >= vf.len() {
            continue;
        }
        let (Some(x0), Some(x1)) = (vf[lo], vf[lo + 1]) else {
            continue;
        };
        let w = tv - lo as f64;
        let mut v = [0.0; 10];
        for k in 0..10 {
            v[k] = x0[k] + (x1[k] - x0[k]) * w;
        }
        pairs.push((i, v));
    }
    if (pairs.len() as f64) < min_overlap * n as f64 || pairs.len() < 5 {
        return f64::INFINITY;
    }
    let m = pairs.len() as f64;
    let mut mk = [0.0; 10];
    let mut mv = [0.0; 10];
    for (i, v) in &pairs {
        for k in 0..10 {
            mk[k] += kf[*i][k] / m;
            mv[k] += v[k] / m;
        }
    }
    let mut c = 0.0;
    for (i, v) in &pairs {
        for k in 0..10 {
            c += ((kf[*i][k] - mk[k]) - (v[k] - mv[k])).powi(2);
        }
    }
    c / m
}

/// Mean 3-D distance over paper joints after the map and the transform (vicon -> kinect).
fn spatial_cost(
    k: &Sequence,
    v: &Sequence,
    t: &RigidTransform,
    map: TimeMap,
    min_overlap: f64,
) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    let mut frames = 0usize;
    for f in &k.frames {
        let tv = map.apply(f.time);
        let mut any = false;
        for j in PAPER_JOINTS {
            if let (Some(pk), Some(pv)) = (f.get(j), interpolate_joint(v, j, tv, 0.1)) {
                sum += (t.apply(pv) - pk).norm();
                count += 1;
                any = true;
            }
        }
        frames += any as usize;
    }
    if (frames as f64) < min_overlap * k.len() as f64 || count == 0 {
        f64::INFINITY
    } else {
        sum / count as f64
    }
}

fn fit_recording(reps: &[(&Sequence, &Sequence, TimeMap)]) -> Result<RigidTransform> {
    let mut src = Vec::new();
    let mut dst = Vec::new();
    for (k, v, map) in reps {
        for f in &k.frames {
            let tv = map.apply(f.time);
            for j in k.joints.iter() {
                if let (Some(pk), Some(pv)) = (f.get(j), interpolate_joint(v, j, tv, 0.1)) {
                    src.push(pv);
                    dst.push(pk);
                }
            }
        }
    }
    fit_rigid_trimmed(&src, &dst, 0.9, false)
}

/// Aligns one hypothesis (as recorded, or mirrored) of a recording; returns the refined maps,
/// the transform and the median spatial cost.
fn align_hypothesis(
    kinect: &[Sequence],
    vicon: &[Sequence],
    cfg: &UiPrmdConfig,
) -> Option<(Vec<Option<TimeMap>>, RigidTransform, f64)> {
    let mut maps: Vec<Option<TimeMap>> = kinect
        .iter()
        .zip(vicon)
        .map(|(k, v)| {
            let kf: Option<Vec<[f64; 10]>> = k.frames.iter().map(features).collect();
            let kf = kf?;
            let kt: Vec<f64> = k.frames.iter().map(|f| f.time).collect();
            let vf: Vec<Option<[f64; 10]>> = v.frames.iter().map(features).collect();
            let m = search_time_map(
                |a, b| feature_cost(&kf, &kt, &vf, a, b, cfg.min_overlap),
                &cfg.time_search,
            );
            m.cost.is_finite().then_some(m)
        })
        .collect();
    let mut transform = RigidTransform::default();
    for _round in 0..3 {
        let usable: Vec<(&Sequence, &Sequence, TimeMap)> = maps
            .iter()
            .zip(kinect.iter().zip(vicon))
            .filter_map(|(m, (k, v))| m.map(|m| (k, v, m)))
            .collect();
        if usable.is_empty() {
            return None;
        }
        transform = fit_recording(&usable).ok()?;
        for (m, (k, v)) in maps.iter_mut().zip(kinect.iter().zip(vicon)) {
            if let Some(cur) = *m {
                let start = TimeMap {
                    cost: spatial_cost(k, v, &transform, cur, cfg.min_overlap),
                    ..cur
                };
                if start.cost.is_finite() {
                    *m = Some(refine_time_map(
                        |a, b| {
                            spatial_cost(
                                k,
                                v,
                                &transform,
                                TimeMap { a, b, cost: 0.0 },
                                cfg.min_overlap,
                            )
                        },
                        start,
                        0.02,
                        0.1,
                        &cfg.time_search,
                    ));
                }
            }
        }
    }
    let mut costs: Vec<f64> = maps
        .iter()
        .flatten()
        .map(|m| m.cost)
        .filter(|c| c.is_finite())
        .collect();
    let med = crate::math::median(&mut costs)?;
    Some((maps, transform, med))
}

fn process_recording(
    dir: &Path,
    m: u32,
    s: u32,
    reps: &[u32],
    cfg: &UiPrmdConfig,
) -> RecordingOutcome {
    let recording = format!("m{m:02}_s{s:02}");
    let mut out = RecordingOutcome {
        kept: Vec::new(),
        excluded: Vec::new(),
        flags: Vec::new(),
        alignment: None,
    };
    let Some(split) = cfg.split_of(s) else {
        for e in reps {
            out.excluded.push(Excluded {
                rep: rep_name(m, s, *e),
                reason: format!("subject {s} is in no split"),
            });
        }
        return out;
    };
    // Load both sides.
    let mut loaded: Vec<(u32, Sequence, ViconMarkers)> = Vec::new();
    for &e in reps {
        let id = rep_name(m, s, e);
        let (kp, ka) = kinect_paths(dir, &id);
        let vp = vicon_path(dir, &id);
        if !kp.exists() {
            out.excluded.push(Excluded {
                rep: id,
                reason: "no Kinect file".into(),
            });
            continue;
        }
        if !vp.exists() {
            out.excluded.push(Excluded {
                rep: id,
                reason: "no Vicon file (UI-PRMD lacks this repetition's mocap)".into(),
            });
            continue;
        }
        let k = match fmt::read_kinect(&kp, &ka) {
            Ok(k) => k,
            Err(err) => {
                out.excluded.push(Excluded {
                    rep: id,
                    reason: format!("unreadable Kinect file: {err}"),
                });
                continue;
            }
        };
        match ViconMarkers::read(&vp) {
            Ok(v) => loaded.push((e, k, v)),
            Err(err) => out.excluded.push(Excluded {
                rep: id,
                reason: format!("unreadable Vicon file: {err}"),
            }),
        }
    }
    if loaded.is_empty() {
        return out;
    }
    // Gap filling with cluster shapes from the whole recording.
    let template = ViconMarkers {
        frames: loaded
            .iter()
            .flat_map(|(_, _, v)| v.frames.iter().copied())
            .collect(),
    };
    let mut vicon = Vec::new();
    for (e, _, markers) in loaded.iter_mut() {
        let missing_before: f64 = markers.missing_share().iter().sum();
        let mut filled = markers.fill_cluster_gaps(&template);
        // A marker lost in every repetition (LASI in m08 s10) has no shape in this recording:
        // borrow one from the same subject's other exercises (same session, same placement).
        let mut other = 1..=10u32;
        while markers.missing_share().iter().any(|&share| share > 0.0) {
            let Some(m2) = other.next() else { break };
            if m2 == m {
                continue;
            }
            if let Ok(t) = ViconMarkers::read(&vicon_path(dir, &rep_name(m2, s, 1))) {
                filled += markers.fill_cluster_gaps(&t);
            }
        }
        if filled > 0 {
            out.flags.push(Flag {
                rep: rep_name(m, s, *e),
                flag: format!("{filled} missing marker-frames filled from rigid clusters ({:.1}% of markers were missing)", 100.0 * missing_before / 39.0),
            });
        }
        vicon.push(fmt::vicon_joint_centres(markers));
    }
    let kinect: Vec<Sequence> = loaded.iter().map(|(_, k, _)| k.clone()).collect();
    let mirrored: Vec<Sequence> = kinect
        .iter()
        .map(|k| {
            let mut k = k.clone();
            k.mirror_x();
            k
        })
        .collect();
    let plain = align_hypothesis(&kinect, &vicon, cfg);
    let mirror = align_hypothesis(&mirrored, &vicon, cfg);
    let (is_mirrored, (maps, transform, _)) = match (plain, mirror) {
        (Some(p), Some(q)) if q.2 < 0.7 * p.2 => (true, q),
        (Some(p), _) => (false, p),
        (None, Some(q)) => (true, q),
        (None, None) => {
            for (e, _, _) in &loaded {
                out.excluded.push(Excluded {
                    rep: rep_name(m, s, *e),
                    reason: "time alignment failed: no usable overlap with the Vicon take".into(),
                });
            }
            return out;
        }
    };
    let kinect = if is_mirrored { mirrored } else { kinect };
    let mut scales = Vec::new();
    for (((e, _, _), k), (v, map)) in loaded.iter().zip(&kinect).zip(vicon.iter().zip(&maps)) {
        let id = rep_name(m, s, *e);
        let Some(map) = *map else {
            out.excluded.push(Excluded {
                rep: id,
                reason: format!(
                    "too little overlap with the Vicon take (< {:.0}% of Kinect frames)",
                    100.0 * cfg.min_overlap
                ),
            });
            continue;
        };
        match pair_rep(k, v, &transform, map) {
            Ok((kin, moc)) => {
                let ape = ape_paper(&kin, &moc);
                let ratio = v.duration() / k.duration().max(1e-9);
                if ape.is_nan() || ape > cfg.max_rep_error_m {
                    out.excluded.push(Excluded {
                        rep: id,
                        reason: format!(
                            "raw Kinect error {:.1} mm after alignment exceeds {:.0} mm",
                            ape * 1000.0,
                            cfg.max_rep_error_m * 1000.0
                        ),
                    });
                    continue;
                }
                if ratio < cfg.duration_ratio_range.0 || ratio > cfg.duration_ratio_range.1 {
                    out.flags.push(Flag {
                        rep: id.clone(),
                        flag: format!("Vicon/Kinect duration ratio {ratio:.2} (segmentation mismatch): trimmed to the overlap, {} frames kept of {}", kin.len(), k.len()),
                    });
                }
                if is_mirrored {
                    out.flags.push(Flag {
                        rep: id.clone(),
                        flag: "Kinect recording is mirrored: x negated and left/right swapped"
                            .into(),
                    });
                }
                if m == 3 {
                    out.flags.push(Flag {
                        rep: id.clone(),
                        flag: "inline lunge: subject turned 45-65 degrees to the camera (kept, reported per exercise)".into(),
                    });
                }
                scales.push(map.a);
                out.kept.push(KeptRep {
                    info: RepInfo {
                        id,
                        exercise: m,
                        subject: s,
                        repetition: *e,
                        split,
                        n_frames: kin.len(),
                        time_scale: map.a,
                        time_offset_s: map.b,
                        kinect_ape_m: ape,
                    },
                    kinect: kin,
                    mocap: moc,
                });
            }
            Err(err) => out.excluded.push(Excluded {
                rep: id,
                reason: err.to_string(),
            }),
        }
    }
    out.alignment = Some(RecordingAlignment {
        recording,
        mirrored: is_mirrored,
        rotation_deg: transform.rotation.angle_deg(),
        translation_m: transform.translation.to_array(),
        reps_kept: out.kept.len(),
        median_time_scale: crate::math::median(&mut scales).unwrap_or(f64::NAN),
    });
    out
}

/// Mocap sampled at the mapped Kinect times (anti-aliased), in Kinect space, both trimmed to
/// the frames where the Vicon take covers the Kinect time.
fn pair_rep(
    k: &Sequence,
    v: &Sequence,
    t: &RigidTransform,
    map: TimeMap,
) -> Result<(Sequence, Sequence)> {
    let (v0, v1) = match (v.frames.first(), v.frames.last()) {
        (Some(a), Some(b)) => (a.time, b.time),
        _ => return Err(Error::Data("empty Vicon take".into())),
    };
    let keep: Vec<usize> = (0..k.len())
        .filter(|&i| {
            let tv = map.apply(k.frames[i].time);
            tv >= v0 && tv <= v1
        })
        .collect();
    if keep.len() < 10 {
        return Err(Error::Data(format!(
            "only {} Kinect frames overlap the Vicon take",
            keep.len()
        )));
    }
    let times: Vec<f64> = keep.iter().map(|&i| map.apply(k.frames[i].time)).collect();
    let opts = ResampleOptions {
        rate: fmt::KINECT_RATE / map.a,
        max_gap: 0.1,
        anti_alias: true,
    };
    let mut moc = sample_at(v, &times, &opts)?;
    moc.map_positions(|p| t.apply(p));
    let mut kin = Sequence::new(k.joints, k.source.clone());
    for (slot, &i) in keep.iter().enumerate() {
        kin.frames.push(k.frames[i]);
        moc.frames[slot].time = k.frames[i].time;
    }
    moc.joints = k.joints;
    moc.source.format = "ui-prmd-vicon".into();
    Ok((kin, moc))
}

/// Mean Euclidean error over the paper joints where both sides have a position (m).
pub fn ape_paper(a: &Sequence, b: &Sequence) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (fa, fb) in a.frames.iter().zip(&b.frames) {
        for j in PAPER_JOINTS {
            if let (Some(p), Some(q)) = (fa.get(j), fb.get(j)) {
                sum += (p - q).norm();
                n += 1;
            }
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// Body frame of a mocap pose: columns x = left, y = up, z = forward.
fn body_frame(f: &crate::Frame) -> Option<Mat3> {
    use JointId::*;
    let up = (f.get(SpineShoulder)? - f.get(SpineBase)?).normalized();
    let lr = f.get(HipLeft)? - f.get(HipRight)?;
    let left = (lr - up * lr.dot(up)).normalized();
    let fwd = left.cross(up);
    Some(Mat3([
        [left.x, up.x, fwd.x],
        [left.y, up.y, fwd.y],
        [left.z, up.z, fwd.z],
    ]))
}

fn learn_offsets(reps: &[KeptRep]) -> BTreeMap<JointId, Vec3> {
    let mut sums: BTreeMap<JointId, (Vec3, usize)> = BTreeMap::new();
    for r in reps.iter().filter(|r| r.info.split == Split::Train) {
        for (fk, fm) in r.kinect.frames.iter().zip(&r.mocap.frames) {
            let Some(rot) = body_frame(fm) else { continue };
            let rt = rot.transpose();
            for j in r.kinect.joints.iter() {
                if let (Some(pk), Some(pm)) = (fk.get(j), fm.get(j)) {
                    let e = sums.entry(j).or_insert((Vec3::ZERO, 0));
                    e.0 += rt.mul_vec(pk - pm);
                    e.1 += 1;
                }
            }
        }
    }
    sums.into_iter()
        .map(|(j, (s, n))| (j, s * (1.0 / n.max(1) as f64)))
        .collect()
}

fn apply_offsets(reps: &mut [KeptRep], offsets: &BTreeMap<JointId, Vec3>) {
    for r in reps {
        for fm in &mut r.mocap.frames {
            let Some(rot) = body_frame(fm) else { continue };
            for (j, o) in offsets {
                if let Some(p) = fm.get(*j) {
                    fm.set(*j, p + rot.mul_vec(*o), fm.state(*j));
                }
            }
        }
        r.info.kinect_ape_m = ape_paper(&r.kinect, &r.mocap);
    }
}

/// Builds `out/pairs.skp` and `out/report.json` from a UI-PRMD folder. `progress` is called
/// with (recordings done, recordings total).
pub fn build(
    dir: &Path,
    out: &Path,
    cfg: &UiPrmdConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<BuildReport> {
    cfg.validate()?;
    let kin_ids = scan(dir, "kinect/positions")?;
    let vic_ids = scan(dir, "vicon/positions").unwrap_or_default();
    let mut all: Vec<(u32, u32, u32)> = kin_ids.iter().chain(&vic_ids).copied().collect();
    all.sort();
    all.dedup();
    if !cfg.exercises.is_empty() {
        all.retain(|(m, _, _)| cfg.exercises.contains(m));
    }
    if all.is_empty() {
        return Err(Error::Data(format!("{}: no UI-PRMD repetitions found (expected kinect/positions/mMM_sSS_eEE_positions.txt.gz)", dir.display())));
    }
    let both = all
        .iter()
        .filter(|id| kin_ids.contains(id) && vic_ids.contains(id))
        .count();
    let mut recordings: BTreeMap<(u32, u32), Vec<u32>> = BTreeMap::new();
    for (m, s, e) in &all {
        recordings.entry((*m, *s)).or_default().push(*e);
    }
    let recs: Vec<((u32, u32), Vec<u32>)> = recordings.into_iter().collect();
    let threads = if cfg.threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        cfg.threads
    }
    .min(recs.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<(usize, RecordingOutcome)>> =
        std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= recs.len() {
                    break;
                }
                let ((m, s), reps) = &recs[i];
                let o = process_recording(dir, *m, *s, reps, cfg);
                if let Ok(mut r) = results.lock() {
                    r.push((i, o));
                }
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(d, recs.len());
            });
        }
    });
    let mut results = results
        .into_inner()
        .map_err(|_| Error::Data("a worker thread panicked".into()))?;
    results.sort_by_key(|(i, _)| *i);
    let mut kept = Vec::new();
    let mut excluded = Vec::new();
    let mut flags = Vec::new();
    let mut alignments = Vec::new();
    for (_, o) in results {
        kept.extend(o.kept);
        excluded.extend(o.excluded);
        flags.extend(o.flags);
        alignments.extend(o.alignment);
    }
    let offsets = if cfg.joint_offsets {
        let o = learn_offsets(&kept);
        apply_offsets(&mut kept, &o);
        Some(o)
    } else {
        None
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let joints: Vec<JointId> = fmt::kinect_joint_mask().iter().collect();
    let header = Header {
        format_version: store::FORMAT_VERSION,
        joints,
        frame_rate_hz: fmt::KINECT_RATE,
        reps: kept.iter().map(|r| r.info.clone()).collect(),
        config: serde_json::to_value(cfg).unwrap_or_default(),
    };
    let pairs: Vec<(Sequence, Sequence)> = kept
        .iter()
        .map(|r| (r.kinect.clone(), r.mocap.clone()))
        .collect();
    let fingerprint = store::write(out, &header, &pairs)?;

    // Statistics over kept reps.
    let mut per_joint: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    let mut per_ex: BTreeMap<String, (f64, usize)> = BTreeMap::new();
    let mut per_split: BTreeMap<Split, (f64, usize, usize, usize)> = BTreeMap::new();
    let mut errors = Vec::new();
    for r in &kept {
        let sp = per_split.entry(r.info.split).or_insert((0.0, 0, 0, 0));
        sp.2 += 1;
        sp.3 += r.kinect.len();
        for (fk, fm) in r.kinect.frames.iter().zip(&r.mocap.frames) {
            for j in PAPER_JOINTS {
                if let (Some(p), Some(q)) = (fk.get(j), fm.get(j)) {
                    let e = (p - q).norm();
                    errors.push(e);
                    let pj = per_joint.entry(j.name().to_string()).or_insert((0.0, 0));
                    pj.0 += e;
                    pj.1 += 1;
                    let pe = per_ex
                        .entry(format!("m{:02}", r.info.exercise))
                        .or_insert((0.0, 0));
                    pe.0 += e;
                    pe.1 += 1;
                    sp.0 += e;
                    sp.1 += 1;
                }
            }
        }
    }
    let mean = |(s, n): (f64, usize)| if n == 0 { f64::NAN } else { s / n as f64 };
    let n_err = errors.len().max(1) as f64;
    let ape = errors.iter().sum::<f64>() / n_err;
    let over = errors.iter().filter(|e| **e > 0.10).count() as f64 / n_err;
    let median = crate::math::median(&mut errors).unwrap_or(f64::NAN);
    let mut splits = BTreeMap::new();
    for (split, subjects) in [
        (Split::Train, &cfg.train_subjects),
        (Split::Valid, &cfg.valid_subjects),
        (Split::Test, &cfg.test_subjects),
    ] {
        let (s, n, reps, frames) = per_split.get(&split).copied().unwrap_or_default();
        splits.insert(
            split.name().to_string(),
            SplitSummary {
                subjects: subjects.clone(),
                reps,
                frames,
                raw_kinect_ape_m: mean((s, n)),
            },
        );
    }
    let report = BuildReport {
        source_dir: dir.display().to_string(),
        reps_total: all.len(),
        reps_with_both_sides: both,
        reps_paired: kept.len(),
        excluded,
        flags,
        splits,
        raw_kinect_ape_m: ape,
        raw_kinect_median_error_m: median,
        share_joint_frames_over_10cm: over,
        raw_kinect_ape_per_joint_m: per_joint.into_iter().map(|(k, v)| (k, mean(v))).collect(),
        raw_kinect_ape_per_exercise_m: per_ex.into_iter().map(|(k, v)| (k, mean(v))).collect(),
        joint_offsets_m: offsets.map(|o| {
            o.into_iter()
                .map(|(j, v)| (j.name().to_string(), v.to_array()))
                .collect()
        }),
        recordings: alignments,
        fingerprint,
        config: cfg.clone(),
    };
    let rp = out.join("report.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| Error::Data(e.to_string()))?;
    std::fs::write(&rp, text).map_err(|e| Error::io(&rp, e))?;
    Ok(report)
}
