//! The definiteness check of H(q) over the scheduled weight box (§5).

mod common;

use common::*;
use nalgebra::SymmetricEigen;
use rand::Rng;
use spec::{FractionalScheme, MpcController};
use synth::SynthError;
use synth::diagnostics::hessian::scan;
use synth::ir::Severity;

#[test]
fn paper_spec_passes() {
    let ir = synth::synthesize(&paper_spec(), "paper").unwrap();
    let defs: Vec<_> = ir
        .diagnostics
        .iter()
        .filter(|d| d.code == "hessian-definite")
        .collect();
    assert_eq!(defs.len(), 2);
    assert!(defs.iter().all(|d| d.severity == Severity::Info));
    assert!(
        defs[1].message.contains("16 weight vertices"),
        "{}",
        defs[1].message
    );
}

#[test]
fn paper_scheme_with_small_alpha_is_refused() {
    let mut s = paper_spec();
    s.controllers.tsfo_mpc = Some(MpcController {
        alpha1: 0.2,
        alpha2: 0.2,
        scheme: FractionalScheme::Paper,
        fuzzy: true,
    });
    match synth::synthesize(&s, "paper") {
        Err(SynthError::IndefiniteHessian {
            controller,
            min_eigenvalue,
            ..
        }) => {
            assert_eq!(controller, "tsfo_mpc");
            assert!(min_eigenvalue < 0.0);
        }
        other => panic!("expected IndefiniteHessian, got {other:?}"),
    }
}

#[test]
fn negative_weight_is_refused() {
    let mut s = paper_spec();
    s.mpc.cost.qu = vec![-1.0];
    assert!(matches!(
        synth::synthesize(&s, "p"),
        Err(SynthError::IndefiniteHessian { .. })
    ));
    // A fuzzy table whose gain makes a scheduled weight negative.
    let mut s = paper_spec();
    let f = s.fuzzy.as_mut().unwrap();
    f.tables[3].gain = -1000.0; // qdu
    match synth::synthesize(&s, "p") {
        Err(SynthError::IndefiniteHessian {
            controller,
            weights,
            ..
        }) => {
            assert_eq!(controller, "tsfo_mpc");
            assert!(weights.contains("qdu = -"), "{weights}");
        }
        other => panic!("expected IndefiniteHessian, got {other:?}"),
    }
}

#[test]
fn literal_scheme_with_the_paper_weights_is_refused_for_any_alpha_below_one() {
    // A finding, not a choice: eq. 14 read literally puts a negative weight
    // on the first predicted output, and the paper's weights cannot absorb it.
    for alpha in [0.5, 0.9, 0.99] {
        for fuzzy in [false, true] {
            let mut s = paper_spec();
            s.controllers.tsfo_mpc = Some(MpcController {
                alpha1: alpha,
                alpha2: alpha,
                scheme: FractionalScheme::Paper,
                fuzzy,
            });
            assert!(
                matches!(
                    synth::synthesize(&s, "p"),
                    Err(SynthError::IndefiniteHessian { .. })
                ),
                "α = {alpha}, fuzzy = {fuzzy}"
            );
        }
    }
    // At α = 1 it is accepted; the earliest output weight is zero.
    let mut s = paper_spec();
    s.controllers.tsfo_mpc = Some(MpcController {
        alpha1: 1.0,
        alpha2: 1.0,
        scheme: FractionalScheme::Paper,
        fuzzy: true,
    });
    let ir = synth::synthesize(&s, "p").unwrap();
    let zero = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "zero-step-weights")
        .expect("info");
    assert!(zero.message.contains("y step 1"), "{}", zero.message);
}

#[test]
fn negative_step_weights_warn_when_h_stays_definite() {
    let mut s = paper_spec();
    s.mpc.cost.qu = vec![1.0];
    s.controllers.tsfo_mpc = Some(MpcController {
        alpha1: 0.95,
        alpha2: 1.0,
        scheme: FractionalScheme::Paper,
        fuzzy: false,
    });
    let ir = synth::synthesize(&s, "p").unwrap();
    let neg = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "negative-step-weights")
        .expect("warning");
    assert_eq!(neg.severity, Severity::Warning);
    assert!(
        neg.message.contains("tsfo_mpc") && neg.message.contains("y step 1"),
        "{}",
        neg.message
    );
}

#[test]
fn vertex_scan_bounds_every_interior_point() {
    // λ_min is concave in q: no point of the box can go below the vertex minimum.
    let s = paper_spec();
    let cont = synth::discretize::Continuous::from_plant(&s.plant).unwrap();
    let d = synth::discretize::discretize(&cont, s.sampling.t, s.sampling.discretization).unwrap();
    let ctrl = MpcController {
        alpha1: 0.5,
        alpha2: 0.5,
        scheme: FractionalScheme::Paper,
        fuzzy: false,
    };
    let design = synth::qp::build_mpc(
        synth::ir::ControllerKind::TsfoMpc,
        &s.mpc,
        &d,
        &["u".to_string()],
        &ctrl,
        None,
    )
    .unwrap();
    let bounds = vec![
        (0.0, 100.0),
        (5.0, 50.0),
        (50.0, 60.0),
        (-0.5, 0.2),
        (0.0, 2.0),
    ];
    let r = scan(&design.cost, &bounds).unwrap();
    assert_eq!(r.vertices, 32);
    let lmin = |q: &[f64]| {
        SymmetricEigen::new(design.cost.hessian(q))
            .eigenvalues
            .min()
    };
    // The reported minimum is attained at the reported vertex.
    assert!(close(lmin(&r.worst_weights), r.min_eigenvalue, 1e-9));
    let mut rng = rng(21);
    for _ in 0..500 {
        let q: Vec<f64> = bounds
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        assert!(lmin(&q) >= r.min_eigenvalue - 1e-9 * r.max_eigenvalue.abs());
    }
}
