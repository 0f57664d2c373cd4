// Template: the run-time logic of the emitted `shared` module, which the MPC controllers of
// one file share. Compiled and unit-tested in this crate (`runtime/harness.rs`) and carried
// into the output item by item through syn (`emit/shared.rs`). The emitter puts beside these
// items: `use super::{qp, Status};`, the sizes and constants (`N_VAR`, `N_CON`, `A_HAT`,
// `ROWS` — `A_HAT` as the solver reads it: `A_HAT` itself, or `qp::PairedRows` over
// `PAIR_MOVES` and `SLACK_PART` —, `ROW_SCALE`, `FALLBACK_ROWS`, `B_CONST`, `PRED_A`,
// `BOUND_C`, `BOUND_FIRST_ROWS`, `FREE_RESPONSE_BY_TABLE`, `RESPONSE_X`, `RESPONSE_W` and
// their sizes `N_RESPONSE_ROWS`, `N_RESPONSE_W`, …),
// `Input`, `Output` and the thin functions `input_finite`, `input_within`, `add_preview_to_state` (empty
// without road preview; `ξ += PRED_F·w_j` with it) and `preview_at` (`w_i`, 0 without preview).

/// `H, f, A, b` of this step's QP, `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`.
pub type QpData = super::runtime::QpData<f64, N_VAR, N_CON>;

/// `b = B_CONST + BX·x (+ BW·W)`: output constraint `c` at step `j + 1` moves its upper row
/// `BOUND_FIRST_ROWS[c] + 2j` by `−v_cj` and its lower row, the next, by `+v_cj`, with
/// `v_cj = BOUND_C[c]·ξ_{j+1}` the bounded output along the free response (every move zero):
/// `ξ_0 = x`, `ξ_j = PRED_A ξ_{j−1} + PRED_F w_{j−1}` (eq. 6–10). `BX` and `BW` are not
/// stored; `v` is computed whichever way costs fewer multiply-adds at this module's sizes
/// (`FREE_RESPONSE_BY_TABLE`, decided when it was generated):
/// [`free_response_by_recursion`] or [`free_response_by_table`].
pub(super) fn bounds(input: &Input) -> [f64; N_CON] {
    let mut b = B_CONST;
    if FREE_RESPONSE_BY_TABLE {
        free_response_by_table(input, &mut b);
    } else {
        free_response_by_recursion(input, &mut b);
    }
    b
}

/// Whether every entry is at most `limit` in magnitude (false for NaN).
fn all_within<const N: usize>(v: &[f64; N], limit: f64) -> bool {
    let mut ok = true;
    for i in 0..N {
        ok &= v[i].abs() <= limit;
    }
    ok
}

/// `b` of output constraint `c` at step `j + 1`: its upper row `−= v`, its lower row `+= v`.
fn move_bound_pair(b: &mut [f64; N_CON], c: usize, j: usize, v: f64) {
    let Some(&first) = BOUND_FIRST_ROWS.get(c) else {
        return;
    };
    let upper = first + 2 * j;
    if let Some(bu) = b.get_mut(upper) {
        *bu -= v;
    }
    if let Some(bl) = b.get_mut(upper + 1) {
        *bl += v;
    }
}

/// The free response by its recursion: `ξ_{j+1} = PRED_A ξ_j (+ PRED_F w_j)`, then
/// `v_cj = BOUND_C[c]·ξ_{j+1}` — `NP·(NX² + N_BOUNDED·NX)` multiply-adds (`+ NP·NX` with
/// preview), each step waiting for the one before it.
pub(super) fn free_response_by_recursion(input: &Input, b: &mut [f64; N_CON]) {
    if N_BOUNDED == 0 {
        return;
    }
    let mut xi = input.x;
    for j in 0..NP {
        let mut next = [0.0; NX];
        for r in 0..NX {
            next[r] = dot_in_two(&PRED_A[r], &xi);
        }
        add_preview_to_state(&mut next, j, input);
        xi = next;
        for c in 0..N_BOUNDED {
            move_bound_pair(b, c, j, dot_in_two(&BOUND_C[c], &xi));
        }
    }
}

