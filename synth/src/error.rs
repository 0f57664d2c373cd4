//! Why a design is refused.

use thiserror::Error;

/// A design `synthesize` refuses to emit. Everything that is merely worth a
/// look is an [`crate::ir::Diagnostic`] in the IR instead.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SynthError {
    /// A matrix or vector of the spec has the wrong size.
    #[error("{what}: expected {expected}, found {found}")]
    Dimension {
        /// Which quantity.
        what: String,
        /// Expected size.
        expected: String,
        /// Size found.
        found: String,
    },
    /// A number of the spec, or one computed from it, is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which quantity.
        what: String,
    },
    /// A controller asks for fuzzy scheduling but the spec has no `[fuzzy]`.
    #[error("controller `{controller}` is fuzzy-scheduled but the spec defines no [fuzzy] section")]
    MissingFuzzy {
        /// Controller name.
        controller: String,
    },
    /// The QP Hessian `H(q)` is not (numerically) positive definite for some
    /// weight vector the controller can use (§5).
    #[error(
        "controller `{controller}`: QP Hessian loses definiteness: min eigenvalue {min_eigenvalue:.4e} \
         vs max {max_eigenvalue:.4e} at weights [{weights}] (hint: {hint})"
    )]
    IndefiniteHessian {
        /// Controller name.
        controller: String,
        /// Smallest eigenvalue of H at the worst weight vector.
        min_eigenvalue: f64,
        /// Largest eigenvalue of H at that weight vector.
        max_eigenvalue: f64,
        /// The worst weight vector, `name = value` pairs.
        weights: String,
        /// What to change.
        hint: String,
    },
    /// The design cannot run in `f32` (`[codegen] precision = "f32"`).
    #[error("controller `{controller}` is not safe in f32: {reason}")]
    PrecisionUnsafe {
        /// Controller name.
        controller: String,
        /// The figure that shows why.
        reason: String,
    },
    /// The Riccati iteration of the LQR baseline did not converge.
    #[error(
        "LQR: the Riccati equation did not converge in {iterations} doubling steps (relative change {change:.3e})"
    )]
    LqrNotConverged {
        /// Iterations run.
        iterations: usize,
        /// Last relative change of P.
        change: f64,
    },
    /// The LQR baseline does not stabilize the discrete model.
    #[error("LQR: closed loop is not stable (spectral radius {spectral_radius:.6})")]
    LqrUnstable {
        /// ρ(Ã − B̃K).
        spectral_radius: f64,
    },
    /// The input cannot act on a mode of the discrete model that does not decay
    /// (PBH rank test, `diagnostics::controllability`): no controller can stabilize it.
    #[error("no control authority: {reason}")]
    Unstabilizable {
        /// Which modes, and why.
        reason: String,
    },
    /// An output constraint's bound `max` outside the range in which its constraint rows
    /// (`gain / max` times the predicted output, eq. 19–21) and their row scales are
    /// representable in the emitted precision.
    #[error(
        "output constraint `{name}`: max = {max:e} puts its constraint rows (gain/max × the \
         predicted output) or their row scales past the range of {precision}; usable: \
         {low:.3e} ≤ max ≤ {high:.3e}"
    )]
    OutputBound {
        /// Index of the constraint in `[[mpc.constraints.output]]`.
        index: usize,
        /// Its name.
        name: String,
        /// Its bound.
        max: f64,
        /// The smallest usable bound.
        low: f64,
        /// The largest usable bound (`inf` for a soft constraint).
        high: f64,
        /// `f64` or `f32`.
        precision: String,
    },
    /// A scenario drives the passive plant past the range verify's statistics can hold
    /// (sums of squares over the run): a disturbance, road or initial state far too large.
    #[error("scenario `{scenario}`: {detail}")]
    ScenarioRange {
        /// Index of the scenario in `[[simulation.scenario]]`.
        index: usize,
        /// Its name.
        scenario: String,
        /// The key of the scenario that sets the response's size (`amplitude`, `gq`, …).
        key: String,
        /// Which signal peaks where, the limit, and the usable range of `key`.
        detail: String,
    },
    /// The measured outputs do not see a mode of the discrete model that does not decay (PBH
    /// rank test on `(Ã, C_m)`): no estimator can track it.
    #[error("unobservable: {reason}")]
    Unobservable {
        /// Which modes, and why.
        reason: String,
    },
    /// The estimator's filter cannot be designed (its Riccati equation has no stabilizing
    /// solution, or the error dynamics do not decay).
    #[error("estimator: {reason}")]
    Estimator {
        /// Why.
        reason: String,
    },
    /// No steady state holds the referenced outputs at their reference (MATH.md
    /// "References").
    #[error("references: {reason}")]
    Target {
        /// Why.
        reason: String,
    },
    /// The steady state of a reference within the stated `reference_range` needs an input
    /// beyond its bound (MATH.md "References").
    #[error("references: {reason}")]
    ReferenceRange {
        /// The referenced output whose range decides it, when one does (a single reference).
        index: Option<usize>,
        /// Which input, how far, and its bound.
        reason: String,
    },
    /// A matrix that must be inverted is singular.
    #[error("{what} is singular")]
    Singular {
        /// Which matrix.
        what: String,
    },
}
