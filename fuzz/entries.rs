// Each fuzz target binary uses one of these functions, the replay test all of them.
#![allow(dead_code)]
//! The fuzzed entry points, one function a target, shared by the fuzz targets
//! (`fuzz_targets/*.rs`) and the stable replay test (`crates/skelfix/tests/fuzz_replay.rs`,
//! which includes this file by path): what the fuzzer ran is exactly what the replay runs.
//! Every function feeds bytes to the library's in-memory readers and ignores the `Result`: an
//! error is a correct answer to bad input, a panic or an abort is the bug.

use skelfix::io::{
    azure_kinect, bvh, c3d, csv, jsonl, kinect_json, kinect_v1, krajjat, mediapipe, ntu, text, trc,
    ui_prmd, JointMap,
};
use std::path::Path;

/// Every target, by name (the corpus folder names).
pub const TARGETS: [&str; 17] = [
    "csv",
    "jsonl",
    "jsonl_line",
    "ui_prmd_kinect",
    "ui_prmd_vicon",
    "bvh",
    "kinect_json",
    "krajjat_tsv",
    "ntu",
    "model",
    "store",
    "azure_kinect_csv",
    "azure_kinect_json",
    "kinect_v1_csv",
    "mediapipe",
    "trc",
    "c3d",
];

/// Runs one target on one input; `false` for an unknown target name.
pub fn run(target: &str, data: &[u8]) -> bool {
    match target {
        "csv" => fuzz_csv(data),
        "jsonl" => fuzz_jsonl(data),
        "jsonl_line" => fuzz_jsonl_line(data),
        "ui_prmd_kinect" => fuzz_ui_prmd_kinect(data),
        "ui_prmd_vicon" => fuzz_ui_prmd_vicon(data),
        "bvh" => fuzz_bvh(data),
        "kinect_json" => fuzz_kinect_json(data),
        "krajjat_tsv" => fuzz_krajjat_tsv(data),
        "ntu" => fuzz_ntu(data),
        "model" => fuzz_model(data),
        "store" => fuzz_store(data),
        "azure_kinect_csv" => fuzz_azure_kinect_csv(data),
        "azure_kinect_json" => fuzz_azure_kinect_json(data),
        "kinect_v1_csv" => fuzz_kinect_v1_csv(data),
        "mediapipe" => fuzz_mediapipe(data),
        "trc" => fuzz_trc(data),
        "c3d" => fuzz_c3d(data),
        _ => return false,
    }
    true
}

/// The bytes through the same decoding (gzip, UTF-16, UTF-8) a file read goes through.
fn text_of(name: &str, data: &[u8]) -> Option<String> {
    text::decode_text(Path::new(name), data.to_vec()).ok()
}

pub fn fuzz_csv(data: &[u8]) {
    if let Some(t) = text_of("fuzz.csv", data) {
        let _ = csv::parse(Path::new("fuzz.csv"), &t);
    }
}

pub fn fuzz_jsonl(data: &[u8]) {
    if let Some(t) = text_of("fuzz.jsonl", data) {
        let _ = jsonl::parse(Path::new("fuzz.jsonl"), &t);
    }
}

/// The streaming path: one line at a time, as `refine` reads a live stream.
pub fn fuzz_jsonl_line(data: &[u8]) {
    if let Ok(t) = std::str::from_utf8(data) {
        let _ = jsonl::parse_line(Path::new("stdin"), 1, t);
    }
}

/// Positions and angles, split at the first NUL byte (the same text twice when there is none).
pub fn fuzz_ui_prmd_kinect(data: &[u8]) {
    let (p, a) = match data.iter().position(|b| *b == 0) {
        Some(k) => (&data[..k], &data[k + 1..]),
        None => (data, data),
    };
    if let (Some(p), Some(a)) = (text_of("p", p), text_of("a", a)) {
        let _ = ui_prmd::parse_kinect(
            Path::new("m01_s01_e01_positions.txt"),
            &p,
            Path::new("m01_s01_e01_angles.txt"),
            &a,
        );
    }
}

pub fn fuzz_ui_prmd_vicon(data: &[u8]) {
    if let Some(t) = text_of("v", data) {
        let _ = ui_prmd::parse_vicon(Path::new("m01_s01_e01_positions.txt"), &t);
    }
}

/// With a guessed map and inferred unit, and with a fixed map and unit (so inputs whose names
/// or heights defeat the guess still reach the forward kinematics).
pub fn fuzz_bvh(data: &[u8]) {
    if let Some(t) = text_of("fuzz.bvh", data) {
        let p = Path::new("fuzz.bvh");
        let _ = bvh::parse(p, &t, &bvh::BvhOptions::default());
        if let Ok(b) = bvh::Bvh::parse(p, &t) {
            let opts = bvh::BvhOptions {
                unit_m: Some(0.01),
                joint_map: JointMap::builtin("cmu-3dsmax"),
            };
            let _ = bvh::to_sequence(p, &b, &opts);
        }
    }
}

pub fn fuzz_kinect_json(data: &[u8]) {
    if let Some(t) = text_of("frame_1.json", data) {
        let _ = kinect_json::parse(Path::new("frame_1.json"), &t);
    }
}

