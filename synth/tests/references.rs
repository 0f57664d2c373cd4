//! References (`[mpc.cost] reference`, MATH.md "References") on specs this test writes: the
//! steady state against the mass–spring's closed form (`u_ss = k·r`), the QP's reference terms
//! against a brute-force rollout of the cost around that steady state (random moves, states,
//! previous inputs and references), the unconstrained optimum tracking a constant reference on
//! the exact model without offset, the two-input pair holding two references, and the
//! refusals.
// Index loops mirror the math's sums.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::discretize::{Continuous, discretize};
use synth::error::SynthError;
use synth::linalg::from_ir;

const STATE_SPACE: &str = include_str!("../../spec/examples/state_space.toml");

/// The mass–spring example following references on `reference` (a TOML array).
fn spring(reference: &str) -> spec::Spec {
    let text = STATE_SPACE.replace(
        "qdu = 1e-3\n",
        &format!("qdu = 1e-3\nreference = {reference}\n"),
    );
    assert!(text.contains("reference ="));
    spec::parse_str(&text, "references.toml", None).unwrap_or_else(|d| panic!("{d}"))
}

/// `f = f_const + Σ q_k (Fx_k x + Fu_k u_prev + Fr_k r)` and `H(q)` of controller `c`.
fn quadratic(
    m: &synth::ir::MpcIr,
    x: &DVector<f64>,
    u_prev: &DVector<f64>,
    r: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    let reference = m.reference.as_ref().expect("a reference design");
    let mut h = from_ir(&m.h_const);
    let mut f = DVector::from_column_slice(&m.f_const.data);
    for (k, &q) in m.nominal_weights.iter().enumerate() {
        h += from_ir(&m.h_basis[k]) * q;
        f += (from_ir(&m.fx_basis[k]) * x
            + from_ir(&m.fu_basis[k]) * u_prev
            + from_ir(&reference.fr_basis[k]) * r)
            * q;
    }
    (h, f)
}

#[test]
fn the_steady_state_is_the_spring_s() {
    let spec = spring("[\"stroke\"]");
    let ir = synth::synthesize(&spec, "references.toml").unwrap();
    for m in &ir.mpc {
        let r = m.reference.as_ref().unwrap();
        assert_eq!(r.outputs, [1], "stroke is the second cost output");
        // k/m = 100, 1/m = 0.1: m ẍ = −k s + u holds s at r with u = k r = 1000 r
        let (x, u) = (from_ir(&r.x), from_ir(&r.u));
        assert!(
            (x[(0, 0)] - 1.0).abs() < 1e-9 && x[(1, 0)].abs() < 1e-9,
            "{x}"
        );
        assert!((u[(0, 0)] - 1000.0).abs() < 1e-6, "{u}");
    }
}

/// `J(z)` by rolling the discrete model out, the moves held after `Nc`, around the steady
/// state of `r` from the closed form; the quadratic model must differ from it by a constant.
#[test]
fn the_reference_terms_are_the_cost_around_the_steady_state() {
    let spec = spring("[\"stroke\"]");
    let ir = synth::synthesize(&spec, "references.toml").unwrap();
    let cont = Continuous::from_plant(&spec.plant).unwrap();
    let disc = discretize(&cont, spec.sampling.t, spec.sampling.discretization).unwrap();
    let (np, nc) = (spec.mpc.np, spec.mpc.nc);
    let cost = &spec.mpc.cost;
    let sigma = cost.input_scale[0];
    for (m, ctrl) in ir
        .mpc
        .iter()
        .zip([spec.controllers.mpc, spec.controllers.tsfo_mpc])
    {
        let ctrl = ctrl.unwrap();
        let g1 = synth::fractional::output_weights(
            spec.sampling.t,
            ctrl.alpha1,
            np,
            spec.mpc.output_indexing,
            ctrl.scheme,
        );
        let g2 = synth::fractional::move_weights(spec.sampling.t, ctrl.alpha2, nc, ctrl.scheme);
        let q = &m.nominal_weights;
        let n_cost = cost.outputs.len();
        let brute = |x0: &DVector<f64>, u_prev: f64, r: f64, z: &DVector<f64>| {
            // the steady state of a stroke held at r (closed form)
            let (x_ss, u_ss) = (DVector::from_row_slice(&[r, 0.0]), 1000.0 * r);
            let y_ss = &disc.c * &x_ss;
            let u = |i: usize| sigma * z[i.min(nc)];
            let mut j = 0.0;
            let mut x = x0.clone();
            for step in 0..np {
                x = &disc.a * &x + &disc.b * u(step);
                let y = &disc.c * &x;
                for (k, &l) in cost.outputs.iter().enumerate() {
                    let e = (y[l] - y_ss[l]) / cost.output_scale[k];
                    j += g1[step] * q[k] * e * e;
                }
            }
            for i in 0..=nc {
                let before = if i == 0 { u_prev } else { u(i - 1) };
                j += g2[i]
                    * (q[n_cost] * (u(i) - u_ss).powi(2) + q[n_cost + 1] * (u(i) - before).powi(2));
            }
            j
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let x = DVector::from_fn(2, |_, _| rng.random_range(-0.03..0.03));
            let u_prev = rng.random_range(-40.0..40.0);
            let r = rng.random_range(-0.02..0.02);
            let (h, f) = quadratic(
                m,
                &x,
                &DVector::from_element(1, u_prev),
                &DVector::from_element(1, r),
            );
            let quad = |z: &DVector<f64>| 0.5 * (z.transpose() * &h * z)[(0, 0)] + f.dot(z);
            // the moves random, the slacks zero (the brute force leaves their penalty out)
            let mut z1 = DVector::from_fn(m.n_var, |_, _| rng.random_range(-1.0..1.0));
            let mut z2 = DVector::from_fn(m.n_var, |_, _| rng.random_range(-1.0..1.0));
            for i in m.n_moves..m.n_var {
                z1[i] = 0.0;
                z2[i] = 0.0;
            }
            let (b, qd) = (
                brute(&x, u_prev, r, &z1) - brute(&x, u_prev, r, &z2),
                quad(&z1) - quad(&z2),
            );
            assert!(
                (b - qd).abs() <= 1e-9 * b.abs().max(1e-6),
                "{}: brute {b} vs quadratic {qd}",
                m.module_name()
            );
        }
    }
}

