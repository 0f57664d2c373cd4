// Template: the private helpers of a generated file with at least one controller; carried
// into the output through syn (`emit/common.rs`).

/// Saturate an input to `±max`; NaN becomes 0 (passive).
fn clamp_input(u: f64, max: f64) -> f64 {
    if u.is_nan() {
        0.0
    } else if u > max {
        max
    } else if u < -max {
        -max
    } else {
        u
    }
}

/// Whether every entry is finite.
fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    let mut ok = true;
    for i in 0..N {
        ok &= v[i].is_finite();
    }
    ok
}
