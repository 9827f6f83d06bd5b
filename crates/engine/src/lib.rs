//! rpod-engine: the experiment and its runs. Its modules, each importing only the ones before it:
//! - [`error`]: what can go wrong, with the file, line and key of bad input.
//! - [`stats`]: the statistics the stopping rule, the summary and the regression share.
//! - [`manifest`]: the experiment description (TOML), its validation and its cells.
//! - [`stopping`]: a cell's tally under a stopping rule.
//! - [`record`]: what one run is and produced: its values, ids, status and row.
//! - [`schema`]: every column of a dataset, declared once.
//! - [`dataset`]: the Parquet dataset folder (runs in parts, summary, trends).
//! - [`sweep`]: manifest → cells → runs, seeds, parallel execution, shards, resume.
//! - [`lincov`]: linear covariance of a manifest's CW-guided cells, beside the Monte Carlo.
//!
//! [`bench`] measures the hot paths.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
#![warn(clippy::too_many_lines)]

pub mod bench;
pub mod dataset;
pub mod ephemeris;
pub mod error;
pub mod lincov;
pub mod manifest;
pub mod record;
pub mod schema;
pub mod stats;
pub mod stopping;
pub mod sweep;

pub use error::{Error, InputError};

/// The engine's version, written into every dataset's `manifest.toml`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
