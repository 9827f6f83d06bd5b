//! The analysis's errors: the engine's (reading a dataset, bad input), polars' kept as sources, and
//! a figure that could not be drawn or written.

use rpod_engine::error::{InputError, exit};
use std::path::{Path, PathBuf};

/// Why an analysis call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The engine's error: bad input, a dataset folder, I/O, a missing column.
    #[error(transparent)]
    Engine(#[from] rpod_engine::Error),
    /// polars failed computing a frame.
    #[error("polars: {0}")]
    Polars(#[from] polars::error::PolarsError),
    /// A figure could not be drawn or written.
    #[error("{}: {message}", file.display())]
    Figure {
        /// The figure's file.
        file: PathBuf,
        /// What the drawing library said.
        message: String,
    },
}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Engine(e.into())
    }
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Engine(rpod_engine::Error::io(path, source))
    }

    /// A column `column` that `within` lacks.
    pub fn missing_column(column: &str, within: &str) -> Self {
        Error::Engine(rpod_engine::Error::MissingColumn {
            column: column.to_string(),
            within: within.to_string(),
        })
    }

    /// The process exit status for this error (`rpod_engine::error::exit`).
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Engine(e) => e.exit_code(),
            Error::Polars(_) | Error::Figure { .. } => exit::SYSTEM,
        }
    }
}

/// The analysis's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
