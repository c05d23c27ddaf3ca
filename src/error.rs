//! Typed library errors. Each names the input (file, field, phase, backend) that failed, so
//! `main.rs` can print the chain once and exit non-zero.

use std::path::{Path, PathBuf};

/// Every error the library returns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario field holds a bad value.
    #[error("scenario field `{field}`: {problem}")]
    Field { field: String, problem: String },
    /// A scenario document does not parse (wrong type, unknown key, bad TOML).
    #[error("scenario: {0}")]
    Scenario(String),
    /// Any error about a named file.
    #[error("{}: {inner}", path.display())]
    InFile { path: PathBuf, inner: Box<Error> },
    /// Reading or writing failed.
    #[error("{what}: {err}")]
    Io { what: String, err: std::io::Error },
    /// A phase index outside the scenario.
    #[error("phase {phase} does not exist: the scenario has phases 0..={last}")]
    NoSuchPhase { phase: usize, last: usize },
    /// A table that does not belong to the scenario, or is malformed.
    #[error("table {}: {problem}", path.display())]
    Table { path: PathBuf, problem: String },
    /// A links CSV with a bad column or value.
    #[error("links input: {0}")]
    Links(String),
    /// The GPU backend could not be used.
    #[error("GPU backend: {0}")]
    Gpu(String),
    /// Bad options to a command (seeds, methods, iterations…).
    #[error("{0}")]
    Invalid(String),
    /// An output path skyhaul will not write: it is not a regular file (or a folder where a
    /// folder is wanted), or its folder cannot be one. `what` names the option or "output".
    #[error("{what} {}: {problem}", path.display())]
    Output {
        what: String,
        path: PathBuf,
        problem: String,
    },
    /// An environment variable holds a value skyhaul does not accept.
    #[error("environment variable {var}={value:?}: {expected}")]
    Env {
        var: &'static str,
        value: String,
        expected: String,
    },
    /// An allocation the machine refused (an address-space or cgroup limit the estimate did
    /// not foresee): the size and what it was for, instead of an abort.
    #[error("cannot allocate {size} for {what}: out of memory under this process's limits; run it with less (fewer users or candidates) or where more memory is available")]
    OutOfMemory { what: String, size: String },
    /// SIGINT, SIGTERM or SIGHUP arrived (`interrupt`); nothing was renamed into place.
    #[error(
        "interrupted by {signal}: stopped; temporary files removed, the outputs left as they were"
    )]
    Interrupted { signal: String },
}

/// Library result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error with what was being done.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            what: what.into(),
            err: source,
        }
    }

    /// Wraps the error with the file it concerns.
    pub fn in_file(self, path: &Path) -> Self {
        Error::InFile {
            path: path.to_path_buf(),
            inner: Box::new(self),
        }
    }

    /// A table problem.
    pub fn table(path: &Path, problem: impl Into<String>) -> Self {
        Error::Table {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }
}
