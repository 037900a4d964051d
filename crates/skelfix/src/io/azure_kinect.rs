//! Azure Kinect Body Tracking SDK (k4abt) recordings: the 32-joint body in two exports.
//!
//! - **`azure-kinect-csv`**: a `;`-separated table (as PyMoCapViewer and the RPE study write
//!   it): `timestamp;body_idx;PELVIS (c);PELVIS (x);PELVIS (y);PELVIS (z);SPINE_NAVEL (c);...`,
//!   one row per body and frame. `timestamp` in microseconds (device time), `body_idx`
//!   optional, per joint the SDK confidence level `(c)` (optional: absent means tracked) and the
//!   position `(x)`, `(y)`, `(z)` in millimetres.
//! - **`azure-kinect-json`**: the whole-file JSON of Microsoft's `offline_processor` sample
//!   (Azure-Kinect-Samples, `body-tracking-samples/offline_processor`): `joint_names` (the
//!   k4abt names in order), `bone_list`, and `frames`, each with `timestamp_usec` and `bodies`
//!   (`body_id`, `joint_positions` as `[x, y, z]` mm one per joint name, `joint_orientations`
//!   ignored). The sample writes no confidences: every joint is tracked, unless a body carries
//!   a `joint_confidences` array (same levels as the CSV's), which is used when present.
//!
//! **Joints** go through a joint map (the built-in `azure-kinect` unless the user gives one):
//! PELVIS -> SpineBase, SPINE_NAVEL -> SpineMid, SPINE_CHEST -> SpineShoulder, NECK -> Neck,
//! HEAD -> Head, SHOULDER/ELBOW/WRIST/HAND/HANDTIP/THUMB, HIP/KNEE/ANKLE/FOOT to their Kinect v2
//! namesakes. SPINE_CHEST is the k4abt joint nearest Kinect v2's SpineShoulder (k4abt's chest
//! sits at the lower sternum, a few cm below v2's base of the neck; CLAVICLE_* start at the
//! sternal notch but are one per side, so they are not averaged in). CLAVICLE_*, NOSE,
//! EYE_*, EAR_* have no Kinect v2 joint and are read but not used. A name that is neither a
//! k4abt joint nor in the map is an error naming the column.
//!
//! **Confidence** (k4abt_joint_confidence_level_t): 0 none (out of range) -> not tracked,
//! 1 low (predicted) -> inferred, 2 medium and 3 high -> tracked; anything else is an error.
//!
//! **Coordinates**: the SDK's depth-camera space is +x right (as the camera sees it), +y down,
//! +z forward, mm; the project's Kinect v2 camera space is +x to the sensor's left, +y up, +z
//! away. Both are right-handed and differ by a half turn about z: `(x, y, z)_v2 =
//! (-x, -y, z) / 1000`. The depth camera's 6° tilt against the colour camera is not removed
//! (a Kinect v2 reports its own tilted frame too). The subject's left joints keep their names.
//!
//! **Bodies**: the body read is `body_id` when given ([`super::ReadOptions::body_id`]), else
//! the one seen in most frames (ties: the lowest id). Frames where it is absent are kept, all
//! joints not tracked. Times are seconds from the first frame's timestamp.

use super::joint_map::JointMap;
use super::text::{parse_number, read_text};
use crate::skeleton::{Frame, JointId, JointMask, Sequence, SourceInfo, TrackingState};
use crate::{Error, Result, Vec3};
use std::collections::BTreeMap;
use std::path::Path;

mod json;
pub use json::{parse_json, read_json};

/// The 32 k4abt joints in `k4abt_joint_id_t` order.
pub const K4ABT_JOINTS: [&str; 32] = [
    "PELVIS",
    "SPINE_NAVEL",
    "SPINE_CHEST",
    "NECK",
    "CLAVICLE_LEFT",
    "SHOULDER_LEFT",
    "ELBOW_LEFT",
    "WRIST_LEFT",
    "HAND_LEFT",
    "HANDTIP_LEFT",
    "THUMB_LEFT",
    "CLAVICLE_RIGHT",
    "SHOULDER_RIGHT",
    "ELBOW_RIGHT",
    "WRIST_RIGHT",
    "HAND_RIGHT",
    "HANDTIP_RIGHT",
    "THUMB_RIGHT",
    "HIP_LEFT",
    "KNEE_LEFT",
    "ANKLE_LEFT",
    "FOOT_LEFT",
    "HIP_RIGHT",
    "KNEE_RIGHT",
    "ANKLE_RIGHT",
    "FOOT_RIGHT",
    "HEAD",
    "NOSE",
    "EYE_LEFT",
    "EAR_LEFT",
    "EYE_RIGHT",
    "EAR_RIGHT",
];

/// Most joints a body may list (k4abt has 32; room for later SDKs, never sized by the file).
const MAX_JOINT_NAMES: usize = 256;

