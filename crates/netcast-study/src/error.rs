//! The one error type of netcast-study: every failure is a single clear message
//! that names the file, and the plan key where there is one.

use std::path::{Path, PathBuf};

/// Why a study could not be run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The plan is not valid TOML, or a key or value does not fit the plan format.
    #[error("plan {}: {message}", path.display())]
    Plan {
        /// The plan file.
        path: PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
    /// An output could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// SIGINT or SIGTERM stopped the study; `message` says what was kept.
    #[error("interrupted by {}: {message}", netcast_core::stop::signal_name(*signal))]
    Interrupted {
        /// The signal number.
        signal: i32,
        /// What was kept, and how to go on.
        message: String,
    },
    /// The command line is not one of the study commands (the usage follows).
    #[error("{0}")]
    Usage(String),
    /// An output folder holds runs of another study, or shards that do not fit together.
    #[error("{0}")]
    Mismatch(String),
    /// A `--shard` argument is not `K/N` with 1 <= K <= N, `auto` or `auto/N`.
    #[error("--shard `{0}`: expected K/N with 1 <= K <= N (e.g. --shard 2/8), auto, or auto/N")]
    Shard(String),
    /// `--shard auto` found no job array, or one that does not map onto slices.
    #[error("{0}")]
    ShardAuto(String),
    /// An optimisation was given `--shard`: it runs on one node.
    #[error("{0}")]
    OneNode(String),
}

impl Error {
    /// A write error from any displayable cause.
    pub fn write(path: &Path, cause: impl std::fmt::Display) -> Error {
        Error::Write { path: path.to_path_buf(), message: cause.to_string() }
    }
    /// A read error from any displayable cause.
    pub fn read(path: &Path, cause: impl std::fmt::Display) -> Error {
        Error::Read { path: path.to_path_buf(), message: cause.to_string() }
    }
}

/// The result type of netcast-study.
pub type Result<T> = std::result::Result<T, Error>;
