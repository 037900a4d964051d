//! A method run both ways over the recording (causal, or one that looks ahead): forward as usual, and over the recording
//! played backward (frame times mirrored so they still increase), the two estimates averaged
//! joint by joint. A causal estimator lags the motion; played backward it leads it by as
//! much, so the average cancels that lag where a forward-only smoother keeps the network's.

use crate::refine::{needs_look_ahead, run, Lag, Refiner};
use crate::skeleton::{Frame, Sequence};
use crate::Result;

pub struct Bidirectional {
    id: String,
    forward: Box<dyn Refiner>,
    backward: Box<dyn Refiner>,
    frames: Vec<Frame>,
}

impl Bidirectional {
    pub fn new(id: &str, forward: Box<dyn Refiner>, backward: Box<dyn Refiner>) -> Self {
        Bidirectional {
            id: id.to_string(),
            forward,
            backward,
            frames: Vec::new(),
        }
    }
}

impl Refiner for Bidirectional {
    fn name(&self) -> &str {
        &self.id
    }
    fn reset(&mut self) {
        self.forward.reset();
        self.backward.reset();
        self.frames.clear();
    }
    fn step(&mut self, _: &Frame) -> Result<Frame> {
        Err(needs_look_ahead(&self.id, Lag::Whole))
    }
    fn lag(&self) -> Lag {
        Lag::Whole
    }
    fn push(&mut self, frame: &Frame, _: &mut Vec<Frame>) -> Result<()> {
        self.frames.push(*frame);
        Ok(())
    }
    fn flush(&mut self, out: &mut Vec<Frame>) -> Result<()> {
        let (Some(first), Some(last)) = (self.frames.first(), self.frames.last()) else {
            return Ok(());
        };
        let mirror = first.time + last.time;
        let mut seq = Sequence::new(crate::skeleton::JointMask::ALL, Default::default());
        seq.frames = std::mem::take(&mut self.frames);
        let fwd = run(self.forward.as_mut(), &seq)?;
        seq.frames.reverse();
        for f in &mut seq.frames {
            f.time = mirror - f.time;
        }
        let mut bwd = run(self.backward.as_mut(), &seq)?;
        bwd.frames.reverse();
        for (mut f, b) in fwd.frames.into_iter().zip(bwd.frames) {
            for j in 0..f.positions.len() {
                if f.states[j].has_position() && b.states[j].has_position() {
                    f.positions[j] = (f.positions[j] + b.positions[j]) * 0.5;
                }
            }
            out.push(f);
        }
        self.reset();
        Ok(())
    }
}
