// Overlay of `runtime/shared.rs` for a plant with `NU > 1` inputs: each item here replaces the
// item of the same name there (`emit/template.rs`, `items_with`). The emitter adds `NU`,
// `U_MAX` and `INPUT_SCALE` as arrays (one entry per input), `Input::u_prev` and `Output::u`
// as `[f64; NU]`. Move variable `i` is input `i % NU` of move `i / NU`.

/// The output for a solved QP (its answer `z` finite): moves clamped, each to its input's
/// bound, slacks read and clamped at 0 (a violation; the solver's rounding can leave one a
/// few ε below, −4e-9 in `f32`), soft violations flagged.
pub(super) fn finish(
    z: &[f64; N_VAR],
    status: Status,
    iterations: u32,
    weights: &[f64; N_WEIGHTS],
) -> Output {
    let mut moves = [0.0; N_MOVES];
    for i in 0..N_MOVES {
        let r = i % NU;
        moves[i] = super::clamp_input(INPUT_SCALE[r] * z[i], U_MAX[r]);
    }
    // the first move of every input (`zip`: the shorter of the two, no index to check)
    let mut u = [0.0; NU];
    for (slot, first) in u.iter_mut().zip(&moves) {
        *slot = *first;
    }
    let mut slack = [0.0; N_SLACK];
    let mut softened = false;
    for c in 0..N_SLACK {
        slack[c] = z[N_MOVES + c].max(0.0);
        softened |= slack[c] > SLACK_TOL;
    }
    let status = if status == Status::Optimal && softened {
        Status::SoftConstraintsActive
    } else {
        status
    };
    Output {
        u,
        moves,
        slack,
        status,
        iterations,
        weights: *weights,
    }
}

/// The passive output `u = 0`.
pub(super) fn passive(status: Status, iterations: u32, weights: &[f64; N_WEIGHTS]) -> Output {
    Output {
        u: [0.0; NU],
        moves: [0.0; N_MOVES],
        slack: [0.0; N_SLACK],
        status,
        iterations,
        weights: *weights,
    }
}

impl super::runtime::Decision<f64> for Output {
    fn u(&self) -> &[f64] {
        &self.u
    }

    fn status(&self) -> Status {
        self.status
    }

    fn iterations(&self) -> u32 {
        self.iterations
    }

    fn moves(&self) -> &[f64] {
        &self.moves
    }

    fn slack(&self) -> &[f64] {
        &self.slack
    }

    fn weights(&self) -> &[f64] {
        &self.weights
    }
}
