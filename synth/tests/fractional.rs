//! GL coefficients vs the closed form Γ(i+α)/(Γ(α)·i!), and the step-weight
//! maps of both schemes.
// Index loops mirror the math's sums.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use spec::{FractionalScheme, OutputIndexing};
use synth::fractional::{gl_coefficients, move_weights, output_weights, step_weights};

#[test]
fn lanczos_reference_is_right() {
    // Γ(n) = (n−1)! and Γ(1/2) = √π pin the reference itself.
    assert!(close(ln_gamma(5.0).exp(), 24.0, 1e-13));
    assert!(close(
        ln_gamma(0.5).exp(),
        std::f64::consts::PI.sqrt(),
        1e-13
    ));
    assert!(close(ln_gamma(0.25).exp(), 3.625_609_908_221_908, 1e-13));
}

#[test]
fn recursion_matches_closed_form() {
    for alpha in [0.1, 0.35, 0.5, 0.9, 0.999, 1.0] {
        let w = gl_coefficients(alpha, 40);
        for (i, &wi) in w.iter().enumerate() {
            let c = gl_closed(alpha, i);
            assert!(close(wi, c, 1e-11), "α={alpha} i={i}: {wi} vs {c}");
        }
    }
}

#[test]
fn alpha_one_window_gives_all_weights_t() {
    for idx in [OutputIndexing::Next, OutputIndexing::Current] {
        let g = output_weights(0.01, 1.0, 10, idx, FractionalScheme::Window);
        assert_eq!(g.len(), 10);
        assert!(g.iter().all(|&v| close(v, 0.01, 1e-15)));
    }
    let g = move_weights(0.01, 1.0, 2, FractionalScheme::Window);
    assert_eq!(g.len(), 3);
    assert!(g.iter().all(|&v| close(v, 0.01, 1e-15)));
}

#[test]
fn step_weights_follow_math_md() {
    let (t, np, nc) = (0.01, 10, 2);
    for scheme in [FractionalScheme::Window, FractionalScheme::Paper] {
        for alpha in [0.3, 0.7, 1.0] {
            let x = step_weights(alpha, np, np, scheme);
            for (i, &xi) in x.iter().enumerate() {
                assert!(
                    (xi - x_closed(alpha, np, i, scheme)).abs() < 1e-12,
                    "{scheme:?} α={alpha} i={i}"
                );
            }
            // next: y(k+j), j = 1…Np → T^α X_{Np−j}; current: j = 0…Np−1.
            let next = output_weights(t, alpha, np, OutputIndexing::Next, scheme);
            let cur = output_weights(t, alpha, np, OutputIndexing::Current, scheme);
            for j in 1..=np {
                let e = t.powf(alpha) * x_closed(alpha, np, np - j, scheme);
                assert!((next[j - 1] - e).abs() < 1e-13);
            }
            for j in 0..np {
                let e = t.powf(alpha) * x_closed(alpha, np, np - j, scheme);
                assert!((cur[j] - e).abs() < 1e-13);
            }
            let mv = move_weights(t, alpha, nc, scheme);
            for i in 0..=nc {
                let e = t.powf(alpha) * x_closed(alpha, nc, nc - i, scheme);
                assert!((mv[i] - e).abs() < 1e-13, "{scheme:?} α={alpha} move {i}");
            }
        }
    }
}

#[test]
fn window_weights_fade_towards_the_start_and_stay_positive() {
    let g = output_weights(
        0.01,
        0.6,
        10,
        OutputIndexing::Next,
        FractionalScheme::Window,
    );
    assert!(g.iter().all(|&v| v > 0.0));
    assert!(g.windows(2).all(|w| w[0] < w[1]), "{g:?}");
    assert!(close(g[9], 0.01f64.powf(0.6), 1e-15));
}

#[test]
fn paper_scheme_makes_the_first_weight_negative_and_zero_at_alpha_one() {
    // X_{Np−1} = ω_{Np−1} − ω_0 < 0 for α < 1; = 0 at α = 1 (§4).
    let g = output_weights(0.01, 0.8, 10, OutputIndexing::Next, FractionalScheme::Paper);
    assert!(g[0] < 0.0 && g[1..].iter().all(|&v| v > 0.0), "{g:?}");
    let g1 = output_weights(0.01, 1.0, 10, OutputIndexing::Next, FractionalScheme::Paper);
    assert_eq!(g1[0], 0.0);
    assert!(g1[1..].iter().all(|&v| close(v, 0.01, 1e-15)));
    // current indexing: y(k) gets X_Np = ω_Np − ω_1, y(k+1) gets X_{Np−1}.
    let c1 = output_weights(
        0.01,
        1.0,
        10,
        OutputIndexing::Current,
        FractionalScheme::Paper,
    );
    assert_eq!((c1[0], c1[1]), (0.0, 0.0));
    // Nc = 0: X_0 = ω_0 − ω_1 = 1 − α.
    let m0 = move_weights(1.0, 0.7, 0, FractionalScheme::Paper);
    assert!(close(m0[0], 0.3, 1e-14));
}
