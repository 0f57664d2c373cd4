//! The errors of the verification crate.

use thiserror::Error;

/// Everything that can go wrong while simulating, rebuilding or reporting.
#[derive(Debug, Error)]
pub enum VerifyError {
    /// The spec's matrices or settings cannot be used as given.
    #[error("invalid spec: {0}")]
    Spec(String),
    /// A controller module does not match the spec it is run against.
    #[error("controller `{controller}` does not fit spec `{spec}`: {reason}")]
    Mismatch {
        /// Controller name.
        controller: String,
        /// Spec name.
        spec: String,
        /// What differs.
        reason: String,
    },
    /// The reference QP could not be solved (not infeasibility: a solver failure).
    #[error("reference QP solver failed: {0}")]
    Solver(String),
    /// The generated controller and the independent reference disagree.
    #[error("cross-check failed: {0}")]
    Disagreement(Box<crate::crosscheck::Disagreement>),
    /// Writing a report file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("plotting {path}: {reason}")]
    Plot {
        /// The file.
        path: String,
        /// The cause.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, VerifyError>;
