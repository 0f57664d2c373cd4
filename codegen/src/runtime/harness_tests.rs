//! Unit tests of the run-time templates through the harness design (see `harness.rs`).

use super::shared::{self, N_CON, N_VAR, U_MAX};
use super::{Status, mpc, tsfo_mpc};
use synth_runtime::QpData;

fn input(x: f64, u_prev: f64) -> shared::Input {
    shared::Input {
        x: [x],
        u_prev,
        preview: [0.3, -0.2],
    }
}

fn cost(h: &[[f64; N_VAR]; N_VAR], f: &[f64; N_VAR], z: &[f64; N_VAR]) -> f64 {
    let mut c = 0.0;
    for i in 0..N_VAR {
        c += f[i] * z[i];
        for j in 0..N_VAR {
            c += 0.5 * z[i] * h[i][j] * z[j];
        }
    }
    c
}

fn feasible(rows: &[usize], a: &[[f64; N_VAR]; N_CON], b: &[f64; N_CON], z: &[f64; N_VAR]) -> bool {
    rows.iter()
        .all(|&i| a[i][0] * z[0] + a[i][1] * z[1] <= b[i] + 1e-9)
}

/// The least cost over a 0.002 grid of the box `[−1, 1]²` restricted to `rows`; `None`
/// when no grid point is feasible.
fn grid_minimum(data: &shared::QpData, rows: &[usize]) -> Option<f64> {
    let QpData { h, f, a, b } = data;
    let mut best: Option<f64> = None;
    for i in 0..=1000 {
        for j in 0..=1000 {
            let z = [-1.0 + 0.002 * i as f64, -1.0 + 0.002 * j as f64];
            if feasible(rows, a, b, &z) {
                let c = cost(h, f, &z);
                best = Some(best.map_or(c, |m: f64| m.min(c)));
            }
        }
    }
    best
}

/// `z` is feasible for `rows` and no grid point beats it by more than the grid's resolution.
fn assert_grid_optimal(data: &shared::QpData, rows: &[usize], z: &[f64; N_VAR]) {
    let QpData { h, f, a, b } = data;
    assert!(feasible(rows, a, b, z), "{z:?} infeasible");
    let best = grid_minimum(data, rows).expect("a feasible grid point");
    let c = cost(h, f, z);
    assert!(c <= best + 1e-9, "cost {c} above the grid minimum {best}");
    assert!(
        c >= best - 1e-2,
        "cost {c} far below the grid minimum {best}"
    );
}

const ALL: [usize; N_CON] = [0, 1, 2, 3, 4, 5, 6, 7];

#[test]
fn bounds_are_b_const_plus_bx_x_plus_bw_w() {
    let inp = input(0.25, 0.0);
    let QpData { b, .. } = mpc::qp_data(&inp);
    // the bounds of a step (from the tables here) and both ways of the free response
    let mut by_recursion = shared::B_CONST;
    shared::free_response_by_recursion(&inp, &mut by_recursion);
    let mut by_table = shared::B_CONST;
    shared::free_response_by_table(&inp, &mut by_table);
    for (way, b) in [
        ("step", b),
        ("recursion", by_recursion),
        ("table", by_table),
    ] {
        for i in 0..N_CON {
            let expect = shared::B_CONST[i]
                + shared::BX[i][0] * 0.25
                + shared::BW[i][0] * 0.3
                + shared::BW[i][1] * -0.2;
            assert!(
                (b[i] - expect).abs() <= 1e-15,
                "{way}, row {i}: {} vs {expect}",
                b[i]
            );
        }
    }
}

#[test]
fn the_paired_rows_are_a_hat() {
    use synth_runtime::qp::Rows;
    for i in 0..N_CON {
        assert_eq!(
            Rows::<f64, N_VAR, N_CON>::row(&shared::ROWS, i),
            shared::A_HAT[i],
            "row {i}"
        );
    }
}

