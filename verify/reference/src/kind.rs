//! The vocabulary the reference and the generated controllers share: which
//! controller, and why a step returned what it returned.

use std::fmt;

use serde::Serialize;

/// Which of the spec's controllers this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum ControllerKind {
    /// u = 0.
    Passive,
    /// `u = clamp(−K x)`.
    Lqr,
    /// Plain MPC, fixed weights.
    Mpc,
    /// Fractional-order MPC with T–S fuzzy weights.
    TsfoMpc,
    /// The ablation of the fuzzy layer: `tsfo_mpc`'s QP (its α1, α2, scheme) with the
    /// weights held at what the fuzzy layer chooses at rest (`x = 0`, `u_prev = 0`).
    TsfoFixed,
}

impl ControllerKind {
    /// The module / table name: `passive`, `lqr`, `mpc`, `tsfo_mpc`, `tsfo_fixed`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Passive => "passive",
            ControllerKind::Lqr => "lqr",
            ControllerKind::Mpc => "mpc",
            ControllerKind::TsfoMpc => "tsfo_mpc",
            ControllerKind::TsfoFixed => "tsfo_fixed",
        }
    }

    /// Whether it solves a QP every step.
    pub fn is_mpc(self) -> bool {
        matches!(
            self,
            ControllerKind::Mpc | ControllerKind::TsfoMpc | ControllerKind::TsfoFixed
        )
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a step returned what it returned (mirrors the generated `Status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Status {
    /// QP solved, every slack ≤ 1e-9.
    Optimal,
    /// QP solved, some slack > 1e-9.
    SoftConstraintsActive,
    /// Hard constraints cannot hold; the input-constrained optimum was applied.
    Infeasible,
    /// Iteration bound hit; the input-constrained optimum was applied.
    IterationLimit,
    /// NaN/inf in the measurement or preview; u = 0.
    InvalidInput,
}

impl Status {
    /// All statuses, in declaration order.
    pub const ALL: [Status; 5] = [
        Status::Optimal,
        Status::SoftConstraintsActive,
        Status::Infeasible,
        Status::IterationLimit,
        Status::InvalidInput,
    ];
}
