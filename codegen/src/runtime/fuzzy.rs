// Template: the T–S fuzzy layer (§6, Tables 2–5) of a scheduled module: triangular
// memberships of two measured signals, product rule firing, weighted mean of the zero-order
// consequents. Compiled and tested in this crate (`runtime/harness.rs`), carried into the
// output through syn (`emit/fuzzy.rs`). The emitter puts beside these items the tables:
// `ROW_C`, `ROW_D`, `ROW_SETS`, `ROW_PEAKS`, `ROW_WIDTH`, the same for `COL_`, `N_TABLES`,
// `TABLE_WEIGHTS`, `TABLE_GAINS`, `TABLES`.

/// `|x|` without `std`.
fn abs(x: f64) -> f64 {
    if x < 0.0 { -x } else { x }
}

/// Triangular memberships `max(0, 1 − |e − p_a| / width)` of `e` clamped to `[lo, hi]`
/// (§6): neighbours overlap at 0.5, they sum to 1.
fn memberships<const N: usize>(e: f64, peaks: &[f64; N], lo: f64, hi: f64, width: f64) -> [f64; N] {
    let e = if e < lo {
        lo
    } else if e > hi {
        hi
    } else {
        e
    };
    let mut mu = [0.0; N];
    for a in 0..N {
        let dist = abs(e - peaks[a]) / width;
        mu[a] = if dist < 1.0 { 1.0 - dist } else { 0.0 };
    }
    mu
}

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
/// Non-finite input, or a non-finite result, keeps the nominal weight.
pub fn schedule(input: &Input) -> [f64; N_WEIGHTS] {
    let mut weights = NOMINAL_WEIGHTS;
    if !input_finite(input) {
        return weights;
    }
    let mu_r = memberships(
        signal(&ROW_C, ROW_D, input),
        &ROW_PEAKS,
        ROW_PEAKS[0],
        ROW_PEAKS[ROW_SETS - 1],
        ROW_WIDTH,
    );
    let mu_c = memberships(
        signal(&COL_C, COL_D, input),
        &COL_PEAKS,
        COL_PEAKS[0],
        COL_PEAKS[COL_SETS - 1],
        COL_WIDTH,
    );
    for t in 0..N_TABLES {
        let mut num = 0.0;
        let mut den = 0.0;
        for r in 0..ROW_SETS {
            for c in 0..COL_SETS {
                let w = mu_r[r] * mu_c[c];
                num += w * TABLES[t][r][c];
                den += w;
            }
        }
        let value = TABLE_GAINS[t] * num / den;
        if den > 0.0 && value.is_finite() {
            weights[TABLE_WEIGHTS[t]] = value;
        }
    }
    weights
}
