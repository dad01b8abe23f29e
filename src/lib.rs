//! # skyhook
//!
//! Optimal active-suspension controllers for railway vehicles, designed and proved before they go
//! on a train. One vehicle description (`models/*.json`) feeds two views of the same physics:
//!
//! 1. [`model`] parses and validates vehicle, spec and case files (SI units, named signals);
//! 2. [`physics`] holds each equation once — bodies and small-angle kinematics, suspension
//!    elements, wheel–rail creep, pneumatic and hydraulic actuators — with its linearisation;
//! 3. [`linear`] assembles ẋ = A x + B u + D w with named states, inputs, disturbances, outputs;
//! 4. [`control`] solves Riccati, Lyapunov and Sylvester equations (knows nothing of trains);
//! 5. [`analysis`] computes poles, frequency responses and margins;
//! 6. [`sim`] integrates the nonlinear plant with its controller and excitation;
//! 7. [`metrics`] turns traces into rms, peaks, PSDs, ride indices and power;
//! 8. [`report`] writes gain files, tables and plots atomically.
//!
#![warn(missing_docs)]
#![warn(rustdoc::broken_intra_doc_links)]

pub mod analysis;
pub mod cli;
pub mod control;
pub mod linear;
pub mod metrics;
pub mod model;
pub mod physics;
pub mod report;
pub mod sim;
pub mod synth;
