//! Built-in ground-truth motion: a [`Body`] performing the paper's eleven activities (Sec. 6.1)
//! from keyframed joint angles. Between keyframes the angles follow the minimum-jerk profile
//! `s(u) = 10u^3 - 15u^4 + 6u^5` (Flash & Hogan 1985: the smooth velocity profile of human
//! point-to-point movement). Every repetition varies its amplitude (x N(1, 0.12)), its timing
//! (x N(1, 0.1)) and small details, from a seed.
//!
//! The person stands about 3 m in front of the sensor, whose camera space puts the floor at
//! y = -1.3 m (a sensor 1.3 m high).

use super::body::{pose_frame, Body, Limb, Pose};
use crate::rng::Rng;
use crate::skeleton::{JointId, JointMask, Sequence, SourceInfo};
use crate::{Error, Result};
use std::f64::consts::{FRAC_PI_2, PI};

/// The paper's activities, by id.
pub const ACTIVITIES: [&str; 11] = [
    "crossing-arms",
    "crossing-arms-and-legs",
    "crossing-legs",
    "bowing",
    "punching",
    "running",
    "crossing-legs-on-chair",
    "sitting-on-chair",
    "spinning",
    "walking-around",
    "kicking",
];

/// Floor height in camera space (m).
pub const FLOOR_Y: f64 = -1.3;
/// Seat height above the floor (m).
pub const SEAT_HEIGHT: f64 = 0.46;
/// Frame rate of the generated motion (Hz).
pub const RATE: f64 = 30.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Support {
    /// The lower ankle rests at ankle height on the floor.
    Feet,
    /// The pelvis rests on a seat.
    Seat,
}

fn neutral() -> Pose {
    let arm = Limb {
        elevation: 0.12,
        azimuth: FRAC_PI_2,
        bend: 0.25,
        bend_roll: 0.0,
    };
    Pose {
        pelvis: [0.0, 0.0, 3.0],
        left_arm: arm,
        right_arm: arm,
        ..Default::default()
    }
}

fn seated() -> Pose {
    let mut p = neutral();
    let leg = Limb {
        elevation: FRAC_PI_2,
        azimuth: 0.08,
        bend: FRAC_PI_2,
        bend_roll: 0.0,
    };
    p.left_leg = leg;
    p.right_leg = leg;
    p.left_arm.elevation = 0.5;
    p.left_arm.azimuth = 0.2;
    p.left_arm.bend = 1.2;
    p.right_arm = p.left_arm;
    p
}

