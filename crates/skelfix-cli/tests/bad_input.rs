//! The bad-input matrix: per class of bad input and per format, the built binary must exit 1
//! with a message naming the file (and the value or line), never panic (101) or abort (134),
//! and never change its inputs. Inputs are generated here, in temporary folders.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skelfix"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skelfix-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    bin().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 1 (not a panic, abort or usage error) with every `want` in the message.
#[track_caller]
fn assert_error(case: &str, o: &Output, want: &[&str]) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{case}: exit {:?} (101 = panic, 134 = abort, None = signal)\n{err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{case}: {err}");
    for w in want {
        assert!(err.contains(w), "{case}: message lacks {w:?}:\n{err}");
    }
}

/// Runs `inspect` (with `extra` flags) on `file`; asserts a clean error naming the file and
/// each `want`, and that the file's bytes did not change.
#[track_caller]
fn inspect_fails(file: &Path, extra: &[&str], want: &[&str]) {
    let before = read_input(file);
    let mut args: Vec<&std::ffi::OsStr> = vec!["inspect".as_ref()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    args.push(file.as_os_str());
    let o = run(&args);
    let name = file.file_name().unwrap().to_string_lossy().into_owned();
    let mut all = vec![name.as_str()];
    all.extend_from_slice(want);
    assert_error(&format!("inspect {}", file.display()), &o, &all);
    assert_eq!(before, read_input(file), "{} changed", file.display());
}

/// A file's bytes, or a folder's files' bytes (Kinect JSON frames).
fn read_input(p: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    if p.is_dir() {
        let mut v: Vec<_> = std::fs::read_dir(p)
            .unwrap()
            .flatten()
            .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
            .collect();
        v.sort();
        v
    } else {
        vec![(p.to_path_buf(), std::fs::read(p).unwrap())]
    }
}

fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

// ---- generated inputs, one a format -------------------------------------------------------

const K2: [&str; 6] = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
];

fn pos(i: usize, j: usize) -> [f64; 3] {
    let t = i as f64 / 30.0;
    [
        0.1 * (t + j as f64).sin(),
        0.05 * j as f64 - 0.4,
        2.2 + 0.01 * t,
    ]
}

fn csv_text(frames: usize) -> String {
    let mut s = String::from("time");
    for n in K2 {
        s.push_str(&format!(",{n}_x,{n}_y,{n}_z,{n}_state"));
    }
    s.push('\n');
    for i in 0..frames {
        s.push_str(&format!("{:.6}", i as f64 / 30.0));
        for j in 0..K2.len() {
            let p = pos(i, j);
            s.push_str(&format!(",{:.6},{:.6},{:.6},2", p[0], p[1], p[2]));
        }
        s.push('\n');
    }
    s
}

fn jsonl_text(frames: usize) -> String {
    (0..frames)
        .map(|i| {
            let joints: Vec<String> = K2
                .iter()
                .enumerate()
                .map(|(j, n)| {
                    let p = pos(i, j);
                    format!(
                        "\"{n}\":{{\"pos\":[{},{},{}],\"state\":\"tracked\"}}",
                        p[0], p[1], p[2]
                    )
                })
                .collect();
            format!(
                "{{\"time\":{},\"joints\":{{{}}}}}\n",
                i as f64 / 30.0,
                joints.join(",")
            )
        })
        .collect()
}

/// CMU-3dsMax names (so the joint map is guessed), centimetres (so the unit is inferred).
const BVH_JOINTS: [(&str, Option<usize>, [f64; 3]); 13] = [
    ("Hips", None, [0.0, 0.0, 0.0]),
    ("LeftHip", Some(0), [9.0, -5.0, 0.0]),
    ("LeftKnee", Some(1), [0.0, -42.0, 0.0]),
    ("LeftAnkle", Some(2), [0.0, -40.0, 0.0]),
    ("RightHip", Some(0), [-9.0, -5.0, 0.0]),
    ("RightKnee", Some(4), [0.0, -42.0, 0.0]),
    ("RightAnkle", Some(5), [0.0, -40.0, 0.0]),
    ("Chest", Some(0), [0.0, 20.0, 0.0]),
    ("LowerNeck", Some(7), [0.0, 25.0, 0.0]),
    ("Neck", Some(8), [0.0, 8.0, 0.0]),
    ("Head", Some(9), [0.0, 12.0, 0.0]),
    ("LeftShoulder", Some(8), [17.0, 0.0, 0.0]),
    ("RightShoulder", Some(8), [-17.0, 0.0, 0.0]),
];

