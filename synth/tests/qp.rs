//! The QP data against a direct evaluation of MATH.md's cost and
//! constraints by rollout: `J(z) − J(0) = ½ zᵀHz + fᵀz` exactly, and
//! `A z − b` equals the normalized constraint values of the rolled-out
//! outputs.
// Index loops mirror the math's sums.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use spec::*;
use synth::discretize::{Continuous, discretize};
use synth::ir::{Bound, ConstraintRow, ControllerKind};
use synth::ir::{DiscreteModel, MpcIr};
use synth::linalg::from_ir;
use synth::qp::{MpcDesign, build_mpc};

/// [`build_mpc`] of the paper car's one input, `u`.
fn build(
    kind: ControllerKind,
    setup: &MpcSetup,
    d: &synth::discretize::Discrete,
    ctrl: &MpcController,
    fuzzy: Option<synth::ir::FuzzyIr>,
) -> Result<MpcDesign, synth::error::SynthError> {
    build_mpc(kind, setup, d, &["u".to_string()], ctrl, fuzzy)
}

/// A randomized setup: indexing, preview, scales, soft/hard constraints.
fn random_setup(r: &mut ChaCha8Rng, indexing: OutputIndexing, preview: bool) -> MpcSetup {
    let mut s = paper_spec().mpc;
    s.output_indexing = indexing;
    s.road_preview = preview;
    s.cost.q = rand_vec(r, 3, 1.0)
        .iter()
        .map(|v| 10.0 + 50.0 * v.abs())
        .collect();
    s.cost.qu = vec![0.01 + r.random_range(0.0..1.0)];
    s.cost.qdu = vec![0.1 + r.random_range(0.0..2.0)];
    s.cost.output_scale = vec![
        r.random_range(0.5..2.0),
        r.random_range(0.01..0.1),
        r.random_range(0.01..0.1),
    ];
    s.cost.input_scale = vec![r.random_range(1000.0..4000.0)];
    s.constraints.outputs[0].softness = Softness::Soft {
        linear: 7.0,
        quadratic: 300.0,
    };
    s.constraints.outputs[1].gain = 2.0;
    s.constraints.outputs.push(OutputConstraint {
        name: "acc".into(),
        output: 0,
        gain: 1.0,
        max: 3.0,
        softness: Softness::Soft {
            linear: 1.5,
            quadratic: 40.0,
        },
    });
    s
}

fn model(method: Discretization) -> (synth::discretize::Discrete, DiscreteModel) {
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let d = discretize(&cont, 0.01, method).unwrap();
    let ir = d.to_ir(&plant);
    (d, ir)
}

/// MATH.md's cost, written out by rollout (γ from the closed-form GL weights).
#[allow(clippy::too_many_arguments)]
fn direct_cost(
    setup: &MpcSetup,
    ctrl: &MpcController,
    m: &DiscreteModel,
    q: &[f64],
    x: &[f64],
    u_prev: f64,
    w: &[f64],
    z: &[f64],
) -> f64 {
    let (np, nc) = (setup.np, setup.nc);
    let su = setup.cost.input_scale[0];
    let u: Vec<f64> = z[..=nc].iter().map(|v| v * su).collect();
    let w_used = if setup.road_preview {
        w.to_vec()
    } else {
        vec![0.0; np]
    };
    let ys = rollout(m, x, &u, &w_used, np);
    let t = m.t;
    let steps: Vec<usize> = match setup.output_indexing {
        OutputIndexing::Next => (1..=np).collect(),
        OutputIndexing::Current => (0..np).collect(),
    };
    let mut j_total = 0.0;
    for &j in &steps {
        let g1 = t.powf(ctrl.alpha1) * x_closed(ctrl.alpha1, np, np - j, ctrl.scheme);
        for (k, &o) in setup.cost.outputs.iter().enumerate() {
            let e = ys[j][o] / setup.cost.output_scale[k];
            j_total += g1 * q[k] * e * e;
        }
    }
    let nq = setup.cost.outputs.len();
    let (qu, qdu) = (q[nq], q[nq + 1]);
    for i in 0..=nc {
        let g2 = t.powf(ctrl.alpha2) * x_closed(ctrl.alpha2, nc, nc - i, ctrl.scheme);
        let prev = if i == 0 { u_prev } else { u[i - 1] };
        j_total += g2 * (qu * u[i] * u[i] + qdu * (u[i] - prev) * (u[i] - prev));
    }
    let mut sc = nc + 1;
    for c in &setup.constraints.outputs {
        if let Softness::Soft { linear, quadratic } = c.softness {
            j_total += linear * z[sc] + quadratic * z[sc] * z[sc];
            sc += 1;
        }
    }
    j_total
}

