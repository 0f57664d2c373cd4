// Overlay of `runtime/scheduled.rs` for a design with rate bounds (see `rate/shared.rs`):
// the steps answer `InvalidInput` for a previous input outside its bound and limit every
// answer to the rate bounds (`limit_rates`).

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

    /// One sampling instant with the weights of [`schedule`] (a non-finite input, or a
    /// previous input outside its bound, gives `InvalidInput` and the reachable input nearest
    /// 0, at the nominal weights; the input is checked once, the weights `schedule` gives are
    /// always finite), every move within its bound and within `RATE_MAX` of the one before
    /// it (`limit_rates`). An input within `INPUT_LIMIT` gives finite `f` and `b` at any
    /// weights `schedule` can give (proved when this module was generated), which the solver
    /// then takes unchecked; a larger one is checked.
    pub fn step(&mut self, input: &Input) -> Output {
        let within = input_within(input, INPUT_LIMIT);
        if (!within && !input_finite(input)) || !prev_within_bounds(input) {
            return limit_rates(passive(Status::InvalidInput, 0, &NOMINAL_WEIGHTS), input);
        }
        let weights = schedule_finite(input);
        let out = self.step_finite(input, &weights, within);
        limit_rates(out, input)
    }

    /// One sampling instant with the caller's weights (NaN or an infinity among them or in
    /// the input, a previous input outside its bound, or weights that make `H` indefinite,
    /// give `InvalidInput` and the reachable input nearest 0), limited like [`Controller::step`].
    /// `H(q)` is factored once for the step's solves; `f` and `b` are checked (`INPUT_LIMIT`
    /// holds only for the weights of `schedule`).
    pub fn step_with_weights(&mut self, input: &Input, weights: &[f64; N_WEIGHTS]) -> Output {
        if !input_finite(input) || !super::all_finite(weights) || !prev_within_bounds(input) {
            return limit_rates(passive(Status::InvalidInput, 0, weights), input);
        }
        let out = self.step_finite(input, weights, false);
        limit_rates(out, input)
    }

    /// [`Controller::step_with_weights`] of a finite input and finite weights, before the
    /// rate limit; `data_finite`: `f` and `b` are proven finite, not checked again.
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
