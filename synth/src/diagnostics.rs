//! Design diagnostics (§2, §4, §5): stability of the model, definiteness and
//! conditioning of the QP Hessian over the scheduled weights, negative step
//! weights, and the passive response against the hard output bounds.

pub mod feasibility;
pub mod hessian;
pub mod road;
pub mod stability;
pub mod weights;

use crate::ir::{Diagnostic, Severity};

/// Shorthand constructor.
pub fn diagnostic(
    severity: Severity,
    code: &str,
    message: String,
    hint: Option<String>,
) -> Diagnostic {
    Diagnostic {
        severity,
        code: code.to_string(),
        message,
        hint,
    }
}
