//! The fixed-lag and whole-recording RTS smoother over any Kalman filter that keeps a record
//! per frame ([`Smoothable`]).
//!
//! Forward, the filter runs as it does causally and keeps each frame's record (its filtered
//! state and covariance, what the backward pass needs). With a lag of L frames, step t runs
//! the Rauch-Tung-Striebel backward recursion from frame t down to frame t - L and gives frame
//! t - L back: its estimate given every frame up to t, the exact fixed-lag smoother of a
//! linear-Gaussian model. At the end (or before a reset) the frames still held are smoothed
//! by the same recursion from the last frame. With [`Lag::Whole`] nothing comes out before the
//! end, which is the fixed-interval RTS smoother; with L = 0 the output is the causal filter.

use crate::refine::{needs_look_ahead, Lag, Refiner};
use crate::skeleton::Frame;
use crate::Result;
use std::collections::VecDeque;

/// A Kalman filter whose per-frame records an RTS backward pass can smooth.
pub trait Smoothable: Send {
    /// What one frame's forward step keeps: the filtered state and covariance, the output
    /// frame; [`Smoothable::smooth`] overwrites the state with the smoothed one.
    type Record: Clone + Send;
    fn name(&self) -> &str;
    fn reset(&mut self);
    /// The forward (causal) step of one frame.
    fn forward(&mut self, frame: &Frame) -> Result<Self::Record>;
    /// The backward step: `rec` (frame k, filtered) becomes smoothed, from frame k + 1's
    /// filtered record `next` (its prediction from k) and its smoothed record `next_smoothed`.
    fn smooth(&self, rec: &mut Self::Record, next: &Self::Record, next_smoothed: &Self::Record);
    /// The frame a record (filtered or smoothed) stands for.
    fn frame(&self, rec: &Self::Record) -> Frame;
}

/// A [`Smoothable`] filter smoothed with lag `lag` (see the module notes).
pub struct LagSmoother<S: Smoothable> {
    filter: S,
    lag: Lag,
    /// Filtered records not given back yet, oldest first.
    held: VecDeque<S::Record>,
}

impl<S: Smoothable> LagSmoother<S> {
    pub fn new(filter: S, lag: Lag) -> Self {
        LagSmoother {
            filter,
            lag,
            held: VecDeque::new(),
        }
    }

    /// The oldest held record, smoothed by every held record after it.
    fn smoothed_front(&self) -> Option<S::Record> {
        let mut s = self.held.back()?.clone();
        for k in (0..self.held.len() - 1).rev() {
            let mut r = self.held[k].clone();
            self.filter.smooth(&mut r, &self.held[k + 1], &s);
            s = r;
        }
        Some(s)
    }
}

impl<S: Smoothable> Refiner for LagSmoother<S> {
    fn name(&self) -> &str {
        self.filter.name()
    }
    fn reset(&mut self) {
        self.filter.reset();
        self.held.clear();
    }
    fn lag(&self) -> Lag {
        self.lag
    }
    fn step(&mut self, frame: &Frame) -> Result<Frame> {
        if self.lag.is_causal() {
            let rec = self.filter.forward(frame)?;
            return Ok(self.filter.frame(&rec));
        }
        Err(needs_look_ahead(self.filter.name(), self.lag))
    }
    fn push(&mut self, frame: &Frame, out: &mut Vec<Frame>) -> Result<()> {
        let rec = self.filter.forward(frame)?;
        self.held.push_back(rec);
        if let Lag::Frames(l) = self.lag {
            if self.held.len() > l {
                if let Some(s) = self.smoothed_front() {
                    out.push(self.filter.frame(&s));
                }
                self.held.pop_front();
            }
        }
        Ok(())
    }
    fn flush(&mut self, out: &mut Vec<Frame>) -> Result<()> {
        // One backward pass from the last frame smooths every held one.
        let n = self.held.len();
        if n > 0 {
            let mut smoothed: Vec<S::Record> = Vec::with_capacity(n);
            smoothed.push(self.held[n - 1].clone());
            for k in (0..n - 1).rev() {
                let mut r = self.held[k].clone();
                let next_s = smoothed.last().unwrap_or(&self.held[k + 1]);
                self.filter.smooth(&mut r, &self.held[k + 1], next_s);
                smoothed.push(r);
            }
            out.extend(smoothed.iter().rev().map(|r| self.filter.frame(r)));
        }
        self.reset();
        Ok(())
    }
}