/// Under the default (strict) Kinect v2 map and under a user map (lenient, warns).
pub fn fuzz_krajjat_tsv(data: &[u8]) {
    if let Some(t) = text_of("fuzz.tsv", data) {
        let p = Path::new("fuzz.tsv");
        let _ = krajjat::parse(p, &t, None);
        let _ = krajjat::parse(p, &t, JointMap::builtin("kinect-v1").as_ref());
    }
}

pub fn fuzz_ntu(data: &[u8]) {
    if let Some(t) = text_of("fuzz.skeleton", data) {
        let _ = ntu::parse(Path::new("fuzz.skeleton"), &t);
    }
}

/// `model.json`, a NUL byte, then `weights.safetensors`. Run as given, and again with every
/// network's `weights_fnv1a64` recomputed from the weights, so mutations get past the checksum
/// to the shape and value checks behind it.
pub fn fuzz_model(data: &[u8]) {
    use skelfix::refine::drnn::Model;
    let Some(k) = data.iter().position(|b| *b == 0) else {
        return;
    };
    let (json, weights) = (&data[..k], &data[k + 1..]);
    let Ok(json) = std::str::from_utf8(json) else {
        return;
    };
    let (mp, wp) = (Path::new("model.json"), Path::new("weights.safetensors"));
    let _ = Model::parse(mp, json, wp, weights);
    if let Some(fixed) = fix_model_checksums(json, weights) {
        if let Ok(m) = Model::parse(mp, &fixed, wp, weights) {
            // A model that loads must build its runners without panicking.
            for net in m.networks.values() {
                let _ = skelfix::refine::drnn::NetRunner::new(net);
            }
        }
    }
}

fn fix_model_checksums(json: &str, weights: &[u8]) -> Option<String> {
    let mut v: serde_json::Value = serde_json::from_str(json).ok()?;
    let hlen = usize::try_from(u64::from_le_bytes(weights.get(..8)?.try_into().ok()?)).ok()?;
    let hend = hlen.checked_add(8)?;
    let header: serde_json::Value = serde_json::from_slice(weights.get(8..hend)?).ok()?;
    let data = &weights[hend..];
    for (name, e) in v.get_mut("networks")?.as_object_mut()? {
        let off = header.get(name)?.get("data_offsets")?.as_array()?;
        let (b, end) = (
            off.first()?.as_u64()? as usize,
            off.get(1)?.as_u64()? as usize,
        );
        let raw = data.get(b..end)?;
        let sum = format!("{:016x}", skelfix::dataset::store::fnv1a64(raw));
        *e.as_object_mut()?.get_mut("weights_fnv1a64")? = serde_json::Value::String(sum);
    }
    Some(v.to_string())
}

/// As given, and with the trailing checksum recomputed (mutations then reach the header and
/// frame checks).
pub fn fuzz_store(data: &[u8]) {
    use skelfix::dataset::store;
    let p = Path::new("pairs.skp");
    let _ = store::parse(p, data);
    if data.len() >= 8 {
        let body = &data[..data.len() - 8];
        let mut fixed = body.to_vec();
        fixed.extend_from_slice(&store::fnv1a64(body).to_le_bytes());
        let _ = store::parse(p, &fixed);
    }
}

/// The main body and a chosen one, under the default map and a user map.
pub fn fuzz_azure_kinect_csv(data: &[u8]) {
    if let Some(t) = text_of("fuzz.csv", data) {
        let p = Path::new("fuzz.csv");
        let _ = azure_kinect::parse_csv(p, &t, None, None);
        let _ = azure_kinect::parse_csv(p, &t, None, Some(1));
    }
}

pub fn fuzz_azure_kinect_json(data: &[u8]) {
    if let Some(t) = text_of("fuzz.json", data) {
        let p = Path::new("fuzz.json");
        let _ = azure_kinect::parse_json(p, &t, None, None);
        let _ =
            azure_kinect::parse_json(p, &t, JointMap::builtin("azure-kinect").as_ref(), Some(1));
    }
}

/// At the default rate and at an odd one.
pub fn fuzz_kinect_v1_csv(data: &[u8]) {
    if let Some(t) = text_of("fuzz.csv", data) {
        let p = Path::new("fuzz.csv");
        let _ = kinect_v1::parse(p, &t, None, None);
        let _ = kinect_v1::parse(p, &t, None, Some(7.5));
    }
}

pub fn fuzz_mediapipe(data: &[u8]) {
    if let Some(t) = text_of("fuzz.jsonl", data) {
        let _ = mediapipe::parse(Path::new("fuzz.jsonl"), &t);
    }
}

/// By marker names, and under a user map (Pose2Sim-style names onto Kinect joints).
pub fn fuzz_trc(data: &[u8]) {
    if let Some(t) = text_of("fuzz.trc", data) {
        let p = Path::new("fuzz.trc");
        let _ = trc::parse(p, &t, None);
        let _ = trc::parse(p, &t, JointMap::builtin("kinect-v1").as_ref());
    }
}

/// The C3D reader: its own checks, then `c3dio`. The reader also turns a panic inside
/// `c3dio` into an error, but under the fuzzer any panic aborts: so this target shows whether
/// the checks alone keep `c3dio` from panicking.
pub fn fuzz_c3d(data: &[u8]) {
    let p = Path::new("fuzz.c3d");
    let _ = c3d::parse(p, data, None);
    let _ = c3d::parse(p, data, JointMap::builtin("kinect-v2").as_ref());
}
