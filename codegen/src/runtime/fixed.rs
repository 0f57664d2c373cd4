// Template: the run-time logic of the fixed-weight module (`mpc`). Compiled and tested in
// this crate (`runtime/harness.rs`), carried into the output through syn (`emit/mpc.rs`).
// The emitter puts beside these items: the re-exports of `shared` (sizes, constraints,
// `Input`, `Output`, `QpData`), `use super::shared::{bounds, passive, Solver, …}`, the
// constants `H`, `H_FACTOR` (its `L D Lᵀ` factor, computed by synth), `F_CONST`, `FX`, `FU`
// (`FW_COLUMNS`: `FW` by column, its move rows), `INPUT_LIMIT` (`lower::input_limit`),
// `GRADIENT_SPAN` (rows `0..GRADIENT_SPAN` hold every nonzero entry of `FX`, `FU`, `FW`: the
// slack rows are zero) and the thin `add_preview_to_gradient` (empty without road preview).

/// The QP of this step: `(H, f, A, b)` with
/// `f = F_CONST + FX·x + FU·u(k−1) (+ FW·W)`, `b = B_CONST + BX·x (+ BW·W)`.
pub fn qp_data(input: &Input) -> QpData {
    QpData {
        h: H,
        f: gradient(input),
        a: A,
        b: bounds(input),
    }
}

/// `f = F_CONST + FX·x + FU·u(k−1) (+ FW·W)`, over the rows `0..GRADIENT_SPAN` (the others
/// are `F_CONST` exactly).
fn gradient(input: &Input) -> [f64; N_VAR] {
    let mut f = F_CONST;
    for i in 0..GRADIENT_SPAN.min(N_VAR) {
        f[i] += FU[i] * input.u_prev;
    }
    qp::add_leading_rows_times(&FX, &input.x, &mut f, GRADIENT_SPAN);
    add_preview_to_gradient(&mut f, input);
    f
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

    /// One sampling instant: solve the QP at the nominal weights (`H` factored at
    /// generation time), return the first move (see the module docs for the failure
    /// behaviour). An input within `INPUT_LIMIT` gives finite `f` and `b` (proved when this
    /// module was generated), which the solver then takes unchecked; a larger one is checked.
    pub fn step(&mut self, input: &Input) -> Output {
        let within = input_within(input, INPUT_LIMIT);
        if !within && !input_finite(input) {
            return passive(Status::InvalidInput, 0, &NOMINAL_WEIGHTS);
        }
        let (f, b) = (gradient(input), bounds(input));
        if within {
            self.solver.solve_finite(&H, &H_FACTOR, true, &f, &b, &NOMINAL_WEIGHTS)
        } else {
            self.solver.solve(&H, &H_FACTOR, true, &f, &b, &NOMINAL_WEIGHTS)
        }
    }
}

impl super::runtime::Controller for Controller {
    type Real = f64;
    type Input = Input;
    type Output = Output;
    const KIND: super::runtime::Kind = super::runtime::Kind::Mpc;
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
