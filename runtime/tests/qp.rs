#![allow(clippy::needless_range_loop)]
//! Tests of the solver (`src/qp.rs`): every solution is
//! certified by a vanishing KKT residual.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use synth_runtime::Real;
use synth_runtime::qp::{
    Factor, QpStatus, Workspace, box_of_rows, box_stationary, solve, solve_box, solve_factored,
    solve_normalized,
};

const PRIMAL_TOL: f64 = <f64 as Real>::PRIMAL_TOL;

const NV: usize = 4;
const NC: usize = 12;

struct Problem {
    h: [[f64; NV]; NV],
    f: [f64; NV],
    a: [[f64; NV]; NC],
    b: [f64; NC],
}

fn random_problem(rng: &mut ChaCha8Rng, feasible: bool) -> Problem {
    let mut r = [[0.0; NV]; NV];
    for row in r.iter_mut() {
        for e in row.iter_mut() {
            *e = rng.random_range(-1.0..1.0);
        }
    }
    let mut h = [[0.0; NV]; NV];
    for i in 0..NV {
        for j in 0..NV {
            h[i][j] = (0..NV).map(|k| r[i][k] * r[j][k]).sum::<f64>();
        }
        h[i][i] += 0.1;
    }
    let mut a = [[0.0; NV]; NC];
    for row in a.iter_mut() {
        for e in row.iter_mut() {
            *e = rng.random_range(-1.0..1.0);
        }
    }
    let z0: [f64; NV] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
    let mut b = [0.0; NC];
    for i in 0..NC {
        let az: f64 = (0..NV).map(|k| a[i][k] * z0[k]).sum();
        b[i] = az
            + if feasible {
                rng.random_range(0.01..0.5)
            } else {
                rng.random_range(-0.5..0.5)
            };
    }
    let f: [f64; NV] = core::array::from_fn(|_| rng.random_range(-20.0..20.0));
    Problem { h, f, a, b }
}

/// Largest KKT residual — stationarity, primal feasibility, dual sign, complementarity —
/// relative to `1 + max |λ|` (the stationarity sum `Aᵀλ` carries rounding of that size: an
/// almost infeasible problem has multipliers in the thousands).
fn kkt_residual(p: &Problem, z: &[f64; NV], lam: &[f64; NC]) -> f64 {
    let scale = 1.0 + lam.iter().fold(0.0f64, |m, &l| m.max(l.abs()));
    kkt_absolute(p, z, lam) / scale
}

fn kkt_absolute(p: &Problem, z: &[f64; NV], lam: &[f64; NC]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..NV {
        let mut g = p.f[i];
        for j in 0..NV {
            g += p.h[i][j] * z[j];
        }
        for c in 0..NC {
            g += p.a[c][i] * lam[c];
        }
        worst = worst.max(g.abs());
    }
    for c in 0..NC {
        let slack = p.b[c] - (0..NV).map(|k| p.a[c][k] * z[k]).sum::<f64>();
        worst = worst.max((-slack).max(0.0));
        worst = worst.max((-lam[c]).max(0.0));
        worst = worst.max((lam[c] * slack).abs());
    }
    worst
}

#[test]
fn feasible_problems_satisfy_kkt() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let mut active_total = 0;
    for _ in 0..500 {
        let p = random_problem(&mut rng, true);
        ws.clear();
        let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        let r = kkt_residual(&p, &res.z, &ws.multipliers());
        assert!(r < 1e-8, "KKT residual {r}");
        active_total += ws.active().iter().filter(|&&a| a).count();
    }
    assert!(
        active_total > 500,
        "too few active constraints: {active_total}"
    );
}

#[test]
fn infeasibility_reports_are_consistent() {
    // A reported infeasibility is checked against a dense random sample (no sample point
    // may satisfy every row); a reported optimum by its KKT residual.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let (mut n_inf, mut n_opt) = (0, 0);
    for _ in 0..300 {
        let p = random_problem(&mut rng, false);
        ws.clear();
        let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
        match res.status {
            QpStatus::Optimal => {
                n_opt += 1;
                let r = kkt_residual(&p, &res.z, &ws.multipliers());
                assert!(r < 1e-8, "residual {r:e}, {} iterations", res.iterations);
            }
            QpStatus::Infeasible => {
                n_inf += 1;
                for _ in 0..2000 {
                    let z: [f64; NV] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
                    let ok =
                        (0..NC).all(|c| (0..NV).map(|k| p.a[c][k] * z[k]).sum::<f64>() <= p.b[c]);
                    assert!(!ok, "reported infeasible but {z:?} is feasible");
                }
            }
            s => panic!("unexpected {s:?}"),
        }
    }
    assert!(
        n_inf > 20 && n_opt > 20,
        "{n_inf} infeasible, {n_opt} optimal"
    );
}

#[test]
fn contradictory_pair_is_infeasible() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut p = random_problem(&mut rng, true);
    p.a[0] = [1.0, 0.0, 0.0, 0.0];
    p.b[0] = -1.0;
    p.a[1] = [-1.0, 0.0, 0.0, 0.0];
    p.b[1] = -1.0;
    let mut ws = Workspace::<f64, NV, NC>::new();
    let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
    assert_eq!(res.status, QpStatus::Infeasible);
}

#[test]
fn duplicate_rows_and_zero_rows_are_handled() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut ws = Workspace::<f64, NV, NC>::new();
    for _ in 0..200 {
        let mut p = random_problem(&mut rng, true);
        // Rows 1, 2 repeat row 0 (scaled); row 3 is zero with a satisfied bound.
        for k in 0..NV {
            p.a[1][k] = 2.0 * p.a[0][k];
            p.a[2][k] = 0.5 * p.a[0][k];
            p.a[3][k] = 0.0;
        }
        p.b[1] = 2.0 * p.b[0];
        p.b[2] = 0.5 * p.b[0];
        p.b[3] = 0.0;
        ws.clear();
        let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        assert!(kkt_residual(&p, &res.z, &ws.multipliers()) < 1e-8);
    }
}

