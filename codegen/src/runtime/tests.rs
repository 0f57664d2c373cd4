//! Unit tests of the solver source (`runtime/qp.rs`) as ordinary Rust: every solution is
//! certified by a vanishing KKT residual.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::qp_runtime::{QpStatus, Workspace, solve, solve_normalized};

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

/// Largest KKT residual: stationarity, primal feasibility, dual sign, complementarity.
fn kkt_residual(p: &Problem, z: &[f64; NV], lam: &[f64; NC]) -> f64 {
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
    let mut ws = Workspace::<NV, NC>::new();
    let mut active_total = 0;
    for _ in 0..500 {
        let p = random_problem(&mut rng, true);
        ws.clear();
        let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        let r = kkt_residual(&p, &res.z, ws.multipliers());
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
    let mut ws = Workspace::<NV, NC>::new();
    let (mut n_inf, mut n_opt) = (0, 0);
    for _ in 0..300 {
        let p = random_problem(&mut rng, false);
        ws.clear();
        let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
        match res.status {
            QpStatus::Optimal => {
                n_opt += 1;
                assert!(kkt_residual(&p, &res.z, ws.multipliers()) < 1e-8);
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
    let mut ws = Workspace::<NV, NC>::new();
    let res = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws);
    assert_eq!(res.status, QpStatus::Infeasible);
}

#[test]
fn duplicate_rows_and_zero_rows_are_handled() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut ws = Workspace::<NV, NC>::new();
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
        assert!(kkt_residual(&p, &res.z, ws.multipliers()) < 1e-8);
    }
}

#[test]
fn warm_start_reproduces_the_solution_faster() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut cold = Workspace::<NV, NC>::new();
    let mut warm = Workspace::<NV, NC>::new();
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
    let mut ws = Workspace::<NV, NC>::new();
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
    let mut ws = Workspace::<NV, NC>::new();
    let mut ws_plain = Workspace::<NV, NC>::new();
    for _ in 0..300 {
        let mut p = random_problem(&mut rng, true);
        let (a_hat, inv) = normalized(&mut p, &mut rng);
        let res = solve_normalized(&p.h, &p.f, &a_hat, &inv, &p.b, 200, &mut ws);
        assert_eq!(res.status, QpStatus::Optimal);
        let r = kkt_residual(&p, &res.z, ws.multipliers());
        assert!(r < 1e-7, "KKT residual {r}");
        let plain = solve(&p.h, &p.f, &p.a, &p.b, 200, &mut ws_plain);
        let dz = (0..NV)
            .map(|k| (res.z[k] - plain.z[k]).abs())
            .fold(0.0, f64::max);
        assert!(dz < 1e-9, "solve and solve_normalized differ by {dz}");
    }
}

#[test]
fn normalized_entry_refuses_bad_scales() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut ws = Workspace::<NV, NC>::new();
    let mut p = random_problem(&mut rng, true);
    let (a_hat, inv) = normalized(&mut p, &mut rng);
    for bad in [f64::NAN, f64::INFINITY, -1.0] {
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
