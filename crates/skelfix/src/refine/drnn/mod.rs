//! The paper's deep recurrent networks (pDRNN, vDRNN, vDRNN+): network, gradients, training
//! data, and the causal per-frame refiners.

pub mod linalg;
pub mod network;

pub use network::{Architecture, Layout, NetworkConfig, Scratch};
