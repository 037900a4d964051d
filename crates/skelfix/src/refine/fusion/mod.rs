//! Fusion of the two networks' outputs (Sec. 4): Kalman filtering.

pub mod kalman;

pub use kalman::{DiagonalKalman, KalmanFusion, KalmanParams};
