//! The reference MPC step: the independently rebuilt QP ([`crate::qp`]) solved
//! with clarabel, with the generated controller's status logic (`synth/MATH.md`,
//! "Generated-controller behaviour").

use nalgebra::DVector;
use spec::{MpcController, Spec};

use crate::error::{Error, Result};
use crate::kind::{ControllerKind, Status};
use crate::qp::{Params, Qp, QpSetup};
use crate::solve::{self, Outcome};

/// A slack above this makes a solved step `SoftConstraintsActive`.
pub const SLACK_ACTIVE: f64 = 1e-9;

/// The reference controller of one MPC controller of a spec.
#[derive(Debug, Clone)]
pub struct Reference {
    /// The QP structure.
    pub setup: QpSetup,
}

/// The reference's answer for one step.
#[derive(Debug, Clone)]
pub struct RefDecision {
    /// The inputs to apply, one per plant input.
    pub u: Vec<f64>,
    /// The optimal moves u(k … k+Nc), move by move (every input of a move, then the next).
    pub moves: Vec<f64>,
    /// The slacks (zero when the fallback ran).
    pub slack: Vec<f64>,
    /// Why.
    pub status: Status,
    /// The QP that was solved (absent for `InvalidInput`).
    pub qp: Option<Qp>,
    /// Clarabel iterations (both solves when the fallback ran).
    pub iterations: u32,
    /// Whether the steady state of the reference is within the input bounds (true without
    /// references; false for a reference that is not finite).
    pub reachable: bool,
}

impl Reference {
    /// The reference for the `mpc` or `tsfo_mpc` controller of `spec`.
    pub fn new(spec: &Spec, kind: ControllerKind) -> Result<Self> {
        let controller = mpc_controller(spec, kind)?;
        Ok(Reference {
            setup: QpSetup::new(spec, &controller)?,
        })
    }

    /// One step at `p` (the weights are whatever the caller passes).
    pub fn step(&self, p: &Params) -> Result<RefDecision> {
        let s = &self.setup;
        let (m, nm, ns) = (s.m(), s.n_move_vars(), s.n_slack);
        let len = s.preview_len();
        let preview_bad =
            s.preview && (p.preview.len() < len || p.preview[..len].iter().any(|v| !v.is_finite()));
        let n_ref = s.reference_len();
        let reference_bad =
            p.reference.len() < n_ref || p.reference[..n_ref].iter().any(|v| !v.is_finite());
        let reachable = match &s.target {
            None => true,
            Some(t) => !reference_bad && t.reachable(&p.reference[..n_ref], &s.input_max),
        };
        let x_bad = p.x.len() != s.model.n()
            || p.u_prev.len() != m
            || p.x.iter().any(|v| !v.is_finite())
            || !s.u_prev_valid(p.u_prev);
        if x_bad || preview_bad || reference_bad {
            // passive: the reachable input nearest 0 (0 without rate bounds)
            let moves = if p.u_prev.len() == m {
                s.limited(&vec![0.0; nm], p.u_prev)
            } else {
                vec![0.0; nm]
            };
            return Ok(RefDecision {
                u: moves[..m].to_vec(),
                moves,
                slack: vec![0.0; ns],
                status: Status::InvalidInput,
                qp: None,
                iterations: 0,
                reachable,
            });
        }
        if p.weights.len() != s.n_weights() || p.weights.iter().any(|v| !v.is_finite()) {
            return Err(Error::Solver(format!("bad weights {:?}", p.weights)));
        }
        let qp = s.build(p);
        let (z, status, iterations) = match solve::solve(&qp.h, &qp.f, &qp.a, &qp.b) {
            Outcome::Solved { z, iterations, .. } => {
                let max_slack = z.rows(nm, ns).iter().fold(0.0f64, |m, v| m.max(*v));
                let status = if max_slack > SLACK_ACTIVE {
                    Status::SoftConstraintsActive
                } else {
                    Status::Optimal
                };
                (z, status, iterations)
            }
            Outcome::Infeasible => {
                let (z, iterations) = input_only(&qp)?;
                let mut full = DVector::zeros(nm + ns);
                full.rows_mut(0, nm).copy_from(&z);
                (full, Status::Infeasible, iterations)
            }
            Outcome::Failed(why) => return Err(Error::Solver(why)),
        };
        let moves = s.moves(z.as_slice());
        Ok(RefDecision {
            u: s.limited(&moves, p.u_prev)[..m].to_vec(),
            moves,
            // a violation, ≥ 0 as the generated controllers report it (the solver's rounding
            // can leave a slack a hair below 0)
            slack: z.rows(nm, ns).iter().map(|v| v.max(0.0)).collect(),
            status,
            qp: Some(qp),
            iterations,
            reachable,
        })
    }
}

