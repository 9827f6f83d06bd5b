//! The engine's errors: bad input (with the file, line, key and what is wrong), a dataset folder that
//! does not fit what was asked of it, an interrupted sweep, and the failures of the system (a file
//! that could not be read or written, polars' own errors kept as sources). Each says what it is in
//! values: the command line and the Python package each tell the user which of their options fixes
//! it ([`Conflict`] names no flag), and [`Error::exit_code`] is the status the command line exits with.

use std::fmt;
use std::path::{Path, PathBuf};

/// A mistake in what the user gave: a manifest, an option, a dataset folder.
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

/// An output folder that does not fit the run asked of it. What would resolve it (overwriting,
/// resuming, another folder) is the caller's to say in its own terms.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Conflict {
    /// The folder holds files, but no dataset.
    #[error("{} exists and is not an rpod dataset", dir.display())]
    NotADataset {
        /// The folder.
        dir: PathBuf,
    },
    /// The folder's `manifest.toml` does not read.
    #[error("{} holds a manifest.toml that is not valid ({problem})", dir.display())]
    BadManifest {
        /// The folder.
        dir: PathBuf,
        /// What is wrong with it.
        problem: InputError,
    },
    /// The folder holds a dataset already (and the run was to start one).
    #[error("{} already holds a dataset", dir.display())]
    Exists {
        /// The folder.
        dir: PathBuf,
    },
    /// The folder holds the dataset of another manifest than the one resumed, sharded or covaried.
    #[error("{} holds a dataset of a different experiment (manifest `{name}`)", dir.display())]
    OtherExperiment {
        /// The folder.
        dir: PathBuf,
        /// The other manifest's dataset name.
        name: String,
    },
    /// The folder's dataset was written by another engine version: its runs would not match.
    #[error("{} was written by rpod {version}; this is rpod {}: runs would not match bit for bit", dir.display(), crate::VERSION)]
    OtherEngine {
        /// The folder.
        dir: PathBuf,
        /// The engine version that wrote it.
        version: String,
    },
    /// A shard starting afresh finds one of its own parts written.
    #[error("{} already has part {part} of shard {index}/{count}", dir.display())]
    ShardPartPresent {
        /// The folder.
        dir: PathBuf,
        /// The part.
        part: u64,
        /// The shard, 1-based.
        index: u64,
        /// Of how many.
        count: u64,
    },
    /// There is no dataset to resume.
    #[error("{} holds no dataset to resume", dir.display())]
    NothingToResume {
        /// The folder.
        dir: PathBuf,
    },
}

impl Conflict {
    /// The folder at stake.
    pub fn dir(&self) -> &Path {
        match self {
            Conflict::NotADataset { dir }
            | Conflict::BadManifest { dir, .. }
            | Conflict::Exists { dir }
            | Conflict::OtherExperiment { dir, .. }
            | Conflict::OtherEngine { dir, .. }
            | Conflict::ShardPartPresent { dir, .. }
            | Conflict::NothingToResume { dir } => dir,
        }
    }
}

/// A sweep stopped by its caller before every part was written: what is there, to resume from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{written} of this run's {}{todo} runs are written in {}", if *.bounded { "at most " } else { "" }, dir.display())]
pub struct Interrupted {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Runs written by this call.
    pub written: u64,
    /// Runs this call had to fly.
    pub todo: u64,
    /// Whether `todo` is a bound (cells under a stopping rule may stop sooner).
    pub bounded: bool,
}

/// A dataset with parts that do not verify: read, it would give numbers of data that is not there.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} is damaged: {}", dir.display(), problems.join("; "))]
pub struct Damaged {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Each damaged file and what is wrong with it.
    pub problems: Vec<String>,
}

/// Why an engine call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input or usage.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The output folder does not fit the run.
    #[error(transparent)]
    Conflict(#[from] Conflict),
    /// The sweep was interrupted (Ctrl-C or a termination signal) and left a resumable dataset.
    #[error("interrupted: {0}")]
    Interrupted(#[from] Interrupted),
    /// The dataset's parts do not all verify.
    #[error(transparent)]
    Damaged(#[from] Damaged),
    /// A part could not be written (no space left, a file-size limit, an I/O error); nothing that
    /// looks like a part is left of it.
    #[error("could not write {what} into {}: {reason}", dir.display())]
    WriteFailed {
        /// The folder.
        dir: PathBuf,
        /// What was being written.
        what: String,
        /// What the system said.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// polars failed (reading, writing or computing a frame).
    #[error("polars: {0}")]
    Polars(#[from] polars::error::PolarsError),
    /// A table lacks a column it must have.
    #[error("{}no column `{column}`", if within.is_empty() { String::new() } else { format!("{within} has ") })]
    MissingColumn {
        /// The column.
        column: String,
        /// What lacks it (a file, a frame), for the message.
        within: String,
    },
    /// The compute threads could not be started.
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// The thread writing the parts panicked.
    #[error("the writer thread panicked")]
    WriterPanicked,
    /// A dataset or computation is not as it should be.
    #[error("{0}")]
    Data(String),
}

/// The exit statuses of the command line (docs/conventions.md, "Exit status").
pub mod exit {
    /// Done.
    pub const OK: u8 = 0;
    /// A finding: `rpod regress` found a change.
    pub const FINDING: u8 = 1;
    /// Bad input or usage: a manifest, an option, an output folder that does not fit, a damaged
    /// dataset to read; nothing written.
    pub const INPUT: u8 = 2;
    /// The system failed: a file could not be read or written, or the engine met a defect.
    pub const SYSTEM: u8 = 3;
    /// Interrupted: the finished parts are kept, and the dataset is resumable.
    pub const INTERRUPTED: u8 = 130;
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The process exit status for this error ([`exit`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) | Error::Conflict(_) | Error::Damaged(_) => exit::INPUT,
            Error::Interrupted(_) => exit::INTERRUPTED,
            _ => exit::SYSTEM,
        }
    }
}

/// rpod's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
