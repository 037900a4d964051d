//! Ablations of the guard, judged as the cross-domain suite judges methods: UI-PRMD's test
//! split, the simulated domain sweeps and raw recordings from other sources, per variant.
//! `cargo run --release -p skelfix --example guard_probe -- DATASET MODEL|shipped REC...`
//! (`$(cat out/suite-args.txt)`-style `--recording` flags are accepted too). Prints one row a
//! variant: test APE (mm) / AJE (m/frame³), worst sweep APE against raw, and the suite's
//! worse-than-raw checks by kind with the mean still-joint added motion on the recordings.

use skelfix::dataset;
use skelfix::experiment::suite::{run_suite, SuiteInputs};
use skelfix::refine::baselines::{kalman, BaselineConfig, KalmanCvParams};
use skelfix::refine::drnn::Model;
use skelfix::refine::fusion::trackers;
use skelfix::refine::guarded::{BonePass, GuardConfig, Guarded};
use skelfix::refine::Refiner;
use skelfix::simulator::domain::standard_sweep;

fn variants() -> Vec<(&'static str, GuardConfig)> {
    let d = GuardConfig::default;
    vec![
        ("default", d()),
        (
            "mean vel",
            GuardConfig {
                still_from_mean_velocity: true,
                ..d()
            },
        ),
        (
            "mean vel+.2",
            GuardConfig {
                still_from_mean_velocity: true,
                follow_velocity_time_s: 0.2,
                ..d()
            },
        ),
        (
            "still vel .3",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.15),
                ..d()
            },
        ),
        (
            "still vel .6",
            GuardConfig {
                follow_velocity_time_s: 0.6,
                follow_velocity_below_m_per_s: Some(0.15),
                ..d()
            },
        ),
        (
            "still vel .6 <.08",
            GuardConfig {
                follow_velocity_time_s: 0.6,
                follow_velocity_below_m_per_s: Some(0.08),
                ..d()
            },
        ),
        (
            "v0.2<0.1",
            GuardConfig {
                follow_velocity_time_s: 0.2,
                follow_velocity_below_m_per_s: Some(0.1),
                ..d()
            },
        ),
        (
            "v0.3<0.1",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.1),
                ..d()
            },
        ),
        (
            "v0.2<0.15",
            GuardConfig {
                follow_velocity_time_s: 0.2,
                follow_velocity_below_m_per_s: Some(0.15),
                ..d()
            },
        ),
        (
            "v0.3<0.12",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.12),
                ..d()
            },
        ),
        (
            "v.3<.1 r1.3",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.1),
                jerk_ratio_max: 1.3,
                ..d()
            },
        ),
        (
            "v.3<.1 r1.2",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.1),
                jerk_ratio_max: 1.2,
                ..d()
            },
        ),
        (
            "v.4<.1",
            GuardConfig {
                follow_velocity_time_s: 0.4,
                follow_velocity_below_m_per_s: Some(0.1),

                ..d()
            },
        ),
        (
            "v0.2<0.08",
            GuardConfig {
                follow_velocity_time_s: 0.2,
                follow_velocity_below_m_per_s: Some(0.08),
                ..d()
            },
        ),
        (
            "v0.3<0.08",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.08),
                ..d()
            },
        ),
        (
            "v0.3<0.06",
            GuardConfig {
                follow_velocity_time_s: 0.3,
                follow_velocity_below_m_per_s: Some(0.06),
                ..d()
            },
        ),
        (
            "v0.5<0.06",
            GuardConfig {
                follow_velocity_time_s: 0.5,
                follow_velocity_below_m_per_s: Some(0.06),
                ..d()
            },
        ),
        (
            "rigid ends",
            GuardConfig {
                bound_extremities: false,
                ..d()
            },
        ),
        (
            "safe only",
            GuardConfig {
                max_correction_m: 1e-9,
                ..d()
            },
        ),
        (
            "no follow",
            GuardConfig {
                correction_follow: f64::INFINITY,
                ..d()
            },
        ),
        (
            "follow .7",
            GuardConfig {
                correction_follow: 0.7,
                ..d()
            },
        ),
        (
            "follow .6",
            GuardConfig {
                correction_follow: 0.6,
                ..d()
            },
        ),
        (
            "follow .5",
            GuardConfig {
                correction_follow: 0.5,
                ..d()
            },
        ),
        (
            "follow 1",
            GuardConfig {
                correction_follow: 1.0,
                ..d()
            },
        ),
        (
            "local",
            GuardConfig {
                bone_pass: BonePass::Local,
                ..d()
            },
        ),
        (
            "chained",
            GuardConfig {
                bone_pass: BonePass::Chained,
                ..d()
            },
        ),
        (
            "no bones",
            GuardConfig {
                fix_bone_lengths: false,
                ..d()
            },
        ),
        (
            "tol .03",
            GuardConfig {
                bone_tolerance: 0.03,
                ..d()
            },
        ),
        (
            "previous",
            GuardConfig {
                bone_pass: BonePass::Local,
                bone_tolerance: 0.03,
                correction_follow: f64::INFINITY,
                ..d()
            },
        ),
    ]
}

