//! Model files: vehicle descriptions (`models/<vehicle>.json`), controller specs and simulation
//! cases — parsed with the JSON path of every error, validated, in SI units.
pub mod error;
pub mod quantity;
pub mod spec;
pub mod vehicle;

pub use error::ModelError;
pub use quantity::{Quantity, Scalar, Vector3};
pub use vehicle::{load_vehicle, Dof, Vehicle, VehicleFile};
