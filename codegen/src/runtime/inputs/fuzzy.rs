// Overlay of `runtime/fuzzy.rs` for a plant with `NU > 1` inputs (see `inputs/shared.rs`):
// `ROW_D`, `COL_D` have one entry per input.

/// A fuzzy input `e = d·u(k−1) + c·x`.
fn signal(c: &[f64; NX], d: [f64; NU], input: &Input) -> f64 {
    let mut e = 0.0;
    for r in 0..NU {
        e += d[r] * input.u_prev[r];
    }
    for j in 0..NX {
        e += c[j] * input.x[j];
    }
    e
}
