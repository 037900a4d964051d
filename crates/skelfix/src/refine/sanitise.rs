//! The guard every registered method runs inside ([`crate::refine::methods`] wraps each one):
//!
//! - a frame with no body (no joint tracked or inferred) passes through untouched and resets
//!   the method, so no tracker invents a skeleton where the sensor saw none, and the next
//!   body starts from a clean state;
//! - a joint whose input coordinates are not finite counts as not tracked in that frame;
//! - an output with a non-finite coordinate (a 1e308 input through a filter, a diverged
//!   network state) is never emitted: the method resets, the raw frame is passed through, and
//!   the reset is reported once per run on stderr with the frame time and joint.

use crate::refine::Refiner;
use crate::skeleton::{Frame, JointId, TrackingState};
use crate::Result;

/// A method behind the guard.
pub struct Sanitised {
    inner: Box<dyn Refiner>,
    /// Non-finite outputs replaced since the last reset of the guard.
    resets: usize,
}

impl Sanitised {
    pub fn new(inner: Box<dyn Refiner>) -> Self {
        Sanitised { inner, resets: 0 }
    }
    /// How many outputs were replaced by the raw frame because they were not finite.
    pub fn resets(&self) -> usize {
        self.resets
    }
}

fn has_body(f: &Frame) -> bool {
    f.states.iter().any(|s| s.has_position())
}

/// The first joint with a position whose coordinates are not all finite.
fn non_finite(f: &Frame) -> Option<JointId> {
    JointId::ALL.into_iter().find(|j| {
        f.state(*j) != TrackingState::NotTracked
            && !f.position(*j).to_array().iter().all(|v| v.is_finite())
    })
}

impl Refiner for Sanitised {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.resets = 0;
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        // A joint with a non-finite coordinate has no position: it is lost in this frame.
        let mut input = *frame;
        while let Some(j) = non_finite(&input) {
            input.clear(j);
        }
        if !has_body(&input) {
            self.inner.reset();
            return Ok(input);
        }
        let out = self.inner.step(&input)?;
        if let Some(j) = non_finite(&out) {
            if self.resets == 0 {
                eprintln!(
                    "warning: {}: non-finite output at t = {:.3} s ({}); the method was reset and the raw frame passed through",
                    self.inner.name(),
                    frame.time,
                    j.name()
                );
            }
            self.resets += 1;
            self.inner.reset();
            return Ok(input);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::methods::{self, BuildInputs};
    use crate::Vec3;

    fn body(t: f64, x: f64) -> Frame {
        let mut f = Frame::at(t);
        for j in JointId::ALL {
            f.set(
                j,
                Vec3::new(x, 0.1 * j.index() as f64, 2.5),
                TrackingState::Tracked,
            );
        }
        f
    }

    #[test]
    fn no_body_stays_untracked_and_huge_values_never_come_out_non_finite() {
        let knn = Default::default();
        for m in methods::METHODS
            .iter()
            .filter(|m| !m.needs_model() && !m.needs_dataset())
        {
            let mut r = m.build(BuildInputs::none(&knn)).unwrap().refiner;
            for t in 0..10 {
                let out = r.step(&body(t as f64 / 30.0, 0.01 * t as f64)).unwrap();
                assert!(non_finite(&out).is_none());
            }
            let empty = Frame::at(0.4);
            assert_eq!(r.step(&empty).unwrap(), empty, "{}", m.id);
            for t in 13..20 {
                let x = if t % 2 == 0 { 1e308 } else { -1e308 };
                let out = r.step(&body(t as f64 / 30.0, x)).unwrap();
                assert!(non_finite(&out).is_none(), "{}: frame {t}", m.id);
            }
            let mut nan = body(0.9, 0.2);
            nan.positions[5].y = f64::NAN;
            let out = r.step(&nan).unwrap();
            assert!(non_finite(&out).is_none(), "{}", m.id);
            assert_eq!(out.states[5], TrackingState::NotTracked, "{}", m.id);
        }
    }
}
