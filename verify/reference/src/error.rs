//! The errors of the reference.

use thiserror::Error;

/// What can go wrong while rebuilding or solving the reference.
#[derive(Debug, Error)]
pub enum Error {
    /// The spec's matrices or settings cannot be used as given.
    #[error("invalid spec: {0}")]
    Spec(String),
    /// The reference QP could not be solved (not infeasibility: a solver failure).
    #[error("reference QP solver failed: {0}")]
    Solver(String),
}

/// The reference's result.
pub type Result<T> = std::result::Result<T, Error>;