/// H(q) and f(q, x, u_prev, W) from the IR bases.
fn qp_from_ir(
    ir: &MpcIr,
    q: &[f64],
    x: &[f64],
    u_prev: f64,
    w: &[f64],
) -> (DMatrix<f64>, DVector<f64>) {
    let mut h = from_ir(&ir.h_const);
    let mut f = DVector::from_column_slice(&ir.f_const.data);
    let (x, w) = (DVector::from_column_slice(x), DVector::from_column_slice(w));
    for k in 0..q.len() {
        h += from_ir(&ir.h_basis[k]) * q[k];
        let fk = from_ir(&ir.fx_basis[k]) * &x
            + from_ir(&ir.fu_basis[k]) * u_prev
            + from_ir(&ir.fw_basis[k]) * &w;
        f += fk.column(0) * q[k];
    }
    (h, f)
}

#[test]
fn hessian_and_gradient_reproduce_the_cost_exactly() {
    let mut r = rng(11);
    let mut cases = 0;
    for method in [Discretization::Euler, Discretization::Zoh] {
        let (d, m) = model(method);
        for indexing in [OutputIndexing::Next, OutputIndexing::Current] {
            for preview in [false, true] {
                for scheme in [FractionalScheme::Window, FractionalScheme::Paper] {
                    let setup = random_setup(&mut r, indexing, preview);
                    let ctrl = MpcController {
                        alpha1: r.random_range(0.3..1.0),
                        alpha2: r.random_range(0.3..1.0),
                        scheme,
                        fuzzy: false,
                    };
                    let ir = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
                        .unwrap()
                        .ir;
                    assert_eq!(ir.n_slack, 2);
                    assert_eq!(ir.weight_names, ["q1", "q2", "q3", "qu", "qdu"]);
                    for _ in 0..4 {
                        // Random weights too: H is linear in q.
                        let q: Vec<f64> = (0..5).map(|_| r.random_range(0.0..60.0)).collect();
                        let x = vec![
                            r.random_range(-0.5..0.5),
                            r.random_range(-0.5..0.5),
                            r.random_range(-0.05..0.05),
                            r.random_range(-0.01..0.01),
                        ];
                        let u_prev = r.random_range(-3000.0..3000.0);
                        let w = rand_vec(&mut r, setup.np, 0.5);
                        let z: Vec<f64> =
                            (0..ir.n_var).map(|_| r.random_range(-1.0..1.0)).collect();
                        let (h, f) = qp_from_ir(&ir, &q, &x, u_prev, &w);
                        let zv = DVector::from_column_slice(&z);
                        let quad = 0.5 * zv.dot(&(&h * &zv)) + f.dot(&zv);
                        let j0 = direct_cost(
                            &setup,
                            &ctrl,
                            &m,
                            &q,
                            &x,
                            u_prev,
                            &w,
                            &vec![0.0; ir.n_var],
                        );
                        let jz = direct_cost(&setup, &ctrl, &m, &q, &x, u_prev, &w, &z);
                        let scale = j0.abs().max(jz.abs());
                        assert!(
                            ((jz - j0) - quad).abs() <= 1e-9 * scale,
                            "{method:?} {indexing:?} preview={preview} {scheme:?}: J(z)−J(0) = {} vs {quad}",
                            jz - j0
                        );
                        assert!((&h - h.transpose()).amax() <= 1e-12 * h.amax());
                        cases += 1;
                    }
                }
            }
        }
    }
    assert_eq!(cases, 64);
}

