//! Why an IR could not be lowered.

/// An IR whose tables cannot be built or do not agree with each other, or lowered tables
/// that do not agree with their IR ([`crate::check`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LowerError {
    /// A number the module cannot hold (NaN or an infinity where a table must be finite).
    #[error("{what} is {value}: a generated constant must be finite")]
    NonFinite {
        /// Where the number sits, e.g. `shared::A_HAT[3]`.
        what: String,
        /// The offending value as text.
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
    /// Any other inconsistency, the item named first.
    #[error("{0}")]
    Invalid(String),
}