#[test]
fn a_feasible_step_is_the_qp_optimum() {
    let mut c = mpc::Controller::new();
    for x in [-0.3, -0.1, 0.0, 0.05, 0.2] {
        let inp = input(x, 0.4);
        let out = c.step(&inp);
        assert_eq!(out.status, Status::Optimal, "x = {x}");
        assert_grid_optimal(&mpc::qp_data(&inp), &ALL, &out.moves);
        assert_eq!(out.u, out.moves[0]);
        assert_eq!(out.weights, mpc::NOMINAL_WEIGHTS);
    }
}

#[test]
fn an_infeasible_step_returns_the_input_box_optimum() {
    let mut c = mpc::Controller::new();
    let inp = input(3.0, 0.0);
    let data = mpc::qp_data(&inp);
    assert_eq!(
        grid_minimum(&data, &ALL),
        None,
        "the full QP must be infeasible"
    );
    let out = c.step(&inp);
    assert_eq!(out.status, Status::Infeasible);
    assert_grid_optimal(&data, &shared::FALLBACK_ROWS, &out.moves);
    // The next, benign step recovers.
    assert_eq!(c.step(&input(0.0, out.u)).status, Status::Optimal);
}

#[test]
fn huge_finite_states_saturate_instead_of_going_passive() {
    // The optimum under the input bounds is the saturated vertex (the gradient is dominated
    // by FX·x = [4x, x]). The active-set solve of that QP loses accuracy as |f|·ε grows and,
    // from ~1e15 on, fails on rounding; the box solver then still finds the vertex exactly.
    for x in [1e12, 1e16, 1e20, 1e100, 1e300] {
        let tol = if x < 1e15 { 1e-3 } else { 0.0 };
        for sign in [1.0, -1.0] {
            let check = |out: shared::Output| {
                assert_eq!(out.status, Status::Infeasible, "x = {}", sign * x);
                for u in out.moves {
                    assert!(
                        (u + sign * U_MAX).abs() <= tol,
                        "x = {}: {:?}",
                        sign * x,
                        out.moves
                    );
                }
            };
            check(mpc::Controller::new().step(&input(sign * x, 0.0)));
            check(
                tsfo_mpc::Controller::new()
                    .step_with_weights(&input(sign * x, 0.0), &tsfo_mpc::NOMINAL_WEIGHTS),
            );
        }
    }
    // Past f64's range the data itself overflows: flagged, passive.
    let out = mpc::Controller::new().step(&input(f64::MAX, 0.0));
    assert_eq!((out.status, out.u), (Status::InvalidInput, 0.0));
}

#[test]
fn non_finite_input_is_passive() {
    let mut c = mpc::Controller::new();
    let mut t = tsfo_mpc::Controller::new();
    for bad in [
        input(f64::NAN, 0.0),
        input(0.0, f64::INFINITY),
        shared::Input {
            preview: [0.0, f64::NAN],
            ..input(0.0, 0.0)
        },
    ] {
        let out = c.step(&bad);
        assert_eq!(
            (out.status, out.u, out.iterations),
            (Status::InvalidInput, 0.0, 0)
        );
        let out = t.step(&bad);
        assert_eq!((out.status, out.u), (Status::InvalidInput, 0.0));
        assert_eq!(out.weights, tsfo_mpc::NOMINAL_WEIGHTS);
    }
    let out = t.step_with_weights(&input(0.1, 0.0), &[f64::NAN, 1.0]);
    assert_eq!((out.status, out.u), (Status::InvalidInput, 0.0));
    // Weights that make H indefinite.
    let out = t.step_with_weights(&input(0.1, 0.0), &[-5.0, 1.0]);
    assert_eq!((out.status, out.u), (Status::InvalidInput, 0.0));
}