#[test]
fn warm_start_reproduces_the_solution_faster() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut cold = Workspace::<f64, NV, NC>::new();
    let mut warm = Workspace::<f64, NV, NC>::new();
    let (mut it_cold, mut it_warm) = (0, 0);
    for _ in 0..300 {
        let mut p = random_problem(&mut rng, true);
        let _ = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut warm);
        for e in p.f.iter_mut() {
            *e += rng.random_range(-0.05..0.05);
        }
        cold.clear();
        let rc = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut cold);
        let rw = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut warm);
        assert_eq!(rc.status, QpStatus::Optimal);
        assert_eq!(rw.status, QpStatus::Optimal);
        for k in 0..NV {
            assert!((rc.z[k] - rw.z[k]).abs() <= 1e-9 * (1.0 + rc.z[k].abs()));
        }
        it_cold += rc.iterations;
        it_warm += rw.iterations;
    }
    assert!(it_warm < it_cold, "warm {it_warm} vs cold {it_cold}");
}

#[test]
fn bad_data_is_reported() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let p = random_problem(&mut rng, true);
    let mut h = p.h;
    h[1][1] = -1.0;
    assert_eq!(
        solve(&h, &p.f, &p.a, &p.b, 200, &mut ws).status,
        QpStatus::NotConvex
    );
    let mut f = p.f;
    f[2] = f64::NAN;
    assert_eq!(
        solve(&p.h, &f, &p.a, &p.b, 200, &mut ws).status,
        QpStatus::NonFinite
    );
    let mut b = p.b;
    b[5] = f64::INFINITY;
    assert_eq!(
        solve(&p.h, &p.f, &p.a, &b, 200, &mut ws).status,
        QpStatus::NonFinite
    );
    let res = solve(&p.h, &p.f, &p.a, &p.b, 1, &mut ws);
    assert!(matches!(
        res.status,
        QpStatus::IterationLimit | QpStatus::Optimal
    ));
}

/// Finite data whose answer is not: `H = diag(1e-300, 1)`, `f = (1e300, 1)` overflow
/// `z₀ = −f₀/H₀₀` to `−∞` (the loose bound `z₀ ≤ 1` never binds). A solved status needs a
/// finite answer, so this is `NonFinite` (`z = 0`, cold workspace), never `Optimal` — in `f64`
/// and, with `1e-30` and `1e30`, in `f32`. Fails if the solver reports the infinite `z`
/// optimal.
#[test]
fn an_answer_that_is_not_finite_is_never_optimal() {
    fn check<T: Real>(tiny: f64, huge: f64) {
        let h = [[T::from_f64(tiny), T::ZERO], [T::ZERO, T::ONE]];
        let f = [T::from_f64(huge), T::ONE];
        let a = [[T::ONE, T::ZERO], [T::ZERO, T::ONE]];
        let b = [T::ONE, T::from_f64(10.0)];
        assert!(f.iter().chain(&b).all(|x| x.is_finite()));
        let mut ws = Workspace::<T, 2, 2>::new();
        let res = solve(&h, &f, &a, &b, 50, &mut ws);
        assert_eq!(res.status, QpStatus::NonFinite, "{res:?}");
        assert_eq!(res.z, [T::ZERO; 2]);
        assert!(res.iterations >= 1);
        assert_eq!(ws.active(), &[false; 2]);
        // the same problem scaled to finite numbers is solved: z = (−1, −1)
        let h = [[T::ONE, T::ZERO], [T::ZERO, T::ONE]];
        let res = solve(&h, &[T::ONE; 2], &a, &b, 50, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        assert_eq!(res.z, [-T::ONE; 2]);
    }
    check::<f64>(1e-300, 1e300);
    check::<f32>(1e-30, 1e30);
}

/// `A` with rows scaled by random factors over six decades, then split by hand into
/// `Â = diag(1/‖aᵢ‖∞) A` and the reciprocal norms (row 3 zeroed, with `bᵢ ≥ 0`).
fn normalized(p: &mut Problem, rng: &mut ChaCha8Rng) -> ([[f64; NV]; NC], [f64; NC]) {
    let mut a_hat = [[0.0; NV]; NC];
    let mut inv = [0.0; NC];
    for c in 0..NC {
        let scale = 10f64.powf(rng.random_range(-3.0..3.0));
        for k in 0..NV {
            p.a[c][k] *= if c == 3 { 0.0 } else { scale };
        }
        p.b[c] = if c == 3 { p.b[c].abs() } else { p.b[c] * scale };
        let nrm = p.a[c].iter().fold(0.0f64, |n, e| n.max(e.abs()));
        if nrm > 0.0 {
            inv[c] = 1.0 / nrm;
            for k in 0..NV {
                a_hat[c][k] = p.a[c][k] / nrm;
            }
        }
    }
    (a_hat, inv)
}

#[test]
fn normalized_entry_solves_the_same_qp() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let mut ws_plain = Workspace::<f64, NV, NC>::new();
    for _ in 0..300 {
        let mut p = random_problem(&mut rng, true);
        let (a_hat, inv) = normalized(&mut p, &mut rng);
        let res = solve_normalized(&p.h, &p.f, &a_hat, &inv, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        let r = kkt_residual(&p, &res.z, &ws.multipliers());
        assert!(r < 1e-7, "KKT residual {r}");
        let plain = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws_plain);
        let dz = (0..NV)
            .map(|k| (res.z[k] - plain.z[k]).abs())
            .fold(0.0, f64::max);
        assert!(dz < 1e-9, "solve and solve_normalized differ by {dz}");
    }
}