/// With `reference_preview = true` the reference is `r(k) … r(k+Np−1)`: the output at step
/// `s` (here `s = 1 … Np`, `next` indexing) is weighed from the steady state of sample
/// `min(s, Np − 1)`, move `i` from that of sample `i`. The quadratic model must differ from
/// that cost, rolled out, by a constant; a constant preview must give the held reference's
/// gradient.
#[test]
fn a_previewed_reference_is_the_cost_around_each_step_s_steady_state() {
    let text = STATE_SPACE.replace(
        "qdu = 1e-3\n",
        "qdu = 1e-3\nreference = [\"stroke\"]\nreference_preview = true\n",
    );
    let spec = spec::parse_str(&text, "preview.toml", None).unwrap_or_else(|d| panic!("{d}"));
    assert!(spec.mpc.cost.reference_preview);
    let ir = synth::synthesize(&spec, "preview.toml").unwrap();
    let held = synth::synthesize(&spring("[\"stroke\"]"), "references.toml").unwrap();
    let cont = Continuous::from_plant(&spec.plant).unwrap();
    let disc = discretize(&cont, spec.sampling.t, spec.sampling.discretization).unwrap();
    let (np, nc) = (spec.mpc.np, spec.mpc.nc);
    let cost = &spec.mpc.cost;
    let sigma = cost.input_scale[0];
    let m = &ir.mpc[0];
    let reference = m.reference.as_ref().unwrap();
    assert!(reference.preview && reference.fr_basis[0].cols == np);
    let ctrl = spec.controllers.mpc.unwrap();
    let g1 = synth::fractional::output_weights(
        spec.sampling.t,
        ctrl.alpha1,
        np,
        spec.mpc.output_indexing,
        ctrl.scheme,
    );
    let g2 = synth::fractional::move_weights(spec.sampling.t, ctrl.alpha2, nc, ctrl.scheme);
    let q = &m.nominal_weights;
    let n_cost = cost.outputs.len();
    let brute = |x0: &DVector<f64>, u_prev: f64, r: &[f64], z: &DVector<f64>| {
        let y_ss = |s: usize| &disc.c * DVector::from_row_slice(&[r[s.min(np - 1)], 0.0]);
        let u = |i: usize| sigma * z[i.min(nc)];
        let mut j = 0.0;
        let mut x = x0.clone();
        for step in 0..np {
            x = &disc.a * &x + &disc.b * u(step);
            let (y, target) = (&disc.c * &x, y_ss(step + 1));
            for (k, &l) in cost.outputs.iter().enumerate() {
                let e = (y[l] - target[l]) / cost.output_scale[k];
                j += g1[step] * q[k] * e * e;
            }
        }
        for i in 0..=nc {
            let before = if i == 0 { u_prev } else { u(i - 1) };
            j += g2[i]
                * (q[n_cost] * (u(i) - 1000.0 * r[i]).powi(2)
                    + q[n_cost + 1] * (u(i) - before).powi(2));
        }
        j
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let x = DVector::from_fn(2, |_, _| rng.random_range(-0.03..0.03));
        let u_prev = rng.random_range(-40.0..40.0);
        let r: Vec<f64> = (0..np).map(|_| rng.random_range(-0.02..0.02)).collect();
        let (h, f) = quadratic(
            m,
            &x,
            &DVector::from_element(1, u_prev),
            &DVector::from_column_slice(&r),
        );
        let quad = |z: &DVector<f64>| 0.5 * (z.transpose() * &h * z)[(0, 0)] + f.dot(z);
        let mut z1 = DVector::from_fn(m.n_var, |_, _| rng.random_range(-1.0..1.0));
        let mut z2 = DVector::from_fn(m.n_var, |_, _| rng.random_range(-1.0..1.0));
        for i in m.n_moves..m.n_var {
            z1[i] = 0.0;
            z2[i] = 0.0;
        }
        let (b, qd) = (
            brute(&x, u_prev, &r, &z1) - brute(&x, u_prev, &r, &z2),
            quad(&z1) - quad(&z2),
        );
        assert!(
            (b - qd).abs() <= 1e-9 * b.abs().max(1e-6),
            "brute {b} vs quadratic {qd}"
        );
    }
    // a constant preview is the held reference
    let (x, u_prev) = (
        DVector::from_element(2, 0.01),
        DVector::from_element(1, 3.0),
    );
    let (_, f_preview) = quadratic(m, &x, &u_prev, &DVector::from_element(np, 0.015));
    let (_, f_held) = quadratic(&held.mpc[0], &x, &u_prev, &DVector::from_element(1, 0.015));
    assert!(
        (&f_preview - &f_held).norm() <= 1e-12 * f_held.norm(),
        "{f_preview} vs {f_held}"
    );
}