/// `a·x` as two running sums, of the even and of the odd terms, added at the end: half the
/// chain of dependent additions of one running sum — the recursion's steps wait for each
/// other, so its time is that chain. Both sums start from `−0`, which adds nothing to any
/// value (no addition is spent on the start).
fn dot_in_two<const N: usize>(a: &[f64; N], x: &[f64; N]) -> f64 {
    let mut s = [-0.0; 2];
    for c in 0..N {
        s[c % 2] += a[c] * x[c];
    }
    s[0] + s[1]
}

/// The free response from its tables: `v_cj = RESPONSE_X[c·NP + j]·x` (the rows
/// `BOUND_C[c]·PRED_Aʲ⁺¹`) plus, with preview, `Σ_{i ≤ j} RESPONSE_W[c][j − i]·w_i` (the
/// preview's Markov parameters `BOUND_C[c]·PRED_Aᵐ·PRED_F`) — `N_BOUNDED·NP·NX`
/// multiply-adds (`+ N_BOUNDED·NP(NP + 1)/2` with preview), every row independent of the
/// others. Without the tables (`N_RESPONSE_ROWS = 0`) it does nothing.
pub(super) fn free_response_by_table(input: &Input, b: &mut [f64; N_CON]) {
    let mut v = [0.0; N_RESPONSE_ROWS];
    qp::add_rows_times(&RESPONSE_X, &input.x, &mut v);
    // the preview's part, sample by sample: `w_i` adds `RESPONSE_W[c][m]·w_i` to step
    // `i + m`, one contiguous run per sample
    for c in 0..N_RESPONSE_W {
        for i in 0..NP {
            let wi = preview_at(input, i);
            for m in 0..NP - i {
                if let Some(vj) = v.get_mut(c * NP + i + m) {
                    *vj += RESPONSE_W[c][m] * wi;
                }
            }
        }
    }
    for c in 0..N_BOUNDED {
        for j in 0..NP {
            let Some(&s) = v.get(c * NP + j) else {
                return;
            };
            move_bound_pair(b, c, j, s);
        }
    }
}

/// The output for a solved QP (its answer `z` finite): moves clamped, slacks read and
/// clamped at 0 (a violation; the solver's rounding can leave one a few ε below, −4e-9 in
/// `f32`), soft violations flagged.
pub(super) fn finish(
    z: &[f64; N_VAR],
    status: Status,
    iterations: u32,
    weights: &[f64; N_WEIGHTS],
) -> Output {
    let mut moves = [0.0; N_MOVES];
    for i in 0..N_MOVES {
        moves[i] = super::clamp_input(INPUT_SCALE * z[i], U_MAX);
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
        u: moves[0],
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
        u: 0.0,
        moves: [0.0; N_MOVES],
        slack: [0.0; N_SLACK],
        status,
        iterations,
        weights: *weights,
    }
}

/// Relative KKT tolerance an answer of the input-bounds fallback QP must meet
/// (`qp::box_stationary`); a worse one is polished by `qp::solve_box`.
const BOX_KKT_TOL: f64 = 1e-6;

/// The solver workspaces of one controller and the solve-then-fall-back logic.
#[derive(Clone, Debug)]
pub(super) struct Solver {
    ws: qp::Workspace<f64, N_VAR, N_CON>,
    fallback_ws: qp::Workspace<f64, N_VAR, N_FALLBACK>,
}

impl Solver {
    /// Cold workspaces.
    pub(super) const fn new() -> Self {
        Self {
            ws: qp::Workspace::new(),
            fallback_ws: qp::Workspace::new(),
        }
    }

    /// Forget the warm-start working sets.
    pub(super) fn reset(&mut self) {
        self.ws.clear();
        self.fallback_ws.clear();
    }

    /// [`Solver::solve_finite`] after checking `f` and `b`: NaN or an infinity in them (from
    /// an input so large that they overflow) gives `InvalidInput`, `u = 0`, and cold
    /// workspaces.
    pub(super) fn solve(
        &mut self,
        h: &[[f64; N_VAR]; N_VAR],
        hf: &qp::Factor<f64, N_VAR>,
        constant_h: bool,
        f: &[f64; N_VAR],
        b: &[f64; N_CON],
        weights: &[f64; N_WEIGHTS],
    ) -> Output {
        if !qp::data_finite(f, b) {
            self.reset();
            return passive(Status::InvalidInput, 0, weights);
        }
        self.solve_finite(h, hf, constant_h, f, b, weights)
    }

