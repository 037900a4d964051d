//! `skelfix eval --dataset D --model M [--split test] [--json]` and
//! `skelfix refine --model M --method ID IN -o OUT`.

use crate::inspect::InputArgs;
use crate::progress::Progress;
use anyhow::{bail, Context, Result};
use clap::Args;
use skelfix::dataset::{self, Split};
use skelfix::experiment::evaluate;
use skelfix::refine::baselines;
use skelfix::refine::drnn::Model;
use skelfix::refine::fusion::{self, FusionData, SoftKnnConfig};
use std::path::{Path, PathBuf};

/// The fusion data saved beside the model, or fitted on the dataset (and saved) when absent.
pub fn fusion_data(
    model_dir: &Path,
    model: &Model,
    ds: Option<&dataset::PairedDataset>,
) -> Result<FusionData> {
    if model_dir.join(fusion::data::FUSION_JSON).exists() {
        return Ok(FusionData::load(model_dir)?);
    }
    let Some(ds) = ds else {
        bail!(
            "{} has no fusion data: run `skelfix eval` or `skelfix train` with the dataset first",
            model_dir.display()
        );
    };
    eprintln!(
        "fitting the fusion data (soft-KNN sets, gating variances) on {} ...",
        ds.fingerprint
    );
    let f = FusionData::fit(ds, model)?;
    f.save(model_dir)?;
    Ok(f)
}

