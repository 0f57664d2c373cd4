// Template: the run-time logic of the scheduled-weight module (`tsfo_mpc`). Compiled and
// tested in this crate (`runtime/harness.rs`), carried into the output through syn
// (`emit/mpc.rs`). The emitter puts beside these items: the re-exports of `shared`,
// `use super::shared::{bounds, passive, Solver, …}`, the constants `H_CONST`,
// `H_BASIS`, `F_CONST`, `FX_BASIS`, `FU_BASIS` (`FW_BASIS_COLUMNS`: the nonzero bases only, by
// column, their move rows), `INPUT_LIMIT`
// (`lower::input_limit`), their structural zeros
// (`H_SPANS`: the nonzero columns of each basis row's lower triangle; `GRADIENT_SPANS`: one
// past the last row where some gradient basis of a weight is nonzero), the thin
// `add_preview_to_gradient` (empty without road preview) and `schedule` (the fuzzy layer of
// `runtime/fuzzy.rs`, or the nominal weights); and where the sums start (`lower::nominal`):
// `H_START`, `add_start_gradient` and `weight_step` — `H_CONST`, nothing and every weight as
// it is, or `H_NOMINAL`, the nominal maps `FX_NOMINAL`, `FU_NOMINAL` (`FW_NOMINAL_COLUMNS`)
// and each weight's difference from `NOMINAL_WEIGHTS`, `None` where it is zero.

/// The QP of this step at weights `q`: `H = H_CONST + Σ q_k H_BASIS[k]`,
/// `f = F_CONST + Σ q_k (FX_BASIS[k]·x + FU_BASIS[k]·u(k−1) (+ Fw_k·W))`,
/// `b = B_CONST + BX·x (+ BW·W)`; summed from a start `s` (zero, or the nominal weights), as
/// `H = H_START + Σ (q_k − s_k) H_BASIS[k]` and `f = F_CONST + add_start_gradient +
/// Σ (q_k − s_k) (…)`, `weight_step` giving each `q_k − s_k` (`None`, skipped, where it is
/// an exact zero from the nominal start).
pub fn qp_data(input: &Input, weights: &[f64; N_WEIGHTS]) -> QpData {
    let (h, f) = cost(input, weights);
    QpData {
        h,
        f,
        a: A,
        b: bounds(input),
    }
}

/// `(H, f)` of [`qp_data`].
fn cost(input: &Input, weights: &[f64; N_WEIGHTS]) -> ([[f64; N_VAR]; N_VAR], [f64; N_VAR]) {
    let mut h = H_START;
    let mut f = F_CONST;
    add_start_gradient(&mut f, input);
    for k in 0..N_WEIGHTS {
        let Some(q) = weight_step(weights, k) else {
            continue;
        };
        for i in 0..N_VAR {
            for j in 0..N_VAR {
                h[i][j] += q * H_BASIS[k][i][j];
            }
        }
        let g = gradient_basis(k, input);
        for i in 0..N_VAR {
            f[i] += q * g[i];
        }
    }
    (h, f)
}

/// `g = FU_BASIS[k]·u(k−1) + FX_BASIS[k]·x (+ Fw_k·W)`, each entry summed in that order, over
/// the rows `0..GRADIENT_SPANS[k]` (zero beyond).
fn gradient_basis(k: usize, input: &Input) -> [f64; N_VAR] {
    let mut g = [0.0; N_VAR];
    if let (Some(fu), Some(fx), Some(&span)) = (FU_BASIS.get(k), FX_BASIS.get(k), GRADIENT_SPANS.get(k)) {
        for i in 0..span.min(N_VAR) {
            g[i] = fu[i] * input.u_prev;
        }
        qp::add_leading_rows_times(fx, &input.x, &mut g, span);
        add_preview_to_gradient(&mut g, k, input);
    }
    g
}

