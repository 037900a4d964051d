//! `skelfix simulate --mocap FILE -o OUT`: what a Kinect v2 would report for a mocap clip;
//! `skelfix simulate calibrate --dataset D -o sim.json`: fit the simulator on the training
//! subjects; `skelfix simulate check --dataset D [--params sim.json]`: the realism table on the
//! test subjects.

use crate::inspect::InputArgs;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use skelfix::dataset::{self, Split};
use skelfix::simulator::calibrate::{calibrate, realism_check};
use skelfix::simulator::kinect::{place_camera, simulate, Placement, SimConfig};
use skelfix::skeleton::Sequence;
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SimulateArgs {
    #[command(subcommand)]
    pub command: Option<SimulateCommand>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Subcommand)]
pub enum SimulateCommand {
    /// Fit the simulator's parameters on a paired dataset's training subjects.
    Calibrate(CalibrateArgs),
    /// Compare simulated and real Kinect on the test subjects, statistic by statistic.
    Check(CheckArgs),
}

#[derive(Args)]
pub struct RunArgs {
    /// Ground-truth joint positions: BVH, canonical CSV/JSONL, UI-PRMD Vicon, ...
    #[arg(long)]
    pub mocap: Option<PathBuf>,
    /// Output recording (.csv or .jsonl); dropped frames are absent, as in a real stream.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulator parameters (JSON from `simulate calibrate`; default: the built-in calibration).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// `front` places a sensor in front of the subject (y-up world clips); `as-is` takes the
    /// input as already in the sensor's camera space.
    #[arg(long, default_value = "front")]
    pub camera: String,
    /// Sensor distance from the subject (m), with `--camera front`.
    #[arg(long, default_value_t = 3.0)]
    pub distance: f64,
    /// Sensor height above the floor (m), with `--camera front`.
    #[arg(long, default_value_t = 1.3)]
    pub height: f64,
    #[command(flatten)]
    pub input: InputArgs,
}

#[derive(Args)]
pub struct CalibrateArgs {
    #[arg(long)]
    pub dataset: PathBuf,
    #[arg(short, long)]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct CheckArgs {
    #[arg(long)]
    pub dataset: PathBuf,
    #[arg(long)]
    pub params: Option<PathBuf>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON rows instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn load_params(path: Option<&Path>) -> Result<SimConfig> {
    let cfg = match path {
        None => SimConfig::default(),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?
        }
    };
    cfg.validate()?;
    Ok(cfg)
}

pub fn run(a: SimulateArgs) -> Result<()> {
    match a.command {
        Some(SimulateCommand::Calibrate(c)) => {
            let ds = dataset::load(&c.dataset)
                .with_context(|| format!("loading {}", c.dataset.display()))?;
            let train: Vec<_> = ds.split(Split::Train).collect();
            let cfg = calibrate(&train, &SimConfig::default())?;
            std::fs::write(&c.out, serde_json::to_string_pretty(&cfg)?)
                .with_context(|| format!("writing {}", c.out.display()))?;
            println!(
                "calibrated on {} training repetitions: drift rho {:.3}, offset spread {:.1} mm; wrote {}",
                train.len(),
                cfg.drift_rho,
                cfg.offset_spread_m * 1000.0,
                c.out.display()
            );
            Ok(())
        }
        Some(SimulateCommand::Check(c)) => {
            let ds = dataset::load(&c.dataset)
                .with_context(|| format!("loading {}", c.dataset.display()))?;
            let cfg = load_params(c.params.as_deref())?;
            let test: Vec<_> = ds.split(Split::Test).collect();
            let rows = realism_check(&test, &cfg, c.seed)?;
            if c.json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
                return Ok(());
            }
            println!(
                "realism check on {} test repetitions (simulated from their mocap)",
                test.len()
            );
            println!("| statistic | real | simulated | ratio |");
            println!("|---|---|---|---|");
            for r in &rows {
                println!(
                    "| {} | {:.4} | {:.4} | {:.2} |",
                    r.statistic,
                    r.real,
                    r.simulated,
                    r.ratio()
                );
            }
            Ok(())
        }
        None => {
            let r = a.run;
            let (Some(mocap), Some(out)) = (&r.mocap, &r.out) else {
                bail!("give --mocap FILE -o OUT (or a subcommand: calibrate, check)");
            };
            let cfg = load_params(r.params.as_deref())?;
            let seq = skelfix::io::read(mocap, &r.input.options()?)?;
            let cam = match r.camera.as_str() {
                "front" => place_camera(
                    &seq,
                    &Placement {
                        distance_m: r.distance,
                        height_m: r.height,
                    },
                )?,
                "as-is" => seq,
                other => bail!("--camera {other:?}: expected front or as-is"),
            };
            let frames = simulate(&cam, &cfg, r.seed)?;
            let mut stream = Sequence::new(cam.joints, cam.source.clone());
            stream.source.format = "skelfix-simulated-kinect".into();
            stream.frames = frames.iter().flatten().copied().collect();
            skelfix::io::write(out, &stream)?;
            println!(
                "simulated {} frames ({} dropped) into {}",
                stream.len(),
                frames.len() - stream.len(),
                out.display()
            );
            Ok(())
        }
    }
}
