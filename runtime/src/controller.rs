//! The interface every emitted controller implements: step from an input, reset, read the
//! answer — so that one function can drive any controller of any module.

use super::real::Real;
use super::status::Status;

/// Which law a controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// The infinite-horizon LQR gain, saturated (`lqr`).
    Lqr,
    /// MPC with fixed weights (`mpc`).
    Mpc,
    /// MPC with the weights scheduled by the T–S fuzzy layer (`tsfo_mpc`).
    TsfoMpc,
}

/// `(H, f, A, b)` of one step's QP, `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`, with `NV` variables
/// and `NC` rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpData<T, const NV: usize, const NC: usize> {
    /// The Hessian `H` (symmetric).
    pub h: [[T; NV]; NV],
    /// The gradient `f`.
    pub f: [T; NV],
    /// The constraint rows `A`.
    pub a: [[T; NV]; NC],
    /// The bounds `b`.
    pub b: [T; NC],
}

/// What a controller step answered, read without knowing the module.
pub trait Decision<T: Real> {
    /// The inputs to apply now (one per plant input), within their bounds.
    fn u(&self) -> &[T];
    /// Why the step returned what it did.
    fn status(&self) -> Status;
    /// Solver iterations of the step (0 without a QP).
    fn iterations(&self) -> u32;
    /// The whole move sequence (empty without a QP).
    fn moves(&self) -> &[T];
    /// The slacks of the softened output constraints (empty without a QP or without soft
    /// constraints).
    fn slack(&self) -> &[T];
    /// The cost weights the step used, in the order of [`Controller::WEIGHT_NAMES`] (empty
    /// without a QP).
    fn weights(&self) -> &[T];
    /// Whether the steady state of the step's reference is within the input bounds (every
    /// `|ū_r| ≤ U_MAX_r`, `ū = U r`; with a reference preview, at every step): false when no
    /// bounded input can hold the outputs at their reference — the returned input is still
    /// within its bounds, the outputs then settle short of the reference. Always true for a
    /// controller without references.
    fn reachable(&self) -> bool {
        true
    }
}

/// One emitted controller: `Controller::new()` (a `const fn` of each module) and then
/// [`Controller::step`] once per sampling instant.
pub trait Controller {
    /// The float type it runs in.
    type Real: Real;
    /// What it reads at a sampling instant (the module's `Input`).
    type Input: Copy;
    /// What it answers (the module's `Output`).
    type Output: Decision<Self::Real> + Copy;
    /// Which law it runs.
    const KIND: Kind;
    /// States in `Input::x`.
    const NX: usize;
    /// Samples of disturbance preview in `Input::preview` (0: the input has none).
    const N_PREVIEW: usize;
    /// The names of the weights [`Decision::weights`] reports (empty without a QP).
    const WEIGHT_NAMES: &'static [&'static str];
    /// Numbers of reference in `Input::reference` (0: the controller regulates its outputs to
    /// zero): one per referenced output (`NR`), or with a reference preview `NP·NR`, step by
    /// step (entry `j·NR + i`: output `i` at step `k + j`).
    const N_REFERENCE: usize = 0;

    /// The input from slices: the state `x` (`NX` entries), the previous input `u_prev`
    /// (one entry per plant input; not read by the LQR) and the preview (`N_PREVIEW`
    /// entries, or more: the first are taken). `None` when a slice is too short or `x` too
    /// long.
    fn input(
        x: &[Self::Real],
        u_prev: &[Self::Real],
        preview: &[Self::Real],
    ) -> Option<Self::Input>;

    /// The input from slices with a reference: as [`Controller::input`], and `reference` the
    /// `N_REFERENCE` numbers of `Input::reference` (or more: the first are taken). `None` when
    /// a slice is too short. [`Controller::input`] gives a controller that follows references
    /// the reference 0 (regulation); one without references ignores `reference`.
    fn tracking_input(
        x: &[Self::Real],
        u_prev: &[Self::Real],
        reference: &[Self::Real],
        preview: &[Self::Real],
    ) -> Option<Self::Input> {
        let _ = reference;
        Self::input(x, u_prev, preview)
    }

    /// One sampling instant. Never panics; NaN or infinite input gives a flagged, passive
    /// answer ([`Status::InvalidInput`]).
    fn step(&mut self, input: &Self::Input) -> Self::Output;

    /// Forget all history (the solver's warm start).
    fn reset(&mut self);
}

/// A controller whose weights the fuzzy layer schedules, run at weights of the caller's.
pub trait Scheduled: Controller {
    /// One weight per entry of [`Controller::WEIGHT_NAMES`].
    type Weights: Copy + AsRef<[Self::Real]>;

    /// The weights the fuzzy layer gives for this input.
    fn schedule(input: &Self::Input) -> Self::Weights;

    /// One sampling instant at the given weights (NaN among them, or weights that make the
    /// Hessian indefinite, give [`Status::InvalidInput`]).
    fn step_with_weights(&mut self, input: &Self::Input, weights: &Self::Weights) -> Self::Output;
}