    /// Solve the QP `(H, f, A, b)` of finite `f` and `b` (checked by [`Solver::solve`], or
    /// proven by the caller: an input within `INPUT_LIMIT`), `H` (its lower triangle) given
    /// with its factor `hf` and `A` the constant `A`, given to the solver normalized as `ROWS`
    /// (`A_HAT`) and `ROW_SCALE` (checked when this module was generated); when it is
    /// infeasible or out of iterations, solve it again with the fallback rows only (input
    /// bounds, `s ≥ 0`) and the same factor, and flag the answer. Should that solve fail, or
    /// its answer miss the box KKT conditions by more than `BOX_KKT_TOL` (only for data so
    /// large, |f| ≳ 1e12, that the dual's rounding exceeds its tolerances), the same
    /// input-bounds problem is solved by projected coordinate descent (`qp::solve_box`), which
    /// cannot fail on finite data.
    ///
    /// `constant_h`: `hf` is the one factor this controller ever passes (a fixed-weight
    /// controller's `H_FACTOR`), so each workspace keeps its working set's factor from one
    /// step to the next (`qp::solve_factored_again`) instead of rebuilding it.
    pub(super) fn solve_finite(
        &mut self,
        h: &[[f64; N_VAR]; N_VAR],
        hf: &qp::Factor<f64, N_VAR>,
        constant_h: bool,
        f: &[f64; N_VAR],
        b: &[f64; N_CON],
        weights: &[f64; N_WEIGHTS],
    ) -> Output {
        let main = qp::solve_factored_trusted(
            hf,
            f,
            &ROWS,
            &ROW_SCALE,
            b,
            MAX_ITERATIONS,
            &mut self.ws,
            constant_h,
        );
        let flag = match main.status {
            qp::QpStatus::Optimal => {
                return finish(&main.z, Status::Optimal, main.iterations, weights);
            }
            // `NonFinite` of finite `f` and `b`: an answer that is not finite, from data so
            // large (an input near `INPUT_LIMIT`) that the solver's products overflow. Like
            // the dual's rounding failures at smaller huge data (reported infeasible), it
            // gets the input-bounds optimum, flagged.
            qp::QpStatus::Infeasible | qp::QpStatus::NonFinite => Status::Infeasible,
            qp::QpStatus::IterationLimit => Status::IterationLimit,
            qp::QpStatus::NotConvex => {
                self.reset();
                return passive(Status::InvalidInput, main.iterations, weights);
            }
        };
        self.ws.clear();
        let mut fb = [0.0; N_FALLBACK];
        for r in 0..N_FALLBACK {
            if let Some(x) = b.get(FALLBACK_ROWS[r]) {
                fb[r] = *x;
            }
        }
        let backup = qp::solve_factored_trusted(
            hf,
            f,
            &FALLBACK_A_HAT,
            &FALLBACK_ROW_SCALE,
            &fb,
            MAX_ITERATIONS,
            &mut self.fallback_ws,
            constant_h,
        );
        let iterations = main.iterations.saturating_add(backup.iterations);
        let solved = backup.status == qp::QpStatus::Optimal;
        let Some((lo, hi)) = qp::box_of_rows(&FALLBACK_A_HAT, &FALLBACK_ROW_SCALE, &fb) else {
            if solved {
                return finish(&backup.z, flag, iterations, weights);
            }
            self.fallback_ws.clear();
            return passive(flag, iterations, weights);
        };
        if solved && qp::box_stationary(h, f, &lo, &hi, &backup.z, BOX_KKT_TOL) {
            return finish(&backup.z, flag, iterations, weights);
        }
        self.fallback_ws.clear();
        let start = if solved { backup.z } else { [0.0; N_VAR] };
        let last = qp::solve_box(h, f, &lo, &hi, &start, MAX_ITERATIONS);
        let iterations = iterations.saturating_add(last.iterations);
        match last.status {
            qp::QpStatus::Optimal | qp::QpStatus::IterationLimit => {
                finish(&last.z, flag, iterations, weights)
            }
            _ => passive(flag, iterations, weights),
        }
    }
}

impl super::runtime::Decision<f64> for Output {
    fn u(&self) -> &[f64] {
        core::slice::from_ref(&self.u)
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
