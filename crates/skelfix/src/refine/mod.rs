//! Refiners: every method, from raw pass-through to the fused trackers, is a causal per-frame
//! filter. Batch evaluation, streaming and benchmarks all drive the same [`Refiner::step`], so
//! offline and live results cannot differ.

pub mod baselines;
pub mod drnn;
pub mod fusion;

use crate::skeleton::{Frame, Sequence};
use crate::Result;

/// A causal filter: the output for frame t depends only on frames up to t.
pub trait Refiner: Send {
    /// The method's CLI id.
    fn name(&self) -> &str;
    /// Forget all state (a new sequence, or tracking lost).
    fn reset(&mut self);
    /// Refines one frame. In steady state this allocates nothing.
    fn step(&mut self, frame: &Frame) -> Result<Frame>;
}

/// Offline refinement: a loop over `step` from a reset state.
pub fn run(r: &mut dyn Refiner, seq: &Sequence) -> Result<Sequence> {
    r.reset();
    let mut out = Sequence::new(seq.joints, seq.source.clone());
    out.frames.reserve(seq.len());
    for f in &seq.frames {
        out.frames.push(r.step(f)?);
    }
    Ok(out)
}

/// Raw input, unchanged (the `kinect` baseline of every table).
#[derive(Clone, Debug, Default)]
pub struct PassThrough;

impl Refiner for PassThrough {
    fn name(&self) -> &str {
        "kinect"
    }
    fn reset(&mut self) {}
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        Ok(*frame)
    }
}
