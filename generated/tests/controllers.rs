//! Behaviour of the generated controllers, checked without the solver that produced them:
//! LQR against its closed form, MPC answers for feasibility and optimality (no feasible
//! perturbation lowers the cost), the fuzzy layer against the rule tables at the peaks and
//! cell centres, and the failure behaviour of synth/MATH.md.

use generated::{vehicle, vehicle_zoh};

/// A small deterministic generator (the crate has no dependencies, not even in tests).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

fn cost<const NV: usize>(h: &[[f64; NV]; NV], f: &[f64; NV], z: &[f64; NV]) -> f64 {
    let mut j = 0.0;
    for i in 0..NV {
        j += f[i] * z[i];
        for k in 0..NV {
            j += 0.5 * z[i] * h[i][k] * z[k];
        }
    }
    j
}

fn feasible<const NV: usize, const NC: usize>(
    a: &[[f64; NV]; NC],
    b: &[f64; NC],
    z: &[f64; NV],
    tol: f64,
) -> bool {
    (0..NC).all(|i| (0..NV).map(|k| a[i][k] * z[k]).sum::<f64>() <= b[i] + tol)
}

/// A QP's `H, f, A, b`.
type QpData<const NV: usize, const NC: usize> = synth_runtime::QpData<f64, NV, NC>;

/// `z` is feasible and no feasible point nearby (random directions, several step lengths)
/// has a lower cost: for a convex QP, a local minimum is the global one.
fn assert_optimal<const NV: usize, const NC: usize>(
    data: &QpData<NV, NC>,
    z: &[f64; NV],
    rng: &mut Rng,
) {
    let QpData { h, f, a, b } = data;
    assert!(feasible(a, b, z, 1e-8), "returned point is infeasible");
    let j0 = cost(h, f, z);
    for _ in 0..400 {
        let d: [f64; NV] = core::array::from_fn(|_| rng.next());
        for eps in [1e-2, 1e-4, 1e-6] {
            let zp: [f64; NV] = core::array::from_fn(|k| z[k] + eps * d[k]);
            if feasible(a, b, &zp, 0.0) {
                let jp = cost(h, f, &zp);
                assert!(
                    jp >= j0 - 1e-9 * (1.0 + j0.abs()),
                    "cost {jp} < {j0} at {zp:?}"
                );
            }
        }
    }
}

#[test]
fn lqr_is_the_clamped_linear_feedback() {
    use vehicle::lqr;
    let mut rng = Rng(1);
    let mut c = lqr::Controller::new();
    let mut clamped = 0;
    for _ in 0..1000 {
        let scale = 10f64.powf(3.0 * rng.next() - 1.0) * 0.01;
        let x: [f64; lqr::NX] = core::array::from_fn(|_| scale * rng.next());
        let raw: f64 = -(0..lqr::NX).map(|i| lqr::K[i] * x[i]).sum::<f64>();
        let out = c.step(&lqr::Input { x });
        assert_eq!(out.status, generated::vehicle::Status::Optimal);
        assert_eq!(out.u, raw.clamp(-lqr::U_MAX, lqr::U_MAX));
        clamped += usize::from(raw.abs() > lqr::U_MAX);
    }
    assert!(clamped > 0, "no state saturated the actuator");
    for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
        let out = c.step(&lqr::Input {
            x: [0.01, bad, 0.0, 0.0],
        });
        assert_eq!(out.u, 0.0);
        assert_eq!(out.status, generated::vehicle::Status::InvalidInput);
    }
    // Finite but overflowing: −K x is infinite.
    let out = c.step(&lqr::Input {
        x: [1e308; lqr::NX],
    });
    assert_eq!(out.u, 0.0);
    assert_eq!(out.status, generated::vehicle::Status::InvalidInput);
}

#[test]
fn mpc_moves_solve_their_qp() {
    use vehicle::mpc;
    let mut rng = Rng(2);
    let mut c = mpc::Controller::new();
    let mut solved = 0;
    for _ in 0..300 {
        let scale = 10f64.powf(2.0 * rng.next() - 3.0);
        let input = mpc::Input {
            x: core::array::from_fn(|_| scale * rng.next()),
            u_prev: 3000.0 * rng.next(),
        };
        let out = c.step(&input);
        assert!(out.u.abs() <= mpc::U_MAX);
        assert_eq!(out.u, out.moves[0]);
        if out.status == vehicle::Status::Optimal {
            let z: [f64; mpc::N_VAR] = core::array::from_fn(|i| out.moves[i] / mpc::INPUT_SCALE);
            assert_optimal(&mpc::qp_data(&input), &z, &mut rng);
            solved += 1;
        }
    }
    assert!(solved > 100, "only {solved} steps were solved");
}

