//! A training set for the input users have: the real UI-PRMD pairs together with simulated
//! pairs from every mocap source, seen by Kinects set up in many ways.
//!
//! UI-PRMD's Kinect files are a processed hierarchy (synthetic neck and collar points, 22 joints),
//! recorded by one sensor at one place with ten subjects; users' recordings are raw SDK output
//! from other rooms, distances and bodies. So every training and validation repetition's mocap,
//! and every extra mocap clip, is also simulated ([`crate::simulator::domain::simulate_pair`])
//! under settings drawn uniformly from [`MixRanges`]: distance, sensor height and pitch, body
//! size, facing and stream rate. A 15 Hz or frame-dropping stream is brought to the truth's
//! 30 Hz clock the way `refine` brings real input to it ([`crate::skeleton::sample_at`], the
//! same resampler), so the networks learn from what they will be given.
//!
//! The test split stays real and untouched: it is what the model is judged on. Validation stays
//! real too, so early stopping picks the networks that do best on real Kinect.

use super::store::{self, Header, PairedDataset, RepInfo, Split};
use crate::metrics::accuracy::ape_where_present;
use crate::rng::Rng;
use crate::simulator::domain::{simulate_pair, DomainSetting};
use crate::simulator::kinect::SimConfig;
use crate::skeleton::{sample_at, JointMask, ResampleOptions, Sequence, PAPER_JOINTS};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Uniform ranges the simulated setups are drawn from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MixRanges {
    /// Sensor distance (m).
    pub distance_m: (f64, f64),
    /// Sensor height above the floor (m).
    pub height_m: (f64, f64),
    /// Sensor pitch (degrees).
    pub tilt_deg: (f64, f64),
    /// Body size factor.
    pub body_scale: (f64, f64),
    /// The subject's heading from facing the sensor (degrees).
    pub facing_deg: (f64, f64),
    /// Share of setups streamed at 15 Hz instead of 30 Hz.
    pub share_15hz: f64,
}

impl Default for MixRanges {
    /// The ranges the project's issue on other labs' recordings names: 1.5-4.5 m, pitch
    /// ±15 degrees, bodies ±15%, facing up to ±45 degrees, a quarter at 15 Hz.
    fn default() -> Self {
        MixRanges {
            distance_m: (1.5, 4.5),
            height_m: (0.8, 1.6),
            tilt_deg: (-15.0, 15.0),
            body_scale: (0.85, 1.15),
            facing_deg: (-45.0, 45.0),
            share_15hz: 0.25,
        }
    }
}

/// How the mixed set is made (plain data, checked by [`build_mix`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MixConfig {
    /// Simulated copies of each real training repetition.
    pub copies_per_rep: usize,
    /// Simulated copies of each extra mocap clip.
    pub copies_per_clip: usize,
    /// Clips longer than this are cut into pieces of this many frames (30 Hz).
    pub max_clip_frames: usize,
    pub ranges: MixRanges,
    pub seed: u64,
}

impl Default for MixConfig {
    fn default() -> Self {
        MixConfig {
            copies_per_rep: 1,
            copies_per_clip: 3,
            max_clip_frames: 600,
            ranges: MixRanges::default(),
            seed: 7,
        }
    }
}

impl MixConfig {
    fn check(&self) -> Result<()> {
        let r = &self.ranges;
        for (name, (lo, hi)) in [
            ("ranges.distance_m", r.distance_m),
            ("ranges.height_m", r.height_m),
            ("ranges.tilt_deg", r.tilt_deg),
            ("ranges.body_scale", r.body_scale),
            ("ranges.facing_deg", r.facing_deg),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(Error::config(
                    name,
                    format!("({lo}, {hi})"),
                    "needs finite lo <= hi",
                ));
            }
        }
        if !(0.0..=1.0).contains(&r.share_15hz) {
            return Err(Error::config(
                "ranges.share_15hz",
                r.share_15hz,
                "must be in [0, 1]",
            ));
        }
        if self.max_clip_frames < 60 {
            return Err(Error::config(
                "max_clip_frames",
                self.max_clip_frames,
                "must be >= 60",
            ));
        }
        Ok(())
    }
}

/// What [`build_mix`] wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MixReport {
    pub fingerprint: String,
    pub real_reps: usize,
    pub simulated_reps: usize,
    pub clip_pieces: usize,
    pub skipped: Vec<String>,
    pub frames_by_split: Vec<(String, usize)>,
}

