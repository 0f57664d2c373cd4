//! The fuzzy layer's evaluation (`synth_runtime::fuzzy`) against its definitions: the
//! memberships are a partition of unity, the support holds every nonzero membership, and the
//! weighted means over the active rules equal the weighted means over every rule (brute
//! force), in `f64` and `f32`.

use synth_runtime::Real;
use synth_runtime::fuzzy::{memberships, support, weighted_means};

#[test]
fn memberships_are_a_partition_of_unity_and_the_support_holds_them() {
    let peaks = [-1.0, -0.5, 0.0, 0.5, 1.0];
    for k in 0..=300 {
        let e = -1.5 + 0.01 * k as f64;
        let mu = memberships(e, &peaks, -1.0, 1.0, 0.5);
        let sum: f64 = mu.iter().sum();
        assert!((sum - 1.0).abs() <= 1e-15, "e = {e}: {mu:?}");
        assert!(mu.iter().all(|m| (0.0..=1.0).contains(m)));
        let (lo, hi) = support(&mu);
        assert!(hi - lo <= 3 && lo < hi, "e = {e}: {mu:?}");
        for (a, m) in mu.iter().enumerate() {
            assert_eq!(
                *m > 0.0,
                (lo..hi).contains(&a),
                "e = {e}: {mu:?} {lo}..{hi}"
            );
        }
        // the clamped ends: the outer set alone
        if e <= -1.0 {
            assert_eq!(mu[0], 1.0);
        }
        if e >= 1.0 {
            assert_eq!(mu[4], 1.0);
        }
    }
    assert_eq!(support(&[0.0; 4]), (0, 0), "nothing fires: an empty range");
}

/// `gain · Σ μ_r μ_c P / Σ μ_r μ_c` over every rule.
fn brute<T: Real, const R: usize, const C: usize>(
    mu_r: &[T; R],
    mu_c: &[T; C],
    table: &[[T; C]; R],
    gain: T,
) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for r in 0..R {
        for c in 0..C {
            let w = mu_r[r].to_f64() * mu_c[c].to_f64();
            num += w * table[r][c].to_f64();
            den += w;
        }
    }
    gain.to_f64() * num / den
}

fn check<T: Real>(tolerance: f64) {
    let t = |x: f64| T::from_f64(x);
    let peaks = [-2.0, -1.0, 0.0, 1.0, 2.0].map(t);
    let tables = [
        [
            [0.66, 0.55, 0.28],
            [0.85, 0.55, 0.28],
            [0.98, 0.66, 0.55],
            [0.1, 0.2, 0.3],
            [1.0, 2.0, 3.0],
        ],
        [
            [5.0, 4.0, 3.0],
            [2.0, 1.0, 0.5],
            [0.25, 0.125, 0.0625],
            [9.0, 8.0, 7.0],
            [6.0, 5.0, 4.0],
        ],
    ]
    .map(|m| m.map(|row| row.map(t)));
    let gains = [t(50.0), t(1.5)];
    let targets = [2, 0];
    for k in 0..=80 {
        let e_r = -2.5 + 0.0625 * k as f64;
        let e_c = 1.3 - 0.04 * k as f64;
        let mu_r = memberships(t(e_r), &peaks, peaks[0], peaks[4], t(1.0));
        let col_peaks = [-1.0, 0.0, 1.0].map(t);
        let mu_c = memberships(t(e_c), &col_peaks, col_peaks[0], col_peaks[2], t(1.0));
        let nominal = [t(7.0), t(8.0), t(9.0)];
        let mut weights = nominal;
        weighted_means(&mu_r, &mu_c, &tables, &gains, &targets, &mut weights);
        assert_eq!(
            weights[1], nominal[1],
            "an unscheduled weight stays nominal"
        );
        for (table, (&gain, &target)) in tables.iter().zip(gains.iter().zip(&targets)) {
            let want = brute(&mu_r, &mu_c, table, gain);
            let got = weights[target].to_f64();
            assert!(
                (got - want).abs() <= tolerance * want.abs(),
                "k {k}: {got} vs {want}"
            );
        }
    }
    // no rule fires: every weight keeps its value; a target outside the weights is ignored
    let mut weights = [t(7.0), t(8.0)];
    let zero = [T::ZERO; 3];
    let small = [[[t(1.0); 3]; 3]; 1];
    weighted_means(&zero, &zero, &small, &[t(1.0)], &[0], &mut weights);
    assert_eq!(weights, [t(7.0), t(8.0)]);
    let one = [T::ZERO, T::ONE, T::ZERO];
    weighted_means(&one, &one, &small, &[t(1.0)], &[5], &mut weights);
    assert_eq!(weights, [t(7.0), t(8.0)]);
}

#[test]
fn weighted_means_over_the_active_rules_are_those_over_every_rule() {
    check::<f64>(1e-14);
    check::<f32>(1e-6);
}
