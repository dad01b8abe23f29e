//! A physical quantity as written in a model file: value, SI unit, and where the number came from.
use serde::Deserialize;

/// `{"value": 430e3, "unit": "N/m", "source": "Iwnicki 1998, Manchester vehicle 1 secondary kz"}`.
///
/// Every number in a model file carries its unit (checked against the field's SI unit, so a value
/// typed in lb/ft is refused rather than silently misread) and a `source` note.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Quantity<T> {
    /// The value, in the SI unit named by `unit`.
    pub value: T,
    /// The SI unit, spelled as the field's documentation says (ASCII: `kg*m^2`, `N*s/m`).
    pub unit: String,
    /// Where the value came from (paper, table, derivation, or the stated assumption).
    pub source: String,
}

/// A scalar quantity.
pub type Scalar = Quantity<f64>;
/// A point or vector quantity (x forward, y left, z up).
pub type Vector3 = Quantity<[f64; 3]>;
