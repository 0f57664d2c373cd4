//! The hand-built fixture modules (codegen/tests/common) exercise emitter branches the
//! shipped specs do not: a scheduled MPC module without a fuzzy layer (hard constraints,
//! road preview, no LQR) and a spec with only an LQR.

use generated::{fixture_lqr, fixture_plain};
use synth_runtime::QpData;

#[test]
fn module_without_fuzzy_layer_keeps_the_nominal_weights() {
    use fixture_plain::tsfo_mpc as m;
    let input = m::Input {
        x: [0.01, -0.02, 0.0],
        u_prev: 5.0,
        preview: [0.1; m::NP],
    };
    assert_eq!(m::schedule(&input), m::NOMINAL_WEIGHTS);
    let mut c = m::Controller::new();
    let out = c.step(&input);
    assert_eq!(out.weights, m::NOMINAL_WEIGHTS);
    assert!(out.u.abs() <= m::U_MAX);
    // The same as stepping with the nominal weights explicitly.
    c.reset();
    assert_eq!(c.step_with_weights(&input, &m::NOMINAL_WEIGHTS), out);
}

#[test]
fn hard_fixture_reports_infeasibility_and_falls_back() {
    use fixture_plain::tsfo_mpc as m;
    let mut c = m::Controller::new();
    let mut infeasible = 0;
    let mut optimal = 0;
    for k in 0..200 {
        let s = 0.002 * k as f64;
        let input = m::Input {
            x: [s, -s, 0.5 * s],
            u_prev: 0.0,
            preview: [s; m::NP],
        };
        let out = c.step(&input);
        assert!(out.u.abs() <= m::U_MAX);
        let QpData { a, b, .. } = m::qp_data(&input, &out.weights);
        let z: [f64; m::N_VAR] = core::array::from_fn(|i| out.moves[i] / m::INPUT_SCALE);
        let feasible = (0..m::N_CON)
            .all(|i| (0..m::N_VAR).map(|j| a[i][j] * z[j]).sum::<f64>() <= b[i] + 1e-8);
        match out.status {
            generated::fixture_plain::Status::Optimal => {
                assert!(feasible);
                optimal += 1;
            }
            generated::fixture_plain::Status::Infeasible => infeasible += 1,
            other => panic!("{other:?}"),
        }
    }
    assert!(
        optimal > 0 && infeasible > 0,
        "{optimal} optimal, {infeasible} infeasible"
    );
}

#[test]
fn lqr_only_module() {
    use fixture_lqr::lqr;
    let x = [0.3, -0.1, 0.2];
    let raw = -(0..lqr::NX).map(|i| lqr::K[i] * x[i]).sum::<f64>();
    let out = lqr::Controller::new().step(&lqr::Input { x });
    assert_eq!(out.u, raw.clamp(-lqr::U_MAX, lqr::U_MAX));
}
