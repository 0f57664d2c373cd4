//! The errors of the verification crate.

use spec::text::{escape, escape_display};
use thiserror::Error;

impl From<verify_reference::Error> for VerifyError {
    fn from(e: verify_reference::Error) -> Self {
        match e {
            verify_reference::Error::Spec(m) => VerifyError::Spec(m),
            verify_reference::Error::Solver(m) => VerifyError::Solver(m),
        }
    }
}

impl From<synth::road::RoadError> for VerifyError {
    fn from(e: synth::road::RoadError) -> Self {
        VerifyError::Spec(e.0)
    }
}

/// Everything that can go wrong while simulating, rebuilding or reporting. Shown with every
/// name, path and message of the spec or the file system in it [`escape`]d, so no control or
/// bidirectional character reaches the terminal.
#[derive(Debug, Error)]
pub enum VerifyError {
    /// The spec's matrices or settings cannot be used as given.
    #[error("invalid spec: {}", escape(.0))]
    Spec(String),
    /// A controller module does not match the spec it is run against.
    #[error(
        "controller `{}` does not fit spec `{}`: {}",
        escape(controller),
        escape(spec),
        escape(reason)
    )]
    Mismatch {
        /// Controller name.
        controller: String,
        /// Spec name.
        spec: String,
        /// What differs.
        reason: String,
    },
    /// The spec's generated module is missing from this build of verify, stale,
    /// or generated from another spec: nothing was run.
    #[error("{}\n  fix: {}", escape(problem), fix(.spec_file.as_deref()))]
    Module {
        /// Spec name.
        spec: String,
        /// What is wrong.
        problem: String,
        /// The spec file, for the command to run (`SPEC` when unknown).
        spec_file: Option<String>,
    },
    /// The reference QP could not be solved (not infeasibility: a solver failure).
    #[error("reference QP solver failed: {}", escape(.0))]
    Solver(String),
    /// The generated controller and the independent reference disagree.
    #[error("cross-check failed: {}", escape_display(.0))]
    Disagreement(Box<crate::crosscheck::Disagreement>),
    /// Writing a report file failed.
    #[error("i/o error on {}: {}", escape(path), escape_display(source))]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A problem of the spec found after parsing (a varied plant unstable on its own), at
    /// the dotted `key` of the spec text ([`VerifyError::located`] turns it into a located
    /// diagnostic).
    #[error("{}: {}", escape(key), escape(message))]
    Located {
        /// The dotted key, e.g. `simulation.variation[0].plant.ks`.
        key: String,
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: Option<String>,
    },
    /// Drawing a figure failed.
    #[error("plotting {}: {}", escape(path), escape(reason))]
    Plot {
        /// The file.
        path: String,
        /// The cause.
        reason: String,
    },
}

/// The commands that bring a spec's module into verify.
fn fix(spec_file: Option<&str>) -> String {
    let file = escape(spec_file.unwrap_or("SPEC"));
    format!(
        "run `cargo run --release -p synth -- build {file}`, then run verify through cargo \
         (`cargo run --release -p verify -- report {file}`), which rebuilds it with the \
         generated module; or pass --reference to run the controllers rebuilt from the spec"
    )
}

impl VerifyError {
    /// A [`VerifyError::Located`] as a diagnostic located in the spec's text (file:line:column
    /// of its key; `None` for any other error).
    pub fn located(&self, source: &spec::SourceFile) -> Option<spec::Diagnostic> {
        match self {
            VerifyError::Located { key, message, hint } => {
                let d = source.locate(key, message.clone());
                Some(match hint {
                    Some(h) => d.hint(h.clone()),
                    None => d,
                })
            }
            _ => None,
        }
    }

    /// Name the spec file in the fix of a [`VerifyError::Module`] error.
    pub fn with_spec_file(self, path: &std::path::Path) -> Self {
        match self {
            VerifyError::Module { spec, problem, .. } => VerifyError::Module {
                spec,
                problem,
                spec_file: Some(spec::text::escape_path(path)),
            },
            other => other,
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, VerifyError>;
