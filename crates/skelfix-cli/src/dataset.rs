//! `skelfix dataset ...`

use crate::progress::Progress;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use skelfix::dataset::{self, UiPrmdConfig};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum DatasetCommand {
    /// Pair UI-PRMD's Kinect and Vicon recordings (time and rigid alignment, mocap joint centres).
    UiPrmd(UiPrmdArgs),
}

#[derive(Args)]
pub struct UiPrmdArgs {
    /// The UI-PRMD folder (with kinect/positions, kinect/angles, vicon/positions).
    pub dir: PathBuf,
    /// Output directory for pairs.skp and report.json.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Training subjects, comma-separated (default 1-6).
    #[arg(long, value_delimiter = ',')]
    pub train: Option<Vec<u32>>,
    /// Validation subjects (default 7).
    #[arg(long, value_delimiter = ',')]
    pub valid: Option<Vec<u32>>,
    /// Test subjects (default 8,9,10).
    #[arg(long, value_delimiter = ',')]
    pub test: Option<Vec<u32>>,
    /// Exclude repetitions whose aligned raw Kinect error exceeds this (metres).
    #[arg(long, default_value_t = 0.10)]
    pub max_rep_error: f64,
    /// Learn per-joint mocap offsets on the training subjects and apply them.
    #[arg(long)]
    pub joint_offsets: bool,
    /// Only these exercises (1-10), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub exercises: Option<Vec<u32>>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

pub fn run(cmd: DatasetCommand) -> Result<()> {
    match cmd {
        DatasetCommand::UiPrmd(a) => {
            let d = UiPrmdConfig::default();
            let cfg = UiPrmdConfig {
                train_subjects: a.train.unwrap_or(d.train_subjects),
                valid_subjects: a.valid.unwrap_or(d.valid_subjects),
                test_subjects: a.test.unwrap_or(d.test_subjects),
                max_rep_error_m: a.max_rep_error,
                joint_offsets: a.joint_offsets,
                exercises: a.exercises.unwrap_or_default(),
                threads: a.threads,
                ..d
            };
            let bar = Progress::new("pairing recordings");
            let report = dataset::build(&a.dir, &a.out, &cfg, &|done, total| {
                bar.update(done, total, "")
            })
            .with_context(|| format!("building the UI-PRMD dataset from {}", a.dir.display()))?;
            println!(
                "{} of {} repetitions paired ({} with both sides, {} excluded); raw Kinect APE {:.1} mm (median {:.1} mm, {:.1}% of joint-frames > 10 cm)",
                report.reps_paired,
                report.reps_total,
                report.reps_with_both_sides,
                report.excluded.len(),
                report.raw_kinect_ape_m * 1000.0,
                report.raw_kinect_median_error_m * 1000.0,
                report.share_joint_frames_over_10cm * 100.0
            );
            for (name, s) in &report.splits {
                println!(
                    "  {name:<5} subjects {:?}: {} reps, {} frames, APE {:.1} mm",
                    s.subjects,
                    s.reps,
                    s.frames,
                    s.raw_kinect_ape_m * 1000.0
                );
            }
            println!(
                "wrote {} and {}",
                a.out.join("pairs.skp").display(),
                a.out.join("report.json").display()
            );
            Ok(())
        }
    }
}