#[test]
fn tsfo_with_slack_solves_its_qp() {
    use vehicle_zoh::tsfo_mpc as m;
    let mut rng = Rng(3);
    let mut c = m::Controller::new();
    let mut soft = 0;
    for _ in 0..300 {
        let scale = 10f64.powf(2.0 * rng.next() - 2.5);
        let input = m::Input {
            x: core::array::from_fn(|_| scale * rng.next()),
            u_prev: 3000.0 * rng.next(),
            preview: core::array::from_fn(|_| rng.next()),
        };
        let out = c.step(&input);
        assert!(out.u.abs() <= m::U_MAX);
        assert!(matches!(
            out.status,
            vehicle_zoh::Status::Optimal | vehicle_zoh::Status::SoftConstraintsActive
        ));
        let soft_now = out.slack.iter().any(|&s| s > m::SLACK_TOL);
        assert_eq!(
            soft_now,
            out.status == vehicle_zoh::Status::SoftConstraintsActive
        );
        soft += usize::from(soft_now);
        let z: [f64; m::N_VAR] = core::array::from_fn(|i| {
            if i < m::N_MOVES {
                out.moves[i] / m::INPUT_SCALE
            } else {
                out.slack[i - m::N_MOVES]
            }
        });
        assert_optimal(&m::qp_data(&input, &out.weights), &z, &mut rng);
    }
    assert!(soft > 0, "no step softened a constraint");
}

#[test]
fn infeasible_hard_constraints_fall_back_to_the_input_bounds() {
    use vehicle::mpc;
    let mut c = mpc::Controller::new();
    // A suspension deflection far beyond the 0.06 m bound cannot be brought back in one
    // step: the hard-constrained QP is infeasible.
    let input = mpc::Input {
        x: [0.0, 0.0, 0.5, 0.0],
        u_prev: 0.0,
    };
    let out = c.step(&input);
    assert_eq!(out.status, vehicle::Status::Infeasible);
    assert!(out.u.abs() <= mpc::U_MAX);
    // The fallback answer is optimal for the QP with the input rows only.
    let QpData { h, f, a, b } = mpc::qp_data(&input);
    let mut fa = [[0.0; mpc::N_VAR]; vehicle::shared::N_FALLBACK];
    let mut fb = [0.0; vehicle::shared::N_FALLBACK];
    for (r, &i) in vehicle::shared::FALLBACK_ROWS.iter().enumerate() {
        fa[r] = a[i];
        fb[r] = b[i];
    }
    let z: [f64; mpc::N_VAR] = core::array::from_fn(|i| out.moves[i] / mpc::INPUT_SCALE);
    assert_optimal(&QpData { h, f, a: fa, b: fb }, &z, &mut Rng(4));
    assert!(
        !feasible(&a, &b, &z, 1e-9),
        "the full QP was feasible after all"
    );
    // And the next, benign step recovers.
    let out = c.step(&mpc::Input {
        x: [0.0, 0.0, 0.01, 0.0],
        u_prev: out.u,
    });
    assert_eq!(out.status, vehicle::Status::Optimal);
}

#[test]
fn invalid_input_is_passive() {
    use vehicle_zoh::tsfo_mpc as m;
    let mut c = m::Controller::new();
    let good = m::Input {
        x: [0.01, 0.0, 0.001, 0.0],
        u_prev: 10.0,
        preview: [0.1; m::NP],
    };
    let mut inputs = Vec::new();
    for bad in [f64::NAN, f64::INFINITY] {
        inputs.push(m::Input {
            u_prev: bad,
            ..good
        });
        let mut x = good;
        x.x[2] = bad;
        inputs.push(x);
        let mut p = good;
        p.preview[m::NP - 1] = bad;
        inputs.push(p);
    }
    for input in inputs {
        let out = c.step(&input);
        assert_eq!(out.status, vehicle_zoh::Status::InvalidInput, "{input:?}");
        assert_eq!(out.u, 0.0);
        assert_eq!(out.moves, [0.0; m::N_MOVES]);
    }
    // Finite but huge: the answer saturates, or the QP data overflows and the step is
    // passive; either way the bound holds.
    for big in [1e305, f64::MAX, -f64::MAX] {
        let out = c.step(&m::Input {
            x: [big; m::NX],
            ..good
        });
        assert!(out.u.abs() <= m::U_MAX);
        if out.status == vehicle_zoh::Status::InvalidInput {
            assert_eq!(out.u, 0.0);
        }
    }
    let mut w = m::NOMINAL_WEIGHTS;
    w[0] = f64::NAN;
    let out = c.step_with_weights(&good, &w);
    assert_eq!(
        (out.u, out.status),
        (0.0, vehicle_zoh::Status::InvalidInput)
    );
    // Weights that make H indefinite.
    let out = c.step_with_weights(&good, &[-1e6; m::N_WEIGHTS]);
    assert_eq!(
        (out.u, out.status),
        (0.0, vehicle_zoh::Status::InvalidInput)
    );
    // A valid step afterwards is unaffected.
    assert_eq!(c.step(&good).status, vehicle_zoh::Status::Optimal);
}