/// A k4abt name, including the SDK samples' `SPINE_NAVAL` spelling.
fn is_k4abt(name: &str) -> bool {
    name.eq_ignore_ascii_case("SPINE_NAVAL")
        || K4ABT_JOINTS.iter().any(|k| k.eq_ignore_ascii_case(name))
}

/// Depth-camera millimetres (x right, y down, z forward) to Kinect v2 camera metres.
pub fn to_kinect_v2(x_mm: f64, y_mm: f64, z_mm: f64) -> Vec3 {
    Vec3::new(-x_mm / 1000.0, -y_mm / 1000.0, z_mm / 1000.0)
}

/// k4abt confidence level to a tracking state.
pub fn confidence_state(level: f64) -> Option<TrackingState> {
    if level == 0.0 {
        Some(TrackingState::NotTracked)
    } else if level == 1.0 {
        Some(TrackingState::Inferred)
    } else if level == 2.0 || level == 3.0 {
        Some(TrackingState::Tracked)
    } else {
        None
    }
}

fn default_map() -> JointMap {
    JointMap::builtin("azure-kinect").unwrap_or(JointMap {
        name: "azure-kinect".into(),
        joints: BTreeMap::new(),
    })
}

/// One frame time and the bodies seen in it.
type RawFrame = (f64, Vec<(u64, Frame)>);

/// Picks the body and lays the frames out as a sequence (times from the first frame).
fn assemble(
    path: &Path,
    format: &str,
    map: &JointMap,
    mask: JointMask,
    frames: Vec<RawFrame>,
    body: Option<u64>,
) -> Result<Sequence> {
    let mut seen: BTreeMap<u64, usize> = BTreeMap::new();
    for (_, bodies) in &frames {
        for (id, _) in bodies {
            *seen.entry(*id).or_default() += 1;
        }
    }
    let chosen = match body {
        Some(b) if seen.contains_key(&b) => Some(b),
        Some(b) => {
            let ids: Vec<String> = seen.keys().map(u64::to_string).collect();
            return Err(Error::format(
                path,
                format!(
                    "body {b} does not appear in the file (bodies seen: {})",
                    if ids.is_empty() {
                        "none".to_string()
                    } else {
                        ids.join(", ")
                    }
                ),
            ));
        }
        // BTreeMap iterates ids in ascending order and max_by_key keeps the last maximum,
        // so reverse to prefer the lowest id on a tie.
        None => seen
            .iter()
            .rev()
            .max_by_key(|(_, n)| **n)
            .map(|(id, _)| *id),
    };
    let mut seq = Sequence::new(
        mask,
        SourceInfo {
            format: format.into(),
            joint_set: map.name.clone(),
        },
    );
    let t0 = frames.first().map(|f| f.0).unwrap_or(0.0);
    for (t, bodies) in frames {
        let mut f = bodies
            .into_iter()
            .find(|(id, _)| Some(*id) == chosen)
            .map(|(_, f)| f)
            .unwrap_or_default();
        f.time = t - t0;
        seq.frames.push(f);
    }
    super::check_read(path, seq)
}

/// A non-negative integer id written as a number (`1`, `1.0`).
fn integer_id(v: f64) -> Option<u64> {
    (v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64).then_some(v as u64)
}

// ---------------------------------------------------------------------------------------------
// CSV

#[derive(Clone, Copy, PartialEq, Debug)]
enum Col {
    Time,
    Body,
    /// Kinect joint, component: 0..3 position, 3 confidence.
    Joint(JointId, usize),
    /// A known k4abt joint without a Kinect v2 joint (or a column the map skips).
    Unused,
}

pub fn read_csv(path: &Path, map: Option<&JointMap>, body: Option<u64>) -> Result<Sequence> {
    parse_csv(path, &read_text(path)?, map, body)
}