#[test]
fn constraints_are_the_normalized_rolled_out_bounds() {
    let mut r = rng(12);
    for indexing in [OutputIndexing::Next, OutputIndexing::Current] {
        for preview in [false, true] {
            let (d, m) = model(Discretization::Zoh);
            let setup = random_setup(&mut r, indexing, preview);
            let ctrl = MpcController {
                alpha1: 1.0,
                alpha2: 1.0,
                scheme: FractionalScheme::Window,
                fuzzy: false,
            };
            let ir = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
                .unwrap()
                .ir;
            let c = &ir.constraints;
            let (np, nm) = (setup.np, setup.nc + 1);
            let n_out = setup.constraints.outputs.len();
            assert_eq!(ir.n_con, 2 * nm + 2 * np * n_out + ir.n_slack);
            assert_eq!(c.rows.len(), ir.n_con);
            for _ in 0..5 {
                let x = rand_vec(&mut r, 4, 0.2);
                let w = rand_vec(&mut r, np, 0.5);
                let z = rand_vec(&mut r, ir.n_var, 1.2);
                let su = setup.cost.input_scale[0];
                let u: Vec<f64> = z[..nm].iter().map(|v| v * su).collect();
                let w_used = if preview { w.clone() } else { vec![0.0; np] };
                let ys = rollout(&m, &x, &u, &w_used, np);
                // Expected row values g(z) − 1 (so that A z ≤ b ⇔ g ≤ 1), in MATH.md order.
                let mut expected = Vec::new();
                let umax = setup.constraints.input_max[0];
                for ui in &u {
                    expected.push(ui / umax - 1.0);
                    expected.push(-ui / umax - 1.0);
                }
                let mut slack = nm;
                let mut slack_of = Vec::new();
                for oc in &setup.constraints.outputs {
                    let s = match oc.softness {
                        Softness::Hard => 0.0,
                        Softness::Soft { .. } => {
                            slack += 1;
                            slack_of.push(slack - 1);
                            z[slack - 1]
                        }
                    };
                    for y in &ys[1..=np] {
                        let v = oc.gain * y[oc.output] / oc.max;
                        expected.push(v - s - 1.0);
                        expected.push(-v - s - 1.0);
                    }
                }
                for &si in &slack_of {
                    expected.push(-z[si]);
                }
                let a = from_ir(&c.a);
                let b = from_ir(&c.b_const)
                    + from_ir(&c.bx) * DVector::from_vec(x.clone())
                    + from_ir(&c.bw) * DVector::from_vec(w.clone());
                let got = &a * DVector::from_vec(z.clone()) - b;
                assert_eq!(got.len(), expected.len());
                for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
                    assert!(
                        (g - e).abs() <= 1e-9 * (1.0 + e.abs()),
                        "row {i} {:?}: {g} vs {e}",
                        c.rows[i]
                    );
                }
            }
            // Row metadata in order.
            assert_eq!(
                c.rows[0],
                ConstraintRow::Input {
                    bound: Bound::Upper,
                    step: 0,
                    input: 0
                }
            );
            assert_eq!(
                c.rows[1],
                ConstraintRow::Input {
                    bound: Bound::Lower,
                    step: 0,
                    input: 0
                }
            );
            assert_eq!(
                c.rows[2 * nm],
                ConstraintRow::Output {
                    signal: "susp_defl".into(),
                    bound: Bound::Upper,
                    step: 1,
                    slack: Some(0)
                }
            );
            assert_eq!(c.rows.last(), Some(&ConstraintRow::Slack { slack: 1 }));
            // The fallback keeps exactly the input and slack rows.
            let expect: Vec<usize> = (0..2 * nm).chain(c.rows.len() - 2..c.rows.len()).collect();
            assert_eq!(c.fallback_rows, expect);
        }
    }
}

