//! The linear view: ẋ = A x + B u + D w, y = C x + Du u + Dw w, with named signals.
//!
//! D is the DISTURBANCE input matrix (Sasaki's naming, eq 27); the output feedthroughs are `Du`
//! (from the control inputs) and `Dw` (from the disturbances).
pub mod assemble;
pub mod modes;
pub mod stability;
pub mod statespace;

pub use assemble::{assemble, AssemblyError, AssemblyOptions, PneumaticInputs};
pub use modes::{passive_modes, Mode};
pub use statespace::{SecondOrder, Signal, StateSpace};
