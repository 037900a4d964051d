//! OSC 1.0 framing of stream frames for `skelfix stream` (`osc://` input and output): one
//! bundle a frame, `/bodies/{id}/time` (double, seconds) and `/bodies/{id}/joints/{Joint}`
//! (x, y, z floats in metres, tracking state int) for each joint with a position.

use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use skelfix::skeleton::{Frame, JointId, JointMask, TrackingState};
use skelfix::stream::{BodyId, StreamFrame};
use skelfix::Vec3;

/// A frame as an OSC bundle (see the module documentation).
pub(crate) fn osc_encode(f: &StreamFrame) -> Vec<u8> {
    let id = f.body.unwrap_or(0);
    let mut content = Vec::with_capacity(1 + f.joints.len());
    content.push(OscPacket::Message(OscMessage {
        addr: format!("/bodies/{id}/time"),
        args: vec![OscType::Double(f.frame.time)],
    }));
    for j in f.joints.iter() {
        if let Some(p) = f.frame.get(j) {
            content.push(OscPacket::Message(OscMessage {
                addr: format!("/bodies/{id}/joints/{}", j.name()),
                args: vec![
                    OscType::Float(p.x as f32),
                    OscType::Float(p.y as f32),
                    OscType::Float(p.z as f32),
                    OscType::Int(f.frame.state(j).code() as i32),
                ],
            }));
        }
    }
    let bundle = OscPacket::Bundle(OscBundle {
        // "Immediately" (OSC 1.0): the frame's own time is in its `time` message.
        timetag: OscTime {
            seconds: 0,
            fractional: 1,
        },
        content,
    });
    rosc::encoder::encode(&bundle).unwrap_or_default()
}

fn osc_number(a: &OscType) -> Option<f64> {
    match *a {
        OscType::Float(v) => Some(v as f64),
        OscType::Double(v) => Some(v),
        OscType::Int(v) => Some(v as f64),
        OscType::Long(v) => Some(v as f64),
        _ => None,
    }
}

/// The frames of one OSC packet: one per body id that has a `time` message.
pub(crate) fn osc_decode(bytes: &[u8]) -> std::result::Result<Vec<StreamFrame>, String> {
    let (_, packet) = rosc::decoder::decode_udp(bytes).map_err(|e| format!("not OSC: {e:?}"))?;
    // (body, time, frame, joints); a packet holds a handful of bodies at most.
    let mut bodies: Vec<(BodyId, Option<f64>, Frame, JointMask)> = Vec::new();
    let mut stack = vec![packet];
    let mut messages = 0usize;
    while let Some(p) = stack.pop() {
        let m = match p {
            OscPacket::Bundle(b) => {
                stack.extend(b.content.into_iter().rev());
                continue;
            }
            OscPacket::Message(m) => m,
        };
        messages += 1;
        if messages > 4096 {
            return Err("more than 4096 OSC messages in one packet".into());
        }
        let parts: Vec<&str> = m.addr.trim_start_matches('/').split('/').collect();
        let (id, rest) = match parts.as_slice() {
            ["bodies", id, rest @ ..] => (
                id.parse::<BodyId>()
                    .map_err(|_| format!("{}: body id {id:?} is not a number", m.addr))?,
                rest,
            ),
            _ => continue, // someone else's address: not ours to judge
        };
        let k = match bodies.iter().position(|b| b.0 == id) {
            Some(k) => k,
            None => {
                if bodies.len() >= 64 {
                    return Err("more than 64 bodies in one packet".into());
                }
                bodies.push((id, None, Frame::default(), JointMask::EMPTY));
                bodies.len() - 1
            }
        };
        let b = &mut bodies[k];
        match rest {
            ["time"] => {
                let t = m.args.first().and_then(osc_number);
                match t {
                    Some(t) if t.is_finite() => b.1 = Some(t),
                    _ => return Err(format!("{}: a finite number expected", m.addr)),
                }
            }
            ["joints", name] => {
                let j = JointId::from_name(name)
                    .ok_or_else(|| format!("{}: {name:?} is not a Kinect v2 joint", m.addr))?;
                let v: Vec<f64> = m.args.iter().filter_map(osc_number).collect();
                if v.len() < 3 || v.len() > 4 || v.len() != m.args.len() {
                    return Err(format!("{}: x, y, z and a state expected", m.addr));
                }
                let p = Vec3::new(v[0], v[1], v[2]);
                let state = match v.get(3) {
                    None => TrackingState::Tracked,
                    Some(&s) => TrackingState::from_code(s as u8)
                        .filter(|_| s.fract() == 0.0 && (0.0..=2.0).contains(&s))
                        .ok_or_else(|| format!("{}: state {s} is not 0, 1 or 2", m.addr))?,
                };
                if !p.is_finite() || p.x.abs().max(p.y.abs()).max(p.z.abs()) > 1e5 {
                    return Err(format!("{}: position out of range", m.addr));
                }
                if b.3.contains(j) {
                    return Err(format!("{}: joint given twice", m.addr));
                }
                b.2.set(j, p, state);
                b.3.insert(j);
            }
            _ => continue,
        }
    }
    bodies
        .into_iter()
        .map(|(id, t, mut frame, joints)| {
            let t = t.ok_or_else(|| format!("/bodies/{id}: no time message"))?;
            frame.time = t;
            Ok(StreamFrame {
                body: Some(id),
                frame,
                joints,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn osc_bundles_round_trip() {
        let mut frame = Frame::at(12.345678);
        frame.set(
            JointId::Head,
            Vec3::new(0.25, 1.5, 2.0),
            TrackingState::Tracked,
        );
        frame.set(
            JointId::HandLeft,
            Vec3::new(-0.5, 0.75, 1.75),
            TrackingState::Inferred,
        );
        let f = StreamFrame {
            body: Some(3),
            frame,
            joints: JointMask::of(&[JointId::Head, JointId::HandLeft, JointId::KneeLeft]),
        };
        let back = osc_decode(&osc_encode(&f)).unwrap();
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].body, Some(3));
        // Positions are exact here (representable in f32); the time is a double.
        assert_eq!(back[0].frame, f.frame);
        assert_eq!(
            back[0].joints,
            JointMask::of(&[JointId::Head, JointId::HandLeft])
        );
        assert!(osc_decode(b"not osc").is_err());
    }
}
