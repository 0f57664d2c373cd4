// Template: the T–S fuzzy layer (§6, Tables 2–5) of a scheduled module: the two measured
// signals, then the run time's triangular memberships, product rule firing and weighted mean
// of the zero-order consequents (`synth_runtime::fuzzy`). Compiled and tested in this crate
// (`runtime/harness.rs`), carried into the output through syn (`emit/fuzzy.rs`). The emitter
// puts beside these items the tables: `ROW_C`, `ROW_D`, `ROW_SETS`, `ROW_PEAKS`, `ROW_WIDTH`,
// the same for `COL_`, `N_TABLES`, `TABLE_WEIGHTS`, `TABLE_GAINS`, `TABLES`.

/// A fuzzy input `e = c·x + d·u(k−1)`.
fn signal(c: &[f64; NX], d: f64, input: &Input) -> f64 {
    let mut e = d * input.u_prev;
    for j in 0..NX {
        e += c[j] * input.x[j];
    }
    e
}

/// The T–S fuzzy layer alone (§6): for each table, `gain · Σ μ_r μ_c P_rc / Σ μ_r μ_c` with
/// `μ` the memberships of the row and column signals; the other weights stay nominal.
/// Non-finite input, or a non-finite result, keeps the nominal weight. Only the active rules
/// (both memberships nonzero, ≤ 2 × 2 of them) are evaluated; the others add exactly zero.
/// The firing strengths, hence `Σ μ_r μ_c`, are the same for every table: its reciprocal is
/// taken once.
pub fn schedule(input: &Input) -> [f64; N_WEIGHTS] {
    if !input_finite(input) {
        return NOMINAL_WEIGHTS;
    }
    schedule_finite(input)
}

/// [`schedule`] of an input already checked finite: the memberships of the two signals, then
/// the weighted means of the tables (`runtime::fuzzy`).
fn schedule_finite(input: &Input) -> [f64; N_WEIGHTS] {
    let mut weights = NOMINAL_WEIGHTS;
    let mu_r = super::runtime::fuzzy::memberships(
        signal(&ROW_C, ROW_D, input),
        &ROW_PEAKS,
        ROW_PEAKS[0],
        ROW_PEAKS[ROW_SETS - 1],
        ROW_WIDTH,
    );
    let mu_c = super::runtime::fuzzy::memberships(
        signal(&COL_C, COL_D, input),
        &COL_PEAKS,
        COL_PEAKS[0],
        COL_PEAKS[COL_SETS - 1],
        COL_WIDTH,
    );
    super::runtime::fuzzy::weighted_means(
        &mu_r,
        &mu_c,
        &TABLES,
        &TABLE_GAINS,
        &TABLE_WEIGHTS,
        &mut weights,
    );
    weights
}
