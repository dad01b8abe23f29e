//! Reports: gain files, tables, plots — every file written atomically.
pub mod atomic;
pub mod gains;
pub mod sim_plots;