/// The state (with `u_prev = 0`) of least norm at which the row and column signals take
/// the values `er`, `ec`: `x = Cᵀ (C Cᵀ)⁻¹ e` with `C` the two signal rows.
fn state_for(row_c: &[f64; 4], col_c: &[f64; 4], er: f64, ec: f64) -> [f64; 4] {
    let dot = |p: &[f64; 4], q: &[f64; 4]| (0..4).map(|i| p[i] * q[i]).sum::<f64>();
    let (g11, g12, g22) = (dot(row_c, row_c), dot(row_c, col_c), dot(col_c, col_c));
    let det = g11 * g22 - g12 * g12;
    let y1 = (g22 * er - g12 * ec) / det;
    let y2 = (g11 * ec - g12 * er) / det;
    core::array::from_fn(|i| y1 * row_c[i] + y2 * col_c[i])
}

#[test]
fn schedule_reproduces_the_rule_tables() {
    use vehicle::tsfo_mpc as m;
    let rs = m::ROW_PEAKS;
    let cs = m::COL_PEAKS;
    for i in 0..m::ROW_SETS {
        for j in 0..m::COL_SETS {
            // At a pair of peaks exactly one rule fires.
            let x = state_for(&m::ROW_C, &m::COL_C, rs[i], cs[j]);
            let w = m::schedule(&m::Input { x, u_prev: 0.0 });
            for t in 0..m::N_TABLES {
                let expect = m::TABLE_GAINS[t] * m::TABLES[t][i][j];
                let got = w[m::TABLE_WEIGHTS[t]];
                assert!(
                    (got - expect).abs() <= 1e-9 * (1.0 + expect),
                    "peak ({i},{j}) table {t}: {got} vs {expect}"
                );
            }
            // At a cell centre four rules fire equally.
            if i + 1 < m::ROW_SETS && j + 1 < m::COL_SETS {
                let x = state_for(
                    &m::ROW_C,
                    &m::COL_C,
                    0.5 * (rs[i] + rs[i + 1]),
                    0.5 * (cs[j] + cs[j + 1]),
                );
                let w = m::schedule(&m::Input { x, u_prev: 0.0 });
                for t in 0..m::N_TABLES {
                    let p = m::TABLES[t];
                    let mean = 0.25 * (p[i][j] + p[i + 1][j] + p[i][j + 1] + p[i + 1][j + 1]);
                    let expect = m::TABLE_GAINS[t] * mean;
                    let got = w[m::TABLE_WEIGHTS[t]];
                    assert!(
                        (got - expect).abs() <= 1e-9 * (1.0 + expect),
                        "centre ({i},{j}) table {t}"
                    );
                }
            }
        }
    }
    // Outside the domain the signals are clamped to the corner peaks.
    let far = state_for(
        &m::ROW_C,
        &m::COL_C,
        10.0 * rs[m::ROW_SETS - 1],
        10.0 * cs[0],
    );
    let w = m::schedule(&m::Input {
        x: far,
        u_prev: 0.0,
    });
    for t in 0..m::N_TABLES {
        let expect = m::TABLE_GAINS[t] * m::TABLES[t][m::ROW_SETS - 1][0];
        assert!((w[m::TABLE_WEIGHTS[t]] - expect).abs() <= 1e-9 * (1.0 + expect));
    }
    // Unscheduled weights stay nominal; a bad input gives the nominal weights.
    let scheduled: Vec<usize> = m::TABLE_WEIGHTS.to_vec();
    for k in (0..m::N_WEIGHTS).filter(|k| !scheduled.contains(k)) {
        assert_eq!(w[k], m::NOMINAL_WEIGHTS[k], "{}", m::WEIGHT_NAMES[k]);
    }
    let nan = m::schedule(&m::Input {
        x: [f64::NAN; 4],
        u_prev: 0.0,
    });
    assert_eq!(nan, m::NOMINAL_WEIGHTS);
}