#[derive(Args)]
pub struct EvalArgs {
    #[arg(long)]
    pub dataset: PathBuf,
    #[arg(long)]
    pub model: PathBuf,
    /// train, valid or test.
    #[arg(long, default_value = "test")]
    pub split: String,
    /// Print JSON: {"methods": [{"name", "ape_m", "aje_m_per_frame3", ...}]}.
    #[arg(long)]
    pub json: bool,
    /// Method ids, comma-separated: the nine trackers and the baselines (default: all).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// Soft-KNN neighbours.
    #[arg(long, default_value_t = 300)]
    pub k: usize,
    /// Soft-KNN density threshold.
    #[arg(long, default_value_t = 0.05)]
    pub theta: f64,
    /// Soft-KNN neighbour space: root-relative (default) or absolute (the paper's).
    #[arg(long, default_value = "root-relative")]
    pub knn_frame: String,
    /// Soft-KNN combination: mean (Eq. 5 as written) or density (weighted by the gate's density).
    #[arg(long, default_value = "mean")]
    pub knn_weighting: String,
    /// Soft-KNN neighbour contribution: correction (default) or pose (Eq. 5 as written).
    #[arg(long, default_value = "correction")]
    pub knn_target: String,
    /// Soft-KNN offset smoothing gain in (0, 1]; 1 = none.
    #[arg(long, default_value_t = 0.03)]
    pub knn_smoothing: f64,
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let ds =
        dataset::load(&a.dataset).with_context(|| format!("loading {}", a.dataset.display()))?;
    let model = Model::load(&a.model)?;
    if model.dataset_fingerprint != ds.fingerprint {
        eprintln!(
            "warning: the model was trained on dataset {}, this is {}",
            model.dataset_fingerprint, ds.fingerprint
        );
    }
    let split = Split::parse(&a.split)
        .with_context(|| format!("--split {:?}: expected train, valid or test", a.split))?;
    let fd = fusion_data(&a.model, &model, Some(&ds))?;
    let methods: Vec<String> = a.methods.unwrap_or_else(|| {
        skelfix::experiment::all_methods()
            .iter()
            .map(|s| s.to_string())
            .collect()
    });
    let ids: Vec<&str> = methods.iter().map(String::as_str).collect();
    let frame = match a.knn_frame.as_str() {
        "root-relative" => skelfix::refine::fusion::KnnFrame::RootRelative,
        "absolute" => skelfix::refine::fusion::KnnFrame::Absolute,
        other => bail!("--knn-frame {other:?}: expected root-relative or absolute"),
    };
    let weighting = match a.knn_weighting.as_str() {
        "mean" => fusion::KnnWeighting::Mean,
        "density" => fusion::KnnWeighting::Density,
        other => bail!("--knn-weighting {other:?}: expected mean or density"),
    };
    let target = match a.knn_target.as_str() {
        "correction" => fusion::KnnTarget::Correction,
        "pose" => fusion::KnnTarget::Pose,
        other => bail!("--knn-target {other:?}: expected correction or pose"),
    };
    let knn = SoftKnnConfig {
        k: a.k,
        theta: a.theta,
        frame,
        weighting,
        target,
        smoothing: a.knn_smoothing,
    };
    let bar = Progress::new("evaluating");
    let report = evaluate(&ds, &model, &fd, &ids, split, &knn, &mut |m, d, t| {
        bar.update(d, t, m)
    })?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "{:<20} {:>8} {:>10} {:>9} {:>9} {:>8} {:>7} {:>7} {:>9} {:>9}",
        "method",
        "APE mm",
        "AJE m/f^3",
        "AJE m/s^3",
        "acc mm/f2",
        "bone CV",
        "PCK5",
        "PCK10",
        "worst mm",
        "step us"
    );
    for m in &report.methods {
        let x = &m.metrics;
        println!(
            "{:<20} {:>8.1} {:>10.5} {:>9.1} {:>9.2} {:>8.4} {:>7.3} {:>7.3} {:>9.1} {:>9.1}",
            m.name,
            x.ape_m * 1000.0,
            x.aje_m_per_frame3,
            x.aje_m_per_s3,
            x.accel_error_mm_per_frame2,
            x.bone_length_cv,
            x.pck_5cm,
            x.pck_10cm,
            x.worst_frames_ape_m * 1000.0,
            m.median_step_us
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct RefineArgs {
    /// The trained model (needed by the trackers, not by the fixed baselines).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Method id: a tracker (kinect, pdrnn, sknn, kf, sknnkf, sknn-pdrnn, sknn-vdrnn,
    /// naive-sknn, kf-pdrnn) or a baseline (holt-gesture, holt-menu, holt-smooth, one-euro,
    /// kalman-cv, kalman-ca, savgol, moving-average; `-tuned` forms need --dataset).
    #[arg(long, default_value = "sknnkf")]
    pub method: String,
    /// A recording in any supported format.
    pub input: PathBuf,
    /// Output: .csv or .jsonl.
    #[arg(short, long)]
    pub out: PathBuf,
    /// The paired dataset: fits the fusion data if the model directory lacks it, and tunes a
    /// `-tuned` baseline on its validation split.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    #[command(flatten)]
    pub opts: InputArgs,
}

pub fn refine(a: RefineArgs) -> Result<()> {
    let ds = match &a.dataset {
        Some(d) => Some(dataset::load(d)?),
        None => None,
    };
    // A tracker needs the model (and its fusion data); baselines need none.
    let model = match (&a.model, baselines::is_baseline(&a.method)) {
        (Some(m), false) => {
            let model = Model::load(m)?;
            let fd = fusion_data(m, &model, ds.as_ref())?;
            Some((model, fd))
        }
        _ => None,
    };
    let (mut tracker, _, tuning) = skelfix::experiment::build_method(
        &a.method,
        ds.as_ref(),
        model.as_ref().map(|(m, f)| (m, f)),
        &SoftKnnConfig::default(),
    )?;
    if let Some(t) = tuning {
        eprintln!("tuned parameters: {}", serde_json::to_string(&t.config)?);
    }
    let mut seq = skelfix::io::read(&a.input, &a.opts.options()?)?;
    // The networks were trained on 30 Hz: resample anything else.
    if let Some(rate) = seq.rate() {
        if (rate - 30.0).abs() > 1.5 {
            eprintln!("input is {rate:.1} Hz: resampling to 30 Hz first");
            seq = skelfix::skeleton::resample(&seq, &Default::default())?;
        }
    }
    let out = skelfix::refine::run(tracker.as_mut(), &seq)?;
    skelfix::io::write(&a.out, &out)?;
    println!(
        "refined {} frames with {} into {}",
        out.len(),
        a.method,
        a.out.display()
    );
    Ok(())
}
