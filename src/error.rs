//! The crate error every command returns, and its one mapping to the exit codes.
//!
//! The readers, the deck parser and the translator report with it directly (a file:line:column and what was
//! expected); the solver layers have their own typed errors (`linalg::LinalgError`, `fe::FeError`,
//! `msd::EsnError`), converted into it where they meet the commands, keeping the typed error as the source.

use std::fmt;
use std::path::PathBuf;

/// Where in an input file something went wrong (1-based line and column; 0 = unknown).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    /// The file (or a pseudo-name such as `<string>`).
    pub file: PathBuf,
    /// 1-based line number, 0 when not applicable.
    pub line: usize,
    /// 1-based column number, 0 when not applicable.
    pub column: usize,
}

impl Location {
    /// A location at `file:line:column`.
    pub fn new(file: impl Into<PathBuf>, line: usize, column: usize) -> Self {
        Self { file: file.into(), line, column }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if self.column > 0 {
                write!(f, ":{}", self.column)?;
            }
        }
        Ok(())
    }
}

/// Every error kdfem reports to a user; each names where it happened and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The content of an input file is malformed.
    #[error("{at}: {message}")]
    Syntax {
        /// Where the problem is.
        at: Location,
        /// What was found and what was expected.
        message: String,
    },
    /// The input is well formed but its meaning is wrong (unknown names, non-physical values...).
    #[error("{at}: {message}")]
    Invalid {
        /// Where the problem is.
        at: Location,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The command line asks for something kdfem refuses to do (exit 2), e.g. to write over its input.
    #[error("{message}")]
    Usage {
        /// What was refused and what to do instead.
        message: String,
    },
    /// The inputs were read but describe a model the solver cannot take (exit 1): an element inverted in its
    /// reference state, an index out of range, a linear system it cannot order.
    #[error("{message}")]
    Model {
        /// What is wrong with the model.
        message: String,
        /// The layer's own typed error, when there is one.
        #[source]
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
    /// The inputs were read but the job could not be done (exit 3): a solve without equilibrium, a
    /// recruitment without a solution.
    #[error("{message}")]
    Failed {
        /// What failed, where in the job, and what to try.
        message: String,
        /// The layer's own typed error (e.g. `msd::EsnError`, `fe::FeError`), for callers that match on it.
        #[source]
        source: Option<Box<dyn std::error::Error + Send + Sync>>,
    },
}

impl Error {
    /// A syntax error at `at`.
    pub fn syntax(at: Location, message: impl Into<String>) -> Self {
        Error::Syntax { at, message: message.into() }
    }
    /// A semantic error at `at`.
    pub fn invalid(at: Location, message: impl Into<String>) -> Self {
        Error::Invalid { at, message: message.into() }
    }
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
    /// A refused command line (exit 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Error::Usage { message: message.into() }
    }
    /// A job that failed on readable inputs (exit 3).
    pub fn failed(message: impl Into<String>) -> Self {
        Error::Failed { message: message.into(), source: None }
    }
    /// A job that failed on readable inputs (exit 3), keeping the layer's typed error as the source.
    pub fn failed_by(source: impl std::error::Error + Send + Sync + 'static) -> Self {
        Error::Failed { message: source.to_string(), source: Some(Box::new(source)) }
    }
    /// A model the solver cannot take (exit 1), keeping the layer's typed error as the source.
    pub fn model_by(source: impl std::error::Error + Send + Sync + 'static) -> Self {
        Error::Model { message: source.to_string(), source: Some(Box::new(source)) }
    }
    /// The process exit code of the README: 1 an input is wrong, 2 a refused command line, 3 a failed job. This
    /// is the one mapping: every layer's error reaches the command line as one of these variants.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Io { .. } | Error::Syntax { .. } | Error::Invalid { .. } | Error::Model { .. } => 1,
            Error::Usage { .. } => 2,
            Error::Failed { .. } => 3,
        }
    }
    /// The location of the error, if it has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Error::Io { .. } | Error::Usage { .. } | Error::Model { .. } | Error::Failed { .. } => None,
            Error::Syntax { at, .. } | Error::Invalid { at, .. } => Some(at),
        }
    }
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;
