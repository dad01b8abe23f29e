//! Reports: gain files, tables, plots — every file written atomically.
pub mod atomic;
pub mod bode;
pub mod plot;