#[test]
fn scheduled_at_the_nominal_weights_is_the_fixed_controller() {
    let mut c = mpc::Controller::new();
    let mut t = tsfo_mpc::Controller::new();
    for x in [-0.4, -0.05, 0.0, 0.1, 0.3, 3.0] {
        let inp = input(x, -0.2);
        let QpData {
            h: hf,
            f: ff,
            b: bf,
            ..
        } = mpc::qp_data(&inp);
        let QpData {
            h: hs,
            f: fs,
            b: bs,
            ..
        } = tsfo_mpc::qp_data(&inp, &tsfo_mpc::NOMINAL_WEIGHTS);
        for i in 0..N_VAR {
            assert!((ff[i] - fs[i]).abs() <= 1e-12);
            for j in 0..N_VAR {
                assert!((hf[i][j] - hs[i][j]).abs() <= 1e-12);
            }
        }
        assert_eq!(bf, bs);
        let a = c.step(&inp);
        let b = t.step_with_weights(&inp, &tsfo_mpc::NOMINAL_WEIGHTS);
        assert_eq!(a.status, b.status, "x = {x}");
        for k in 0..2 {
            assert!((a.moves[k] - b.moves[k]).abs() <= 1e-9, "x = {x}");
        }
    }
}

#[test]
fn fuzzy_layer_is_the_weighted_mean_of_the_table() {
    // Row signal x, column signal u_prev. At a peak pair one rule fires alone.
    let w = tsfo_mpc::schedule(&input(0.0, -1.0));
    assert_eq!(w, [2.0 * 0.5, 1.0]);
    let w = tsfo_mpc::schedule(&input(1.0, 1.0));
    assert_eq!(w, [2.0 * 0.25, 1.0]);
    // Half-way between the row peaks 0 and 1, at the column peak 1: the mean of 0.5 and 0.25.
    let w = tsfo_mpc::schedule(&input(0.5, 1.0));
    assert!((w[0] - 2.0 * 0.375).abs() <= 1e-15, "{w:?}");
    // Outside the domain the signal is clamped to it.
    assert_eq!(
        tsfo_mpc::schedule(&input(7.0, 9.0)),
        tsfo_mpc::schedule(&input(1.0, 1.0))
    );
    // Non-finite input keeps the nominal weights.
    assert_eq!(
        tsfo_mpc::schedule(&input(f64::NAN, 0.0)),
        tsfo_mpc::NOMINAL_WEIGHTS
    );
    // Anywhere, the scheduled weight lies within gain · [min, max] of the table.
    for i in 0..=40 {
        for j in 0..=40 {
            let w = tsfo_mpc::schedule(&input(-2.0 + 0.1 * i as f64, -2.0 + 0.1 * j as f64));
            assert!(
                w[0] >= 2.0 * 0.25 - 1e-15 && w[0] <= 2.0 * 1.0 + 1e-15,
                "{w:?}"
            );
            assert_eq!(w[1], 1.0);
        }
    }
    // `step` uses the schedule.
    let inp = input(0.2, 0.3);
    let out = tsfo_mpc::Controller::new().step(&inp);
    assert_eq!(out.weights, tsfo_mpc::schedule(&inp));
}

#[test]
fn reset_forgets_the_warm_start_without_changing_answers() {
    let mut warm = mpc::Controller::new();
    let inp = input(0.2, 0.0);
    let first = warm.step(&inp);
    let again = warm.step(&inp);
    warm.reset();
    let cold = warm.step(&inp);
    for k in 0..2 {
        assert!((first.moves[k] - again.moves[k]).abs() <= 1e-12);
        assert!((first.moves[k] - cold.moves[k]).abs() <= 1e-12);
    }
    assert!(again.iterations <= first.iterations);
    let _ = mpc::Controller::default();
}

#[test]
fn the_constant_factor_is_the_one_the_solver_computes() {
    assert_eq!(super::qp::Factor::of(&mpc::H), Some(mpc::H_FACTOR));
}

