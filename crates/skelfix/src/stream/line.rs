//! Stream frames as JSON Lines: exactly the lines [`crate::io::jsonl`] reads and writes (and
//! `skelfix convert` produces), with an optional `"body": N` field (a non-negative integer, the
//! sensor's body or tracking id) naming which body the frame belongs to:
//!
//! ```text
//! {"body":1,"time":0.033,"joints":{"SpineBase":{"pos":[0.1,0.2,2.3],"state":"tracked"}}}
//! ```
//!
//! A frame without `body` is written back without it, byte for byte as `convert` and `refine`
//! write it; with one, `"body":N,` leads the object.

use super::{BodyId, StreamFrame};
use crate::io::jsonl;
use crate::{Error, Result};
use serde::Deserialize;
use std::path::Path;

/// The one field this module adds; everything else is left to [`jsonl::parse_line`].
#[derive(Deserialize)]
struct BodyField {
    #[serde(default)]
    body: Option<BodyId>,
}

/// Parses one line. `source` and `line_no` name it in errors (`<stdin>:12: ...`).
pub fn parse(source: &Path, line_no: usize, line: &str) -> Result<StreamFrame> {
    let (frame, joints) = jsonl::parse_line(source, line_no, line)?;
    let body = serde_json::from_str::<BodyField>(line)
        .map_err(|e| {
            Error::parse(
                source,
                line_no,
                format!("\"body\" must be a non-negative integer: {e}"),
            )
        })?
        .body;
    Ok(StreamFrame {
        body,
        frame,
        joints,
    })
}

/// One frame as a line (no trailing newline): the joints of `f.joints` that have a position.
pub fn format(f: &StreamFrame) -> String {
    let line = jsonl::frame_to_line(&f.frame, f.joints);
    match f.body {
        None => line,
        Some(b) => match line.strip_prefix('{') {
            Some(rest) => format!("{{\"body\":{b},{rest}"),
            None => line,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{Frame, JointId, JointMask, TrackingState};
    use crate::Vec3;

    #[test]
    fn body_field_round_trips_and_plain_lines_stay_plain() {
        let mut f = Frame::at(1.0 / 30.0);
        f.set(
            JointId::Head,
            Vec3::new(0.1, 0.7, 2.2),
            TrackingState::Inferred,
        );
        let joints = JointMask::of(&[JointId::Head, JointId::KneeLeft]);
        let plain = StreamFrame {
            body: None,
            frame: f,
            joints,
        };
        let line = format(&plain);
        assert_eq!(line, jsonl::frame_to_line(&f, joints));
        let with = StreamFrame {
            body: Some(7),
            ..plain
        };
        let line7 = format(&with);
        assert!(line7.starts_with("{\"body\":7,\"time\":"), "{line7}");
        let src = Path::new("<test>");
        let back = parse(src, 1, &line7).unwrap();
        assert_eq!(back.body, Some(7));
        assert_eq!(back.frame.time, f.time);
        assert_eq!(
            back.frame.position(JointId::Head),
            f.position(JointId::Head)
        );
        assert_eq!(format(&back), line7);
        assert_eq!(parse(src, 1, &line).unwrap().body, None);
        for bad in ["-1", "1.5", "\"a\""] {
            let l = line7.replace("\"body\":7", &format!("\"body\":{bad}"));
            let e = parse(src, 3, &l).unwrap_err().to_string();
            assert!(e.contains("<test>:3") && e.contains("body"), "{e}");
        }
    }
}
