//! The one error type of netcast-io: every failure is a single clear message.

use std::path::{Path, PathBuf};

/// Where in a scenario file something is, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

impl Location {
    /// The line and column of byte offset `at` in `text`.
    pub fn of(text: &str, at: usize) -> Location {
        let at = at.min(text.len());
        let before = &text[..at];
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |i| i + 1);
        Location { line, column: before[start..].chars().count() + 1 }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A scenario file is not valid TOML, or a value does not fit its key.
    #[error("{}:{location}: {}{message}", path.display(), key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Where.
        location: Location,
        /// The dotted key, when known.
        key: Option<String>,
        /// What was expected.
        message: String,
    },
    /// A value is outside its allowed range (or unknown, or mistyped) after loading.
    #[error("{origin}: {message}")]
    Invalid {
        /// `file:line:col`, `--set key=value`, or "the scenario" for a default value.
        origin: String,
        /// The dotted key.
        key: String,
        /// The full message, naming the key.
        message: String,
    },
    /// A `--set` argument is not `key=value`.
    #[error("--set `{0}`: expected key=value, e.g. --set net.nodes_per_edge=20")]
    SetSyntax(String),
    /// The simulation stopped.
    #[error("case `{case}`: {source}")]
    Simulation {
        /// The case name.
        case: String,
        /// The cause.
        source: netcast_core::SimError,
    },
    /// SIGINT or SIGTERM stopped the command before it ended.
    #[error("interrupted by {}", netcast_core::stop::signal_name(*signal))]
    Interrupted {
        /// The signal number.
        signal: i32,
    },
    /// An output could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

impl Error {
    /// A write error from any displayable cause.
    pub fn write(path: &Path, cause: impl std::fmt::Display) -> Error {
        Error::Write { path: path.to_path_buf(), message: cause.to_string() }
    }
}

/// The result type of netcast-io.
pub type Result<T> = std::result::Result<T, Error>;
