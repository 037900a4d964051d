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
//!
//! Files: this one holds the configuration, loading and the build; `ui_prmd_pairing.rs` the
//! time costs and sampling (steps 2, 4, 5), `ui_prmd_align.rs` the rigid fit and mirror
//! detection (2-4), `ui_prmd_gaps.rs` the Vicon gap filling (1), `ui_prmd_offsets.rs` the joint
//! offsets (7), `ui_prmd_report.rs` the report (6).

use super::store::{self, Header, RepInfo, Split};
use super::ui_prmd_align::align_recording;
use super::ui_prmd_gaps::fill_gaps_and_centre;
use super::ui_prmd_offsets::{apply_offsets, learn_offsets};
use super::ui_prmd_pairing::pair_rep;
use super::ui_prmd_report::raw_kinect_error;
pub use super::ui_prmd_report::{BuildReport, Excluded, Flag, RecordingAlignment, SplitSummary};
use crate::io::ui_prmd::{self as fmt, ViconMarkers};
/// Mean Euclidean error over the paper joints where both sides have a position (m).
pub use crate::metrics::accuracy::ape_where_present as ape_paper;
use crate::skeleton::{JointId, Sequence, TimeSearch};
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
pub(super) struct KeptRep {
    pub(super) info: RepInfo,
    pub(super) kinect: Sequence,
    pub(super) mocap: Sequence,
}

struct RecordingOutcome {
    kept: Vec<KeptRep>,
    excluded: Vec<Excluded>,
    flags: Vec<Flag>,
    alignment: Option<RecordingAlignment>,
}

pub(super) fn rep_name(m: u32, s: u32, e: u32) -> String {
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

pub(super) fn vicon_path(dir: &Path, id: &str) -> PathBuf {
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
    let vicon = fill_gaps_and_centre(dir, m, s, &mut loaded, &mut out.flags);
    let kinect: Vec<Sequence> = loaded.iter().map(|(_, k, _)| k.clone()).collect();
    let Some(fit) = align_recording(kinect, &vicon, cfg) else {
        for (e, _, _) in &loaded {
            out.excluded.push(Excluded {
                rep: rep_name(m, s, *e),
                reason: "time alignment failed: no usable overlap with the Vicon take".into(),
            });
        }
        return out;
    };
    let (is_mirrored, kinect, maps, transform) =
        (fit.mirrored, fit.kinect, fit.maps, fit.transform);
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
        return Err(Error::format(
            dir,
            "no UI-PRMD repetitions found (expected kinect/positions/mMM_sSS_eEE_positions.txt.gz)",
        ));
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
    let threads = crate::worker_threads(cfg.threads).min(recs.len().max(1));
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
    let mut results = results.into_inner().map_err(|_| Error::WorkerPanicked {
        task: "pairing UI-PRMD recordings",
    })?;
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

    let stats = raw_kinect_error(&kept, cfg);
    let report = BuildReport {
        source_dir: dir.display().to_string(),
        reps_total: all.len(),
        reps_with_both_sides: both,
        reps_paired: kept.len(),
        excluded,
        flags,
        splits: stats.splits,
        raw_kinect_ape_m: stats.ape,
        raw_kinect_median_error_m: stats.median,
        share_joint_frames_over_10cm: stats.over_10cm,
        raw_kinect_ape_per_joint_m: stats.per_joint,
        raw_kinect_ape_per_exercise_m: stats.per_exercise,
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
    let text = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::serialise(rp.display().to_string(), e))?;
    std::fs::write(&rp, text).map_err(|e| Error::io(&rp, e))?;
    Ok(report)
}