fn draw(rng: &mut Rng, r: &MixRanges) -> DomainSetting {
    DomainSetting {
        distance_m: rng.range(r.distance_m.0, r.distance_m.1),
        height_m: rng.range(r.height_m.0, r.height_m.1),
        tilt_deg: rng.range(r.tilt_deg.0, r.tilt_deg.1),
        body_scale: rng.range(r.body_scale.0, r.body_scale.1),
        facing_deg: rng.range(r.facing_deg.0, r.facing_deg.1),
        rate_hz: if rng.uniform() < r.share_15hz {
            15.0
        } else {
            30.0
        },
    }
}

/// The 16 paper joints of `seq` only (what a pair holds).
fn paper_only(mut seq: Sequence) -> Sequence {
    let mask = JointMask::of(&PAPER_JOINTS);
    for f in &mut seq.frames {
        for j in crate::JointId::ALL {
            if !mask.contains(j) {
                f.clear(j);
            }
        }
    }
    seq.joints = mask;
    seq
}

/// Whether a repetition of a mixed set is one [`build_mix`] simulated: a copy of a real
/// repetition (`<id>_sim<c>`) or a clip piece (`clip<ci>_<pi>_<c>`), by the ids it gives them.
pub fn is_simulated(info: &RepInfo) -> bool {
    let copy = info
        .id
        .rsplit_once("_sim")
        .is_some_and(|(_, c)| !c.is_empty() && c.bytes().all(|b| b.is_ascii_digit()));
    copy || info.id.starts_with("clip")
}

/// The set without its simulated repetitions ([`is_simulated`]): a mixed set's real pairs.
pub fn real_only(ds: &PairedDataset) -> PairedDataset {
    ds.only(|r| !is_simulated(&r.info))
}

/// One simulated pair on the truth's clock: the stream resampled at the truth's frame times,
/// as `refine` resamples real input.
fn simulated_pair(
    mocap: &Sequence,
    setting: &DomainSetting,
    sim: &SimConfig,
    seed: u64,
) -> Result<(Sequence, Sequence)> {
    let (stream, truth) = simulate_pair(mocap, setting, sim, seed)?;
    let times: Vec<f64> = truth.frames.iter().map(|f| f.time).collect();
    let kinect = sample_at(&stream, &times, &ResampleOptions::default())?;
    Ok((paper_only(kinect), paper_only(truth)))
}