#[test]
fn factor_reproduces_h_and_refuses_indefinite_or_non_finite_h() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let p = random_problem(&mut rng, true);
        let hf = Factor::of(&p.h).expect("positive definite");
        let scale = p.h.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..NV {
            assert_eq!(hf.l[i][i], 1.0);
            for j in 0..NV {
                if j > i {
                    assert_eq!(hf.l[i][j], 0.0);
                }
                let ldl: f64 = (0..NV).map(|k| hf.l[i][k] * hf.l[j][k] / hf.d_inv[k]).sum();
                assert!(
                    (ldl - p.h[i][j]).abs() <= 1e-12 * scale,
                    "L D Lᵀ ≠ H at {i},{j}"
                );
            }
        }
    }
    let mut h = [[0.0; NV]; NV];
    for i in 0..NV {
        h[i][i] = 1.0;
    }
    h[2][2] = -1.0;
    assert!(Factor::of(&h).is_none(), "indefinite");
    h[2][2] = 1.0;
    h[3][1] = f64::NAN;
    assert!(Factor::of(&h).is_none(), "NaN in the lower triangle");
    h[3][1] = 0.0;
    h[1][3] = f64::NAN;
    assert!(Factor::of(&h).is_some(), "the upper triangle is never read");
}

/// The row-by-row `LDLᵀ` (each row's sums in the order `p = 0, 1, …`), the reference
/// of the column-by-column [`Factor::refactor`].
fn factor_row_by_row<const N: usize>(h: &[[f64; N]; N]) -> ([[f64; N]; N], [f64; N]) {
    let mut l = [[0.0; N]; N];
    let mut d_inv = [0.0; N];
    for i in 0..N {
        let mut t = [0.0; N];
        for j in 0..i {
            let mut s = h[i][j];
            for p in 0..j {
                s -= t[p] * l[j][p];
            }
            t[j] = s;
            l[i][j] = s * d_inv[j];
        }
        let mut s = h[i][i];
        for p in 0..i {
            s -= t[p] * l[i][p];
        }
        l[i][i] = 1.0;
        d_inv[i] = 1.0 / s;
    }
    (l, d_inv)
}

#[test]
fn refactor_is_the_row_by_row_factor_bit_for_bit_in_any_storage() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut reused = Factor::<f64, NV>::UNFACTORED;
    for k in 0..200 {
        let p = random_problem(&mut rng, true);
        let (l, d_inv) = factor_row_by_row(&p.h);
        // storage left by the previous factor, or by a refused one half way through
        assert!(reused.refactor(&p.h), "problem {k}");
        assert_eq!(reused, Factor { l, d_inv }, "problem {k}");
        let mut bad = p.h;
        bad[NV - 1][NV - 1] = -1.0;
        assert!(!reused.refactor(&bad));
    }
    // odd sizes (the last row has no partner) and a refused pivot in either row of a pair
    fn odd<const N: usize>(rng: &mut ChaCha8Rng) {
        let r: [[f64; N]; N] =
            core::array::from_fn(|_| core::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let h: [[f64; N]; N] = core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                (0..N).map(|k| r[i][k] * r[j][k]).sum::<f64>() + if i == j { 0.5 } else { 0.0 }
            })
        });
        let (l, d_inv) = factor_row_by_row(&h);
        assert_eq!(Factor::of(&h), Some(Factor { l, d_inv }), "N = {N}");
        for row in 0..N {
            let mut bad = h;
            bad[row][row] = -1.0;
            assert_eq!(Factor::of(&bad), None, "N = {N}, pivot {row}");
        }
    }
    for _ in 0..50 {
        odd::<1>(&mut rng);
        odd::<3>(&mut rng);
        odd::<5>(&mut rng);
        odd::<6>(&mut rng);
    }
}

#[test]
fn factored_entry_gives_the_normalized_entry_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let mut ws_factored = Workspace::<f64, NV, NC>::new();
    for k in 0..300 {
        let mut p = random_problem(&mut rng, k % 3 != 0);
        let (a_hat, inv) = normalized(&mut p, &mut rng);
        let hf = Factor::of(&p.h).expect("positive definite");
        let plain = solve_normalized(&p.h, &p.f, &a_hat, &inv, &p.b, 200, &mut ws);
        let factored = solve_factored(&hf, &p.f, &a_hat, &inv, &p.b, 200, &mut ws_factored);
        assert_eq!(plain, factored, "problem {k}");
        assert_eq!(ws.multipliers(), ws_factored.multipliers());
    }
    let p = random_problem(&mut rng, true);
    let (a_hat, inv) = (p.a, [1.0; NC]);
    let hf = Factor::of(&p.h).unwrap();
    for (f_bad, b_bad) in [(f64::NAN, 0.0), (0.0, f64::INFINITY)] {
        let (mut f, mut b) = (p.f, p.b);
        f[1] += f_bad;
        b[5] += b_bad;
        let res = solve_factored(&hf, &f, &a_hat, &inv, &b, 200, &mut ws_factored);
        assert_eq!(res.status, QpStatus::NonFinite);
    }
}

#[test]
fn normalized_entry_refuses_bad_scales() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut ws = Workspace::<f64, NV, NC>::new();
    let mut p = random_problem(&mut rng, true);
    let (a_hat, inv) = normalized(&mut p, &mut rng);
    // a zero scale at a nonzero row is as wrong as a negative one
    for bad in [f64::NAN, f64::INFINITY, -1.0, 0.0] {
        let mut s = inv;
        s[4] = bad;
        let res = solve_normalized(&p.h, &p.f, &a_hat, &s, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::NonFinite, "scale {bad}");
    }
    let mut a = a_hat;
    a[0][0] = f64::NAN;
    let res = solve_normalized(&p.h, &p.f, &a, &inv, &p.b, 200, &mut ws);
    assert_eq!(res.status, QpStatus::NonFinite);
}

/// `2·NV` box rows `±σᵢ zᵢ ≤ σᵢ rᵢ` (upper, then lower, per variable), normalized.
fn box_rows(
    r: &[f64; NV],
    sigma: &[f64; NV],
) -> ([[f64; NV]; 2 * NV], [f64; 2 * NV], [f64; 2 * NV]) {
    let mut a_hat = [[0.0; NV]; 2 * NV];
    let mut inv = [0.0; 2 * NV];
    let mut b = [0.0; 2 * NV];
    for i in 0..NV {
        for (k, sign) in [(2 * i, 1.0), (2 * i + 1, -1.0)] {
            a_hat[k][i] = sign;
            inv[k] = 1.0 / sigma[i];
            b[k] = sigma[i] * r[i];
        }
    }
    (a_hat, inv, b)
}