/// The input-constrained optimum: the moves' block of the QP with the input rows (and the
/// rate rows) only.
fn input_only(qp: &Qp) -> Result<(DVector<f64>, u32)> {
    let nm = qp.n_moves;
    let h = qp.h.view((0, 0), (nm, nm)).into_owned();
    let f = qp.f.rows(0, nm).into_owned();
    let a = qp.a.view((0, 0), (qp.n_input_rows, nm)).into_owned();
    let b = qp.b.rows(0, qp.n_input_rows).into_owned();
    match solve::solve(&h, &f, &a, &b) {
        Outcome::Solved { z, iterations, .. } => Ok((z, iterations)),
        Outcome::Infeasible => Err(Error::Solver("input rows alone infeasible".into())),
        Outcome::Failed(why) => Err(Error::Solver(format!("fallback: {why}"))),
    }
}

/// The spec's settings of the `mpc` or `tsfo_mpc` controller.
pub fn mpc_controller(spec: &Spec, kind: ControllerKind) -> Result<MpcController> {
    let c = match kind {
        ControllerKind::Mpc => spec.controllers.mpc,
        ControllerKind::TsfoMpc => spec.controllers.tsfo_mpc,
        _ => None,
    };
    c.ok_or_else(|| Error::Spec(format!("spec `{}` has no {kind} controller", spec.name)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::paper_vehicle;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use spec::{Discretization, OutputIndexing, Softness};

    fn variants() -> Vec<(Spec, ControllerKind)> {
        let mut out = Vec::new();
        for kind in [ControllerKind::Mpc, ControllerKind::TsfoMpc] {
            for zoh in [false, true] {
                for current in [false, true] {
                    let mut s = paper_vehicle();
                    s.sampling.discretization = if zoh {
                        Discretization::Zoh
                    } else {
                        Discretization::Euler
                    };
                    s.mpc.output_indexing = if current {
                        OutputIndexing::Current
                    } else {
                        OutputIndexing::Next
                    };
                    s.mpc.road_preview = zoh; // exercise the preview path too
                    out.push((s, kind));
                }
            }
        }
        out
    }

    fn random_params(rng: &mut ChaCha8Rng, n_w: usize) -> (Vec<f64>, [f64; 1], Vec<f64>, Vec<f64>) {
        let x = vec![
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.05..0.05),
            rng.random_range(-0.01..0.01),
        ];
        let w: Vec<f64> = (0..10).map(|_| rng.random_range(-1.0..1.0)).collect();
        let q: Vec<f64> = (0..n_w).map(|_| rng.random_range(0.01..80.0)).collect();
        (x, [rng.random_range(-3000.0..3000.0)], w, q)
    }

    /// Brute force: J by direct rollout at random z equals ½zᵀHz + fᵀz + J(0),
    /// and A z − b equals the constraint residuals evaluated by rollout.
    #[test]
    fn quadratic_form_equals_rollout_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (spec, kind) in variants() {
            let r = Reference::new(&spec, kind).unwrap();
            for _ in 0..20 {
                let (x, u_prev, w, q) = random_params(&mut rng, r.setup.n_weights());
                let p = Params {
                    x: &x,
                    u_prev: &u_prev,
                    preview: &w,
                    weights: &q,
                    reference: &[],
                };
                let qp = r.setup.build(&p);
                let z = DVector::from_fn(r.setup.n_var(), |_, _| rng.random_range(-1.0..1.0));
                let direct = r.setup.cost(&p, z.as_slice());
                let quad = qp.objective(&z);
                assert!(
                    (direct - quad).abs() <= 1e-9 * direct.abs().max(1.0),
                    "{direct} vs {quad}"
                );
                let res = r.setup.constraint_residuals(&p, z.as_slice());
                let az = &qp.a * &z - &qp.b;
                assert_eq!(res.len(), az.len());
                for (a, b) in res.iter().zip(az.iter()) {
                    assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
                }
            }
        }
    }

    /// The mass–spring example following its stroke (`extra`: more `[mpc.cost]` keys).
    fn spring(extra: &str) -> Spec {
        let text = include_str!("../../../spec/examples/state_space.toml").replace(
            "qdu = 1e-3\n",
            &format!("qdu = 1e-3\nreference = [\"stroke\"]\n{extra}"),
        );
        spec::parse_str(&text, "spring.toml", None).unwrap_or_else(|d| panic!("{d}"))
    }

    /// With a reference, held or previewed: the steady state is the spring's closed form
    /// (`x̄ = (r, 0)`, `ū = k r = 1000 r`); J by rollout around it equals the quadratic form;
    /// a constant preview gives the held reference's QP; a reference the 50 N input cannot
    /// hold is unreachable, a NaN one invalid.
    #[test]
    fn the_cost_follows_the_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let held = Reference::new(&spring(""), ControllerKind::Mpc).unwrap();
        let t = held.setup.target.as_ref().unwrap();
        assert!(
            (t.x[(0, 0)] - 1.0).abs() < 1e-9 && t.x[(1, 0)].abs() < 1e-9,
            "{}",
            t.x
        );
        assert!((t.u[(0, 0)] - 1000.0).abs() < 1e-6, "{}", t.u);
        let previewed =
            Reference::new(&spring("reference_preview = true\n"), ControllerKind::Mpc).unwrap();
        let np = previewed.setup.np;
        assert_eq!(previewed.setup.reference_len(), np);
        for r in [&held, &previewed] {
            for _ in 0..20 {
                let x = [rng.random_range(-0.03..0.03), rng.random_range(-0.3..0.3)];
                let u_prev = [rng.random_range(-50.0..50.0)];
                let q = [1.0, 10.0, 1e-4, 1e-3];
                let reference: Vec<f64> = (0..r.setup.reference_len())
                    .map(|_| rng.random_range(-0.02..0.02))
                    .collect();
                let p = Params {
                    x: &x,
                    u_prev: &u_prev,
                    preview: &[],
                    weights: &q,
                    reference: &reference,
                };
                let qp = r.setup.build(&p);
                let z = DVector::from_fn(r.setup.n_var(), |_, _| rng.random_range(-1.0..1.0));
                let (direct, quad) = (r.setup.cost(&p, z.as_slice()), qp.objective(&z));
                assert!(
                    (direct - quad).abs() <= 1e-9 * direct.abs().max(1.0),
                    "{direct} vs {quad}"
                );
            }
        }
        fn params(reference: &[f64]) -> Params<'_> {
            Params {
                x: &[0.01, 0.0],
                u_prev: &[2.0],
                preview: &[],
                weights: &[1.0, 10.0, 1e-4, 1e-3],
                reference,
            }
        }
        let constant = vec![0.015; np];
        let (a, b) = (
            previewed.setup.build(&params(&constant)),
            held.setup.build(&params(&[0.015])),
        );
        assert!(
            (&a.f - &b.f).norm() <= 1e-12 * b.f.norm(),
            "{} vs {}",
            a.f,
            b.f
        );
        assert!(held.step(&params(&[0.04])).unwrap().reachable);
        let far = held.step(&params(&[0.06])).unwrap();
        assert!(!far.reachable && far.u[0].abs() <= 50.0, "{far:?}");
        let bad = held.step(&params(&[f64::NAN])).unwrap();
        assert_eq!((bad.status, bad.reachable), (Status::InvalidInput, false));
    }

    /// The reference minimizer satisfies the KKT conditions of the rollout cost:
    /// no feasible direction along the inactive set decreases J (checked by
    /// probing J and the constraints by rollout around the answer).
    #[test]
    fn reference_answer_is_a_local_minimum_of_the_rollout_cost() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let spec = paper_vehicle();
        let r = Reference::new(&spec, ControllerKind::Mpc).unwrap();
        for _ in 0..20 {
            let (x, u_prev, w, q) = random_params(&mut rng, r.setup.n_weights());
            let p = Params {
                x: &x,
                u_prev: &u_prev,
                preview: &w,
                weights: &q,
                reference: &[],
            };
            let d = r.step(&p).unwrap();
            let mut z: Vec<f64> = d.moves.iter().map(|u| u / r.setup.input_scale[0]).collect();
            z.extend(&d.slack);
            let j0 = r.setup.cost(&p, &z);
            assert!(
                r.setup
                    .constraint_residuals(&p, &z)
                    .iter()
                    .all(|v| *v < 1e-8)
            );
            for _ in 0..200 {
                let probe: Vec<f64> = z
                    .iter()
                    .map(|v| v + rng.random_range(-1e-3..1e-3))
                    .collect();
                if r.setup
                    .constraint_residuals(&p, &probe)
                    .iter()
                    .all(|v| *v <= 0.0)
                {
                    assert!(r.setup.cost(&p, &probe) >= j0 - 1e-9 * j0.abs().max(1.0));
                }
            }
        }
    }

    /// Hard constraints that cannot hold: the fallback (input rows only) answers,
    /// flagged `Infeasible`, equal to the unconstrained-output optimum clamped by the
    /// input bounds.
    #[test]
    fn infeasible_hard_constraints_fall_back_to_input_rows() {
        let mut spec = paper_vehicle();
        for c in &mut spec.mpc.constraints.outputs {
            c.softness = Softness::Hard;
        }
        spec.mpc.constraints.outputs[0].max = 1e-6; // a deflection bound no move can keep
        let r = Reference::new(&spec, ControllerKind::Mpc).unwrap();
        let x = [0.3, -0.2, 0.04, 0.002];
        let q = spec.mpc.cost.weight_vector();
        let p = Params {
            x: &x,
            u_prev: &[0.0],
            preview: &[],
            weights: &q,
            reference: &[],
        };
        let d = r.step(&p).unwrap();
        assert_eq!(d.status, Status::Infeasible);
        // same QP without output constraints
        let mut free = spec.clone();
        free.mpc.constraints.outputs.clear();
        let rf = Reference::new(&free, ControllerKind::Mpc).unwrap();
        let df = rf.step(&p).unwrap();
        assert_eq!(df.status, Status::Optimal);
        assert!(
            (d.u[0] - df.u[0]).abs() < 1e-6 * df.u[0].abs().max(1.0),
            "{:?} vs {:?}",
            d.u,
            df.u
        );
    }

    /// With rate bounds: `A z − b` equals the residuals by rollout (rate rows included), and
    /// the answer's first move is within `Δ` of `u_prev` and within the bound, for `u_prev`
    /// anywhere in the bound; a `u_prev` outside it is `InvalidInput`, the reachable input
    /// nearest 0.
    #[test]
    fn rate_rows_and_answers_keep_the_rate_bound() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut spec = paper_vehicle();
        spec.mpc.constraints.input_rate_max = Some(vec![4e4]); // 400 N per 10 ms
        let delta = 4e4 * spec.sampling.t;
        for kind in [ControllerKind::Mpc, ControllerKind::TsfoMpc] {
            let r = Reference::new(&spec, kind).unwrap();
            for _ in 0..20 {
                let (x, u_prev, w, q) = random_params(&mut rng, r.setup.n_weights());
                let p = Params {
                    x: &x,
                    u_prev: &u_prev,
                    preview: &w,
                    weights: &q,
                    reference: &[],
                };
                let qp = r.setup.build(&p);
                assert_eq!(qp.n_input_rows, 4 * r.setup.n_move_vars());
                let z = DVector::from_fn(r.setup.n_var(), |_, _| rng.random_range(-1.0..1.0));
                let res = r.setup.constraint_residuals(&p, z.as_slice());
                let az = &qp.a * &z - &qp.b;
                assert_eq!(res.len(), az.len());
                for (a, b) in res.iter().zip(az.iter()) {
                    assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
                }
                let d = r.step(&p).unwrap();
                assert!((d.u[0] - u_prev[0]).abs() <= delta * (1.0 + 1e-12), "{d:?}");
                assert!(d.u[0].abs() <= 3000.0);
            }
            let q = spec.mpc.cost.weight_vector();
            let d = r
                .step(&Params {
                    x: &[0.0; 4],
                    u_prev: &[3500.0],
                    preview: &[0.0; 10],
                    weights: &q,
                    reference: &[],
                })
                .unwrap();
            assert_eq!(d.status, Status::InvalidInput);
            assert_eq!(d.u, vec![3000.0 - delta]);
        }
    }

    #[test]
    fn non_finite_measurement_is_invalid_input() {
        let spec = paper_vehicle();
        let r = Reference::new(&spec, ControllerKind::Mpc).unwrap();
        let q = spec.mpc.cost.weight_vector();
        let x = [0.0, f64::NAN, 0.0, 0.0];
        let d = r
            .step(&Params {
                x: &x,
                u_prev: &[0.0],
                preview: &[],
                weights: &q,
                reference: &[],
            })
            .unwrap();
        assert_eq!((d.u, d.status), (vec![0.0], Status::InvalidInput));
    }
}
