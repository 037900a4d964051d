//! The binary end to end, in temporary folders, on inputs the tests write.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skelfix"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skelfix-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn csv_fixture() -> String {
    let mut s = String::from("time,SpineBase_x,SpineBase_y,SpineBase_z,SpineBase_state,SpineMid_x,SpineMid_y,SpineMid_z,SpineMid_state\n");
    for i in 0..30 {
        let t = i as f64 / 30.0;
        s.push_str(&format!(
            "{t},0.1,{},2.0,2,0.1,{},2.0,2\n",
            0.01 * t,
            0.3 + 0.01 * t
        ));
    }
    s
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        vec!["--help"],
        vec!["inspect", "--help"],
        vec!["convert", "--help"],
        vec!["dataset", "ui-prmd", "--help"],
        vec!["train", "--help"],
        vec!["eval", "--help"],
        vec!["refine", "--help"],
        vec!["report", "--help"],
        vec!["bench", "--help"],
    ] {
        let o = bin().args(&sub).output().unwrap();
        assert!(o.status.success(), "{sub:?}");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("Usage"),
            "{sub:?}"
        );
    }
}

#[test]
fn inspect_json_and_convert_round_trip() {
    let d = tmp("inspect");
    let csv = d.join("a.csv");
    std::fs::write(&csv, csv_fixture()).unwrap();
    let o = bin()
        .args(["inspect", "--json"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["frames"], 30);
    assert!((v["rate_hz"].as_f64().unwrap() - 30.0).abs() < 1e-6);
    assert!(
        v["median_jerk_m_per_s3"].as_f64().unwrap() < 1e-6,
        "constant velocity has no jerk"
    );
    let jsonl = d.join("a.jsonl");
    let o = bin()
        .arg("convert")
        .arg(&csv)
        .arg("-o")
        .arg(&jsonl)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = bin()
        .args(["inspect", "--json"])
        .arg(&jsonl)
        .output()
        .unwrap();
    let w: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(w["frames"], 30);
    assert_eq!(w["bones"], v["bones"]);
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let d = tmp("bad");
    let cases = [
        (
            "cols.csv",
            csv_fixture().replace("0.1,0.3", "0.3"),
            "fields",
        ),
        (
            "nan.csv",
            csv_fixture().replacen("0.1,", "NaN,", 2),
            "not finite",
        ),
        (
            "text.csv",
            csv_fixture().replacen(",2.0,2,", ",abc,2,", 1),
            "not a number",
        ),
    ];
    for (name, text, want) in cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        let o = bin().arg("inspect").arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(name) && err.contains(want) && !err.contains("panicked"),
            "{name}: {err}"
        );
        assert!(err.contains(&format!("{name}:2")), "names the line: {err}");
    }
    // A truncated gzip.
    let gz = d.join("cut.csv.gz");
    let mut bytes = vec![0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3];
    bytes.extend_from_slice(&[0x4b, 0x4c, 0x4a]);
    std::fs::write(&gz, bytes).unwrap();
    let o = bin().arg("inspect").arg(&gz).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("cut.csv.gz") && err.contains("gzip"), "{err}");
    // A missing file.
    let o = bin()
        .arg("inspect")
        .arg(d.join("nope.csv"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.csv"));
}

/// A classic filter needs no model: `refine --method holt-gesture` smooths a recording, keeps
/// its frames and joints, and a tracker without `--model` is a clear error.
#[test]
fn refine_with_a_baseline_needs_no_model() {
    let dir = tmp("refine");
    let (csv, out) = (dir.join("in.csv"), dir.join("out.csv"));
    std::fs::write(&csv, csv_fixture()).unwrap();
    let o = bin()
        .args(["refine", "--method", "holt-gesture"])
        .arg(&csv)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = skelfix::io::csv::read(&csv).unwrap();
    let b = skelfix::io::csv::read(&out).unwrap();
    assert_eq!(a.len(), b.len());
    assert_eq!(a.joints, b.joints);
    let o = bin()
        .args(["refine", "--method", "sknnkf"])
        .arg(&csv)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--model"));
}

/// The fresh-machine path, end to end and offline: `demo --quick` generates motion, simulates
/// the Kinect, trains, evaluates every tracker and baseline and writes the report with its
/// figures.
#[test]
fn quick_demo_writes_the_report() {
    let dir = tmp("demo");
    let o = bin()
        .args(["demo", "--quick", "-o"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(dir.join("report/report.md")).unwrap();
    for method in ["| sknnkf |", "| holt-gesture |", "| one-euro-tuned |"] {
        assert!(md.contains(method), "{method} missing from the report");
    }
    for fig in ["ape", "aje", "pareto", "skeletons", "jerk_histogram_paper"] {
        let png = std::fs::read(dir.join(format!("report/figures/{fig}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{fig}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
