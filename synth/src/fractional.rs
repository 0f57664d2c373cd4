//! Grünwald–Letnikov step weights of the fractional-order cost (§4, eq. 11–16).

use spec::{FractionalScheme, OutputIndexing};

/// GL coefficients `ω_0 … ω_n` of a fractional integral of order α (eq. 15):
/// `ω_0 = 1`, `ω_i = (1 − (1 − α)/i)·ω_{i−1}`.
pub fn gl_coefficients(alpha: f64, n: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(n + 1);
    w.push(1.0);
    for i in 1..=n {
        let prev = w[i - 1];
        w.push((1.0 - (1.0 - alpha) / i as f64) * prev);
    }
    w
}

/// Step weights `X_0 … X_n` for window length `S`: `window` `X_i = ω_i`,
/// `paper` (eq. 14) `X_i = ω_i − ω_{i−S+1}` with `ω_i = 0` for `i < 0`.
pub fn step_weights(alpha: f64, s: usize, n: usize, scheme: FractionalScheme) -> Vec<f64> {
    // ω up to n + 1: with S = 0 the paper form reaches ω_{n+1}.
    let w = gl_coefficients(alpha, n + 1);
    (0..=n)
        .map(|i| match scheme {
            FractionalScheme::Window => w[i],
            FractionalScheme::Paper => {
                let shifted = (i + 1).checked_sub(s).map_or(0.0, |k| w[k]);
                w[i] - shifted
            }
        })
        .collect()
}

/// Output weights `γ1_j = T^α1 · X_{Np−j}` (S = Np) for the cost steps, in
/// cost-step order (`next`: j = 1…Np, `current`: j = 0…Np−1).
pub fn output_weights(
    t: f64,
    alpha1: f64,
    np: usize,
    indexing: OutputIndexing,
    scheme: FractionalScheme,
) -> Vec<f64> {
    let x = step_weights(alpha1, np, np, scheme);
    let scale = t.powf(alpha1);
    crate::predict::cost_steps(indexing, np)
        .into_iter()
        .map(|j| scale * x[np - j])
        .collect()
}

/// Move weights `γ2_i = T^α2 · X_{Nc−i}` (S = Nc) for i = 0…Nc.
pub fn move_weights(t: f64, alpha2: f64, nc: usize, scheme: FractionalScheme) -> Vec<f64> {
    let x = step_weights(alpha2, nc, nc, scheme);
    let scale = t.powf(alpha2);
    (0..=nc).map(|i| scale * x[nc - i]).collect()
}
