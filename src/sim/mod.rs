//! Nonlinear simulation: plants, controllers, excitations.
pub mod railcar;