/// Largest violation of the box KKT conditions, relative to the gradient's size: the
/// projected gradient vanishes (interior: `gᵢ = 0`; at `lo`: `gᵢ ≥ 0`; at `hi`: `gᵢ ≤ 0`).
fn box_kkt(
    h: &[[f64; NV]; NV],
    f: &[f64; NV],
    lo: &[f64; NV],
    hi: &[f64; NV],
    z: &[f64; NV],
) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..NV {
        assert!(
            z[i] >= lo[i] && z[i] <= hi[i],
            "z[{i}] = {} outside the box",
            z[i]
        );
        let terms: Vec<f64> = (0..NV).map(|j| h[i][j] * z[j]).chain([f[i]]).collect();
        let g: f64 = terms.iter().sum();
        let size = terms.iter().fold(1e-300f64, |m, t| m.max(t.abs()));
        let bad = if z[i] <= lo[i] {
            (-g).max(0.0)
        } else if z[i] >= hi[i] {
            g.max(0.0)
        } else {
            g.abs()
        };
        worst = worst.max(bad / size);
    }
    worst
}

#[test]
fn box_rows_give_their_box() {
    let r = [1.0, 2.0, 0.5, 4.0];
    let sigma = [3.0, 0.25, 1.0, 7.0];
    let (a_hat, inv, b) = box_rows(&r, &sigma);
    let (lo, hi) = box_of_rows(&a_hat, &inv, &b).expect("a box");
    for i in 0..NV {
        assert!((hi[i] - r[i]).abs() <= 1e-15 * r[i] && (lo[i] + r[i]).abs() <= 1e-15 * r[i]);
    }
    // A lone lower bound leaves the variable unbounded above; a general row is no box.
    let (lo, hi) = box_of_rows(&[[0.0, -1.0, 0.0, 0.0]], &[1.0], &[0.0]).unwrap();
    assert_eq!(
        (lo[1], hi[1], lo[0]),
        (0.0, f64::INFINITY, f64::NEG_INFINITY)
    );
    assert!(box_of_rows(&[[1.0, 0.5, 0.0, 0.0]], &[1.0], &[1.0]).is_none());
    assert!(box_of_rows(&[[1.0, 0.0, 0.0, 0.0]], &[1.0], &[f64::NAN]).is_none());
}

#[test]
fn box_solver_agrees_with_the_active_set_solver() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut ws = Workspace::<f64, NV, { 2 * NV }>::new();
    let mut at_bound = 0;
    for _ in 0..300 {
        let p = random_problem(&mut rng, true);
        let r: [f64; NV] = core::array::from_fn(|_| rng.random_range(0.1..3.0));
        let sigma: [f64; NV] = core::array::from_fn(|_| rng.random_range(0.5..2.0));
        let (a_hat, inv, b) = box_rows(&r, &sigma);
        let (lo, hi) = box_of_rows(&a_hat, &inv, &b).unwrap();
        let cd = solve_box(&p.h, &p.f, &lo, &hi, &[0.0; NV], 100_000);
        assert_eq!(cd.status, QpStatus::Optimal);
        assert!(box_kkt(&p.h, &p.f, &lo, &hi, &cd.z) < 1e-9);
        assert!(box_stationary(&p.h, &p.f, &lo, &hi, &cd.z, 1e-9));
        // A start off the optimum is not stationary (the check can fail).
        let off: [f64; NV] = core::array::from_fn(|i| 0.5 * (lo[i] + hi[i]));
        if box_kkt(&p.h, &p.f, &lo, &hi, &off) > 1e-3 {
            assert!(!box_stationary(&p.h, &p.f, &lo, &hi, &off, 1e-6));
        }
        ws.clear();
        let das = solve_normalized(&p.h, &p.f, &a_hat, &inv, &b, 200, &mut ws);
        assert_eq!(das.status, QpStatus::Optimal);
        for i in 0..NV {
            assert!(
                (cd.z[i] - das.z[i]).abs() <= 1e-7 * (1.0 + das.z[i].abs()),
                "{:?} vs {:?}",
                cd.z,
                das.z
            );
            at_bound += usize::from(cd.z[i] == lo[i] || cd.z[i] == hi[i]);
        }
    }
    assert!(at_bound > 100, "only {at_bound} variables at a bound");
}

#[test]
fn box_solver_never_fails_on_huge_finite_data() {
    // With |f| ≫ |H|·r the optimum is the vertex −sign(f)·r; the box solver finds it at every
    // scale up to where H·z itself would overflow.
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    for exp in [8, 12, 16, 20, 50, 100, 200, 300] {
        let p = random_problem(&mut rng, true);
        let scale = 10f64.powi(exp);
        let f: [f64; NV] = core::array::from_fn(|i| p.f[i] * scale);
        let r = [1.0, 0.5, 2.0, 1.5];
        let (a_hat, inv, b) = box_rows(&r, &[1.0; NV]);
        let (lo, hi) = box_of_rows(&a_hat, &inv, &b).unwrap();
        let cd = solve_box(&p.h, &f, &lo, &hi, &[0.0; NV], 1000);
        assert_eq!(cd.status, QpStatus::Optimal, "1e{exp}");
        assert!(box_kkt(&p.h, &f, &lo, &hi, &cd.z) < 1e-9, "1e{exp}");
        if exp >= 16 {
            for i in 0..NV {
                assert_eq!(cd.z[i], -f[i].signum() * r[i], "1e{exp}");
            }
        }
    }
}

