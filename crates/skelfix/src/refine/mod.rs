//! Refiners: every method is a causal per-frame filter behind [`Refiner`].

pub mod drnn;
