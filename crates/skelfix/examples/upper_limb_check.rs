//! How wrong a Kinect's right arm is against mocap: another lab's real sessions beside UI-PRMD's
//! real pairs and the simulator, in the same three measures (a check of the simulator's error
//! size on data it was not calibrated on).
//!
//! `cargo run --release -p skelfix --example upper_limb_check -- DATASET [UPPER_LIMB_DIR]`
//! with DATASET a paired dataset (`skelfix dataset ui-prmd`) and UPPER_LIMB_DIR
//! `../shared/data/upper-limb-kinect-mocap` (Kinect v2 and marker mocap of the same sessions as
//! extracted features, protobuf 3; schema in its SOURCE.md). Per session (or repetition), the
//! median over frames of: the angle between the two systems' right upper-arm directions
//! (shoulder to elbow, degrees), the same for the forearm (elbow to wrist), and the distance
//! between their right wrists (cm). Printed: the median and range over sessions.

use skelfix::dataset::{self, Split};
use skelfix::simulator::domain::{simulate_pair, DomainSetting};
use skelfix::skeleton::{sample_at, JointId, ResampleOptions, Sequence};
use skelfix::Vec3;
use std::path::Path;

/// One side's features of one frame: upper-arm and forearm unit directions, wrist position (m).
#[derive(Clone, Copy, Default)]
struct Arm {
    upper: Vec3,
    fore: Vec3,
    wrist: Vec3,
}

/// Protobuf wire format, only what the schema uses: returns (field, wire type, payload) with
/// varints as their value, fixed32/fixed64 as raw bits, length-delimited as a slice.
fn fields(mut b: &[u8]) -> Vec<(u64, u8, u64, &[u8])> {
    fn varint(b: &mut &[u8]) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&x, rest) = b.split_first()?;
            *b = rest;
            v |= u64::from(x & 0x7f) << shift;
            if x & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    let mut out = Vec::new();
    while !b.is_empty() {
        let Some(key) = varint(&mut b) else { break };
        let (field, wire) = (key >> 3, (key & 7) as u8);
        match wire {
            0 => match varint(&mut b) {
                Some(v) => out.push((field, wire, v, &b[..0])),
                None => break,
            },
            1 if b.len() >= 8 => {
                let v = u64::from_le_bytes(b[..8].try_into().unwrap_or_default());
                out.push((field, wire, v, &b[..0]));
                b = &b[8..];
            }
            5 if b.len() >= 4 => {
                let v = u32::from_le_bytes(b[..4].try_into().unwrap_or_default());
                out.push((field, wire, u64::from(v), &b[..0]));
                b = &b[4..];
            }
            2 => {
                let Some(n) = varint(&mut b) else { break };
                let n = n as usize;
                if n > b.len() {
                    break;
                }
                out.push((field, wire, n as u64, &b[..n]));
                b = &b[n..];
            }
            _ => break,
        }
    }
    out
}

/// The right side of every frame of one `ExportSessionProto` file.
fn right_arms(path: &Path) -> std::io::Result<Vec<Arm>> {
    let bytes = std::fs::read(path)?;
    let mut arms = Vec::new();
    for (f, w, _, frame) in fields(&bytes) {
        if (f, w) != (1, 2) {
            continue;
        }
        let mut arm = Arm::default();
        for (f, w, _, side) in fields(frame) {
            if (f, w) != (5, 2) {
                continue;
            }
            let mut v = [0.0f64; 15];
            for (f, w, bits, _) in fields(side) {
                if w == 5 && (1..15).contains(&f) {
                    v[f as usize] = f64::from(f32::from_bits(bits as u32));
                }
            }
            arm = Arm {
                upper: Vec3::new(v[3], v[4], v[5]),
                fore: Vec3::new(v[6], v[7], v[8]),
                wrist: Vec3::new(v[12], v[13], v[14]),
            };
        }
        arms.push(arm);
    }
    Ok(arms)
}

fn angle_deg(a: Vec3, b: Vec3) -> Option<f64> {
    let (na, nb) = (a.norm(), b.norm());
    (na > 1e-9 && nb > 1e-9).then(|| (a.dot(b) / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees())
}

fn median(mut v: Vec<f64>) -> f64 {
    skelfix::math::median(&mut v).unwrap_or(f64::NAN)
}

/// Per-session medians of (upper-arm angle, forearm angle, wrist distance cm).
fn session(kinect: &[Arm], mocap: &[Arm]) -> [f64; 3] {
    let (mut u, mut f, mut w) = (Vec::new(), Vec::new(), Vec::new());
    for (k, m) in kinect.iter().zip(mocap) {
        u.extend(angle_deg(k.upper, m.upper));
        f.extend(angle_deg(k.fore, m.fore));
        if k.wrist.norm() > 0.0 && m.wrist.norm() > 0.0 {
            w.push(100.0 * (k.wrist - m.wrist).norm());
        }
    }
    [median(u), median(f), median(w)]
}

/// The same features from joint positions (camera space: the wrist distance is then the
/// absolute error, not the authors' body-centred one).
fn arms_of(seq: &Sequence) -> Vec<Arm> {
    use JointId::*;
    seq.frames
        .iter()
        .map(
            |f| match (f.get(ShoulderRight), f.get(ElbowRight), f.get(WristRight)) {
                (Some(s), Some(e), Some(w)) => Arm {
                    upper: e - s,
                    fore: w - e,
                    wrist: w,
                },
                _ => Arm::default(),
            },
        )
        .collect()
}

fn print_row(name: &str, rows: &[[f64; 3]]) {
    let col = |i: usize| {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r[i])
            .filter(|x| x.is_finite())
            .collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{:.1} ({:.1}-{:.1})", median(v), lo, hi)
    };
    println!(
        "| {name} | {} | {} | {} | {} |",
        rows.len(),
        col(0),
        col(1),
        col(2)
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ds = dataset::load(Path::new(&args[0]))?;
    let dir = args
        .get(1)
        .map_or("../shared/data/upper-limb-kinect-mocap", String::as_str);
    println!("| source | sessions | upper arm ° | forearm ° | wrist cm |");
    println!("|---|---|---|---|---|");
    let mut real = Vec::new();
    let mut stack = vec![Path::new(dir).join("01KinectAlone")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "ExportSessionProto") {
                let rel = p.strip_prefix(Path::new(dir).join("01KinectAlone"))?;
                let m = Path::new(dir).join("03Marker-based").join(rel);
                real.push(session(&right_arms(&p)?, &right_arms(&m)?));
            }
        }
    }
    print_row(
        "other lab, real Kinect v2 against markers (body frame)",
        &real,
    );
    let opts = ResampleOptions::default();
    let mut uiprmd = Vec::new();
    let mut simulated = Vec::new();
    for (i, r) in ds.split(Split::Test).enumerate() {
        let times: Vec<f64> = r.mocap.frames.iter().map(|f| f.time).collect();
        let k = sample_at(&r.kinect, &times, &opts)?;
        uiprmd.push(session(&arms_of(&k), &arms_of(&r.mocap)));
        let (kin, truth) = simulate_pair(
            &r.mocap,
            &DomainSetting::default(),
            &Default::default(),
            i as u64,
        )?;
        let times: Vec<f64> = truth.frames.iter().map(|f| f.time).collect();
        let kin = sample_at(&kin, &times, &opts)?;
        simulated.push(session(&arms_of(&kin), &arms_of(&truth)));
    }
    print_row("UI-PRMD test, real Kinect v2 against Vicon", &uiprmd);
    print_row("UI-PRMD test mocap through the simulator (3 m)", &simulated);
    Ok(())
}