/// Ordinary MPC built independently in matrix form from rollouts:
/// `J = Σ_j ‖y_j‖²_Q + Σ_i qu u_i² + qΔu Δu_i²` (unit step weights),
/// `H = 2σ²(B̂ᵀQ̄B̂ + qu I + qΔu MᵀM)`, `f = 2σ(B̂ᵀQ̄Âx − qΔu Mᵀe₀ u(k−1))`.
fn ordinary_qp(
    setup: &MpcSetup,
    m: &DiscreteModel,
    x: &[f64],
    u_prev: f64,
) -> (DMatrix<f64>, DVector<f64>) {
    let (np, nm) = (setup.np, setup.nc + 1);
    let outs = &setup.cost.outputs;
    let steps: Vec<usize> = match setup.output_indexing {
        OutputIndexing::Next => (1..=np).collect(),
        OutputIndexing::Current => (0..np).collect(),
    };
    let stack = |x0: &[f64], u: &[f64]| -> DVector<f64> {
        let ys = rollout(m, x0, u, &vec![0.0; np], np);
        DVector::from_iterator(
            steps.len() * outs.len(),
            steps
                .iter()
                .flat_map(|&j| outs.iter().map(move |&o| (j, o)))
                .map(|(j, o)| ys[j][o]),
        )
    };
    let mut bhat = DMatrix::zeros(steps.len() * outs.len(), nm);
    for i in 0..nm {
        let mut e = vec![0.0; nm];
        e[i] = 1.0;
        bhat.set_column(i, &stack(&[0.0; 4], &e));
    }
    let free = stack(x, &vec![0.0; nm]);
    let qbar = DMatrix::from_diagonal(&DVector::from_iterator(
        steps.len() * outs.len(),
        steps.iter().flat_map(|_| setup.cost.q.iter().copied()),
    ));
    let mut diff = DMatrix::<f64>::identity(nm, nm);
    for i in 1..nm {
        diff[(i, i - 1)] = -1.0;
    }
    let su = setup.cost.input_scale[0];
    let h = (bhat.transpose() * &qbar * &bhat
        + DMatrix::identity(nm, nm) * setup.cost.qu[0]
        + diff.transpose() * &diff * setup.cost.qdu[0])
        * (2.0 * su * su);
    let mut e0 = DVector::zeros(nm);
    e0[0] = 1.0;
    let f = (bhat.transpose() * &qbar * free
        - diff.transpose() * e0 * (setup.cost.qdu[0] * u_prev))
        * (2.0 * su);
    (h, f)
}

#[test]
fn alpha_one_window_is_ordinary_mpc_scaled_by_t() {
    let mut r = rng(13);
    for indexing in [OutputIndexing::Next, OutputIndexing::Current] {
        let (d, m) = model(Discretization::Euler);
        let mut setup = paper_spec().mpc;
        setup.output_indexing = indexing;
        let ctrl = MpcController {
            alpha1: 1.0,
            alpha2: 1.0,
            scheme: FractionalScheme::Window,
            fuzzy: false,
        };
        let ir = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
            .unwrap()
            .ir;
        let nominal = setup.cost.weight_vector();
        for _ in 0..3 {
            let x = rand_vec(&mut r, 4, 0.2);
            let u_prev = r.random_range(-2000.0..2000.0);
            let (h, f) = qp_from_ir(&ir, &nominal, &x, u_prev, &vec![0.0; setup.np]);
            let (ho, fo) = ordinary_qp(&setup, &m, &x, u_prev);
            let t = d.t;
            assert!((&h - &ho * t).amax() <= 1e-10 * h.amax(), "H differs");
            assert!(
                (&f - &fo * t).amax() <= 1e-10 * f.amax().max(1e-12),
                "f differs"
            );
            // Same minimizer (unconstrained; the constraints do not depend on α).
            let z = h.clone().lu().solve(&(-&f)).unwrap();
            let zo = ho.clone().lu().solve(&(-&fo)).unwrap();
            assert!((&z - &zo).amax() <= 1e-9 * zo.amax().max(1e-12));
        }
        let fractional = MpcController {
            alpha1: 0.7,
            ..ctrl
        };
        let ir_f = build(ControllerKind::TsfoMpc, &setup, &d, &fractional, None)
            .unwrap()
            .ir;
        assert_eq!(ir.constraints, ir_f.constraints);
        assert_ne!(ir.h_basis, ir_f.h_basis);
    }
}

#[test]
fn no_preview_means_zero_preview_maps() {
    let (d, _) = model(Discretization::Zoh);
    let setup = paper_spec().mpc;
    let ctrl = MpcController {
        alpha1: 1.0,
        alpha2: 1.0,
        scheme: FractionalScheme::Window,
        fuzzy: false,
    };
    let ir = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
        .unwrap()
        .ir;
    assert!(!ir.preview);
    assert!(ir.fw_basis.iter().all(|m| m.data.iter().all(|&v| v == 0.0)));
    assert!(ir.constraints.bw.data.iter().all(|&v| v == 0.0));
    let mut with = setup.clone();
    with.road_preview = true;
    let ir = build(ControllerKind::Mpc, &with, &d, &ctrl, None)
        .unwrap()
        .ir;
    assert!(ir.fw_basis[0].data.iter().any(|&v| v != 0.0));
    assert!(ir.constraints.bw.data.iter().any(|&v| v != 0.0));
}