/// The fuzzy layer of §6 written out over every rule (no active-rule pruning).
fn schedule_every_rule(input: &shared::Input) -> [f64; 2] {
    use tsfo_mpc::*;
    let mu = |e: f64, peaks: &[f64], width: f64| -> Vec<f64> {
        let e = e.clamp(peaks[0], peaks[peaks.len() - 1]);
        peaks
            .iter()
            .map(|p| (1.0 - (e - p).abs() / width).max(0.0))
            .collect()
    };
    let e_r = ROW_C[0] * input.x[0] + ROW_D * input.u_prev;
    let e_c = COL_C[0] * input.x[0] + COL_D * input.u_prev;
    let (mu_r, mu_c) = (
        mu(e_r, &ROW_PEAKS, ROW_WIDTH),
        mu(e_c, &COL_PEAKS, COL_WIDTH),
    );
    let mut weights = NOMINAL_WEIGHTS;
    for t in 0..N_TABLES {
        let (mut num, mut den) = (0.0, 0.0);
        for r in 0..ROW_SETS {
            for c in 0..COL_SETS {
                num += mu_r[r] * mu_c[c] * TABLES[t][r][c];
                den += mu_r[r] * mu_c[c];
            }
        }
        weights[TABLE_WEIGHTS[t]] = TABLE_GAINS[t] * num / den;
    }
    weights
}

#[test]
fn the_active_rules_give_the_weights_of_every_rule() {
    for i in 0..=120 {
        for j in 0..=60 {
            // Peaks, midpoints and the clamped ends included.
            let input = input(-1.5 + 0.025 * i as f64, -1.5 + 0.05 * j as f64);
            let (fast, every) = (tsfo_mpc::schedule(&input), schedule_every_rule(&input));
            for k in 0..2 {
                assert!(
                    (fast[k] - every[k]).abs() <= 1e-15 * every[k].abs(),
                    "{input:?}: {fast:?} vs {every:?}"
                );
            }
        }
    }
}

/// The input as one vector `(x, u(k−1), W)`, and back.
const N_INPUT: usize = 1 + 1 + 2;

fn input_of(v: &[f64; N_INPUT]) -> shared::Input {
    shared::Input {
        x: [v[0]],
        u_prev: v[1],
        preview: [v[2], v[3]],
    }
}

/// `(constant, gain)` of every entry of `f` and `b` of `data` (the QP data as a function of
/// the input), found by probing it — it is affine in the input — at zero and at each unit
/// input: `constant = |data(0)|`, `gain = Σ_k |data(e_k) − data(0)|`.
fn probed_entries(
    data: impl Fn(&shared::Input) -> ([f64; N_VAR], [f64; N_CON]),
) -> Vec<lower::input_limit::Affine> {
    let flat = |(f, b): ([f64; N_VAR], [f64; N_CON])| f.into_iter().chain(b).collect::<Vec<f64>>();
    let zero = flat(data(&input_of(&[0.0; N_INPUT])));
    let mut gain = vec![0.0; zero.len()];
    for k in 0..N_INPUT {
        let mut v = [0.0; N_INPUT];
        v[k] = 1.0;
        for (g, (a, z)) in gain
            .iter_mut()
            .zip(flat(data(&input_of(&v))).iter().zip(&zero))
        {
            *g += (a - z).abs();
        }
    }
    zero.iter()
        .zip(gain)
        .map(|(z, gain)| lower::input_limit::Affine {
            constant: z.abs(),
            gain,
        })
        .collect()
}

/// The weights `schedule` can give at most, from the fuzzy tables: `|gain|·max|P|`, or the
/// nominal weight for the weight no table schedules.
fn schedule_weight_bound() -> [f64; 2] {
    let largest = tsfo_mpc::TABLES[0]
        .iter()
        .flatten()
        .fold(0.0f64, |s, p| s.max(p.abs()));
    [
        tsfo_mpc::TABLE_GAINS[0].abs() * largest,
        tsfo_mpc::NOMINAL_WEIGHTS[1].abs(),
    ]
}