/// Writes the mixed set to `dir/pairs.skp`: every rep of `real` as it is, simulated copies of
/// its training repetitions, and simulated pieces of `clips` (mocap with a vertical y axis, in
/// metres, any rate; all in the training split). `progress` is told each step.
pub fn build_mix(
    real: &PairedDataset,
    clips: &[(String, Sequence)],
    cfg: &MixConfig,
    sim: &SimConfig,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<MixReport> {
    cfg.check()?;
    let mut rng = Rng::new(cfg.seed);
    let mut infos: Vec<RepInfo> = Vec::new();
    let mut pairs: Vec<(Sequence, Sequence)> = Vec::new();
    let mut skipped = Vec::new();
    for r in &real.reps {
        infos.push(r.info.clone());
        pairs.push((r.kinect.clone(), r.mocap.clone()));
    }
    let train: Vec<_> = real.split(Split::Train).collect();
    let total = train.len() * cfg.copies_per_rep + clips.len();
    let mut done = 0;
    let mut simulated = 0;
    for r in &train {
        for c in 0..cfg.copies_per_rep {
            let setting = draw(&mut rng, &cfg.ranges);
            let seed = rng.next_u64();
            match simulated_pair(&r.mocap, &setting, sim, seed) {
                Ok(pair) => {
                    let mut info = r.info.clone();
                    info.id = format!("{}_sim{c}", info.id);
                    info.repetition += 1000 * (c as u32 + 1);
                    info.n_frames = pair.0.len();
                    info.kinect_ape_m = ape_where_present(&pair.0, &pair.1);
                    infos.push(info);
                    pairs.push(pair);
                    simulated += 1;
                }
                Err(e) => skipped.push(format!("{} copy {c}: {e}", r.info.id)),
            }
            done += 1;
            progress(done, total);
        }
    }
    let mut pieces = 0;
    for (ci, (name, clip)) in clips.iter().enumerate() {
        let clip = match clip.rate() {
            Some(rate) if (rate - 30.0).abs() <= 1.5 => clip.clone(),
            _ => crate::skeleton::resample(clip, &ResampleOptions::default())?,
        };
        for (pi, chunk) in clip.frames.chunks(cfg.max_clip_frames).enumerate() {
            if chunk.len() < 60 {
                continue;
            }
            let mut piece = Sequence::new(clip.joints, clip.source.clone());
            piece.frames = chunk.to_vec();
            for c in 0..cfg.copies_per_clip {
                let setting = draw(&mut rng, &cfg.ranges);
                let seed = rng.next_u64();
                match simulated_pair(&piece, &setting, sim, seed) {
                    Ok(pair) => {
                        infos.push(RepInfo {
                            id: format!("clip{ci:03}_{pi}_{c}"),
                            exercise: 100 + ci as u32,
                            subject: 100 + ci as u32,
                            repetition: (pi * 10 + c) as u32 + 1,
                            split: Split::Train,
                            n_frames: pair.0.len(),
                            time_scale: 1.0,
                            time_offset_s: 0.0,
                            kinect_ape_m: ape_where_present(&pair.0, &pair.1),
                        });
                        pairs.push(pair);
                        pieces += 1;
                    }
                    Err(e) => skipped.push(format!("{name} piece {pi} copy {c}: {e}")),
                }
            }
        }
        done += 1;
        progress(done, total);
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let header = Header {
        format_version: store::FORMAT_VERSION,
        joints: PAPER_JOINTS.to_vec(),
        frame_rate_hz: 30.0,
        reps: infos,
        config: serde_json::json!({
            "source": "mix",
            "base_dataset": real.fingerprint,
            "clips": clips.iter().map(|c| c.0.clone()).collect::<Vec<_>>(),
            "mix": cfg,
        }),
    };
    let fingerprint = store::write(dir, &header, &pairs)?;
    let frames_by_split = [Split::Train, Split::Valid, Split::Test]
        .iter()
        .map(|s| {
            let n = header
                .reps
                .iter()
                .filter(|r| r.split == *s)
                .map(|r| r.n_frames)
                .sum();
            (s.name().to_string(), n)
        })
        .collect();
    Ok(MixReport {
        fingerprint,
        real_reps: real.reps.len(),
        simulated_reps: simulated,
        clip_pieces: pieces,
        skipped,
        frames_by_split,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulator::body::Body;
    use crate::simulator::motion::perform;

    #[test]
    fn the_real_pairs_of_a_mixed_set_are_the_ones_it_was_built_from() {
        let mut rng = Rng::new(3);
        let body = Body::from_height(1.7);
        let mut reps = Vec::new();
        for (k, split) in [Split::Train, Split::Train, Split::Valid]
            .into_iter()
            .enumerate()
        {
            let m = perform("bowing", &body, &mut rng).unwrap();
            let mut kinect = m.clone();
            kinect.map_positions(|p| p + crate::Vec3::new(0.01, 0.0, 0.0));
            reps.push(crate::dataset::PairedRep {
                info: RepInfo {
                    id: format!("m01_s0{k}_e01"),
                    exercise: 1,
                    subject: k as u32,
                    repetition: 1,
                    split,
                    n_frames: m.len(),
                    time_scale: 1.0,
                    time_offset_s: 0.0,
                    kinect_ape_m: 0.01,
                },
                kinect,
                mocap: m,
            });
        }
        let real = PairedDataset {
            header: Header {
                format_version: store::FORMAT_VERSION,
                joints: crate::JointId::ALL.to_vec(),
                frame_rate_hz: 30.0,
                reps: reps.iter().map(|r| r.info.clone()).collect(),
                config: serde_json::Value::Null,
            },
            reps,
            fingerprint: "real".into(),
        };
        let clip = perform("punching", &body, &mut rng).unwrap();
        let dir = std::env::temp_dir().join(format!("skelfix-mix-{}", std::process::id()));
        let cfg = MixConfig::default();
        let report = build_mix(
            &real,
            &[("punch".into(), clip)],
            &cfg,
            &SimConfig::default(),
            &dir,
            &mut |_, _| {},
        )
        .unwrap();
        let mixed = store::load(&dir).unwrap();
        let simulated = mixed.reps.iter().filter(|r| is_simulated(&r.info)).count();
        assert!(report.simulated_reps > 0 && report.clip_pieces > 0);
        assert_eq!(simulated, report.simulated_reps + report.clip_pieces);
        let back = real_only(&mixed);
        let ids = |d: &PairedDataset| d.reps.iter().map(|r| r.info.id.clone()).collect::<Vec<_>>();
        assert_eq!(ids(&back), ids(&real));
        assert_eq!(back.header.reps.len(), real.reps.len());
        std::fs::remove_dir_all(&dir).ok();
    }
}