#[test]
fn bad_setup_is_an_error_not_a_panic() {
    let (d, _) = model(Discretization::Zoh);
    let ctrl = MpcController {
        alpha1: 1.0,
        alpha2: 1.0,
        scheme: FractionalScheme::Window,
        fuzzy: false,
    };
    let mut s = paper_spec().mpc;
    s.nc = s.np;
    assert!(build(ControllerKind::Mpc, &s, &d, &ctrl, None).is_err());
    let mut s = paper_spec().mpc;
    s.cost.outputs[0] = 9;
    assert!(build(ControllerKind::Mpc, &s, &d, &ctrl, None).is_err());
    let mut s = paper_spec().mpc;
    s.cost.q.pop();
    assert!(build(ControllerKind::Mpc, &s, &d, &ctrl, None).is_err());
    let mut s = paper_spec().mpc;
    s.cost.input_scale = vec![0.0];
    assert!(build(ControllerKind::Mpc, &s, &d, &ctrl, None).is_err());
}

#[test]
fn fixed_weights_carry_the_cost_combined_at_the_nominal_weights() {
    let (d, _) = model(Discretization::Zoh);
    let mut r = rng(31);
    let setup = random_setup(&mut r, OutputIndexing::Current, true);
    let ctrl = MpcController {
        alpha1: 0.8,
        alpha2: 0.6,
        scheme: FractionalScheme::Window,
        fuzzy: false,
    };
    let ir = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
        .unwrap()
        .ir;
    let synth::ir::Weighting::Fixed(cost) = &ir.weighting else {
        panic!("mpc must have fixed weights");
    };
    let q = &ir.nominal_weights;
    let sum = |start: DMatrix<f64>, bases: &[synth::ir::Matrix]| {
        bases
            .iter()
            .zip(q)
            .fold(start, |acc, (b, &qk)| acc + from_ir(b) * qk)
    };
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| {
        let scale = 1.0 + b.amax();
        assert!((a - b).amax() <= 1e-12 * scale, "{a} vs {b}");
    };
    let nv = ir.n_var;
    close(&from_ir(&cost.h), &sum(from_ir(&ir.h_const), &ir.h_basis));
    close(
        &from_ir(&cost.fx),
        &sum(DMatrix::zeros(nv, ir.nx), &ir.fx_basis),
    );
    close(
        &from_ir(&cost.fu),
        &sum(DMatrix::zeros(nv, 1), &ir.fu_basis),
    );
    close(
        &from_ir(&cost.fw),
        &sum(DMatrix::zeros(nv, ir.np), &ir.fw_basis),
    );
    // The scheduled controller keeps the bases only.
    let scheduled = build(ControllerKind::TsfoMpc, &setup, &d, &ctrl, None)
        .unwrap()
        .ir;
    assert_eq!(
        scheduled.weighting,
        synth::ir::Weighting::Scheduled { fuzzy: None }
    );
}

#[test]
fn normalized_rows_have_unit_max_entry_and_rebuild_a() {
    let (d, _) = model(Discretization::Euler);
    let mut r = rng(32);
    let setup = random_setup(&mut r, OutputIndexing::Next, true);
    let ctrl = MpcController {
        alpha1: 1.0,
        alpha2: 1.0,
        scheme: FractionalScheme::Window,
        fuzzy: false,
    };
    let c = build(ControllerKind::Mpc, &setup, &d, &ctrl, None)
        .unwrap()
        .ir
        .constraints;
    let (a, a_hat, scale) = (from_ir(&c.a), from_ir(&c.a_hat), from_ir(&c.row_scale));
    for i in 0..a.nrows() {
        if a.row(i).amax() == 0.0 {
            assert_eq!((a_hat.row(i).amax(), scale[i]), (0.0, 0.0), "zero row {i}");
            continue;
        }
        let max = a_hat.row(i).amax();
        assert!((max - 1.0).abs() <= 1e-15, "row {i}: max |â| = {max}");
        for j in 0..a.ncols() {
            let rebuilt = a_hat[(i, j)] / scale[i];
            assert!((rebuilt - a[(i, j)]).abs() <= 1e-15 * a.row(i).amax());
        }
    }
    let fa = from_ir(&c.fallback_a_hat);
    let fs = from_ir(&c.fallback_row_scale);
    for (r, &i) in c.fallback_rows.iter().enumerate() {
        assert_eq!(fa.row(r), a_hat.row(i));
        assert_eq!(fs[r], scale[i]);
    }
}
