//! Errors: bad input (exit status 2, with the file, line, key and what is wrong) and the rest.

use std::fmt;
use std::path::{Path, PathBuf};

/// A mistake in what the user gave: a manifest, a flag, a dataset folder.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file at fault.
    pub file: Option<PathBuf>,
    /// The line at fault, 1-based.
    pub line: Option<usize>,
    /// The key (or option) at fault.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// An error saying `message`.
    pub fn new(message: impl Into<String>) -> Self {
        InputError {
            file: None,
            line: None,
            key: None,
            message: message.into(),
        }
    }
    /// Names the file.
    pub fn in_file(mut self, file: &Path) -> Self {
        self.file = Some(file.to_path_buf());
        self
    }
    /// Names the line, where known.
    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }
    /// Names the key.
    pub fn for_key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.display())?;
            if let Some(line) = self.line {
                write!(f, ":{line}")?;
            }
            write!(f, ": ")?;
        }
        if let Some(key) = &self.key {
            write!(f, "key `{key}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for InputError {}

/// Why a command failed.
#[derive(Debug)]
pub enum Error {
    /// Bad input or usage: exit status 2.
    Input(InputError),
    /// The run was interrupted (Ctrl-C or a termination signal) and left a resumable dataset.
    Interrupted(String),
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A dataset or computation is not as it should be.
    Data(String),
    /// A table lacks a column it must have.
    MissingColumn {
        /// The column.
        column: String,
        /// What lacks it (a file, a frame), for the message.
        within: String,
    },
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    /// The process exit status for this error: 2 for bad input, 130 when interrupted, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Interrupted(_) => 130,
            _ => 3,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(e) => write!(f, "{e}"),
            Error::Interrupted(m) => write!(f, "interrupted: {m}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Data(m) => write!(f, "{m}"),
            Error::MissingColumn { column, within } if within.is_empty() => {
                write!(f, "no column `{column}`")
            }
            Error::MissingColumn { column, within } => {
                write!(f, "{within} has no column `{column}`")
            }
        }
    }
}

impl std::error::Error for Error {}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e)
    }
}

impl From<polars::error::PolarsError> for Error {
    fn from(e: polars::error::PolarsError) -> Self {
        Error::Data(format!("polars: {e}"))
    }
}

/// rpod's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