#[test]
fn qp_data_is_affine_in_the_weights() {
    use vehicle_zoh::tsfo_mpc as m;
    let mut rng = Rng(5);
    let input = m::Input {
        x: core::array::from_fn(|_| 0.01 * rng.next()),
        u_prev: 100.0 * rng.next(),
        preview: core::array::from_fn(|_| rng.next()),
    };
    let w1: [f64; m::N_WEIGHTS] = core::array::from_fn(|_| 10.0 * rng.next().abs());
    let w2: [f64; m::N_WEIGHTS] = core::array::from_fn(|_| 10.0 * rng.next().abs());
    let sum: [f64; m::N_WEIGHTS] = core::array::from_fn(|k| w1[k] + w2[k]);
    let QpData {
        h: h1,
        f: f1,
        b: b1,
        ..
    } = m::qp_data(&input, &w1);
    let QpData {
        h: h2,
        f: f2,
        b: b2,
        ..
    } = m::qp_data(&input, &w2);
    let QpData {
        h: hs,
        f: fs,
        b: bs,
        ..
    } = m::qp_data(&input, &sum);
    let QpData {
        h: h0,
        f: f0,
        b: b0,
        ..
    } = m::qp_data(&input, &[0.0; m::N_WEIGHTS]);
    for i in 0..m::N_VAR {
        let tol = 1e-9 * (1.0 + hs[i].iter().fold(0.0f64, |a, v| a.max(v.abs())));
        for j in 0..m::N_VAR {
            assert!((hs[i][j] - h1[i][j] - h2[i][j] + h0[i][j]).abs() <= tol);
        }
        assert!((fs[i] - f1[i] - f2[i] + f0[i]).abs() <= 1e-9 * (1.0 + fs[i].abs()));
    }
    assert_eq!(b1, b2);
    assert_eq!(bs, b0);
}

#[test]
fn warm_start_and_reset() {
    use vehicle::tsfo_mpc as m;
    let input = m::Input {
        x: [0.2, -0.3, 0.02, 0.003],
        u_prev: 500.0,
    };
    let mut c = m::Controller::new();
    let first = c.step(&input);
    let again = c.step(&input);
    assert_eq!(first.u, again.u);
    assert!(
        again.iterations <= first.iterations,
        "{} > {}",
        again.iterations,
        first.iterations
    );
    c.reset();
    assert_eq!(c.step(&input), first);
}

#[test]
fn huge_finite_states_saturate_and_are_flagged() {
    // Far outside any physical range the QP data is still finite; every controller must give
    // a flagged, saturated, box-feasible answer — never u = 0 as if the input were invalid.
    use generated::mass_spring;
    /// (u, largest |move|, InvalidInput?, Optimal?, U_MAX) of one step.
    macro_rules! probe {
        ($m:path, $file:path, $input:expr) => {{
            use $file as file;
            use $m as m;
            let out = m::Controller::new().step(&$input);
            let largest = out.moves.iter().fold(0.0f64, |a, u| a.max(u.abs()));
            (
                out.u,
                largest,
                out.status == file::Status::InvalidInput,
                out.status == file::Status::Optimal,
                m::U_MAX,
            )
        }};
    }
    for scale in [1e10, 1e16, 1e20, 1e50, 1e100] {
        for sign in [1.0, -1.0] {
            let x4 = [sign * scale, 0.0, 0.5 * sign * scale, 0.0];
            let probes = [
                probe!(
                    vehicle::mpc,
                    vehicle,
                    vehicle::mpc::Input { x: x4, u_prev: 0.0 }
                ),
                probe!(
                    vehicle::tsfo_mpc,
                    vehicle,
                    vehicle::tsfo_mpc::Input { x: x4, u_prev: 0.0 }
                ),
                probe!(
                    vehicle_zoh::mpc,
                    vehicle_zoh,
                    vehicle_zoh::mpc::Input {
                        x: x4,
                        u_prev: 0.0,
                        preview: [0.0; vehicle_zoh::mpc::NP],
                    }
                ),
                probe!(
                    mass_spring::mpc,
                    mass_spring,
                    mass_spring::mpc::Input {
                        x: [sign * scale, 0.0],
                        u_prev: 0.0,
                    }
                ),
            ];
            for (k, (u, largest, invalid, optimal, u_max)) in probes.into_iter().enumerate() {
                let at = sign * scale;
                assert!(!invalid, "controller {k} at {at:e}: InvalidInput");
                assert!(
                    largest <= u_max && u != 0.0,
                    "controller {k} at {at:e}: u = {u}"
                );
                // Controller 2 has soft constraints only: its full QP stays feasible and is
                // answered by the main solve (to that solve's accuracy at this scale). The hard
                // ones fall back to the input bounds and saturate.
                if k != 2 {
                    assert!(
                        !optimal,
                        "controller {k} at {at:e}: hard bounds cannot hold"
                    );
                    assert!(
                        u.abs() == u_max,
                        "controller {k} at {at:e}: u = {u}, not saturated"
                    );
                }
            }
        }
    }
}