#[test]
fn box_solver_reports_bad_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let p = random_problem(&mut rng, true);
    let (lo, hi) = ([-1.0; NV], [1.0; NV]);
    let mut f = p.f;
    f[1] = f64::NAN;
    assert_eq!(
        solve_box(&p.h, &f, &lo, &hi, &[0.0; NV], 10).status,
        QpStatus::NonFinite
    );
    let mut h = p.h;
    h[2][2] = 0.0;
    assert_eq!(
        solve_box(&h, &p.f, &lo, &hi, &[0.0; NV], 10).status,
        QpStatus::NotConvex
    );
    let mut bad_lo = lo;
    bad_lo[0] = 2.0;
    assert_eq!(
        solve_box(&p.h, &p.f, &bad_lo, &hi, &[0.0; NV], 10).status,
        QpStatus::Infeasible
    );
    // A bounded sweep count ends with a box-feasible iterate.
    let res = solve_box(&p.h, &p.f, &lo, &[f64::INFINITY; NV], &[0.0; NV], 1);
    assert!(matches!(
        res.status,
        QpStatus::IterationLimit | QpStatus::Optimal
    ));
    assert!(res.z.iter().all(|z| *z >= -1.0));
}

/// Paired rows: six heads of three entries, each the upper row of a constraint
/// (`[h, t]`) and, negated, its lower row (`[−h, t′]`), as a controller's output bounds
/// with a slack column are; the last two rows (`[0, t]`) have no head.
fn paired_rows_problem(rng: &mut ChaCha8Rng) -> ([[f64; 3]; 5], [[f64; 1]; NC]) {
    let mut heads = [[0.0; 3]; 5];
    for head in heads.iter_mut() {
        for e in head.iter_mut() {
            *e = rng.random_range(-1.0..1.0);
        }
    }
    let tails: [[f64; 1]; NC] = core::array::from_fn(|_| [rng.random_range(-1.0..0.0)]);
    (heads, tails)
}

#[test]
fn paired_rows_are_the_dense_rows() {
    use synth_runtime::qp::{PairedRows, Rows};
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut ws_paired = Workspace::<f64, NV, NC>::new();
    let mut ws_dense = Workspace::<f64, NV, NC>::new();
    let mut active = 0;
    let mut zero_row_infeasible = 0;
    for k in 0..300 {
        let (mut heads, mut tails) = paired_rows_problem(&mut rng);
        // every third problem: rows 2 and 3 zero, listed as such, their bounds sometimes
        // violated (which only the zero-row check can see)
        let zero_rows: &[usize] = if k % 3 == 0 { &[3, 2] } else { &[] };
        for &i in zero_rows {
            heads[i / 2] = [0.0; 3];
            tails[i] = [0.0];
        }
        let rows = PairedRows {
            heads: &heads,
            tails: &tails,
            zero_rows,
            block_norms: &[],
        };
        let mut p = random_problem(&mut rng, k % 4 != 0);
        for &i in zero_rows {
            p.b[i] = rng.random_range(-0.5..1.0);
        }
        for i in 0..NC {
            let (sign, head) = match heads.get(i / 2) {
                Some(h) => (if i.is_multiple_of(2) { 1.0 } else { -1.0 }, *h),
                None => (0.0, [0.0; 3]),
            };
            let expected = [sign * head[0], sign * head[1], sign * head[2], tails[i][0]];
            assert_eq!(Rows::<f64, NV, NC>::row(&rows, i), expected, "row {i}");
            p.a[i] = expected;
        }
        assert_eq!(
            Rows::<f64, NV, NC>::row(&rows, NC),
            [0.0; NV],
            "a row past the end"
        );
        // the product against the dense one, to rounding
        let y: [f64; NV] = core::array::from_fn(|_| rng.random_range(-10.0..10.0));
        // (into buffers holding garbage: every entry must be written)
        let mut dense = [f64::NAN; NC];
        Rows::<f64, NV, NC>::slacks(&p.a, &p.b, &y, &mut dense);
        let mut paired = [f64::NAN; NC];
        rows.slacks(&p.b, &y, &mut paired);
        for i in 0..NC {
            let by_hand: f64 = p.b[i] + (0..NV).map(|j| p.a[i][j] * y[j]).sum::<f64>();
            assert!(
                (dense[i] - by_hand).abs() <= 1e-13 * (1.0 + by_hand.abs()),
                "row {i}"
            );
            assert!(
                (dense[i] - paired[i]).abs() <= 1e-13 * (1.0 + dense[i].abs()),
                "row {i}"
            );
        }
        // the same QP through either form (the dense one finds its zero rows from their
        // zero scales): both KKT points of it, or both infeasible
        let mut inv = [1.0; NC];
        for &i in zero_rows {
            inv[i] = 0.0;
        }
        let hf = Factor::of(&p.h).expect("positive definite");
        let a = solve_factored(&hf, &p.f, &rows, &inv, &p.b, 200, &mut ws_paired);
        let d = solve_factored(&hf, &p.f, &p.a, &inv, &p.b, 200, &mut ws_dense);
        assert_eq!(a.status, d.status, "problem {k}");
        if zero_rows.iter().any(|&i| p.b[i] < -PRIMAL_TOL) {
            assert_eq!(a.status, QpStatus::Infeasible, "problem {k}");
            zero_row_infeasible += 1;
        }
        if a.status == QpStatus::Optimal {
            assert!(
                kkt_residual(&p, &a.z, &ws_paired.multipliers()) < 1e-8,
                "problem {k}"
            );
            for j in 0..NV {
                assert!(
                    (a.z[j] - d.z[j]).abs() < 1e-8,
                    "problem {k}: {:?} vs {:?}",
                    a.z,
                    d.z
                );
            }
            active += ws_paired.active().iter().filter(|&&x| x).count();
        }
    }
    assert!(
        active > 100,
        "the problems exercise the working set ({active} active rows)"
    );
    assert!(
        zero_row_infeasible > 10,
        "a violated zero row was seen {zero_row_infeasible} times only"
    );
}

