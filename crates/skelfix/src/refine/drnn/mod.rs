//! The paper's deep recurrent networks (pDRNN, vDRNN, vDRNN+): network, gradients, trained
//! models and their files, and the causal per-frame runner and refiners.

pub mod encoding;
pub mod linalg;
pub mod model;
pub mod network;
pub mod refiners;
pub mod runner;

pub use encoding::{Encoder, RootEncoding};
pub use model::{CurvePoint, Model, TrainedNet};
pub use network::{Architecture, Layout, NetworkConfig, Scratch};
pub use refiners::{JointHold, PdrnnRefiner, VdrnnRefiner};
pub use runner::NetRunner;
