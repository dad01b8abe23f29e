//! Reports: gain files, tables, plots — every file written atomically.
pub mod atomic;
pub mod bode;
pub mod gains;
pub mod plot;
pub mod sim_plots;
