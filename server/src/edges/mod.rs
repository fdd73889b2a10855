//! The edges: files for people and other tools, and the command line.
//!
//! - [`csv`]: `timeseries.csv` (docs/design.md: one row per 10 ms, exact header);
//! - [`files`]: atomic writes (temporary name, then rename);
//! - [`fmu`]: `export-fmu`, the driver as an FMI 2.0 co-simulation FMU, and the FMU's
//!   instance logic;
//! - [`opensim`]: `export-opensim`, the run as OpenSim 4 model and data files;
//! - [`protocol`]: the WebSocket messages shared with the viewer;
//! - [`recording`]: Rerun recordings, written and read back (feature `recording`), with
//!   [`recording_columns`], what changes per frame, sent as columns;
//! - [`server`]: `handwheel serve`, HTTP and WebSocket (feature `server`);
//! - [`report`]: `handwheel report`, the paper's figures and claims (feature `report`);
//! - [`run_files`]: a run's summary.json and timeseries.csv;
//! - [`sweep_cli`]: `handwheel sweep` and `sweep merge` (feature `cli`);
//! - [`tables`]: generated tables (moment arms over the steering range);
//! - [`cli`]: the `handwheel` command line (feature `cli`).

#[cfg(feature = "cli")]
pub mod cli;
pub mod csv;
pub mod files;
pub mod fmu;
pub mod opensim;
pub mod protocol;
#[cfg(feature = "recording")]
pub mod recording;
#[cfg(feature = "recording")]
pub mod recording_columns;
#[cfg(feature = "report")]
pub mod report;
#[cfg(feature = "recording")]
pub(crate) mod rrd_framing;
pub mod run_files;
#[cfg(feature = "server")]
pub mod server;
#[cfg(feature = "cli")]
pub mod sweep_cli;
pub mod tables;

pub use run_files::{summary_json, write_run};
