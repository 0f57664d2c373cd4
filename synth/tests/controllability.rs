//! The PBH test of `diagnostics::controllability` against an independent method: the rank
//! of the Kalman controllability matrix [b, Ab, …, Aⁿ⁻¹b], on random systems built to be
//! controllable or not (a similarity transform hides the structure).

mod common;

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use spec::Discretization;
use synth::diagnostics::controllability::{uncontrollable_modes, unstabilizable};
use synth::discretize::Discrete;

fn discrete(a: DMatrix<f64>, b: DVector<f64>) -> Discrete {
    let n = a.nrows();
    Discrete {
        t: 0.01,
        method: Discretization::Zoh,
        a,
        b: DMatrix::from_column_slice(n, 1, b.as_slice()),
        f: DMatrix::zeros(n, 1),
        c: DMatrix::identity(n, n),
        d: DMatrix::zeros(n, 1),
        e: DMatrix::zeros(n, 1),
    }
}

fn kalman_rank(a: &DMatrix<f64>, b: &DVector<f64>) -> usize {
    let n = a.nrows();
    let mut k = DMatrix::zeros(n, n);
    let mut col = b.clone();
    for j in 0..n {
        k.set_column(j, &col);
        col = a * col;
    }
    k.rank(1e-9 * k.norm().max(1e-300))
}

#[test]
fn pbh_agrees_with_the_kalman_rank_on_random_systems() {
    let mut rng = common::rng(12);
    let (mut controllable, mut not) = (0, 0);
    for case in 0..200 {
        let n = 2 + case % 3;
        // Block form [A1 A12; 0 A2], b = [b1; 0]: the A2 block is unreachable when it exists.
        let hidden = if case % 2 == 0 {
            0
        } else {
            1 + case % (n - 1).max(1)
        };
        let hidden = hidden.min(n - 1);
        let mut a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let mut b = DVector::from_fn(n, |_, _| rng.random_range(0.5..1.0));
        for i in n - hidden..n {
            b[i] = 0.0;
            for j in 0..n - hidden {
                a[(i, j)] = 0.0;
            }
        }
        let t = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                2.0
            } else {
                rng.random_range(-0.5..0.5)
            }
        });
        let t_inv = t.clone().try_inverse().unwrap();
        let (a, b) = (&t * &a * &t_inv, &t * &b);
        let rank = kalman_rank(&a, &b);
        let modes = uncontrollable_modes(&discrete(a.clone(), b.clone())).unwrap();
        assert_eq!(
            modes.is_empty(),
            rank == n,
            "case {case}: rank {rank} of {n}, modes {modes:?}"
        );
        if rank == n {
            controllable += 1;
        } else {
            not += 1;
        }
    }
    assert!(controllable > 50 && not > 50, "{controllable} / {not}");
}

#[test]
fn stabilizable_is_decided_by_the_unreachable_modes_only() {
    // Unreachable mode 0.5 (decays): stabilizable. Unreachable mode 1.2: not.
    for (hidden, stabilizable) in [(0.5, true), (1.2, false), (-1.0, false)] {
        let a = DMatrix::from_row_slice(2, 2, &[1.5, 0.3, 0.0, hidden]);
        let b = DVector::from_row_slice(&[1.0, 0.0]);
        let modes = uncontrollable_modes(&discrete(a, b)).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes[0].eigenvalue.re - hidden).abs() < 1e-12);
        assert_eq!(
            unstabilizable(&modes).is_none(),
            stabilizable,
            "λ = {hidden}"
        );
    }
    // No input at all: every mode is unreachable; a complex pair is reported once.
    let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.2, -0.2, 0.9]);
    let modes = uncontrollable_modes(&discrete(a, DVector::zeros(2))).unwrap();
    assert_eq!(modes.len(), 1, "{modes:?}");
    // Input scale does not matter: a tiny but nonzero b still controls.
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.01, 0.0, 1.0]);
    let b = DVector::from_row_slice(&[0.0, 1e-9]);
    assert!(uncontrollable_modes(&discrete(a, b)).unwrap().is_empty());
}