#[test]
fn input_limits_are_the_probed_bound_of_f_and_b() {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
    let fixed = probed_entries(|i| {
        let QpData { f, b, .. } = mpc::qp_data(i);
        (f, b)
    });
    let want = lower::input_limit::limit(fixed, f64::MAX);
    assert!(
        close(mpc::INPUT_LIMIT, want),
        "{:e} vs {want:e}",
        mpc::INPUT_LIMIT
    );
    // The scheduled gradient is Σ q_k g_k: its bound is Σ Q_k |g_k|, probed weight by weight.
    let q = schedule_weight_bound();
    let mut entries = probed_entries(|i| {
        let QpData { b, .. } = tsfo_mpc::qp_data(i, &[0.0, 0.0]);
        ([0.0; N_VAR], b)
    });
    for (k, qk) in q.iter().enumerate() {
        let mut w = [0.0; 2];
        w[k] = 1.0;
        let by_weight = probed_entries(|i| {
            let QpData { f, .. } = tsfo_mpc::qp_data(i, &w);
            (f, [0.0; N_CON])
        });
        for (e, p) in entries.iter_mut().zip(by_weight) {
            e.gain += qk * p.gain;
        }
    }
    let want = lower::input_limit::limit(entries, f64::MAX);
    assert!(
        close(tsfo_mpc::INPUT_LIMIT, want),
        "{:e} vs {want:e}",
        tsfo_mpc::INPUT_LIMIT
    );
}

/// Within the limit `f` and `b` are finite however the input's signs line up (at the largest
/// weights `schedule` gives), and the unchecked solve is the checked one bit for bit;
/// `HEADROOM`·1.1 times past the limit, with the signs of the tightest entry, `f` overflows
/// and `step`, which checks there, is passive.
#[test]
fn within_the_input_limit_the_data_is_finite_and_the_unchecked_solve_is_the_checked_one() {
    let finite = |f: &[f64], b: &[f64]| f.iter().chain(b).all(|v| v.is_finite());
    for signs in 0..1u32 << N_INPUT {
        let v: [f64; N_INPUT] =
            core::array::from_fn(|k| if signs >> k & 1 == 1 { -1.0 } else { 1.0 });
        let at = |scale: f64| input_of(&v.map(|s| s * scale));
        for (limit, data) in [
            (mpc::INPUT_LIMIT, mpc::qp_data(&at(mpc::INPUT_LIMIT))),
            (
                tsfo_mpc::INPUT_LIMIT,
                tsfo_mpc::qp_data(&at(tsfo_mpc::INPUT_LIMIT), &schedule_weight_bound()),
            ),
        ] {
            let QpData { h, f, b, .. } = data;
            assert!(finite(&f, &b), "signs {signs:b} at {limit:e}");
            let hf = synth_runtime::qp::Factor::of(&h).unwrap();
            let mut checked = shared::Solver::new();
            let mut trusted = shared::Solver::new();
            let w = tsfo_mpc::NOMINAL_WEIGHTS;
            assert_eq!(
                checked.solve(&h, &hf, false, &f, &b, &w),
                trusted.solve_finite(&h, &hf, false, &f, &b, &w)
            );
        }
    }
    // f[0] = 4x + 0.3u + 0.1w₀ (fixed weights) is the tightest entry: past the headroom it
    // overflows, so the check the limit skips is the one that catches it.
    let past = lower::input_limit::HEADROOM * 1.1;
    let over = input_of(&[1.0, 1.0, 1.0, 0.0].map(|s| s * mpc::INPUT_LIMIT * past));
    let QpData { f, .. } = mpc::qp_data(&over);
    assert!(f[0].is_infinite());
    assert_eq!(
        mpc::Controller::new().step(&over).status,
        Status::InvalidInput
    );
    let over = input_of(&[1.0, 1.0, 1.0, 0.0].map(|s| s * tsfo_mpc::INPUT_LIMIT * past));
    let QpData { f, .. } = tsfo_mpc::qp_data(&over, &schedule_weight_bound());
    assert!(f[0].is_infinite());
}
