// Template: the step status every generated file defines (synth/MATH.md,
// "Generated-controller behaviour"); carried into the output through syn (`emit/common.rs`).

/// Why a controller step returned what it returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The QP was solved and every slack is ≤ 1e-9 (LQR: the gain was applied).
    Optimal,
    /// The QP was solved with a soft output constraint violated (a slack > 1e-9).
    SoftConstraintsActive,
    /// The hard constraints cannot hold: the returned move is the optimum under the input
    /// bounds alone.
    Infeasible,
    /// The solver hit its iteration bound: the returned move is the optimum under the input
    /// bounds alone.
    IterationLimit,
    /// NaN or an infinity in the input (or in data computed from it): `u = 0`.
    InvalidInput,
}
