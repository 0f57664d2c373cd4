//! Why a controller step returned what it returned (`synth/MATH.md`, "Generated-controller
//! behaviour"): one type for every emitted controller.

/// Why a controller step returned what it returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// The QP was solved and every slack is at most `SLACK_TOL` (LQR: the gain was applied).
    Optimal,
    /// The QP was solved with a soft output constraint violated (a slack above `SLACK_TOL`).
    SoftConstraintsActive,
    /// The hard constraints cannot hold (or, for data so large that the solver's rounding
    /// or products break down, the full QP could not be solved): the returned move is the
    /// optimum under the input bounds alone.
    Infeasible,
    /// The solver hit its iteration bound: the returned move is the optimum under the input
    /// bounds alone.
    IterationLimit,
    /// NaN or an infinity in the input (or in data computed from it): `u = 0`.
    InvalidInput,
}
