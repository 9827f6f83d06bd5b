//! rpod: the cost in Δv of guiding a chaser with the linear Clohessy–Wiltshire model
//! while the world follows real orbital dynamics.
//!
//! The crate is a library with a thin CLI (`src/main.rs`). Its layers, each importing only the ones
//! before it (docs/design.md draws the stack):
//! - [`physics`]: vectors, constants, frames, exact two-body truth, numerical integration, CW guidance.
//! - [`maneuver`]: what one run flies (NMC, forced circle, intercepts) and how a plan is flown over a truth.
//! - [`manifest`]: the experiment description (TOML), its validation and its cells.
//! - [`record`]: what one run is and produced: its values, ids, status and row.
//! - [`sweep`]: manifest → cells → runs, seeds, parallel execution, shards, resume.
//! - [`dataset`]: the Parquet dataset folder (runs in parts, summary, trends).
//! - [`analysis`]: statistics, summaries, trend fits, regression tests, error budgets, figures.
//! - [`lincov`]: linear covariance of a manifest's CW-guided cells, beside the Monte Carlo.
//! - [`pipeline`]: a sweep, then its dataset finalized.
//!
//! [`error`] and [`bench`] stand beside the stack: every layer reports through the first, and the
//! second measures the hot paths.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
#![warn(clippy::too_many_lines)]

pub mod analysis;
pub mod bench;
pub mod dataset;
pub mod error;
pub mod lincov;
pub mod maneuver;
pub mod manifest;
pub mod physics;
pub mod pipeline;
pub mod record;
pub mod sweep;

pub use error::{Error, InputError};

/// The engine's version, written into every dataset's `manifest.toml`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// `println!` that ignores a closed stdout (`rpod summarize DIR | head` must not panic).
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
