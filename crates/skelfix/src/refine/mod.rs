//! Refiners: every method, from raw pass-through to the fused trackers, is a causal per-frame
//! filter. Batch evaluation, streaming and benchmarks all drive the same [`Refiner::step`], so
//! offline and live results cannot differ.

pub mod baselines;
pub mod drnn;
pub mod file;
pub mod fusion;
pub mod guard_bones;
pub mod guard_config;
pub mod guarded;
pub mod methods;
pub mod sanitise;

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

/// The frame rate every method works at (Hz): the networks were trained on 30 Hz Kinect
/// frames, and the classic filters' defaults are documented for it.
pub const WORKING_RATE_HZ: f64 = 30.0;

/// The input as the methods take it: resampled to [`WORKING_RATE_HZ`] when its median rate
/// differs by more than 5% (a Kinect v2 that dropped frames, a 15 Hz or 60 Hz source); `None`
/// when it is already at that rate. Resampling interpolates across short gaps (see
/// [`crate::skeleton::resample`]).
pub fn at_working_rate(seq: &Sequence) -> Result<Option<Sequence>> {
    match seq.rate() {
        Some(rate) if off_working_rate(rate) => {
            let opts = crate::skeleton::ResampleOptions {
                rate: WORKING_RATE_HZ,
                ..Default::default()
            };
            Ok(Some(crate::skeleton::resample(seq, &opts)?))
        }
        _ => Ok(None),
    }
}

/// A rate (Hz) more than 5% from [`WORKING_RATE_HZ`]: [`at_working_rate`] resamples it.
pub fn off_working_rate(rate: f64) -> bool {
    (rate - WORKING_RATE_HZ).abs() > 0.05 * WORKING_RATE_HZ
}

/// Which frame times a refined recording is written at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum OutputTimes {
    /// The input's own frame times: the same frames come out as went in (a recording that was
    /// resampled to the working rate is sampled back at its own times, which looks up to
    /// three working frames, 0.1 s, ahead).
    #[default]
    Input,
    /// The working rate's regular clock ([`WORKING_RATE_HZ`]).
    Working,
}

/// Offline refinement of a whole recording at any rate: brought to the working rate when it is
/// not at it ([`at_working_rate`]), run through `r` from a reset state, and written at the
/// frame times `times` asks for. Returns the refined recording and whether it was resampled.
pub fn refine_recording(
    r: &mut dyn Refiner,
    seq: &Sequence,
    times: OutputTimes,
) -> Result<(Sequence, bool)> {
    let Some(working) = at_working_rate(seq)? else {
        return Ok((run(r, seq)?, false));
    };
    let out = run(r, &working)?;
    Ok(match times {
        OutputTimes::Working => (out, true),
        OutputTimes::Input => {
            let t: Vec<f64> = seq.frames.iter().map(|f| f.time).collect();
            let mut back = crate::skeleton::sample_at(&out, &t, &Default::default())?;
            // A joint the input lacked in a frame stays lacking there.
            for (b, f) in back.frames.iter_mut().zip(&seq.frames) {
                for j in crate::JointId::ALL {
                    if !f.state(j).has_position() {
                        b.clear(j);
                    }
                }
            }
            (back, true)
        }
    })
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
