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
    // one division, folded at compile time for the module's constant width
    let per_width = 1.0 / width;
    for a in 0..N {
        let dist = abs(e - peaks[a]) * per_width;
        mu[a] = if dist < 1.0 { 1.0 - dist } else { 0.0 };
    }
    mu
}

/// The index range `lo..hi` holding every nonzero membership of `mu` (empty when all are
/// zero): with triangular sets that overlap only their neighbours, at most two (three when
/// `e` sits within rounding of a peak). The rules outside it fire with weight 0 exactly.
fn support<const N: usize>(mu: &[f64; N]) -> (usize, usize) {
    let mut lo = N;
    let mut hi = 0;
    for a in 0..N {
        if mu[a] > 0.0 {
            lo = lo.min(a);
            hi = a + 1;
        }
    }
    (lo.min(hi), hi)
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

/// [`schedule`] of an input already checked finite.
fn schedule_finite(input: &Input) -> [f64; N_WEIGHTS] {
    let mut weights = NOMINAL_WEIGHTS;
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
    let (r0, r1) = support(&mu_r);
    let (c0, c1) = support(&mu_c);
    let mut den = 0.0;
    for r in r0..r1 {
        for c in c0..c1 {
            if let (Some(m_r), Some(m_c)) = (mu_r.get(r), mu_c.get(c)) {
                den += m_r * m_c;
            }
        }
    }
    if den.is_nan() || den <= 0.0 {
        return weights;
    }
    let per_den = 1.0 / den;
    for t in 0..N_TABLES {
        let mut num = 0.0;
        for r in r0..r1 {
            for c in c0..c1 {
                let rule = TABLES[t].get(r).and_then(|row| row.get(c));
                if let (Some(p), Some(m_r), Some(m_c)) = (rule, mu_r.get(r), mu_c.get(c)) {
                    num += m_r * m_c * p;
                }
            }
        }
        let value = TABLE_GAINS[t] * num * per_den;
        if value.is_finite() {
            weights[TABLE_WEIGHTS[t]] = value;
        }
    }
    weights
}
