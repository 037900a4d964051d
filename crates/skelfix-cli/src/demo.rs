//! `skelfix demo [-o DIR] [--quick] [--data UI-PRMD-DIR]`: the whole pipeline on a fresh
//! machine. With no data: generate motion, simulate the Kinect, train the `fast` preset,
//! evaluate every tracker and baseline, write the report. With `--data`: the same on the real
//! UI-PRMD pairs.

use crate::progress::Progress;
use anyhow::{Context, Result};
use clap::Args;
use skelfix::dataset::{self, UiPrmdConfig};
use skelfix::simulator::demo::{write_synthetic, SyntheticConfig};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct DemoArgs {
    /// Output directory: dataset/, model/ and report/.
    #[arg(short, long, default_value = "out/demo")]
    pub out: PathBuf,
    /// A CI-sized run: fewer synthetic subjects, one training epoch per network.
    #[arg(long)]
    pub quick: bool,
    /// A UI-PRMD folder: run on its real pairs instead of synthetic ones.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Seed of the synthetic subjects, motion and simulated errors.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(a: DemoArgs) -> Result<()> {
    let started = Instant::now();
    let ds_dir = a.out.join("dataset");
    let model_dir = a.out.join("model");
    let report_dir = a.out.join("report");
    println!("[1/3] data");
    match &a.data {
        Some(d) => {
            let bar = Progress::new("pairing UI-PRMD recordings");
            let r = dataset::build(d, &ds_dir, &UiPrmdConfig::default(), &|done, total| {
                bar.update(done, total, "")
            })
            .with_context(|| format!("building the dataset from {}", d.display()))?;
            println!(
                "{} real repetitions paired, raw Kinect APE {:.1} mm",
                r.reps_paired,
                r.raw_kinect_ape_m * 1000.0
            );
        }
        None => {
            let cfg = SyntheticConfig {
                seed: a.seed,
                ..if a.quick {
                    SyntheticConfig::quick()
                } else {
                    SyntheticConfig::default()
                }
            };
            let bar = Progress::new("generating motion and simulating the Kinect");
            bar.update(0, 1, "");
            let (fp, frames) = write_synthetic(&ds_dir, &cfg)?;
            bar.update(1, 1, "");
            println!(
                "{} synthetic subjects x 11 activities x {} repetitions: {frames} frames (dataset {fp})",
                cfg.train_subjects + cfg.valid_subjects + cfg.test_subjects,
                cfg.repetitions
            );
        }
    }
    println!("[2/3] training (fast preset)");
    crate::train::run(crate::train::TrainArgs {
        iterations: a.quick.then_some(1),
        augment: a.quick.then_some(0),
        ..crate::train::TrainArgs::preset(
            ds_dir.clone(),
            model_dir.clone(),
            skelfix::training::drnn::Preset::Fast,
        )
    })?;
    println!("[3/3] evaluating every tracker and baseline, writing the report");
    crate::report::run(crate::report::ReportArgs {
        dataset: ds_dir,
        model: model_dir,
        out: report_dir.clone(),
        split: skelfix::dataset::Split::Test,
        methods: None,
        skeleton_exercises: 4,
    })?;
    println!(
        "demo finished in {:.0} s: {}",
        started.elapsed().as_secs_f64(),
        report_dir.join("report.html").display()
    );
    Ok(())
}
