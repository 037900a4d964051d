//! Tests on the real recordings in `../shared/data` (never copied into the project). They are
//! `#[ignore]`d, so a plain `cargo test` leaves them out on a machine without the data;
//! `.ci/run` adds `--include-ignored` when `../shared/data` exists, and then a missing file
//! fails the test.

use skelfix::dataset::{self, Split, UiPrmdConfig};
use skelfix::io::{self, ReadOptions};
use skelfix::JointId;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let p = root.join(rel);
    assert!(
        p.exists(),
        "{} not found: these tests need the real data in ../shared/data",
        p.display()
    );
    p
}

#[test]
#[ignore = "needs ../shared/data"]
fn ui_prmd_kinect_and_vicon_read() {
    let d = data("ui-prmd");
    let k = io::read(
        &d.join("kinect/positions/m01_s01_e01_positions.txt.gz"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(k.len(), 73);
    // Camera space: the subject stands 2.2-2.6 m in front of the sensor.
    let z = k.frames[0].position(JointId::SpineBase).z;
    assert!((2.0..2.8).contains(&z), "SpineBase z = {z}");
    let v = io::read(
        &d.join("vicon/positions/m01_s01_e01_positions.txt.gz"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(v.len(), 191);
    assert!((v.rate().unwrap() - 100.0).abs() < 1e-9);
    // Joint centres make a body: SpineBase-SpineShoulder about 0.4-0.6 m apart.
    let f = &v.frames[0];
    let trunk = (f.position(JointId::SpineShoulder) - f.position(JointId::SpineBase)).norm();
    assert!((0.3..0.7).contains(&trunk), "trunk {trunk}");
}

#[test]
#[ignore = "needs ../shared/data"]
fn ui_prmd_pairs_one_exercise_within_target() {
    let d = data("ui-prmd");
    let out = std::env::temp_dir().join(format!("skelfix-ds-test-{}", std::process::id()));
    let cfg = UiPrmdConfig {
        exercises: vec![2],
        ..Default::default()
    };
    let report = dataset::build(&d, &out, &cfg, &|_, _| {}).unwrap();
    assert_eq!(report.reps_total, 100);
    assert!(report.reps_paired >= 95, "{} paired", report.reps_paired);
    assert!(
        report.raw_kinect_ape_m <= 0.060,
        "APE {}",
        report.raw_kinect_ape_m
    );
    assert_eq!(
        report.reps_paired + report.excluded.len(),
        report.reps_total
    );
    // The stored pairs load back, split by subject, with the report's counts.
    let ds = dataset::load(&out).unwrap();
    assert_eq!(ds.reps.len(), report.reps_paired);
    assert_eq!(ds.fingerprint, report.fingerprint);
    for r in &ds.reps {
        let want = if r.info.subject <= 6 {
            Split::Train
        } else if r.info.subject == 7 {
            Split::Valid
        } else {
            Split::Test
        };
        assert_eq!(r.info.split, want);
        assert_eq!(r.kinect.len(), r.mocap.len());
    }
    assert_eq!(ds.frames_in(Split::Test), report.splits["test"].frames);
    let ape = dataset::ui_prmd::ape_paper(&ds.reps[0].kinect, &ds.reps[0].mocap);
    assert!(
        (ape - ds.reps[0].info.kinect_ape_m).abs() < 1e-4,
        "f32 storage keeps the error"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
#[ignore = "needs ../shared/data"]
fn ui_prmd_mirrored_recording_is_detected() {
    let d = data("ui-prmd");
    let out = std::env::temp_dir().join(format!("skelfix-ds-mirror-{}", std::process::id()));
    let cfg = UiPrmdConfig {
        exercises: vec![3],
        train_subjects: vec![1, 2],
        valid_subjects: vec![],
        test_subjects: vec![],
        ..Default::default()
    };
    let report = dataset::build(&d, &out, &cfg, &|_, _| {}).unwrap();
    let mirrored: Vec<&str> = report
        .recordings
        .iter()
        .filter(|r| r.mirrored)
        .map(|r| r.recording.as_str())
        .collect();
    assert_eq!(mirrored, vec!["m03_s01"]);
    assert!(report
        .flags
        .iter()
        .any(|f| f.rep.starts_with("m03_s01") && f.flag.contains("mirrored")));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
#[ignore = "needs ../shared/data"]
fn bvh_rigs_read_in_metres() {
    let d = data("mocap-clips");
    for (file, rig) in [
        (
            "bandai-namco-research-motiondataset/dataset-1/dataset-1_bow_normal_001.bvh",
            "bandai-namco",
        ),
        ("cmu-3dsmax_bvh11/131_01.bvh", "cmu-3dsmax"),
        ("cmu-mb_fairmotion/01_01.bvh", "cmu-motionbuilder"),
        ("cmu-daz_acRNN/martial/04.bvh", "cmu-daz"),
    ] {
        let s = io::read(&d.join(file), &ReadOptions::default()).unwrap();
        assert_eq!(s.source.joint_set, rig, "{file}");
        for j in skelfix::skeleton::PAPER_JOINTS {
            assert!(s.joints.contains(j), "{file} lacks {j:?}");
        }
        // A standing adult: neck 1.0-1.8 m above the ankles in the first frame (y up; CMU 131
        // is a small subject, 1.14 m, the same in the clip the source scaled to metres itself).
        let f = &s.frames[0];
        let h = f.position(JointId::Neck).y - f.position(JointId::AnkleLeft).y;
        assert!((1.0..1.8).contains(&h), "{file}: neck height {h}");
    }
}

#[test]
#[ignore = "needs ../shared/data"]
fn kinect_json_and_krajjat_tsv_read() {
    let d = data("krajjat-kinect-v2/test/test_sequences");
    let s = io::read(&d.join("test_sequence_kinect"), &ReadOptions::default()).unwrap();
    assert_eq!(s.len(), 12);
    assert!(s.frames[0].get(JointId::Head).is_some());
    let t = io::read(
        &d.join("sequence_ainhoa_trimmed.tsv"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(t.len(), 1100);
    assert_eq!(t.joints.len(), 21);
    let ins = skelfix::metrics::inspect(&t);
    assert!(
        ins.max_frame_gap_s.unwrap() > 0.15,
        "dropped frames show as a long gap"
    );
}

#[test]
#[ignore = "needs ../shared/data"]
fn bvh_unit_inference_matches_the_sources_own_scaling() {
    // cmu-mocap ships 131_01 in CMU units and, scaled by its source, in metres.
    let d = data("cmu-mocap");
    let raw = io::read(&d.join("131_01.bvh"), &ReadOptions::default()).unwrap();
    let metres = io::read(
        &d.join("scaled_131_01.bvh"),
        &ReadOptions {
            bvh_unit_m: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    for j in raw.joints.iter() {
        let (a, b) = (raw.frames[100].position(j), metres.frames[100].position(j));
        assert!((a - b).norm() < 1e-4, "{j:?}: {a:?} vs {b:?}");
    }
}