/// The screen's block norms as the emitter writes them (`lower::slack_screen::block_norms`,
/// restated): for each full block of four pairs, the largest 1-norm of its heads and of its
/// eight rows' tails.
fn block_norms<const NH: usize, const NT: usize>(
    heads: &[[f64; NH]],
    tails: &[[f64; NT]],
) -> Vec<[f64; 2]> {
    let norm = |row: &[f64]| row.iter().map(|x| x.abs()).sum::<f64>();
    (0..heads.len().min(tails.len() / 2) / 4)
        .map(|b| {
            let h = heads[4 * b..4 * b + 4]
                .iter()
                .map(|r| norm(r))
                .fold(0.0, f64::max);
            let t = tails[8 * b..8 * b + 8]
                .iter()
                .map(|r| norm(r))
                .fold(0.0, f64::max);
            [h, t]
        })
        .collect()
}

/// The screen of `PairedRows`' slacks skips only blocks whose every slack is positive (each
/// entry is the unscreened slack bit for bit, or `+∞` where that slack is ≥ 0), it does skip
/// blocks, and the solver's answers, multipliers and iteration counts are those without it,
/// bit for bit.
#[test]
fn screened_slacks_skip_only_slack_blocks_and_change_no_answer() {
    use synth_runtime::qp::{PairedRows, Rows};
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut ws_plain, mut ws_screened) = (
        Workspace::<f64, NV, NC>::new(),
        Workspace::<f64, NV, NC>::new(),
    );
    let (mut skipped, mut computed, mut optimal) = (0, 0, 0);
    for k in 0..400 {
        let (heads, tails) = paired_rows_problem(&mut rng);
        let norms = block_norms(&heads, &tails);
        let plain = PairedRows {
            heads: &heads,
            tails: &tails,
            zero_rows: &[],
            block_norms: &[],
        };
        let screened = PairedRows {
            block_norms: &norms,
            ..plain
        };
        // bounds from tight (blocks that must be computed) to loose (blocks to skip)
        let (lo, spread) = [(-0.1, 0.3), (-0.1, 3.0), (0.2, 30.0)][k % 3];
        let base: [f64; NC] = core::array::from_fn(|_| rng.random_range(lo..1.0) * spread);
        let y: [f64; NV] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let (mut all, mut some) = ([f64::NAN; NC], [f64::NAN; NC]);
        plain.slacks(&base, &y, &mut all);
        screened.slacks(&base, &y, &mut some);
        for i in 0..NC {
            if some[i] == f64::INFINITY {
                assert!(all[i] >= 0.0, "row {i} skipped with slack {}", all[i]);
                skipped += 1;
            } else {
                assert_eq!(some[i].to_bits(), all[i].to_bits(), "row {i}");
                computed += 1;
            }
        }
        // the same QPs through both
        let mut p = random_problem(&mut rng, k % 4 != 0);
        for i in 0..NC {
            p.b[i] *= spread;
        }
        let inv = [1.0; NC];
        let hf = Factor::of(&p.h).expect("positive definite");
        let a = solve_factored(&hf, &p.f, &plain, &inv, &p.b, 200, &mut ws_plain);
        let b = solve_factored(&hf, &p.f, &screened, &inv, &p.b, 200, &mut ws_screened);
        assert_eq!(a, b, "problem {k}");
        assert_eq!(
            ws_plain.multipliers(),
            ws_screened.multipliers(),
            "problem {k}"
        );
        optimal += usize::from(a.status == QpStatus::Optimal);
    }
    // at the screen's edge: `y` aligned with the block's largest head and its tails, so that
    // one row's slack is `b − limit` exactly (`limit = hₙ‖y_head‖∞ + tₙ‖y_tail‖∞`); a bound a
    // little below the limit must be computed (that row violates), a little above skipped
    let mut edge_skips = 0;
    for k in 0..100 {
        let (heads, mut tails) = paired_rows_problem(&mut rng);
        for t in tails.iter_mut().take(8) {
            *t = [-0.5];
        }
        let norms = block_norms(&heads, &tails);
        let plain = PairedRows {
            heads: &heads,
            tails: &tails,
            zero_rows: &[],
            block_norms: &[],
        };
        let screened = PairedRows {
            block_norms: &norms,
            ..plain
        };
        let widest = (0..4)
            .max_by(|&a, &b| {
                let n = |p: usize| heads[p].iter().map(|x| x.abs()).sum::<f64>();
                n(a).total_cmp(&n(b))
            })
            .unwrap();
        let mut y = [0.0; NV];
        for c in 0..3 {
            y[c] = -heads[widest][c].signum();
        }
        y[3] = 1.0;
        let limit = norms[0][0] + norms[0][1];
        let factor = if k % 2 == 0 { 0.999 } else { 1.001 };
        let base = [factor * limit; NC];
        let (mut all, mut some) = ([f64::NAN; NC], [f64::NAN; NC]);
        plain.slacks(&base, &y, &mut all);
        screened.slacks(&base, &y, &mut some);
        assert_eq!(all[2 * widest] < 0.0, factor < 1.0, "{:?}", &all[..8]);
        for i in 0..NC {
            if some[i] == f64::INFINITY {
                assert!(
                    all[i] >= 0.0,
                    "edge case {k}: row {i} skipped with slack {}",
                    all[i]
                );
                edge_skips += 1;
            } else {
                assert_eq!(some[i].to_bits(), all[i].to_bits(), "row {i}");
            }
        }
    }
    assert_eq!(
        edge_skips,
        50 * 8,
        "the blocks just above the limit are skipped"
    );
    assert!(
        skipped > 500 && computed > 500,
        "skipped {skipped}, computed {computed}"
    );
    assert!(optimal > 100, "{optimal} optimal solves");
}