/// The unconstrained optimum, applied every period to the model itself, holds a constant
/// reference without offset (the cost's minimum is the steady state of the reference); the
/// same design without references regulates the stroke to zero.
#[test]
fn a_constant_reference_is_tracked_without_offset() {
    let spec = spring("[\"stroke\"]");
    let ir = synth::synthesize(&spec, "references.toml").unwrap();
    let cont = Continuous::from_plant(&spec.plant).unwrap();
    let disc = discretize(&cont, spec.sampling.t, spec.sampling.discretization).unwrap();
    let m = &ir.mpc[0];
    let sigma = spec.mpc.cost.input_scale[0];
    let r = 0.01;
    let mut x = DVector::zeros(2);
    let mut u_prev = 0.0;
    for _ in 0..3000 {
        let (h, f) = quadratic(
            m,
            &x,
            &DVector::from_element(1, u_prev),
            &DVector::from_element(1, r),
        );
        let z = h.cholesky().unwrap().solve(&(-f));
        let u = sigma * z[0];
        x = &disc.a * &x + &disc.b * u;
        u_prev = u;
    }
    assert!(
        (x[0] - r).abs() < 1e-9 * r.max(1.0),
        "stroke {} vs {r}",
        x[0]
    );
    assert!((u_prev - 1000.0 * r).abs() < 1e-6, "force {u_prev}");
}

