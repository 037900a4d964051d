//! Two methods one after the other: every frame the first gives back goes into the second, so
//! the chain's lag is the sum of both (the whole recording if either reads it whole). Used for
//! the learned fusion smoothed and then low-passed (`kf-rts-butterworth`) and for pre-passes.

use crate::refine::{needs_look_ahead, Lag, Refiner};
use crate::skeleton::Frame;
use crate::Result;

pub struct Chain {
    id: String,
    first: Box<dyn Refiner>,
    second: Box<dyn Refiner>,
    between: Vec<Frame>,
}

impl Chain {
    pub fn new(id: &str, first: Box<dyn Refiner>, second: Box<dyn Refiner>) -> Self {
        Chain {
            id: id.to_string(),
            first,
            second,
            between: Vec::new(),
        }
    }

    fn pass_on(&mut self, out: &mut Vec<Frame>) -> Result<()> {
        for f in self.between.drain(..) {
            self.second.push(&f, out)?;
        }
        Ok(())
    }
}

impl Refiner for Chain {
    fn name(&self) -> &str {
        &self.id
    }
    fn reset(&mut self) {
        self.first.reset();
        self.second.reset();
        self.between.clear();
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        if self.lag().is_causal() {
            let f = self.first.step(frame)?;
            return self.second.step(&f);
        }
        Err(needs_look_ahead(&self.id, self.lag()))
    }
    fn lag(&self) -> Lag {
        match (self.first.lag(), self.second.lag()) {
            (Lag::Frames(a), Lag::Frames(b)) => Lag::Frames(a + b),
            _ => Lag::Whole,
        }
    }
    fn push(&mut self, frame: &Frame, out: &mut Vec<Frame>) -> Result<()> {
        self.first.push(frame, &mut self.between)?;
        self.pass_on(out)
    }
    fn flush(&mut self, out: &mut Vec<Frame>) -> Result<()> {
        self.first.flush(&mut self.between)?;
        self.pass_on(out)?;
        self.second.flush(out)
    }
}
