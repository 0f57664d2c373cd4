//! Why an IR could not be emitted.

/// An IR the lowering or the emitter refuses, or output that failed to parse back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodegenError {
    /// A number that has no Rust literal (NaN or an infinity).
    #[error("{what} is {value}: a generated constant must be finite")]
    NonFinite {
        /// Where the number sits, e.g. `tsfo_mpc::A[3][1]`.
        what: String,
        /// The offending value as text (`NaN`, `inf`, `-inf`).
        value: String,
    },
    /// A matrix whose shape disagrees with the sizes the IR declares.
    #[error("{what} is {rows}×{cols} with {len} entries, expected {expected_rows}×{expected_cols}")]
    Shape {
        /// The matrix.
        what: String,
        /// Declared rows.
        rows: usize,
        /// Declared columns.
        cols: usize,
        /// Number of stored entries.
        len: usize,
        /// Rows the IR sizes imply.
        expected_rows: usize,
        /// Columns the IR sizes imply.
        expected_cols: usize,
    },
    /// A name that is not a Rust identifier.
    #[error("`{0}` is not a valid Rust identifier for a generated module")]
    Ident(String),
    /// Any other inconsistency of the IR.
    #[error("{0}")]
    Invalid(String),
    /// The emitted tokens did not parse as a Rust file (a bug in the emitter).
    #[error("emitted code does not parse: {0}")]
    Syntax(String),
}

impl From<lower::LowerError> for CodegenError {
    fn from(e: lower::LowerError) -> Self {
        match e {
            lower::LowerError::NonFinite { what, value } => Self::NonFinite { what, value },
            lower::LowerError::Shape {
                what,
                rows,
                cols,
                len,
                expected_rows,
                expected_cols,
            } => Self::Shape {
                what,
                rows,
                cols,
                len,
                expected_rows,
                expected_cols,
            },
            lower::LowerError::Invalid(why) => Self::Invalid(why),
        }
    }
}
