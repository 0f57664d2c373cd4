//! Fractional step weights (§4, eq. 13–15), from the definitions in `synth/MATH.md`.

use spec::{FractionalScheme, OutputIndexing};

/// Grünwald–Letnikov coefficients of a fractional integral of order α (eq. 15):
/// `ω_0 = 1`, `ω_i = (1 − (1 − α)/i)·ω_{i−1}`; returns `ω_0 … ω_n`.
pub fn gl_coefficients(alpha: f64, n: usize) -> Vec<f64> {
    let mut omega = Vec::with_capacity(n + 1);
    omega.push(1.0);
    for i in 1..=n {
        let prev = omega[i - 1];
        omega.push((1.0 - (1.0 - alpha) / i as f64) * prev);
    }
    omega
}

/// `X_i`, `i = 0 … s`: `ω_i` (`window`) or `ω_i − ω_{i−S+1}` (`paper`, eq. 14), `ω_{<0} = 0`.
pub fn x_coefficients(scheme: FractionalScheme, alpha: f64, s: usize) -> Vec<f64> {
    let omega = gl_coefficients(alpha, s);
    (0..=s)
        .map(|i| match scheme {
            FractionalScheme::Window => omega[i],
            FractionalScheme::Paper => {
                // ω_{i−S+1}, zero for a negative index
                let back = (i + 1).checked_sub(s).map_or(0.0, |k| omega[k]);
                omega[i] - back
            }
        })
        .collect()
}

/// Output step weights: `(j, γ1_j)` for each cost step `j` (`next`: 1 … Np,
/// `current`: 0 … Np−1), `γ1_j = T^α1 · X_{Np−j}` with `S = Np`.
pub fn output_weights(
    t: f64,
    alpha: f64,
    scheme: FractionalScheme,
    np: usize,
    indexing: OutputIndexing,
) -> Vec<(usize, f64)> {
    let x = x_coefficients(scheme, alpha, np);
    let steps = match indexing {
        OutputIndexing::Next => 1..np + 1,
        OutputIndexing::Current => 0..np,
    };
    steps.map(|j| (j, t.powf(alpha) * x[np - j])).collect()
}

/// Move step weights `γ2_i = T^α2 · X_{Nc−i}`, `i = 0 … Nc`, with `S = Nc`.
pub fn move_weights(t: f64, alpha: f64, scheme: FractionalScheme, nc: usize) -> Vec<f64> {
    let x = x_coefficients(scheme, alpha, nc);
    (0..=nc).map(|i| t.powf(alpha) * x[nc - i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (1 − z)^{−1/2} = 1 + z/2 + 3z²/8 + 5z³/16 + 35z⁴/128 …
    #[test]
    fn half_order_closed_form() {
        let w = gl_coefficients(0.5, 4);
        let exact = [1.0, 0.5, 0.375, 0.3125, 35.0 / 128.0];
        for (a, b) in w.iter().zip(exact) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    /// ω are the series coefficients of (1 − z)^{−α}: convolving them with those of
    /// (1 − z)^{α} (binomial, computed separately) gives 1, 0, 0, …
    #[test]
    fn inverse_series_convolves_to_delta() {
        for alpha in [0.1, 0.37, 0.8, 1.0] {
            let n = 12;
            let omega = gl_coefficients(alpha, n);
            let mut c = vec![1.0];
            for k in 1..=n {
                c.push(c[k - 1] * (k as f64 - 1.0 - alpha) / k as f64);
            }
            for m in 0..=n {
                let s: f64 = (0..=m).map(|i| omega[i] * c[m - i]).sum();
                assert!(
                    (s - if m == 0 { 1.0 } else { 0.0 }).abs() < 1e-14,
                    "α={alpha} m={m}"
                );
            }
        }
    }

    /// α = 1 in the window scheme is ordinary MPC: every step weighs T.
    #[test]
    fn window_at_one_is_uniform() {
        let g = output_weights(
            0.01,
            1.0,
            FractionalScheme::Window,
            10,
            OutputIndexing::Next,
        );
        assert_eq!(g.len(), 10);
        assert!(g.iter().all(|(_, v)| (v - 0.01).abs() < 1e-18));
        let m = move_weights(0.01, 1.0, FractionalScheme::Window, 2);
        assert!(m.iter().all(|v| (v - 0.01).abs() < 1e-18));
    }

    /// The literal scheme at α = 1 zeroes the earliest output step (paper indexing)
    /// and, for α < 1, makes it negative (§4).
    #[test]
    fn paper_scheme_signs() {
        let g = output_weights(0.01, 1.0, FractionalScheme::Paper, 10, OutputIndexing::Next);
        assert_eq!(g[0], (1, 0.0));
        assert!(g[1..].iter().all(|(_, v)| (v - 0.01).abs() < 1e-18));
        let g = output_weights(0.01, 0.7, FractionalScheme::Paper, 10, OutputIndexing::Next);
        assert!(g[0].1 < 0.0);
        // moves: X_2 = ω_2 − ω_1 < 0 for α < 1 (Nc = 2: u(k) gets X_2)
        let m = move_weights(0.01, 0.7, FractionalScheme::Paper, 2);
        assert!(m[0] < 0.0 && m[2] > 0.0);
    }

    /// Window weights fade from the end of the horizon towards its start (0 < α < 1).
    #[test]
    fn window_weights_fade_towards_the_start() {
        let g = output_weights(
            0.01,
            0.6,
            FractionalScheme::Window,
            10,
            OutputIndexing::Current,
        );
        assert_eq!(g[0].0, 0);
        assert!(g.windows(2).all(|p| p[0].1 < p[1].1));
        assert!((g[9].1 - 0.01f64.powf(0.6) * 0.6).abs() < 1e-15); // j = 9 gets X_1 = α
    }
}