/// A constant `H` and constant rows solved again and again, warm-started: keeping the
/// working set's factor (`solve_factored_again`) gives every answer, multiplier and working
/// set bit for bit as rebuilding it (`solve_factored`) — and after `clear` too.
#[test]
fn keeping_the_working_set_factor_changes_no_bit() {
    use synth_runtime::qp::solve_factored_again;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let base = random_problem(&mut rng, true);
    let (a_hat, inv) = normalized(&mut Problem { ..base }, &mut rng);
    let hf = Factor::of(&base.h).expect("positive definite");
    let mut rebuilt = Workspace::<f64, NV, NC>::new();
    let mut kept = Workspace::<f64, NV, NC>::new();
    let mut warm = 0;
    for k in 0..400 {
        let f: [f64; NV] = core::array::from_fn(|_| rng.random_range(-20.0..20.0));
        let b: [f64; NC] = core::array::from_fn(|_| rng.random_range(-0.2..1.0));
        if k % 97 == 0 {
            rebuilt.clear();
            kept.clear();
        }
        let before = kept.active().iter().filter(|&&a| a).count();
        let r = solve_factored(&hf, &f, &a_hat, &inv, &b, 200, &mut rebuilt);
        let q = solve_factored_again(&hf, &f, &a_hat, &inv, &b, 200, &mut kept);
        assert_eq!(r, q, "solve {k}");
        assert_eq!(rebuilt.multipliers(), kept.multipliers(), "solve {k}");
        assert_eq!(rebuilt.active(), kept.active(), "solve {k}");
        warm += usize::from(before > 0);
    }
    assert!(warm > 100, "the working set was kept in {warm} solves only");
}

/// A product by columns over the leading rows is the naive sum in column order, entry by
/// entry and bit for bit (the same operations in the same order as a row times `v`), and
/// leaves the other entries alone.
#[test]
fn columns_times_is_the_row_sum_in_column_order_over_the_leading_rows() {
    use synth_runtime::qp::add_columns_times;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    const N: usize = 9;
    const M: usize = 5;
    const R: usize = 7;
    for _ in 0..50 {
        let columns: [[f64; M]; N] =
            core::array::from_fn(|_| core::array::from_fn(|_| rng.random_range(-1e3..1e3)));
        let v: [f64; N] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let start: [f64; R] = core::array::from_fn(|_| rng.random_range(-10.0..10.0));
        let mut out = start;
        add_columns_times(&columns, &v, &mut out);
        for i in 0..R {
            let mut expected = start[i];
            if i < M {
                for c in 0..N {
                    expected += columns[c][i] * v[c];
                }
            }
            assert_eq!(out[i].to_bits(), expected.to_bits(), "entry {i}");
        }
    }
    // more rows than `out` holds: nothing is added
    let mut out = [1.0; 2];
    add_columns_times(&[[1.0; 3]; 2], &[1.0; 2], &mut out);
    assert_eq!(out, [1.0; 2]);
}

/// A strictly convex QP with a known optimum, badly scaled in the manner of the
/// Maros–Mészáros QPCBOEI2 (issue #28 item 11): rows whose scales span 1e-4..1e4, variables
/// whose scales span two decades, and `NA` active rows with multipliers (of the normalized
/// rows) up to 1e8. Built from the KKT conditions: `z*`, the active rows and `λ* > 0` are
/// drawn, then `f = −Hz* − Aᵀλ*`, `b = A z*` on the active rows and `A z* + slack` off them.
/// `(H, f, A, b, z*)` of a badly scaled QP.
type ScaledQp<const N: usize, const M: usize> =
    ([[f64; N]; N], [f64; N], [[f64; N]; M], [f64; M], [f64; N]);

fn badly_scaled<const N: usize, const M: usize>(
    rng: &mut ChaCha8Rng,
    active: usize,
) -> ScaledQp<N, M> {
    scaled::<N, M>(rng, active, 4.0, 8.0)
}

/// [`badly_scaled`] with row scales over `±row_decades` decades and multipliers of the
/// normalized rows over `0..lam_decades` decades.
fn scaled<const N: usize, const M: usize>(
    rng: &mut ChaCha8Rng,
    active: usize,
    row_decades: f64,
    lam_decades: f64,
) -> ScaledQp<N, M> {
    let col: [f64; N] = core::array::from_fn(|_| 10f64.powf(rng.random_range(-1.0..1.0)));
    let mut r = [[0.0; N]; N];
    for row in r.iter_mut() {
        for e in row.iter_mut() {
            *e = rng.random_range(-1.0..1.0);
        }
    }
    let mut h = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            let s: f64 = (0..N).map(|k| r[i][k] * r[j][k]).sum();
            h[i][j] = col[i] * col[j] * (s + if i == j { 0.5 } else { 0.0 });
        }
    }
    let mut a = [[0.0; N]; M];
    let mut scale = [0.0; M];
    for i in 0..M {
        scale[i] = 10f64.powf(rng.random_range(-row_decades..row_decades));
        for k in 0..N {
            a[i][k] = scale[i] * rng.random_range(-1.0..1.0) / col[k];
        }
    }
    let z: [f64; N] = core::array::from_fn(|k| rng.random_range(-1.0..1.0) / col[k]);
    let mut b = [0.0; M];
    let mut f = [0.0; N];
    for i in 0..N {
        f[i] = -(0..N).map(|j| h[i][j] * z[j]).sum::<f64>();
    }
    for i in 0..M {
        let norm = a[i].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let az: f64 = (0..N).map(|k| a[i][k] * z[k]).sum();
        if i < active {
            // multiplier of the normalized row, 1..1e8; of the row itself, that over its norm
            let lam = 10f64.powf(rng.random_range(0.0..lam_decades)) / norm;
            for k in 0..N {
                f[k] -= a[i][k] * lam;
            }
            b[i] = az;
        } else {
            b[i] = az + norm * rng.random_range(0.01..1.0);
        }
    }
    (h, f, a, b, z)
}

