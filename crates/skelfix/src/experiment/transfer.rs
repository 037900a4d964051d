//! The transfer check (`skelfix simulate transfer`): train on simulated pairs only (the real
//! training and validation subjects' mocap through the Kinect simulator, optionally BVH clips
//! too), evaluate on the real test subjects' Kinect, and compare with a model trained on the
//! real pairs: how much of the real-trained gain the simulator's data recover.

use crate::dataset::store::{self, Header};
use crate::dataset::{self, PairedDataset, Split};
use crate::experiment::evaluate;
use crate::refine::drnn::Model;
use crate::refine::fusion::FusionData;
use crate::simulator::kinect::{place_camera, simulate_on_clock, Placement, SimConfig};
use crate::skeleton::{Sequence, PAPER_JOINTS};
use crate::training::drnn::{Preset, TrainConfig, TrainProgress, Which};
use crate::training::model_dir::train_into;
use crate::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The methods the transfer table compares, raw Kinect first.
pub const TRANSFER_METHODS: [&str; 4] = ["kinect", "pdrnn", "kf", "sknnkf"];

/// How the simulated pairs are drawn and the model trained.
#[derive(Clone, Debug)]
pub struct TransferConfig {
    /// The training recipe of the simulated-pairs model.
    pub preset: Preset,
    /// Seed of the simulated Kinect errors.
    pub seed: u64,
    /// Simulated Kinect copies of each training and validation repetition (different seeds;
    /// at least one).
    pub copies: usize,
    pub simulator: SimConfig,
}

/// What [`simulated_pairs_dataset`] wrote.
#[derive(Clone, Debug, Serialize)]
pub struct SimulatedPairs {
    pub dir: PathBuf,
    pub fingerprint: String,
    /// Simulated training and validation repetitions (copies included).
    pub simulated_reps: usize,
    /// BVH clips simulated as extra training data.
    pub clips: usize,
}

