//! Nonlinear time simulation. The thesis's 1-DOF lateral half-carbody with its actuators and
//! controllers (thesis Ch. 2, SYS/VALVE/FLOW/SEMI listings), and the 7-DOF railcar:
//!
//! - [`engine`]: plant, controllers (passive, ideal active, on-off pneumatic, ideal semi-active),
//!   event-aligned RK4;
//! - [`disturbance`]: Cho's 9-sine truck displacement and its documented family;
//! - [`fit`]: the fit of that family to the passive row of Table 4.1;
//! - [`linear`]: the exact frequency response used as the simulator's reference;
//! - [`case`]: case and disturbance files;
//! - [`sweep`]: parametric studies with the tuning optimiser (Figs 4.3.1–4.3.4);
//! - [`step_test`]: the blocked-actuator filling/exhausting tests of Sec 3.4;
//! - [`railcar`]: the nonlinear 7-DOF Sasaki vehicle with its pneumatic or hydraulic hardware;
//! - [`track`]: track irregularity spectra (FRA, ERRI B176) and their seeded synthesis;
//! - [`sensors`]: the digital controller's measurements (Sasaki's accelerometers and stroke
//!   sensors, the paper's digital integration, or a Kalman estimator).
pub mod case;
pub mod disturbance;
pub mod engine;
pub mod fit;
pub mod linear;
pub mod railcar;
pub mod sensors;
pub mod step_test;
pub mod sweep;
pub mod track;
pub mod validation;

pub use case::{load_case, Case};
pub use disturbance::{NineSine, NineSineFamily, TruckMotion};
pub use engine::{
    simulate, Body, Controller, OnOffParams, Plant, SimError, SimResult, SimSettings, Trace,
};