fn bvh_text(declared: &str, rows: usize) -> String {
    fn emit(i: usize, depth: usize, out: &mut String) {
        let (name, parent, off) = BVH_JOINTS[i];
        let pad = "  ".repeat(depth);
        let kw = if parent.is_none() { "ROOT" } else { "JOINT" };
        out.push_str(&format!(
            "{pad}{kw} {name}\n{pad}{{\n{pad}  OFFSET {} {} {}\n",
            off[0], off[1], off[2]
        ));
        if parent.is_none() {
            out.push_str(&format!(
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            ));
        } else {
            out.push_str(&format!(
                "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation\n"
            ));
        }
        let kids: Vec<usize> = (0..BVH_JOINTS.len())
            .filter(|k| BVH_JOINTS[*k].1 == Some(i))
            .collect();
        if kids.is_empty() {
            out.push_str(&format!(
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 -3 0\n{pad}  }}\n"
            ));
        }
        for k in kids {
            emit(k, depth + 1, out);
        }
        out.push_str(&format!("{pad}}}\n"));
    }
    let mut s = String::from("HIERARCHY\n");
    emit(0, 0, &mut s);
    s.push_str(&format!(
        "MOTION\nFrames: {declared}\nFrame Time: 0.0333333\n"
    ));
    let n = 6 + 3 * (BVH_JOINTS.len() - 1);
    for r in 0..rows {
        let vals: Vec<String> = (0..n)
            .map(|k| {
                if k == 1 {
                    "95".into()
                } else {
                    format!("{}", (k + r) % 7)
                }
            })
            .collect();
        s.push_str(&vals.join(" "));
        s.push('\n');
    }
    s
}

fn kinect_frame(state: &str) -> String {
    let joints: Vec<String> = (0..25)
        .map(|j| {
            let p = pos(0, j);
            format!(
                "{{\"JointType\":{j},\"TrackingState\":{},\"Position\":{{\"X\":{},\"Y\":{},\"Z\":{}}}}}",
                if j == 3 { state } else { "2" },
                p[0],
                p[1],
                p[2]
            )
        })
        .collect();
    format!(
        "{{\"Timestamp\":1000,\"Bodies\":[{{\"IsTracked\":true,\"Joints\":[{}]}}]}}",
        joints.join(",")
    )
}

fn tsv_text(frames: usize) -> String {
    let mut s = String::from("FrameID\t1\nSensorID\t0\nTimestamp");
    for n in K2 {
        s.push_str(&format!("\t{n}_X\t{n}_Y\t{n}_Z"));
    }
    s.push('\n');
    for i in 0..frames {
        s.push_str(&format!("{}", i as f64 * 0.06));
        for j in 0..K2.len() {
            let p = pos(i, j);
            s.push_str(&format!("\t{}\t{}\t{}", p[0], p[1], p[2]));
        }
        s.push('\n');
    }
    s
}

fn ntu_text(declared: &str, frames: usize) -> String {
    let mut s = format!("{declared}\n");
    for i in 0..frames {
        s.push_str("1\n72057594037931101 0 1 1 1 1 0 0.1 0.2 2\n25\n");
        for j in 0..25 {
            let p = pos(i, j);
            s.push_str(&format!(
                "{} {} {} 250.1 200.2 960.5 540.4 0.9 0.1 0.1 0.1 2\n",
                p[0], p[1], p[2]
            ));
        }
    }
    s
}

fn ui_prmd_row(cols: usize, v: &str) -> String {
    let mut r: Vec<String> = (0..cols).map(|k| format!("{}", (k % 7) as f64)).collect();
    r[4] = v.to_string();
    r.join(",") + "\n"
}

/// A UI-PRMD Kinect repetition in the dataset's folder layout; returns the positions file.
fn ui_prmd_kinect(dir: &Path, value: &str) -> PathBuf {
    write(
        dir,
        "kinect/angles/m01_s01_e01_angles.txt",
        ui_prmd_row(66, "0").repeat(3),
    );
    write(
        dir,
        "kinect/positions/m01_s01_e01_positions.txt",
        ui_prmd_row(66, "1").repeat(2) + &ui_prmd_row(66, value),
    )
}