/// What [`transfer`] reports while it runs.
pub enum TransferProgress<'a> {
    /// A clip that could not be read or placed in front of a sensor; it is left out.
    SkippedClip { path: &'a Path, error: &'a Error },
    /// The simulated-pairs dataset is written; training starts.
    Simulated(&'a SimulatedPairs),
    /// Training progress of the simulated-pairs model.
    Training(&'a TrainProgress<'a>),
    /// A step that takes a while is starting (fitting missing fusion data).
    Notice(&'a str),
}

/// Every `.bvh` under `dir` (searched recursively), sorted.
pub fn bvh_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A clip at 30 Hz in a sensor's camera space (the default placement), or why not.
pub fn clip_in_camera(path: &Path) -> Result<Sequence> {
    let seq = crate::io::read(path, &Default::default())?;
    let seq = crate::skeleton::resample(&seq, &Default::default())?;
    place_camera(&seq, &Placement::default())
}

/// Writes `dir/pairs.skp`: the test subjects' real pairs as they are, each training and
/// validation repetition's mocap with `cfg.copies` simulated Kinect streams, and every BVH
/// clip under `clips` (simulated, as training data). `source` is recorded in the header
/// (`"simulated_from"`); `skipped` hears of clips left out.
pub fn simulated_pairs_dataset(
    ds: &PairedDataset,
    source: &Path,
    clips: Option<&Path>,
    cfg: &TransferConfig,
    dir: &Path,
    skipped: &mut dyn FnMut(&Path, &Error),
) -> Result<SimulatedPairs> {
    let mut infos = Vec::new();
    let mut pairs = Vec::new();
    let mut n_sim = 0;
    for (i, r) in ds.reps.iter().enumerate() {
        if r.info.split == Split::Test {
            infos.push(r.info.clone());
            pairs.push((r.kinect.clone(), r.mocap.clone()));
            continue;
        }
        for c in 0..cfg.copies.max(1) {
            n_sim += 1;
            let seed = cfg.seed.wrapping_add((i * 1000 + c) as u64);
            let mut k = simulate_on_clock(&r.mocap, &cfg.simulator, seed)?;
            k.joints = r.mocap.joints;
            let mut info = r.info.clone();
            info.repetition += 1000 * c as u32;
            info.id = format!("{}_sim{c}", info.id);
            infos.push(info);
            pairs.push((k, r.mocap.clone()));
        }
    }
    let mut n_clips = 0;
    if let Some(clips) = clips {
        for (i, f) in bvh_files(clips).iter().enumerate() {
            let mocap = match clip_in_camera(f) {
                Ok(s) => s,
                Err(e) => {
                    skipped(f, &e);
                    continue;
                }
            };
            let seed = cfg.seed.wrapping_add(100_000 + i as u64);
            let kinect = simulate_on_clock(&mocap, &cfg.simulator, seed)?;
            let mut info = ds
                .reps
                .first()
                .ok_or_else(|| Error::Empty {
                    context: "simulated pairs",
                    what: "repetitions in the real dataset".into(),
                })?
                .info
                .clone();
            info.id = format!("clip{i:03}");
            info.exercise = 100 + i as u32;
            info.subject = 100 + i as u32;
            info.repetition = 1;
            info.split = Split::Train;
            info.n_frames = mocap.len();
            infos.push(info);
            pairs.push((kinect, mocap));
            n_clips += 1;
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let header = Header {
        format_version: store::FORMAT_VERSION,
        joints: PAPER_JOINTS.to_vec(),
        frame_rate_hz: 30.0,
        reps: infos,
        config: serde_json::json!({"simulated_from": source.display().to_string()}),
    };
    let fingerprint = store::write(dir, &header, &pairs)?;
    Ok(SimulatedPairs {
        dir: dir.to_path_buf(),
        fingerprint,
        simulated_reps: n_sim,
        clips: n_clips,
    })
}

/// What the transfer check is run on.
pub struct TransferInputs<'a> {
    /// The real paired dataset (loaded) and the path it was loaded from (for the header).
    pub dataset: &'a PairedDataset,
    pub dataset_dir: &'a Path,
    /// A folder of BVH clips simulated as extra training data.
    pub clips: Option<&'a Path>,
    /// A model trained on the real pairs (same preset), to compute the share recovered.
    pub real_model: Option<&'a Path>,
    /// `dataset/` (the simulated pairs) and `model/` (trained on them) go here.
    pub out_dir: &'a Path,
    pub config: TransferConfig,
}

/// One method's test-split numbers on the real test subjects' Kinect.
#[derive(Clone, Debug, Serialize)]
pub struct TransferRow {
    pub method: String,
    /// With the model trained on simulated pairs.
    pub sim_ape_m: f64,
    pub sim_aje_m_per_frame3: f64,
    /// With the model trained on the real pairs, when one was given.
    pub real_ape_m: Option<f64>,
    pub real_aje_m_per_frame3: Option<f64>,
}

/// The transfer check's result: the data written and a row per [`TRANSFER_METHODS`] entry.
#[derive(Clone, Debug, Serialize)]
pub struct TransferReport {
    pub pairs: SimulatedPairs,
    pub model_dir: PathBuf,
    pub rows: Vec<TransferRow>,
}

/// The share (%) of the real-trained model's gain over raw Kinect that the simulated-trained
/// one recovers: `100 (kinect - sim) / (kinect - real)`; None without a real-trained value or
/// when it gains nothing.
pub fn gain_recovered(kinect: f64, sim: f64, real: Option<f64>) -> Option<f64> {
    let r = real?;
    ((kinect - r).abs() > 1e-9 && r.is_finite()).then(|| 100.0 * (kinect - sim) / (kinect - r))
}

/// Builds the simulated-pairs dataset in `out_dir/dataset`, trains `config.preset` on it into
/// `out_dir/model`, and evaluates it (and the real-trained model, if given) on the real test
/// subjects.
pub fn transfer(
    inputs: TransferInputs<'_>,
    progress: &mut dyn FnMut(TransferProgress<'_>),
) -> Result<TransferReport> {
    let ds = inputs.dataset;
    let cfg = &inputs.config;
    let pairs = simulated_pairs_dataset(
        ds,
        inputs.dataset_dir,
        inputs.clips,
        cfg,
        &inputs.out_dir.join("dataset"),
        &mut |path, error| progress(TransferProgress::SkippedClip { path, error }),
    )?;
    progress(TransferProgress::Simulated(&pairs));
    let sim_ds = dataset::load(&pairs.dir)?;
    let model_dir = inputs.out_dir.join("model");
    train_into(
        &model_dir,
        &sim_ds,
        &TrainConfig::preset(cfg.preset),
        Which::All,
        &mut |p| progress(TransferProgress::Training(p)),
    )?;
    let mut eval = |model_path: &Path, d: &PairedDataset| -> Result<Vec<(f64, f64)>> {
        let model = Model::load(model_path)?;
        let fd = FusionData::load_or_fit(model_path, &model, Some(d), &mut |m| {
            progress(TransferProgress::Notice(m))
        })?;
        let r = evaluate(
            d,
            &model,
            Some(&fd),
            &TRANSFER_METHODS,
            Split::Test,
            &Default::default(),
            &mut |_, _, _| {},
        )?;
        Ok(r.methods
            .iter()
            .map(|m| (m.metrics.ape_m, m.metrics.aje_m_per_frame3))
            .collect())
    };
    let sim = eval(&model_dir, &sim_ds)?;
    let real = match inputs.real_model {
        Some(m) => Some(eval(m, ds)?),
        None => None,
    };
    let rows = TRANSFER_METHODS
        .iter()
        .enumerate()
        .map(|(i, m)| TransferRow {
            method: m.to_string(),
            sim_ape_m: sim[i].0,
            sim_aje_m_per_frame3: sim[i].1,
            real_ape_m: real.as_ref().map(|r| r[i].0),
            real_aje_m_per_frame3: real.as_ref().map(|r| r[i].1),
        })
        .collect();
    Ok(TransferReport {
        pairs,
        model_dir,
        rows,
    })
}
