//! skelfix: turns jittery, occlusion-broken depth-camera skeletons into smooth, mocap-like
//! motion, after Park, Moon & Suh, "Tracking Human-like Natural Motion Using Deep Recurrent
//! Neural Networks" (2016).
//!
//! Layout: [`skeleton`] (joint tables, frames, transforms, alignment), [`io`] (formats),
//! [`dataset`] (paired Kinect/mocap data), [`refine`] (baselines, networks, fusion), [`metrics`],
//! [`training`], [`experiment`] (the runner), [`report`] (tables and figures),
//! [`stream`] (live refinement), [`view`] (the browser viewer).

// Numeric kernels walk several fixed-size arrays in lockstep (component k of a pose, its
// velocity, its gate); indexed loops mirror the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod dataset;
pub mod error;
pub mod experiment;
pub mod io;
pub mod math;
pub mod metrics;
pub mod refine;
pub mod report;
pub mod rng;
pub mod simulator;
pub mod skeleton;
pub mod stream;
pub mod training;
pub mod view;

pub use error::{Error, Result};
pub use math::Vec3;
pub use skeleton::{Frame, JointId, Sequence, TrackingState};

/// Worker threads for a `threads` setting: the number asked for, or every core for 0 (one when
/// the count is unknown).
pub(crate) fn worker_threads(requested: usize) -> usize {
    if requested == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        requested
    }
}