/// `(H, f)` for the solver, added to `h` (`H_START`) and `f` (`F_CONST`): only the lower
/// triangle of `H` (all the solver reads), each basis row summed over its nonzero span
/// `H_SPANS[k][i]` only, and the gradient only of the weights with a nonzero row, added at
/// the rows `0..GRADIENT_SPANS[k]`, each weight `weight_step` skips skipped as in
/// [`qp_data`]. The skipped terms are exact zeros, so the lower triangle and `f` equal those
/// of [`qp_data`] bit for bit.
fn add_solver_cost(
    input: &Input,
    weights: &[f64; N_WEIGHTS],
    h: &mut [[f64; N_VAR]; N_VAR],
    f: &mut [f64; N_VAR],
) {
    for k in 0..N_WEIGHTS {
        let Some(q) = weight_step(weights, k) else {
            continue;
        };
        for i in 0..N_VAR {
            let [lo, hi] = H_SPANS[k][i];
            for j in lo..hi.min(N_VAR) {
                h[i][j] += q * H_BASIS[k][i][j];
            }
        }
    }
    add_start_gradient(f, input);
    for k in 0..N_WEIGHTS {
        let span = GRADIENT_SPANS[k];
        if let (true, Some(q)) = (span > 0, weight_step(weights, k)) {
            let g = gradient_basis(k, input);
            for i in 0..span.min(N_VAR) {
                f[i] += q * g[i];
            }
        }
    }
}

/// The controller: solver workspaces, warm-started step to step.
#[derive(Clone, Debug)]
pub struct Controller {
    solver: Solver,
}

impl Default for Controller {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller {
    /// A controller with cold solver workspaces.
    pub const fn new() -> Self {
        Self {
            solver: Solver::new(),
        }
    }

    /// Forget the warm-start working sets.
    pub fn reset(&mut self) {
        self.solver.reset();
    }

    /// One sampling instant with the weights of [`schedule`] (a non-finite input gives
    /// `InvalidInput`, `u = 0`, at the nominal weights; the input is checked once, the
    /// weights `schedule` gives are always finite). An input within `INPUT_LIMIT` gives
    /// finite `f` and `b` at any weights `schedule` can give (proved when this module was
    /// generated), which the solver then takes unchecked; a larger one is checked.
    pub fn step(&mut self, input: &Input) -> Output {
        let within = input_within(input, INPUT_LIMIT);
        if !within && !input_finite(input) {
            return passive(Status::InvalidInput, 0, &NOMINAL_WEIGHTS);
        }
        let weights = schedule_finite(input);
        self.step_finite(input, &weights, within)
    }

    /// One sampling instant with the caller's weights (NaN or an infinity among them, or
    /// weights that make `H` indefinite, give `InvalidInput`, `u = 0`). `H(q)` is factored
    /// once for the step's solves; `f` and `b` are checked (`INPUT_LIMIT` holds only for the
    /// weights of `schedule`).
    pub fn step_with_weights(&mut self, input: &Input, weights: &[f64; N_WEIGHTS]) -> Output {
        if !input_finite(input) || !super::all_finite(weights) {
            return passive(Status::InvalidInput, 0, weights);
        }
        self.step_finite(input, weights, false)
    }

    /// [`Controller::step_with_weights`] of a finite input and finite weights; `data_finite`:
    /// `f` and `b` are proven finite, not checked again.
    fn step_finite(&mut self, input: &Input, weights: &[f64; N_WEIGHTS], data_finite: bool) -> Output {
        let mut h = H_START;
        let mut f = F_CONST;
        add_solver_cost(input, weights, &mut h, &mut f);
        let mut hf = qp::Factor::UNFACTORED;
        if !hf.refactor(&h) {
            self.solver.reset();
            return passive(Status::InvalidInput, 0, weights);
        }
        let b = bounds(input);
        if data_finite {
            self.solver.solve_finite(&h, &hf, false, &f, &b, weights)
        } else {
            self.solver.solve(&h, &hf, false, &f, &b, weights)
        }
    }
}

impl super::runtime::Controller for Controller {
    type Real = f64;
    type Input = Input;
    type Output = Output;
    const KIND: super::runtime::Kind = super::runtime::Kind::TsfoMpc;
    const NX: usize = NX;
    const N_PREVIEW: usize = N_PREVIEW;
    const WEIGHT_NAMES: &'static [&'static str] = &WEIGHT_NAMES;

    fn input(x: &[f64], u_prev: &[f64], preview: &[f64]) -> Option<Input> {
        input_from(x, u_prev, preview)
    }

    fn step(&mut self, input: &Input) -> Output {
        Controller::step(self, input)
    }

    fn reset(&mut self) {
        Controller::reset(self);
    }
}

impl super::runtime::Scheduled for Controller {
    type Weights = [f64; N_WEIGHTS];

    fn schedule(input: &Input) -> [f64; N_WEIGHTS] {
        schedule(input)
    }

    fn step_with_weights(&mut self, input: &Input, weights: &[f64; N_WEIGHTS]) -> Output {
        Controller::step_with_weights(self, input, weights)
    }
}