#[test]
fn badly_scaled_problems_are_optimal_only_when_every_row_holds() {
    const N: usize = 30;
    const M: usize = 80;
    let mut rng = ChaCha8Rng::seed_from_u64(28);
    let mut ws = Workspace::<f64, N, M>::new();
    let (mut optimal, mut worst_row, mut worst_z) = (0, 0.0f64, 0.0f64);
    for trial in 0..200 {
        let (h, f, a, b, z_star) = badly_scaled::<N, M>(&mut rng, 24);
        ws.clear();
        let res = solve(&h, &f, &a, &b, 500, &mut ws);
        if res.status != QpStatus::Optimal {
            continue;
        }
        optimal += 1;
        for i in 0..M {
            let norm = a[i].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let viol = ((0..N).map(|k| a[i][k] * res.z[k]).sum::<f64>() - b[i]) / norm;
            worst_row = worst_row.max(viol);
            assert!(
                viol <= PRIMAL_TOL,
                "trial {trial}: Optimal but row {i} (active {}) violated by {viol:e}",
                ws.active()[i]
            );
        }
        for k in 0..N {
            let e = (res.z[k] - z_star[k]).abs() / (1.0 + z_star[k].abs());
            worst_z = worst_z.max(e);
        }
    }
    eprintln!("{optimal} optimal, worst row {worst_row:e}, worst z {worst_z:e}");
    assert!(worst_z < 1e-6, "z off by {worst_z:e}");
    assert!(optimal >= 150, "{optimal} of 200 optimal");
}

/// The largest violation of a normalized row `âᵢ·z − b̂ᵢ` at `z`, computed in `f64` from the
/// data the solver was given (of type `T`), and the same less what the solver's own
/// evaluation of the slack in `T` may round away (`N + 1` roundings of `ε_T` of the
/// largest term, `|b̂ᵢ|` or `|âᵢⱼ zⱼ|`, each).
fn worst_row<T: Real, const N: usize, const M: usize>(
    a: &[[T; N]; M],
    b: &[T; M],
    z: &[T; N],
    eps: f64,
) -> (f64, f64) {
    let (mut worst, mut beyond_rounding) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for i in 0..M {
        let norm = a[i].iter().fold(0.0f64, |m, x| m.max(x.to_f64().abs()));
        let terms: Vec<f64> = (0..N)
            .map(|k| a[i][k].to_f64() * z[k].to_f64() / norm)
            .collect();
        let bi = b[i].to_f64() / norm;
        let viol = terms.iter().sum::<f64>() - bi;
        let size = terms.iter().fold(bi.abs(), |m, t| m.max(t.abs()));
        worst = worst.max(viol);
        beyond_rounding = beyond_rounding.max(viol - (N + 1) as f64 * eps * size);
    }
    (worst, beyond_rounding)
}

/// What cold solves in `T` of `trials` QPs of [`scaled`] gave.
struct Outcomes {
    /// `Optimal` answers.
    optimal: usize,
    /// `IterationLimit` before the iteration bound: the iterations ended, but the refinement
    /// of the working-set solve left a row violated.
    refinement_failed: usize,
    /// The largest row violation of an `Optimal` answer beyond the solver's own rounding.
    worst_optimal: f64,
    /// The smallest worst-row violation of a refinement failure.
    least_failed: f64,
}

fn refinement_outcomes<T: Real, const N: usize, const M: usize>(
    trials: usize,
    active: usize,
    row_decades: f64,
    lam_decades: f64,
    eps: f64,
) -> Outcomes {
    const MAX_ITER: u32 = 500;
    let mut rng = ChaCha8Rng::seed_from_u64(28);
    let mut ws = Workspace::<T, N, M>::new();
    let mut out = Outcomes {
        optimal: 0,
        refinement_failed: 0,
        worst_optimal: f64::NEG_INFINITY,
        least_failed: f64::INFINITY,
    };
    for _ in 0..trials {
        let (h, f, a, b, _) = scaled::<N, M>(&mut rng, active, row_decades, lam_decades);
        let h = h.map(|r| r.map(T::from_f64));
        let f = f.map(T::from_f64);
        let a = a.map(|r| r.map(T::from_f64));
        let b = b.map(T::from_f64);
        ws.clear();
        let res = solve(&h, &f, &a, &b, MAX_ITER, &mut ws);
        let (worst, beyond_rounding) = worst_row(&a, &b, &res.z, eps);
        match res.status {
            QpStatus::Optimal => {
                out.optimal += 1;
                out.worst_optimal = out.worst_optimal.max(beyond_rounding);
            }
            QpStatus::IterationLimit if res.iterations < MAX_ITER => {
                out.refinement_failed += 1;
                out.least_failed = out.least_failed.min(worst);
            }
            _ => {}
        }
    }
    out
}

/// Multipliers so large that two steps of refinement cannot bring the working rows within
/// `PRIMAL_TOL` (12 decades in `f64`, 4 in `f32`): such a solve ends `IterationLimit` before
/// the iteration bound — never `Optimal` — and its answer does violate a row, by more than
/// `PRIMAL_TOL`, recomputed here in `f64`; every `Optimal` answer holds every row. Fails if
/// a refinement that leaves a row violated is reported `Optimal` (each of the 108 `f64` and
/// 68 `f32` failures here would be, and would break the row check).
#[test]
fn failed_refinement_is_never_optimal() {
    fn check<T: Real, const N: usize, const M: usize>(
        what: &str,
        active: usize,
        lam_decades: f64,
        row_decades: f64,
        eps: f64,
    ) {
        let tol = T::PRIMAL_TOL.to_f64();
        let o = refinement_outcomes::<T, N, M>(200, active, row_decades, lam_decades, eps);
        eprintln!(
            "{what}: {} Optimal (worst row beyond rounding {:e}), {} refinement failures \
             (least worst row {:e})",
            o.optimal, o.worst_optimal, o.refinement_failed, o.least_failed
        );
        assert!(
            o.refinement_failed >= 20,
            "{what}: {} refinement failures",
            o.refinement_failed
        );
        assert!(o.optimal >= 50, "{what}: {} Optimal", o.optimal);
        assert!(
            o.worst_optimal <= tol,
            "{what}: an Optimal answer violates a row by {:e}",
            o.worst_optimal
        );
        assert!(
            o.least_failed > tol,
            "{what}: a refinement failure whose rows all hold to {:e}",
            o.least_failed
        );
    }
    check::<f64, 30, 80>("f64", 24, 12.0, 4.0, f64::EPSILON);
    check::<f32, 8, 20>("f32", 6, 4.0, 1.0, f64::from(f32::EPSILON));
}