/// In-memory twin of [`read_csv`].
pub fn parse_csv(
    path: &Path,
    text: &str,
    map: Option<&JointMap>,
    body: Option<u64>,
) -> Result<Sequence> {
    let default = default_map();
    let map = map.unwrap_or(&default);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (hline, header) = lines
        .next()
        .ok_or_else(|| Error::format(path, "empty file: no header row"))?;
    let hline = hline + 1;
    let names: Vec<&str> = header.split(';').map(str::trim).collect();
    let mut cols: Vec<Col> = Vec::with_capacity(names.len());
    // Which column gave each Kinect joint's component, to name both sides of a clash.
    let mut given: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut mask = JointMask::EMPTY;
    for (k, name) in names.iter().enumerate() {
        let col = if name.eq_ignore_ascii_case("timestamp") {
            Col::Time
        } else if name.eq_ignore_ascii_case("body_idx") || name.eq_ignore_ascii_case("body_id") {
            Col::Body
        } else {
            let (joint, comp) = name
                .strip_suffix(')')
                .and_then(|n| n.rsplit_once('('))
                .map(|(j, c)| (j.trim(), c.trim().to_ascii_lowercase()))
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        hline,
                        format!("column {} ({name:?}) is not `timestamp`, `body_idx` or `JOINT (c|x|y|z)`", k + 1),
                    )
                })?;
            let comp = match comp.as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                "c" => 3,
                _ => {
                    return Err(Error::parse(
                        path,
                        hline,
                        format!(
                            "column {} ({name:?}): component ({comp}) is not c, x, y or z",
                            k + 1
                        ),
                    ))
                }
            };
            match map.lookup(joint) {
                Some(j) => Col::Joint(j, comp),
                None if is_k4abt(joint) => Col::Unused,
                None => {
                    return Err(Error::parse(
                        path,
                        hline,
                        format!(
                            "column {} ({name:?}): {joint:?} is not an Azure Kinect joint nor in joint map {:?}",
                            k + 1,
                            map.name
                        ),
                    ))
                }
            }
        };
        if col != Col::Unused {
            if let Some(prev) = cols.iter().position(|c| *c == col) {
                return Err(Error::parse(
                    path,
                    hline,
                    format!(
                        "column {} ({name:?}) and column {} ({:?}) give the same value",
                        k + 1,
                        prev + 1,
                        names[prev]
                    ),
                ));
            }
        }
        if let Col::Joint(j, c) = col {
            given.insert((j.index(), c), k);
            mask.insert(j);
        }
        cols.push(col);
    }
    if !cols.contains(&Col::Time) {
        return Err(Error::parse(
            path,
            hline,
            "header has no `timestamp` column",
        ));
    }
    for j in mask.iter() {
        if let Some(a) = (0..3).find(|a| !given.contains_key(&(j.index(), *a))) {
            return Err(Error::parse(
                path,
                hline,
                format!("joint {} has no ({}) column", j.name(), ["x", "y", "z"][a]),
            ));
        }
    }
    if mask.is_empty() {
        return Err(Error::parse(
            path,
            hline,
            "no column maps to a Kinect v2 joint",
        ));
    }
    let mut frames: Vec<RawFrame> = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let mut fields: Vec<&str> = line.split(';').collect();
        if fields.len() == cols.len() + 1 && fields.last().is_some_and(|f| f.trim().is_empty()) {
            fields.pop();
        }
        if fields.len() != cols.len() {
            return Err(Error::parse(
                path,
                line_no,
                format!("{} fields, the header has {}", fields.len(), cols.len()),
            ));
        }
        let mut time_us = None;
        let mut body_id = 0u64;
        let mut vals = [[None::<f64>; 4]; crate::skeleton::N_JOINTS];
        for (k, field) in fields.iter().enumerate() {
            let what = || names[k].to_string();
            match cols[k] {
                Col::Time => time_us = Some(parse_number(path, line_no, field, &what)?),
                Col::Body => {
                    let v = parse_number(path, line_no, field, &what)?;
                    body_id = integer_id(v).ok_or_else(|| {
                        Error::parse(
                            path,
                            line_no,
                            format!("body_idx {:?} is not a non-negative integer", field.trim()),
                        )
                    })?;
                }
                Col::Joint(j, c) => {
                    if !field.trim().is_empty() {
                        vals[j.index()][c] = Some(parse_number(path, line_no, field, &what)?);
                    }
                }
                Col::Unused => {}
            }
        }
        let Some(time_us) = time_us else {
            return Err(Error::parse(path, line_no, "no timestamp"));
        };
        let mut f = Frame::default();
        for j in mask.iter() {
            let v = vals[j.index()];
            let state = match v[3] {
                None if given.contains_key(&(j.index(), 3)) => TrackingState::NotTracked,
                None => TrackingState::Tracked,
                Some(c) => confidence_state(c).ok_or_else(|| {
                    Error::parse(
                        path,
                        line_no,
                        format!("{} confidence {c} is not 0, 1, 2 or 3", j.name()),
                    )
                })?,
            };
            if let (true, [Some(x), Some(y), Some(z), _]) = (state.has_position(), v) {
                f.set(j, to_kinect_v2(x, y, z), state);
            }
        }
        let t = time_us / 1e6;
        match frames.last_mut() {
            Some((lt, bodies)) if *lt == t => {
                if bodies.iter().any(|(b, _)| *b == body_id) {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("body {body_id} appears twice at timestamp {time_us}"),
                    ));
                }
                bodies.push((body_id, f));
            }
            _ => frames.push((t, vec![(body_id, f)])),
        }
    }
    if frames.is_empty() {
        return Err(Error::format(path, "no data rows after the header"));
    }
    assemble(path, "azure-kinect-csv", map, mask, frames, body)
}