/// One valid file of every format, by format id.
fn valid_inputs(dir: &Path) -> Vec<(&'static str, PathBuf)> {
    let kj = dir.join("kinect-frames");
    write(&kj, "frame_1.json", kinect_frame("2"));
    vec![
        ("csv", write(dir, "ok.csv", csv_text(4))),
        ("jsonl", write(dir, "ok.jsonl", jsonl_text(4))),
        ("ui-prmd-kinect", ui_prmd_kinect(&dir.join("uiprmd"), "1")),
        (
            "ui-prmd-vicon",
            write(
                dir,
                "m01_s01_e01_vicon.txt",
                ui_prmd_row(117, "5").repeat(3),
            ),
        ),
        ("bvh", write(dir, "ok.bvh", bvh_text("3", 3))),
        ("kinect-json", kj),
        ("krajjat-tsv", write(dir, "ok.tsv", tsv_text(4))),
        ("ntu", write(dir, "ok.skeleton", ntu_text("2", 2))),
    ]
}

// ---- the matrix ----------------------------------------------------------------------------

#[test]
fn every_format_id_is_accepted_and_reads_its_format() {
    let d = tmp("formats");
    let help =
        String::from_utf8_lossy(&run(&["inspect".as_ref(), "--help".as_ref()]).stdout).into_owned();
    for f in skelfix::io::Format::ALL {
        assert!(help.contains(f.id()), "--help does not list {}", f.id());
    }
    // Each generated fixture reads under its own --format (the formats without a fixture
    // here are covered by the parser check below).
    let inputs = valid_inputs(&d);
    for (id, file) in &inputs {
        assert!(
            skelfix::io::Format::from_id(id).is_some(),
            "{id} not in Format::ALL"
        );
        let before = read_input(file);
        let o = run(&[
            "inspect".as_ref(),
            "--json".as_ref(),
            "--format".as_ref(),
            id.as_ref(),
            file.as_os_str(),
        ]);
        assert!(o.status.success(), "--format {id}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["frames"].as_u64().unwrap() >= 1, "{id}: {v}");
        assert_eq!(before, read_input(file));
    }
    // Every id is accepted by the parser even when the file is missing: the error is about
    // the file (exit 1), not the option (exit 2).
    for f in skelfix::io::Format::ALL {
        let o = run(&[
            "inspect".as_ref(),
            "--format".as_ref(),
            f.id().as_ref(),
            d.join("missing.x").as_os_str(),
        ]);
        assert_error(&format!("--format {}", f.id()), &o, &["missing.x"]);
    }
    let o = run(&[
        "inspect".as_ref(),
        "--format".as_ref(),
        "c3d".as_ref(),
        inputs[0].1.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2), "an unknown id is a usage error");
    assert!(
        stderr(&o).contains("krajjat-tsv"),
        "lists the ids: {}",
        stderr(&o)
    );
}

#[test]
fn huge_counts_are_errors_not_aborts() {
    let d = tmp("counts");
    let f = write(&d, "huge.bvh", bvh_text("99999999999999", 3));
    inspect_fails(&f, &[], &["99999999999999"]);
    let f = write(&d, "overflow.bvh", bvh_text("999999999999999999999999", 3));
    inspect_fails(&f, &[], &["999999999999999999999999"]);
    let f = write(
        &d,
        "channels.bvh",
        bvh_text("3", 3).replacen("CHANNELS 3", "CHANNELS 4000000000", 1),
    );
    inspect_fails(&f, &[], &["4000000000"]);
    let f = write(&d, "frames.skeleton", ntu_text("1000000000000000", 2));
    inspect_fails(&f, &[], &["1000000000000000"]);
    let f = write(
        &d,
        "bodies.skeleton",
        ntu_text("2", 2).replacen("\n1\n", "\n99999999999\n", 1),
    );
    inspect_fails(&f, &[], &["99999999999"]);
    let f = write(
        &d,
        "joints.skeleton",
        ntu_text("2", 2).replacen("\n25\n", "\n4294967296\n", 1),
    );
    inspect_fails(&f, &[], &["4294967296"]);
}

/// A model whose `model.json` asks for an absurd window, and a dataset whose header claims more
/// frames than the file holds: errors at load, before anything is sized by them.
#[test]
fn absurd_model_and_dataset_headers_are_errors() {
    use skelfix::refine::drnn::{Model, NetworkConfig, TrainedNet};
    let d = tmp("model");
    let input = write(&d, "in.csv", csv_text(4));
    let config = NetworkConfig {
        hidden: vec![2],
        recurrent_layer: 0,
        ..Default::default()
    };
    let net = TrainedNet::untrained(config, 7, 1, 1.0, 1.0).unwrap();
    let model = Model {
        dataset_fingerprint: "0".into(),
        preset: "test".into(),
        networks: [(skelfix::refine::drnn::NetworkKind::Pdrnn, net)]
            .into_iter()
            .collect(),
        kalman: None,
    };
    let mdir = d.join("model");
    model.save(&mdir).unwrap();
    let mj = mdir.join("model.json");
    let text = std::fs::read_to_string(&mj).unwrap();
    let bad = text.replacen("\"window\": 7", "\"window\": 1000000000000", 1);
    assert_ne!(text, bad, "the fixture has a window");
    std::fs::write(&mj, bad).unwrap();
    let before = read_input(&mdir);
    let out = d.join("out.csv");
    let o = run(&[
        "refine".as_ref(),
        "--method".as_ref(),
        "pdrnn".as_ref(),
        "--model".as_ref(),
        mdir.as_os_str(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_error(
        "model window",
        &o,
        &["model.json", "window", "1000000000000"],
    );
    assert_eq!(before, read_input(&mdir));
    assert!(!out.exists());

    // pairs.skp whose first repetition claims 10^15 frames (checksum recomputed, so the
    // count check itself is what stops it).
    use skelfix::dataset::store;
    let seq = skelfix::io::csv::read(&input).unwrap();
    let header = store::Header {
        format_version: store::FORMAT_VERSION,
        joints: seq.joints.iter().collect(),
        frame_rate_hz: 30.0,
        reps: vec![store::RepInfo {
            id: "m01_s01_e01".into(),
            exercise: 1,
            subject: 1,
            repetition: 1,
            split: store::Split::Train,
            n_frames: seq.len(),
            time_scale: 1.0,
            time_offset_s: 0.0,
            kinect_ape_m: 0.0,
        }],
        config: serde_json::Value::Null,
    };
    let ddir = d.join("ds");
    std::fs::create_dir_all(&ddir).unwrap();
    store::write(&ddir, &header, &[(seq.clone(), seq.clone())]).unwrap();
    let pairs = ddir.join(store::PAIRS_FILE);
    let bytes = std::fs::read(&pairs).unwrap();
    let find = format!("\"n_frames\":{}", seq.len());
    let hay = String::from_utf8_lossy(&bytes).into_owned();
    let at = hay.find(&find).expect("n_frames in the header");
    // Same width, so the header length stays right: 4 frames -> 9 frames... and a
    // many-digit claim by widening the header would need a new length; keep width.
    let mut bad = bytes.clone();
    bad[at + find.len() - 1] = b'9';
    let body = bad.len() - 8;
    let sum = store::fnv1a64(&bad[..body]);
    bad[body..].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(&pairs, &bad).unwrap();
    let o = run(&[
        "refine".as_ref(),
        "--method".as_ref(),
        "holt-gesture".as_ref(),
        "--dataset".as_ref(),
        ddir.as_os_str(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_error("dataset frames", &o, &["pairs.skp", "9 frames"]);
    assert_eq!(bad, std::fs::read(&pairs).unwrap());
}

#[test]
fn truncated_files_are_errors() {
    let d = tmp("truncated");
    let cut = |s: String, keep: usize| s[..keep.min(s.len())].to_string();
    let csv = csv_text(4);
    let f = write(&d, "cut.csv", cut(csv.clone(), csv.rfind(',').unwrap()));
    inspect_fails(&f, &[], &["cut.csv:5", "fields"]);
    let j = jsonl_text(3);
    let f = write(&d, "cut.jsonl", cut(j.clone(), j.len() - 30));
    inspect_fails(&f, &[], &["cut.jsonl:3"]);
    let f = write(&d, "cut.bvh", bvh_text("5", 3));
    inspect_fails(&f, &[], &["5 frames", "truncated"]);
    let n = ntu_text("2", 2);
    let f = write(&d, "cut.skeleton", cut(n.clone(), n.len() / 2));
    inspect_fails(&f, &[], &[]);
    let t = tsv_text(3);
    let f = write(&d, "cut.tsv", cut(t.clone(), t.rfind('\t').unwrap()));
    inspect_fails(&f, &[], &["cut.tsv:6", "fields"]);
    let k = kinect_frame("2");
    let f = write(&d, "cut.json", cut(k.clone(), k.len() / 2));
    inspect_fails(&f, &["--format", "kinect-json"], &[]);
    let f = write(&d, "cut_vicon.txt", ui_prmd_row(117, "1") + "1,2,3");
    inspect_fails(
        &f,
        &["--format", "ui-prmd-vicon"],
        &["cut_vicon.txt:2", "3 columns"],
    );
    // A gzip stream cut short.
    let f = write(
        &d,
        "cut.csv.gz",
        [0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0x4b, 0x4c],
    );
    inspect_fails(&f, &[], &["gzip"]);
}

#[test]
fn more_rows_than_declared_are_not_dropped() {
    let d = tmp("extra");
    // NTU: lines after the declared frames are an error (they cannot be placed).
    let f = write(&d, "extra.skeleton", ntu_text("1", 2));
    inspect_fails(&f, &[], &["after the last of the 1 frames"]);
    // BVH: every row is read, with a warning naming the count.
    let f = write(&d, "extra.bvh", bvh_text("2", 5));
    let o = run(&["inspect".as_ref(), "--json".as_ref(), f.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["frames"], 5, "no row dropped");
    assert!(
        stderr(&o).contains("warning") && stderr(&o).contains("2 frames"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn non_finite_and_absurd_values_are_errors() {
    let d = tmp("values");
    let csv = csv_text(3);
    for (name, v) in [
        ("nan", "NaN"),
        ("inf", "inf"),
        ("ninf", "-inf"),
        ("big", "1e308"),
    ] {
        let f = write(
            &d,
            &format!("{name}.csv"),
            csv.replacen(",2.200000,", &format!(",{v},"), 1),
        );
        inspect_fails(&f, &[], &[]);
        let f = write(
            &d,
            &format!("{name}.tsv"),
            tsv_text(3).replacen("\t2.2\t", &format!("\t{v}\t"), 1),
        );
        inspect_fails(&f, &[], &[]);
        let f = write(
            &d,
            &format!("{name}.skeleton"),
            ntu_text("2", 2).replacen(" 2.2 ", &format!(" {v} "), 1),
        );
        inspect_fails(&f, &[], &[]);
        let f = write(
            &d,
            &format!("{name}_vicon.txt"),
            ui_prmd_row(117, v).repeat(2),
        );
        inspect_fails(&f, &["--format", "ui-prmd-vicon"], &[]);
        let f = ui_prmd_kinect(&d.join(format!("uiprmd-{name}")), v);
        inspect_fails(&f, &[], &[]);
        let f = write(
            &d,
            &format!("{name}.bvh"),
            bvh_text("3", 3).replacen("OFFSET 9 -5 0", &format!("OFFSET 9 {v} 0"), 1),
        );
        inspect_fails(&f, &["--bvh-unit", "0.01"], &[]);
    }
    // Exact messages for the common cases.
    let f = d.join("nan.csv");
    inspect_fails(&f, &[], &["nan.csv:2", "not finite"]);
    let f = d.join("big.csv");
    inspect_fails(&f, &[], &["out of range"]);
    // JSON cannot spell NaN; 1e308 is a number, and out of range; 1e999 is not a number.
    let f = write(&d, "big.jsonl", jsonl_text(2).replacen("2.2]", "1e308]", 1));
    inspect_fails(&f, &[], &["out of range"]);
    let f = write(&d, "nan.jsonl", jsonl_text(2).replacen("2.2]", "NaN]", 1));
    inspect_fails(&f, &[], &["nan.jsonl:1"]);
    let f = write(
        &d,
        "huge.jsonl",
        jsonl_text(2).replacen("2.2]", "1e999]", 1),
    );
    inspect_fails(&f, &[], &["huge.jsonl:1"]);
    let f = write(
        &d,
        "big.json",
        kinect_frame("2").replacen("2.2}", "1e308}", 1),
    );
    inspect_fails(&f, &["--format", "kinect-json"], &["out of range"]);
    // BVH values that overflow the forward kinematics.
    let f = write(
        &d,
        "overflow.bvh",
        bvh_text("3", 3).replace("OFFSET 0 -42 0", "OFFSET 0 -1e300 0"),
    );
    inspect_fails(&f, &["--bvh-unit", "1e3"], &[]);
}

#[test]
fn bad_bvh_unit_is_an_error_naming_the_option() {
    let d = tmp("unit");
    let f = write(&d, "ok.bvh", bvh_text("3", 3));
    for u in ["nan", "inf", "-1", "0", "1e9"] {
        let flag = format!("--bvh-unit={u}");
        let o = run(&["inspect".as_ref(), flag.as_ref(), f.as_os_str()]);
        assert_error(
            &format!("--bvh-unit {u}"),
            &o,
            &["--bvh-unit", "bvh_unit_m"],
        );
    }
}

#[test]
fn duplicate_and_unknown_columns_are_errors() {
    let d = tmp("columns");
    let csv = csv_text(3);
    let f = write(&d, "dup.csv", csv.replacen("SpineMid_x", "SpineBase_x", 1));
    inspect_fails(&f, &[], &["dup.csv:1", "SpineBase_x", "repeats column 2"]);
    let f = write(&d, "dup_time.csv", csv.replacen("time", "time,Time", 1));
    inspect_fails(&f, &[], &["dup_time.csv:1", "repeats"]);
    let f = write(&d, "unknown.csv", csv.replacen("Neck_x", "Nek_x", 1));
    inspect_fails(&f, &[], &["unknown.csv:1", "Nek"]);
    let tsv = tsv_text(3);
    let f = write(&d, "dup.tsv", tsv.replacen("SpineMid_X", "Head_X", 1));
    inspect_fails(&f, &[], &["dup.tsv:3", "Head_X"]);
    let f = write(&d, "unknown.tsv", tsv.replacen("Neck_X", "Nek_X", 1));
    inspect_fails(&f, &[], &["unknown.tsv:3", "Nek_X"]);
    // Under a user-given map, columns it lacks are a warning naming them, not an error.
    let f = write(&d, "foreign.tsv", tsv.replacen("Neck_X", "Extra_X", 1));
    let o = run(&[
        "inspect".as_ref(),
        "--joint-map".as_ref(),
        "kinect-v2".as_ref(),
        f.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("Extra_X"), "{}", stderr(&o));
    // A joint twice in one JSON line.
    let j = jsonl_text(2).replacen("\"SpineMid\"", "\"SpineBase\"", 1);
    let f = write(&d, "dup.jsonl", j);
    inspect_fails(&f, &[], &["dup.jsonl:1", "SpineBase", "twice"]);
}

#[test]
fn duplicate_bvh_joints_are_errors() {
    let d = tmp("bvhdup");
    let f = write(
        &d,
        "dup.bvh",
        bvh_text("3", 3).replacen("JOINT RightHip", "JOINT LeftHip", 1),
    );
    inspect_fails(&f, &[], &["dup.bvh:", "LeftHip", "twice"]);
    let f = write(
        &d,
        "twice.bvh",
        bvh_text("3", 3).replacen(
            "CHANNELS 3 Zrotation Xrotation Yrotation",
            "CHANNELS 3 Zrotation Xrotation Yrotation\n CHANNELS 3 Zrotation Xrotation Yrotation",
            1,
        ),
    );
    inspect_fails(&f, &[], &["twice.bvh:", "second CHANNELS"]);
}

#[test]
fn out_of_range_tracking_states_are_errors() {
    let d = tmp("states");
    let kj = d.join("frames");
    write(&kj, "frame_1.json", kinect_frame("258"));
    inspect_fails(&kj, &[], &["frame_1.json", "258"]);
    for (name, s) in [("neg", "-1"), ("word", "\"Maybe\""), ("null", "null")] {
        let f = write(&d, &format!("{name}.json"), kinect_frame(s));
        inspect_fails(&f, &["--format", "kinect-json"], &["TrackingState"]);
    }
    let csv = csv_text(3);
    for v in ["3", "258", "-1", "2.5"] {
        let f = write(
            &d,
            &format!("state{v}.csv"),
            csv.replacen(",2\n", &format!(",{v}\n"), 1),
        );
        inspect_fails(&f, &[], &["tracking state", v]);
    }
    let f = write(
        &d,
        "state.jsonl",
        jsonl_text(2).replacen("\"tracked\"", "258", 1),
    );
    inspect_fails(&f, &[], &["state.jsonl:1"]);
    let f = write(
        &d,
        "state.skeleton",
        ntu_text("2", 2).replacen(" 0.1 2\n", " 0.1 258\n", 2),
    );
    inspect_fails(&f, &[], &["258", "tracking state"]);
}

#[test]
fn output_equal_to_input_is_refused() {
    let d = tmp("same");
    let input = write(&d, "a.csv", csv_text(4));
    let before = std::fs::read(&input).unwrap();
    let check = |out: &Path, case: &str| {
        for cmd in [
            vec![
                "convert".as_ref(),
                input.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ],
            vec![
                "refine".as_ref(),
                "--method".as_ref(),
                "holt-gesture".as_ref(),
                input.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ],
        ] {
            let o = run(&cmd);
            assert_error(case, &o, &["a.csv", "the output is the input"]);
            assert_eq!(
                before,
                std::fs::read(&input).unwrap(),
                "{case}: input changed"
            );
        }
    };
    check(&input, "same path");
    check(&d.join(".").join("a.csv"), "same file, another spelling");
    #[cfg(unix)]
    {
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        check(&link, "symlink to the input");
        let hard = d.join("hard.csv");
        std::fs::hard_link(&input, &hard).unwrap();
        check(&hard, "hard link to the input");
    }
}

/// A write that fails part-way (a file-size limit standing in for a full disk) or cannot start
/// (a read-only folder, a missing folder) leaves the previous output exactly as it was, and no
/// temporary file behind.
#[cfg(unix)]
#[test]
fn failed_writes_keep_the_previous_output() {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp("write");
    let input = write(&d, "in.csv", csv_text(400));
    let outdir = d.join("out");
    let previous = b"time,SpineBase_x,SpineBase_y,SpineBase_z\n0,1,2,3\n".to_vec();
    let out = write(&outdir, "out.csv", &previous);
    let files = |dir: &Path| std::fs::read_dir(dir).unwrap().count();

    // 8 x 512-byte blocks: the new output (about 30 KB) cannot be written in full. SIGXFSZ is
    // ignored, so the write fails with EFBIG instead of killing the process.
    let script = "trap '' XFSZ; ulimit -f 8; exec \"$0\" convert \"$1\" -o \"$2\"";
    let o = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_skelfix"))
        .arg(&input)
        .arg(&out)
        .output()
        .unwrap();
    assert_error("file-size limit", &o, &["out.csv"]);
    let err = stderr(&o);
    assert_eq!(
        err.matches("File too large").count(),
        1,
        "the OS text once: {err}"
    );
    assert_eq!(
        previous,
        std::fs::read(&out).unwrap(),
        "previous output destroyed"
    );
    assert_eq!(files(&outdir), 1, "a temporary file was left behind");

    // A folder that does not exist.
    let o = run(&[
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        d.join("nope/out.csv").as_os_str(),
    ]);
    assert_error("missing folder", &o, &["nope/out.csv"]);
    assert_eq!(
        stderr(&o).matches("No such file").count(),
        1,
        "{}",
        stderr(&o)
    );

    // A read-only folder (meaningless as root, who may write anyway: then skipped).
    std::fs::set_permissions(&outdir, std::fs::Permissions::from_mode(0o555)).unwrap();
    let probe = outdir.join(".probe");
    if std::fs::write(&probe, b"").is_ok() {
        let _ = std::fs::remove_file(&probe);
        eprintln!("running as root: the read-only folder case is not checkable, skipped");
    } else {
        let o = run(&[
            "convert".as_ref(),
            input.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert_error("read-only folder", &o, &["out.csv", "Permission denied"]);
        assert_eq!(previous, std::fs::read(&out).unwrap());
        assert_eq!(files(&outdir), 1);
    }
    std::fs::set_permissions(&outdir, std::fs::Permissions::from_mode(0o755)).unwrap();
    // And a successful write replaces it whole.
    let o = run(&[
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(skelfix::io::csv::read(&out).unwrap().len(), 400);
    assert_eq!(files(&outdir), 1);
}
