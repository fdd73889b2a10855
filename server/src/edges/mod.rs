//! The edges: files for people and other tools, and the command line.
//!
//! - [`csv`]: `timeseries.csv` (design.md: one row per 10 ms, exact header);
//! - [`files`]: atomic writes (temporary name, then rename);
//! - [`tables`]: generated tables (moment arms over the steering range);
//! - [`cli`]: the `handwheel` command line (feature `cli`).

#[cfg(feature = "cli")]
pub mod cli;
pub mod csv;
pub mod files;
pub mod tables;
