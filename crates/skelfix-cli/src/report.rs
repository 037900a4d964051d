//! `skelfix report --dataset D --model M -o DIR`: every tracker and baseline on the test split,
//! written as report.md / report.html / report.json with SVG and PNG figures.

use crate::progress::Progress;
use anyhow::{Context, Result};
use clap::Args;
use skelfix::dataset::{self, Split};
use skelfix::experiment::evaluate;
use skelfix::refine::drnn::Model;
use skelfix::refine::fusion::SoftKnnConfig;
use skelfix::refine::methods::{self, BuildInputs};
use skelfix::report::{self, Provenance};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct ReportArgs {
    #[arg(long)]
    pub dataset: PathBuf,
    #[arg(long)]
    pub model: PathBuf,
    #[arg(short, long)]
    pub out: PathBuf,
    /// The split to evaluate on.
    #[arg(long, value_enum, default_value_t = Split::Test)]
    pub split: Split,
    /// Method ids, comma-separated (default: every method; `skelfix methods` lists them).
    #[arg(long, value_delimiter = ',', value_parser = crate::eval::method_parser())]
    pub methods: Option<Vec<String>>,
    /// Exercises shown in the skeleton figure (those with the worst raw frames).
    #[arg(long, default_value_t = 4)]
    pub skeleton_exercises: usize,
}

/// The source revision this binary was built from (embedded by `build.rs`).
pub fn git_revision() -> String {
    env!("SKELFIX_GIT_REVISION").to_string()
}

/// FNV-1a 64 over the model's files (model.json, then the weights), hex.
pub fn model_fingerprint(dir: &Path) -> Result<String> {
    let mut bytes = Vec::new();
    for f in ["model.json", "weights.safetensors"] {
        let p = dir.join(f);
        bytes.extend(std::fs::read(&p).with_context(|| format!("reading {}", p.display()))?);
    }
    Ok(format!("{:016x}", dataset::store::fnv1a64(&bytes)))
}

pub fn run(a: ReportArgs) -> Result<()> {
    let ds =
        dataset::load(&a.dataset).with_context(|| format!("loading {}", a.dataset.display()))?;
    let model = Model::load(&a.model)?;
    let split = a.split;
    let fd = crate::eval::fusion_data(&a.model, &model, Some(&ds))?;
    let methods: Vec<String> = a
        .methods
        .clone()
        .unwrap_or_else(|| methods::ids().iter().map(|s| s.to_string()).collect());
    let ids: Vec<&str> = methods.iter().map(String::as_str).collect();
    let knn = SoftKnnConfig::default();
    let bar = Progress::new("report");
    let result = evaluate(&ds, &model, Some(&fd), &ids, split, &knn, &mut |m, d, t| {
        bar.update(d, t, m)
    })?;
    drop(bar);
    let mut sknnkf = methods::build(
        "sknnkf",
        BuildInputs {
            dataset: Some(&ds),
            model: Some(&model),
            fusion: Some(&fd),
            knn: &knn,
        },
    )?
    .refiner;
    let worst = report::worst_frames(&ds, split, sknnkf.as_mut(), a.skeleton_exercises)?;
    let mut seeds: Vec<(String, u64)> = model
        .networks
        .iter()
        .filter_map(|(name, n)| Some((name.clone(), n.settings.get("seed")?.as_u64()?)))
        .collect();
    seeds.sort();
    let prov = Provenance {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        git_revision: git_revision(),
        dataset_fingerprint: ds.fingerprint.clone(),
        model_fingerprint: model_fingerprint(&a.model)?,
        seeds,
        split: result.split.clone(),
        tuning_objective: format!(
            "J = APE (m) + {} x AJE (m/frame^3) on the validation split",
            skelfix::refine::baselines::Objective::DEFAULT_JERK_WEIGHT
        ),
    };
    let files = report::write(&a.out, &result, &prov, &worst)?;
    println!(
        "wrote {} files; open {}",
        files.len(),
        a.out.join("report.html").display()
    );
    Ok(())
}