/// The two-mass pair holds each stroke at its own reference, each input the spring force of
/// its own mass.
#[test]
fn two_inputs_hold_two_references() {
    let text = include_str!("../../spec/examples/state_space.toml");
    let _ = text;
    let pair = "name = \"pair\"\n[plant]\nkind = \"state_space\"\nstates = [\"s1\", \"v1\", \"s2\", \"v2\"]\n\
        input = [\"left\", \"right\"]\noutputs = [\"s1\", \"s2\"]\n\
        a = [[0.0, 1.0, 0.0, 0.0], [-100.0, -2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -64.0, -2.4]]\n\
        b = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.0], [0.0, 0.04]]\nf = [0.0, 0.0, 0.0, 0.0]\n\
        c = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]\n\
        [sampling]\nperiod = 0.005\ndiscretization = \"zoh\"\n\
        [mpc]\nprediction_horizon = 20\ncontrol_horizon = 4\n\
        [mpc.cost]\noutputs = [\"s1\", \"s2\"]\nq = [10.0, 10.0]\nqu = 1e-4\nqdu = 1e-3\nreference = [\"s2\", \"s1\"]\n\
        [mpc.constraints]\ninput_max = [50.0, 80.0]\n[controllers]\n[controllers.mpc]\n\
        [simulation]\nplant_step = 0.001\n[[simulation.scenario]]\nname = \"s\"\nduration = 1.0\ndisturbance = \"none\"\nx0 = [0.01, 0.0, 0.0, 0.0]\n";
    let spec = spec::parse_str(pair, "pair.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let ir = synth::synthesize(&spec, "pair.toml").unwrap();
    let r = ir.mpc[0].reference.as_ref().unwrap();
    assert_eq!(r.outputs, [1, 0], "in the order the spec lists them");
    let u = from_ir(&r.u);
    // r = (s2, s1): the left force holds s1 = r[1] with 1000 N/m, the right s2 = r[0] with 1600
    assert!(
        (u[(0, 1)] - 1000.0).abs() < 1e-6 && u[(0, 0)].abs() < 1e-6,
        "{u}"
    );
    assert!(
        (u[(1, 0)] - 1600.0).abs() < 1e-6 && u[(1, 1)].abs() < 1e-6,
        "{u}"
    );
}

/// A velocity cannot be held at a reference (the spring brings it back to zero); synth
/// refuses at the key. A stroke can, and its design is emitted.
#[test]
fn an_output_that_settles_at_zero_cannot_follow_a_reference() {
    let spec = spring("[\"velocity\"]");
    match synth::synthesize(&spec, "references.toml") {
        Err(SynthError::Target { reason }) => assert!(reason.contains("steady state"), "{reason}"),
        other => panic!("{other:?}"),
    }
    let refusals = synth::refusals::refusals(
        &spec,
        synth::synthesize(&spec, "references.toml").unwrap_err(),
    );
    assert!(
        refusals.iter().any(|r| r.key == "mpc.cost.reference"),
        "{refusals:?}"
    );
    let ir = synth::synthesize(&spring("[\"stroke\"]"), "references.toml").unwrap();
    let code = codegen::generate(&ir).unwrap();
    assert!(
        code.contains("pub reference: [f64; NR],") && code.contains("pub const FR:"),
        "the module takes the reference"
    );
}

/// The spring holds a stroke `r` with `u = 1000 r`, and its input is bounded by 50 N: a
/// `reference_range` reaching past 0.05 m is refused at the range, naming the bound; within it
/// the design is built. A scenario's set-point past it is a warning at its `setpoint`.
#[test]
fn references_the_inputs_cannot_hold_are_refused_or_flagged() {
    let ranged = |range: &str| {
        let text = STATE_SPACE.replace(
            "qdu = 1e-3\n",
            &format!("qdu = 1e-3\nreference = [\"stroke\"]\nreference_range = {range}\n"),
        );
        // the stroke's soft bound (0.02) would refuse the range first
        let text = text.replace("max = 0.02                     # m", "max = 0.2");
        spec::parse_str(&text, "ranges.toml", None).unwrap_or_else(|d| panic!("{d}"))
    };
    let spec = ranged("[[-0.02, 0.06]]");
    let err = synth::synthesize(&spec, "ranges.toml").unwrap_err();
    match &err {
        SynthError::ReferenceRange { index, reason } => {
            assert_eq!(*index, Some(0));
            assert!(
                reason.contains("force = 60 N") && reason.contains("input_max` = 50 N"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    let refusals = synth::refusals::refusals(&spec, err);
    assert!(
        refusals
            .iter()
            .any(|r| r.key == "mpc.cost.reference_range[0]"),
        "{refusals:?}"
    );
    // the lower end decides too
    assert!(synth::synthesize(&ranged("[[-0.051, 0.0]]"), "ranges.toml").is_err());
    let ir = synth::synthesize(&ranged("[[-0.05, 0.05]]"), "ranges.toml").unwrap();
    assert!(ir.mpc[0].reference.is_some());
    // a scenario's set-point the input cannot hold: a warning, located
    let text = STATE_SPACE
        .replace("qdu = 1e-3\n", "qdu = 1e-3\nreference = [\"stroke\"]\n")
        .replace(
            "duration = 2.0                 # s\n",
            "duration = 2.0\nsetpoint = [{ kind = \"step\", time = 0.5, value = 0.07 }]\n",
        );
    let spec = spec::parse_str(&text, "setpoint.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let ir = synth::synthesize(&spec, "setpoint.toml").unwrap();
    let d = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "setpoint-unreachable")
        .expect("a warning");
    assert_eq!(d.key.as_deref(), Some("simulation.scenario[0].setpoint"));
    assert!(d.message.contains("force = 70 N"), "{}", d.message);
    let fine = text.replace("value = 0.07", "value = 0.01");
    let spec = spec::parse_str(&fine, "setpoint.toml", None).unwrap();
    let ir = synth::synthesize(&spec, "setpoint.toml").unwrap();
    assert!(
        ir.diagnostics
            .iter()
            .all(|d| d.code != "setpoint-unreachable")
    );
}
