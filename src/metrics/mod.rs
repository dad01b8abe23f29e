//! Metrics of simulated records (this branch: ride indices only).
pub mod ride;