fn main() -> skelfix::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ds = dataset::load(std::path::Path::new(&args[0]))?;
    let model = if args[1] == "shipped" {
        Model::shipped()?
    } else {
        Model::load(std::path::Path::new(&args[1]))?
    };
    let mut recordings = Vec::new();
    for p in args[2..].iter().filter(|a| *a != "--recording") {
        let path = std::path::Path::new(p);
        let name = path.file_name().and_then(|s| s.to_str()).unwrap_or(p);
        recordings.push((
            name.to_string(),
            skelfix::io::read(path, &Default::default())?,
        ));
    }
    let sweep = if std::env::var_os("PROBE_NO_SWEEP").is_some() {
        Vec::new()
    } else {
        standard_sweep()
    };
    if let Some(v) = std::env::var_os("PROBE_JOINTS") {
        // Per joint, the still-joint added motion of one variant pooled over the recordings:
        // where the motion comes from.
        let v = v.to_string_lossy().to_string();
        let cfg = variants().into_iter().find(|x| x.0 == v).map(|x| x.1);
        let safe = BaselineConfig::new(&kalman::CV_FAMILY, &KalmanCvParams::default())
            .build("kalman-cv")?;
        let mut g = Guarded::new("g", trackers::kf(&model)?, safe, cfg.unwrap_or_default())?;
        for j in skelfix::skeleton::JointId::ALL {
            let mut acc = skelfix::metrics::naturalness::NaturalnessAccumulator::default();
            for (_, raw) in &recordings {
                let input = skelfix::refine::at_working_rate(raw)?.unwrap_or(raw.clone());
                let mut out = skelfix::refine::run(&mut g, &input)?;
                let mut r = raw.clone();
                r.joints = skelfix::skeleton::JointMask::of(&[j]);
                out.joints = r.joints;
                acc.add(&r, &out);
            }
            let n = acc.finish();
            println!(
                "{:<14} windows {:>6} added {:>6.2} mm (raw rms {:.2})",
                j.name(),
                n.still_windows,
                n.still_added_motion_mm.unwrap_or(f64::NAN),
                n.still_raw_rms_mm.unwrap_or(f64::NAN)
            );
        }
        return Ok(());
    }
    let inputs = SuiteInputs {
        dataset: Some(&ds),
        recordings,
        sweep,
        sim: Default::default(),
        seed: 7,
        max_sweep_reps: 20,
    };
    // PROBE_ONLY=a,b runs only those variants.
    let only = std::env::var("PROBE_ONLY").ok();
    let variants: Vec<_> = variants()
        .into_iter()
        .filter(|v| only.as_ref().is_none_or(|o| o.split(',').any(|x| x == v.0)))
        .collect();
    let names: Vec<&str> = variants.iter().map(|v| v.0).collect();
    let safe =
        || BaselineConfig::new(&kalman::CV_FAMILY, &KalmanCvParams::default()).build("kalman-cv");
    let mut build = |id: &str| -> skelfix::Result<Box<dyn Refiner>> {
        let cfg = variants.iter().find(|v| v.0 == id).map(|v| v.1.clone());
        Ok(Box::new(Guarded::new(
            id,
            trackers::kf(&model)?,
            safe()?,
            cfg.unwrap_or_default(),
        )?))
    };
    let report = run_suite(&inputs, &names, &mut build, &mut |_| {})?;
    println!(
        "{:<10} {:>8} {:>8} {:>14} {:>5} {:>5} {:>6} {:>7}",
        "variant", "APE mm", "AJE", "sweep/raw max", "jerk", "CV", "still", "still+"
    );
    for m in &report.methods {
        let count = |k: &str| m.worse_than_raw.iter().filter(|w| w.contains(k)).count();
        let still: Vec<f64> = m
            .recordings
            .iter()
            .filter_map(|r| r.method.still_added_motion_mm)
            .collect();
        let sweep_ratio = m
            .sweep
            .iter()
            .map(|s| s.method_ape_m / s.raw_ape_m)
            .fold(f64::NAN, f64::max);
        let (ape, aje) = m
            .ui_prmd
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |u| (u.ape_m, u.aje_m_per_frame3));
        println!(
            "{:<10} {:>8.1} {:>8.6} {:>14.3} {:>5} {:>5} {:>6} {:>7.2}",
            m.method,
            ape * 1e3,
            aje,
            sweep_ratio,
            count("jerk median"),
            count("bone-length CV"),
            count("still-joint"),
            still.iter().sum::<f64>() / still.len().max(1) as f64
        );
        // PROBE_LIST=1 also prints every check worse than raw.
        if std::env::var_os("PROBE_LIST").is_some() {
            for w in &m.worse_than_raw {
                println!("    {w}");
            }
        }
    }
    Ok(())
}
