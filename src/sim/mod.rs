//! Nonlinear time simulation (this branch: track irregularity only).
pub mod track;
