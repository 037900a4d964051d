//! JSON Lines, for streams: one frame a line,
//! `{"time": 0.033, "joints": {"SpineBase": {"pos": [x, y, z], "state": "tracked"}, ...}}`.
//! Metres and seconds; joints by Kinect v2 SDK name; a joint absent from a line is not tracked
//! in that frame. `state` may be omitted (tracked).

use super::text::read_text;
use crate::skeleton::{Frame, JointId, JointMask, Sequence, SourceInfo, TrackingState};
use crate::{Error, Result, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Serialize, Deserialize)]
struct JointRecord {
    pos: [f64; 3],
    #[serde(default = "tracked")]
    state: TrackingState,
}

fn tracked() -> TrackingState {
    TrackingState::Tracked
}

#[derive(Serialize, Deserialize)]
struct FrameRecord {
    time: f64,
    joints: BTreeMap<String, JointRecord>,
}

pub fn read(path: &Path) -> Result<Sequence> {
    parse(path, &read_text(path)?)
}

/// Parses one JSON line into a frame (the streaming path uses this directly).
pub fn parse_line(path: &Path, line_no: usize, line: &str) -> Result<(Frame, JointMask)> {
    let rec: FrameRecord = serde_json::from_str(line)
        .map_err(|e| Error::parse(path, line_no, format!("column {}: {e}", e.column())))?;
    if !rec.time.is_finite() {
        return Err(Error::parse(path, line_no, "time is not finite"));
    }
    let mut f = Frame::at(rec.time);
    let mut mask = JointMask::EMPTY;
    for (name, j) in rec.joints {
        let id = JointId::from_name(&name).ok_or_else(|| {
            Error::parse(path, line_no, format!("{name:?} is not a Kinect v2 joint"))
        })?;
        let p = Vec3::from_array(j.pos);
        if !p.is_finite() {
            return Err(Error::parse(
                path,
                line_no,
                format!("joint {name}: position is not finite"),
            ));
        }
        f.set(id, p, j.state);
        mask.insert(id);
    }
    Ok((f, mask))
}

pub fn parse(path: &Path, text: &str) -> Result<Sequence> {
    let mut seq = Sequence::new(
        JointMask::EMPTY,
        SourceInfo {
            format: "skelfix-jsonl".into(),
            joint_set: "kinect-v2".into(),
        },
    );
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let (f, mask) = parse_line(path, i + 1, line)?;
        seq.joints = JointMask(seq.joints.0 | mask.0);
        seq.frames.push(f);
    }
    seq.validate()
        .map_err(|e| Error::format(path, e.to_string()))?;
    Ok(seq)
}

/// One frame as a JSON line (no trailing newline).
pub fn frame_to_line(f: &Frame, joints: JointMask) -> String {
    let rec = FrameRecord {
        time: f.time,
        joints: joints
            .iter()
            .filter_map(|j| {
                f.get(j).map(|p| {
                    (
                        j.name().to_string(),
                        JointRecord {
                            pos: p.to_array(),
                            state: f.state(j),
                        },
                    )
                })
            })
            .collect(),
    };
    serde_json::to_string(&rec).unwrap_or_default()
}

pub fn write(path: &Path, seq: &Sequence) -> Result<()> {
    let mut s = String::new();
    for f in &seq.frames {
        s.push_str(&frame_to_line(f, seq.joints));
        s.push('\n');
    }
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let mut seq = Sequence::new(
            JointMask::of(&[JointId::Head, JointId::KneeLeft]),
            SourceInfo::default(),
        );
        let mut f = Frame::at(0.5);
        f.set(
            JointId::Head,
            Vec3::new(0.1, 0.7, 2.2),
            TrackingState::Inferred,
        );
        seq.frames.push(f);
        let line = frame_to_line(&seq.frames[0], seq.joints);
        let back = parse(Path::new("s.jsonl"), &line).unwrap();
        assert_eq!(back.frames[0].state(JointId::Head), TrackingState::Inferred);
        assert_eq!(
            back.frames[0].state(JointId::KneeLeft),
            TrackingState::NotTracked
        );
        assert!((back.frames[0].position(JointId::Head).y - 0.7).abs() < 1e-12);
        let e = parse(
            Path::new("s.jsonl"),
            "{\"time\":0,\"joints\":{\"Hed\":{\"pos\":[0,0,0]}}}",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("s.jsonl:1") && e.contains("Hed"), "{e}");
        let e = parse(Path::new("s.jsonl"), "{\"time\":0,\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.jsonl:1"), "{e}");
    }
}