/// Keyframes `(seconds, pose)` of one repetition, and how the body is supported.
fn keyframes(activity: &str, rng: &mut Rng) -> Result<(Vec<(f64, Pose)>, Support)> {
    let n = neutral();
    let amp = (1.0 + 0.12 * rng.normal()).clamp(0.7, 1.3);
    let pace = (1.0 + 0.1 * rng.normal()).clamp(0.75, 1.25);
    let jit = |rng: &mut Rng, s: f64| s * rng.normal();
    let mut k = vec![(0.0, n)];
    let mut support = Support::Feet;
    // Fold the forearms across the chest, the left one in front.
    let crossed_arms = |rng: &mut Rng| {
        let mut p = n;
        for (arm, front) in [(&mut p.left_arm, 0.25), (&mut p.right_arm, 0.0)] {
            *arm = Limb {
                elevation: (0.45 + front) * amp + jit(rng, 0.04),
                azimuth: 0.35 + jit(rng, 0.04),
                bend: 1.9 + jit(rng, 0.05),
                bend_roll: 1.35,
            };
        }
        p
    };
    let crossed_legs = |base: Pose, rng: &mut Rng| {
        let mut p = base;
        p.right_leg.azimuth = -0.5 * amp + jit(rng, 0.03);
        p.right_leg.elevation = base.right_leg.elevation + 0.25 * amp;
        p.left_leg.azimuth = 0.1;
        p
    };
    match activity {
        "crossing-arms" => {
            let c = crossed_arms(rng);
            k.extend([(1.2, c), (2.7, c), (3.8, n)]);
        }
        "crossing-arms-and-legs" => {
            let c = crossed_legs(crossed_arms(rng), rng);
            k.extend([(1.4, c), (3.0, c), (4.3, n)]);
        }
        "crossing-legs" => {
            let c = crossed_legs(n, rng);
            k.extend([(1.1, c), (2.4, c), (3.4, n)]);
        }
        "bowing" => {
            let mut b = n;
            b.trunk_flexion = 1.0 * amp + jit(rng, 0.05);
            b.left_arm.elevation = 0.9 * amp;
            b.left_arm.azimuth = 0.0;
            b.right_arm = b.left_arm;
            b.left_leg.elevation = 0.15;
            b.right_leg.elevation = 0.15;
            k.extend([(1.5, b), (2.3, b), (3.8, n)]);
        }
        "punching" => {
            let mut guard = n;
            for arm in [&mut guard.left_arm, &mut guard.right_arm] {
                *arm = Limb {
                    elevation: 0.6,
                    azimuth: 0.1,
                    bend: 2.0,
                    bend_roll: 0.0,
                };
            }
            k.push((0.6, guard));
            let mut t = 0.6;
            for i in 0..6 {
                let mut p = guard;
                let arm = if i % 2 == 0 {
                    &mut p.right_arm
                } else {
                    &mut p.left_arm
                };
                *arm = Limb {
                    elevation: 1.5 + jit(rng, 0.08),
                    azimuth: -0.15 + jit(rng, 0.05),
                    bend: 0.1,
                    bend_roll: 0.0,
                };
                p.yaw = if i % 2 == 0 { 0.25 } else { -0.25 } * amp;
                k.push((t + 0.22, p));
                k.push((t + 0.5, guard));
                t += 0.5;
            }
            k.push((t + 0.6, n));
        }
        "running" | "walking-around" => {
            let run = activity == "running";
            let (period, hip, knee, arm, speed) = if run {
                (0.72, 0.7, 1.5, 0.9, 2.0)
            } else {
                (1.1, 0.4, 0.7, 0.35, 0.9)
            };
            let period = period * pace;
            // A circle of radius 1 m in front of the sensor; running turns back halfway.
            let radius = 1.0;
            let mut t = 0.0;
            let mut s = 0.0; // arc length
            for step in 0..12 {
                let half = period / 2.0;
                t += half;
                s += speed * half;
                let phase: f64 = if step % 2 == 0 { 1.0 } else { -1.0 };
                let ang = s / radius;
                let mut p = n;
                p.pelvis = [radius * ang.sin(), 0.0, 3.0 + radius * (1.0 - ang.cos())];
                // Moving counter-clockwise seen from above: facing the tangent.
                p.yaw = -ang - FRAC_PI_2;
                p.trunk_flexion = if run { 0.2 } else { 0.05 };
                p.right_leg = Limb {
                    elevation: hip * amp * phase.max(0.0) + 0.1,
                    azimuth: 0.0,
                    bend: knee * amp * phase.max(0.0) + 0.1,
                    bend_roll: 0.0,
                };
                p.left_leg = Limb {
                    elevation: hip * amp * (-phase).max(0.0) + 0.1,
                    azimuth: 0.0,
                    bend: knee * amp * (-phase).max(0.0) + 0.1,
                    bend_roll: 0.0,
                };
                p.right_arm = Limb {
                    elevation: arm * (-phase).max(0.0) + 0.1,
                    azimuth: 0.0,
                    bend: if run { 1.4 } else { 0.3 },
                    bend_roll: 0.0,
                };
                p.left_arm = Limb {
                    elevation: arm * phase.max(0.0) + 0.1,
                    azimuth: 0.0,
                    bend: if run { 1.4 } else { 0.3 },
                    bend_roll: 0.0,
                };
                k.push((t, p));
            }
        }
        "crossing-legs-on-chair" => {
            support = Support::Seat;
            let s = seated();
            let c = crossed_legs(s, rng);
            k = vec![(0.0, s), (1.3, c), (2.8, c), (4.0, s)];
        }
        "sitting-on-chair" => {
            support = Support::Seat;
            let s = seated();
            let mut lean = s;
            lean.trunk_flexion = 0.45 * amp;
            let stand = n;
            // Stand, lean forward and sit, sit, rise.
            k = vec![
                (0.0, stand),
                (1.2, lean),
                (2.0, s),
                (3.2, s),
                (4.0, lean),
                (5.0, stand),
            ];
        }
        "spinning" => {
            let turns = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
            let mut out = n;
            out.left_arm.elevation = 0.6 * amp;
            out.right_arm.elevation = 0.6 * amp;
            for q in 1..=4 {
                let mut p = out;
                p.yaw = turns * q as f64 * FRAC_PI_2;
                k.push((q as f64 * 0.9 * pace, p));
            }
            let mut end = n;
            end.yaw = turns * 2.0 * PI;
            k.push((4.5 * pace, end));
        }
        "kicking" => {
            let mut t = 0.0;
            for i in 0..3 {
                let mut chamber = n;
                let leg = if i % 2 == 0 {
                    &mut chamber.right_leg
                } else {
                    &mut chamber.left_leg
                };
                *leg = Limb {
                    elevation: 1.2 * amp,
                    azimuth: 0.0,
                    bend: 1.8,
                    bend_roll: 0.0,
                };
                let mut kick = chamber;
                let leg = if i % 2 == 0 {
                    &mut kick.right_leg
                } else {
                    &mut kick.left_leg
                };
                leg.elevation = 1.35 * amp + jit(rng, 0.05);
                leg.bend = 0.15;
                chamber.trunk_flexion = -0.1;
                kick.trunk_flexion = -0.2;
                k.extend([
                    (t + 0.5, chamber),
                    (t + 0.75, kick),
                    (t + 1.1, chamber),
                    (t + 1.6, n),
                ]);
                t += 1.6;
            }
        }
        other => {
            return Err(Error::config(
                "activity",
                other,
                format!("known: {}", ACTIVITIES.join(", ")),
            ))
        }
    }
    // Timing: every interval stretched by the repetition's pace and a little jitter.
    let mut t = 0.0;
    let mut prev = 0.0;
    for (kt, _) in k.iter_mut() {
        let d = (*kt - prev) * pace * (1.0 + 0.05 * rng.normal()).clamp(0.85, 1.15);
        prev = *kt;
        t += d.max(0.1);
        *kt = t;
    }
    if let Some(first) = k.first_mut() {
        first.0 = 0.0;
    }
    Ok((k, support))
}

fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// One repetition of `activity` by `body` at 30 Hz, all 25 joints tracked, with a 0.5 s hold
/// before and after.
pub fn perform(activity: &str, body: &Body, rng: &mut Rng) -> Result<Sequence> {
    let (keys, support) = keyframes(activity, rng)?;
    // Nobody stands perfectly still: postural sway of the pelvis (about 1 cm) and the trunk,
    // and slow drift of the arms, as sums of low-frequency sinusoids (0.1-0.6 Hz) with random
    // phases. Quiet-standing sway is of this order (Winter 1995, "Human balance and posture
    // control during standing and walking").
    let mut waves = |amp: f64| -> [(f64, f64, f64); 3] {
        std::array::from_fn(|_| {
            (
                amp * (0.5 + rng.uniform()) / 2.0,
                0.1 + 0.5 * rng.uniform(),
                2.0 * PI * rng.uniform(),
            )
        })
    };
    let sway = [
        waves(0.01),
        waves(0.01),
        waves(0.02),
        waves(0.04),
        waves(0.04),
    ];
    let at = |w: &[(f64, f64, f64); 3], t: f64| {
        w.iter()
            .map(|(a, f, ph)| a * (2.0 * PI * f * t + ph).sin())
            .sum::<f64>()
    };
    let hold = 0.5;
    let end = keys.last().map_or(0.0, |k| k.0) + 2.0 * hold;
    let n = (end * RATE).round() as usize;
    let mut mask = JointMask::EMPTY;
    for j in JointId::ALL {
        mask.insert(j);
    }
    let mut seq = Sequence::new(
        mask,
        SourceInfo {
            format: "skelfix-motion".into(),
            joint_set: "kinect-v2".into(),
        },
    );
    for i in 0..n {
        let t = i as f64 / RATE;
        let u = t - hold;
        let seg = keys.windows(2).find(|w| u < w[1].0);
        let pose = match seg {
            _ if u <= 0.0 => keys[0].1,
            Some(w) => w[0]
                .1
                .lerp(&w[1].1, min_jerk((u - w[0].0) / (w[1].0 - w[0].0))),
            None => keys[keys.len() - 1].1,
        };
        let mut pose = pose;
        pose.pelvis[0] += at(&sway[0], t);
        pose.pelvis[2] += at(&sway[1], t);
        pose.trunk_flexion += at(&sway[2], t);
        pose.left_arm.elevation += at(&sway[3], t);
        pose.right_arm.elevation += at(&sway[4], t);
        let mut f = pose_frame(body, &pose, t);
        // Support: shift the body vertically onto the floor or the seat.
        let lift = match support {
            Support::Feet => {
                let low = f
                    .position(JointId::AnkleLeft)
                    .y
                    .min(f.position(JointId::AnkleRight).y);
                FLOOR_Y + body.ankle_height - low
            }
            Support::Seat => {
                // Seated frames rest on the seat; standing ones (sit-to-stand) on the feet,
                // whichever holds the body higher.
                let low = f
                    .position(JointId::AnkleLeft)
                    .y
                    .min(f.position(JointId::AnkleRight).y);
                let feet = FLOOR_Y + body.ankle_height - low;
                let seat = FLOOR_Y + SEAT_HEIGHT + 0.08 - f.position(JointId::SpineBase).y;
                feet.max(seat)
            }
        };
        for p in f.positions.iter_mut() {
            p.y += lift;
        }
        seq.frames.push(f);
    }
    Ok(seq)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every activity runs, lasts a few seconds, stays on its feet (no joint below the floor)
    /// and is deterministic for a seed; different seeds give different repetitions.
    #[test]
    fn every_activity_is_plausible_and_seeded() {
        let body = Body::from_height(1.75);
        for a in ACTIVITIES {
            let s1 = perform(a, &body, &mut Rng::new(4)).unwrap();
            let s2 = perform(a, &body, &mut Rng::new(4)).unwrap();
            let s3 = perform(a, &body, &mut Rng::new(5)).unwrap();
            assert_eq!(s1.frames, s2.frames, "{a}");
            assert_ne!(s1.frames, s3.frames, "{a}");
            let dur = s1.duration();
            assert!((3.0..15.0).contains(&dur), "{a}: {dur} s");
            let lowest = s1
                .frames
                .iter()
                .flat_map(|f| f.positions.iter().map(|p| p.y))
                .fold(f64::INFINITY, f64::min);
            assert!(
                lowest > FLOOR_Y - 0.05,
                "{a}: a joint {lowest} m below the floor"
            );
            // Something moves: some joint travels more than 30 cm.
            let path = (0..25)
                .map(|j| {
                    s1.frames
                        .windows(2)
                        .map(|w| (w[1].positions[j] - w[0].positions[j]).norm())
                        .sum::<f64>()
                })
                .fold(0.0, f64::max);
            assert!(path > 0.3, "{a}: no joint moved more than {path} m");
        }
        assert!(perform("juggling", &body, &mut Rng::new(1)).is_err());
    }
}
