//! Ablations of the guard on a paired dataset's test split: which part costs or buys what.
//! `cargo run --release -p skelfix --example guard_probe -- DATASET MODEL`

use skelfix::dataset::{self, Split};
use skelfix::metrics::accuracy::Accumulator;
use skelfix::refine::baselines::{kalman, BaselineConfig, KalmanCvParams};
use skelfix::refine::drnn::Model;
use skelfix::refine::fusion::trackers;
use skelfix::refine::guarded::{GuardConfig, Guarded};
use skelfix::refine::{run, Refiner};

fn main() -> skelfix::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let ds = dataset::load(std::path::Path::new(&args[1]))?;
    let model = Model::load(std::path::Path::new(&args[2]))?;
    let safe =
        || BaselineConfig::new(&kalman::CV_FAMILY, &KalmanCvParams::default()).build("kalman-cv");
    let variants: Vec<(&str, GuardConfig)> = vec![
        ("local", GuardConfig::default()),
        (
            "chained",
            GuardConfig {
                bones_chained: true,
                ..Default::default()
            },
        ),
        (
            "chained .3",
            GuardConfig {
                bones_chained: true,
                still_speed_m_per_s: 0.3,
                ..Default::default()
            },
        ),
        (
            "chained tol.06",
            GuardConfig {
                bones_chained: true,
                bone_tolerance: 0.06,
                ..Default::default()
            },
        ),
    ];
    {
        let mut g = Guarded::new("g", trackers::kf(&model)?, safe()?, GuardConfig::default())?;
        let mut sum = [0.0f64; 25];
        let mut n = 0usize;
        for r in ds.split(Split::Test) {
            g.reset();
            for f in &r.kinect.frames {
                g.step(f)?;
                for j in skelfix::skeleton::PAPER_JOINTS {
                    sum[j.index()] += g.confidence(j);
                }
                n += 1;
            }
        }
        for j in skelfix::skeleton::PAPER_JOINTS {
            print!("{}={:.2} ", j.name(), sum[j.index()] / n as f64);
        }
        println!();
        let mut bins = [(0.0f64, 0usize); 5];
        for r in ds.split(Split::Test) {
            g.reset();
            for (t, f) in r.kinect.frames.iter().enumerate() {
                g.step(f)?;
                let b = match t {
                    0..=9 => 0,
                    10..=19 => 1,
                    20..=39 => 2,
                    40..=79 => 3,
                    _ => 4,
                };
                bins[b].0 += g.body_confidence();
                bins[b].1 += 1;
            }
        }
        println!(
            "body confidence by frame: {:?}",
            bins.iter()
                .map(|(s, n)| format!("{:.2} ({n})", s / *n as f64))
                .collect::<Vec<_>>()
        );
    }
    for (name, cfg) in variants {
        let mut g: Box<dyn Refiner> =
            Box::new(Guarded::new("g", trackers::kf(&model)?, safe()?, cfg)?);
        let mut acc = Accumulator::default();
        for r in ds.split(Split::Test) {
            let est = run(g.as_mut(), &r.kinect)?;
            acc.add(&est, &r.mocap, &[]);
        }
        let m = acc.finish();
        let mut extra = String::new();
        for path in &args[3..] {
            let raw = skelfix::io::read(std::path::Path::new(path), &Default::default())?;
            let raw = skelfix::refine::at_working_rate(&raw)?.unwrap_or(raw);
            let out = run(g.as_mut(), &raw)?;
            if name == "never" {
                let mut gg =
                    Guarded::new("g", trackers::kf(&model)?, safe()?, GuardConfig::default())?;
                let mut c = Vec::new();
                for f in &raw.frames {
                    gg.step(f)?;
                    c.push(gg.body_confidence());
                }
                let n = c.len();
                c.sort_by(f64::total_cmp);
                println!(
                    "body confidence on {path}: p10 {:.2} p50 {:.2} p90 {:.2}",
                    c[n / 10],
                    c[n / 2],
                    c[9 * n / 10]
                );
            }
            let (a, b) = (
                skelfix::metrics::inspect(&raw),
                skelfix::metrics::inspect(&out),
            );
            let nat = skelfix::metrics::naturalness::naturalness(&raw, &out);
            extra += &format!(
                " | still+ {:.1} jerk {:.5}/{:.5} CV {:.3}/{:.3}",
                nat.still_added_motion_mm.unwrap_or(f64::NAN),
                b.median_jerk_m_per_frame3.unwrap_or(f64::NAN),
                a.median_jerk_m_per_frame3.unwrap_or(f64::NAN),
                b.bone_length_cv_mean.unwrap_or(f64::NAN),
                a.bone_length_cv_mean.unwrap_or(f64::NAN)
            );
        }
        println!(
            "{name:<10} APE {:.1} mm  AJE {:.5}  bone CV {:.4}{extra}",
            m.ape_m * 1e3,
            m.aje_m_per_frame3,
            m.bone_length_cv
        );
    }
    Ok(())
}
