//! The emitted dual active-set solver (`generated::<spec>::qp`) against clarabel (interior
//! point, tolerances 1e-11) on random strictly convex QPs of the emitted sizes and on the
//! generated controllers' own QPs: the same minimizer to 1e-8 relative, the same active set
//! (clarabel dual > 1e-7 ⇔ in the working set, degenerate rows aside), infeasibility reported
//! exactly when clarabel reports it, and warm starts that reproduce the cold answer in fewer
//! iterations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use synth_runtime::QpData;
use synth_runtime::qp::{self, QpStatus, Workspace};

/// A dense QP `min ½zᵀHz + fᵀz s.t. Az ≤ b` of fixed size.
#[derive(Clone)]
struct Qp<const NV: usize, const NC: usize> {
    h: [[f64; NV]; NV],
    f: [f64; NV],
    a: [[f64; NV]; NC],
    b: [f64; NC],
}

/// What clarabel says.
enum Reference {
    Solved {
        status: SolverStatus,
        z: Vec<f64>,
        duals: Vec<f64>,
    },
    Infeasible,
}

fn clarabel<const NV: usize, const NC: usize>(p: &Qp<NV, NC>) -> Reference {
    let upper: Vec<Vec<f64>> = (0..NV)
        .map(|i| {
            (0..NV)
                .map(|j| if j >= i { p.h[i][j] } else { 0.0 })
                .collect()
        })
        .collect();
    let rows: Vec<Vec<f64>> = p.a.iter().map(|r| r.to_vec()).collect();
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 500,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        tol_infeas_abs: 1e-11,
        tol_infeas_rel: 1e-11,
        tol_ktratio: 1e-9,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(
        &CscMatrix::from(&upper),
        &p.f,
        &CscMatrix::from(&rows),
        &p.b,
        &[NonnegativeConeT(NC)],
        settings,
    )
    .expect("clarabel setup");
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Reference::Solved {
            status: sol.status,
            z: sol.x.clone(),
            duals: sol.z.clone(),
        },
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Reference::Infeasible
        }
        other => panic!("clarabel: {other:?}"),
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A random SPD Hessian with condition number up to about 1e3.
fn random_h<const NV: usize>(rng: &mut ChaCha8Rng) -> [[f64; NV]; NV] {
    let r: [[f64; NV]; NV] = core::array::from_fn(|_| core::array::from_fn(|_| normal(rng)));
    let shift = 10f64.powf(rng.random_range(-3.0..0.0)) * NV as f64;
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            (0..NV).map(|k| r[i][k] * r[j][k]).sum::<f64>() + if i == j { shift } else { 0.0 }
        })
    })
}

/// A QP with a strictly feasible point `z0` whose unconstrained minimizer lies far away,
/// so that many constraints are active; some rows are nearly tight at `z0`.
fn feasible_qp<const NV: usize, const NC: usize>(rng: &mut ChaCha8Rng) -> Qp<NV, NC> {
    let h = random_h::<NV>(rng);
    let a: [[f64; NV]; NC] = core::array::from_fn(|_| {
        let scale = 10f64.powf(rng.random_range(-1.0..1.0));
        core::array::from_fn(|_| scale * normal(rng))
    });
    let z0: [f64; NV] = core::array::from_fn(|_| normal(rng));
    let b = core::array::from_fn(|i| {
        let az: f64 = (0..NV).map(|k| a[i][k] * z0[k]).sum();
        let margin = if rng.random_bool(0.5) {
            rng.random_range(1e-3..0.05)
        } else {
            rng.random_range(0.05..2.0)
        };
        az + margin
    });
    let far = 10f64.powf(rng.random_range(0.0..2.0));
    let target: [f64; NV] = core::array::from_fn(|k| z0[k] + far * normal(rng));
    let f = core::array::from_fn(|i| -(0..NV).map(|k| h[i][k] * target[k]).sum::<f64>());
    Qp { h, f, a, b }
}

/// A QP whose bounds are random around a point: often infeasible; with `pair`, rows 0 and 1
/// are the contradictory `z_0 ≤ −1`, `−z_0 ≤ −1`.
fn doubtful_qp<const NV: usize, const NC: usize>(rng: &mut ChaCha8Rng, pair: bool) -> Qp<NV, NC> {
    let mut p = feasible_qp::<NV, NC>(rng);
    for i in 0..NC {
        p.b[i] -= rng.random_range(0.0..1.5);
    }
    if pair && NC >= 2 {
        p.a[0] = [0.0; NV];
        p.a[1] = [0.0; NV];
        p.a[0][0] = 1.0;
        p.a[1][0] = -1.0;
        p.b[0] = -1.0;
        p.b[1] = -1.0;
    }
    p
}

fn objective<const NV: usize, const NC: usize>(p: &Qp<NV, NC>, z: &[f64]) -> f64 {
    (0..NV)
        .map(|i| p.f[i] * z[i] + 0.5 * z[i] * (0..NV).map(|k| p.h[i][k] * z[k]).sum::<f64>())
        .sum()
}

fn violation<const NV: usize, const NC: usize>(p: &Qp<NV, NC>, z: &[f64]) -> f64 {
    (0..NC)
        .map(|i| (0..NV).map(|k| p.a[i][k] * z[k]).sum::<f64>() - p.b[i])
        .fold(0.0, f64::max)
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Counts for the suite summary.
#[derive(Default, Debug)]
struct Tally {
    optimal: usize,
    infeasible: usize,
    active: usize,
    degenerate: usize,
    /// Clarabel returned `AlmostSolved`.
    almost: usize,
}

/// Solve cold, compare with clarabel; panics with the problem's description on a mismatch.
fn compare<const NV: usize, const NC: usize>(p: &Qp<NV, NC>, what: &str, tally: &mut Tally) {
    let mut ws = Workspace::<f64, NV, NC>::new();
    let ours = qp::solve(&p.h, &p.f, &p.a, &p.b, 1000, &mut ws);
    match clarabel(p) {
        Reference::Infeasible => {
            assert_eq!(
                ours.status,
                QpStatus::Infeasible,
                "{what}: clarabel says infeasible"
            );
            tally.infeasible += 1;
        }
        Reference::Solved { status, z, duals } => {
            assert_eq!(ours.status, QpStatus::Optimal, "{what}: clarabel solved it");
            if status != SolverStatus::Solved {
                // Clarabel stopped short of its tolerances: only ask for a feasible point at
                // least as good as clarabel's.
                let (mine, theirs) = (objective(p, &ours.z), objective(p, &z));
                assert!(
                    violation(p, &ours.z) <= 1e-9 * (1.0 + inf_norm(&p.b)),
                    "{what}"
                );
                assert!(
                    mine <= theirs + 1e-9 * theirs.abs().max(1.0),
                    "{what}: {mine} > {theirs}"
                );
                tally.almost += 1;
                return;
            }
            let scale = inf_norm(&z).max(1.0);
            for k in 0..NV {
                assert!(
                    (ours.z[k] - z[k]).abs() <= 1e-8 * scale,
                    "{what}: z[{k}] = {} vs clarabel {} ({status:?}, scale {scale}); cost {} vs {}, \
                     violation {} vs {}",
                    ours.z[k],
                    z[k],
                    objective(p, &ours.z),
                    objective(p, &z),
                    violation(p, &ours.z),
                    violation(p, &z),
                );
            }
            // Interior-point multipliers of inactive rows are small but not zero, and scale
            // with the problem: "dual > 1e-7" is read relative to the multiplier scale of the
            // row, |f| + |Hz| over the row's size; "slack > 0" relative to the row's size.
            // A row that is small in both (or in neither) is degenerate and not compared.
            let hz: Vec<f64> = (0..NV)
                .map(|i| (0..NV).map(|k| p.h[i][k] * z[k]).sum())
                .collect();
            let grad_scale = inf_norm(&p.f).max(inf_norm(&hz)).max(1e-300);
            for i in 0..NC {
                let slack = p.b[i] - (0..NV).map(|k| p.a[i][k] * z[k]).sum::<f64>();
                let row_size = inf_norm(&p.a[i]).max(1e-300);
                let dual_tol = 1e-7 * grad_scale / row_size;
                let slack_tol = 1e-7 * row_size.max(p.b[i].abs());
                let strongly_active = duals[i] > dual_tol && slack <= slack_tol;
                let clearly_inactive = duals[i] <= dual_tol && slack > slack_tol;
                let in_set = ws.active()[i];
                if strongly_active {
                    let ours_slack = p.b[i] - (0..NV).map(|k| p.a[i][k] * ours.z[k]).sum::<f64>();
                    assert!(
                        in_set,
                        "{what}: row {i} has clarabel dual {} (max {}) but is not in W; \
                         slack {slack} (ours {ours_slack})",
                        duals[i],
                        inf_norm(&duals)
                    );
                    tally.active += 1;
                } else if clearly_inactive {
                    assert!(
                        !in_set,
                        "{what}: row {i} is in W but clarabel's slack is {slack}"
                    );
                } else {
                    tally.degenerate += 1;
                }
            }
            tally.optimal += 1;
        }
    }
}

/// `n_feasible` constructed-feasible and `n_doubtful` possibly infeasible problems.
fn suite<const NV: usize, const NC: usize>(
    seed: u64,
    n_feasible: usize,
    n_doubtful: usize,
) -> Tally {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tally = Tally::default();
    for t in 0..n_feasible {
        let p = feasible_qp::<NV, NC>(&mut rng);
        compare(&p, &format!("NV={NV} NC={NC} feasible #{t}"), &mut tally);
    }
    for t in 0..n_doubtful {
        let p = doubtful_qp::<NV, NC>(&mut rng, t % 4 == 0);
        compare(&p, &format!("NV={NV} NC={NC} doubtful #{t}"), &mut tally);
    }
    tally
}

/// The emitted sizes (and two small ones): 2500 feasible problems, 1000 doubtful ones.
#[test]
fn random_problems_match_clarabel() {
    use generated::{mass_spring, vehicle, vehicle_zoh};
    let tallies = [
        suite::<{ vehicle::mpc::N_VAR }, { vehicle::mpc::N_CON }>(1, 700, 250),
        suite::<{ vehicle_zoh::tsfo_mpc::N_VAR }, { vehicle_zoh::tsfo_mpc::N_CON }>(2, 700, 250),
        suite::<{ mass_spring::mpc::N_VAR }, { mass_spring::mpc::N_CON }>(3, 500, 250),
        suite::<4, 8>(4, 300, 125),
        suite::<2, 20>(5, 300, 125),
    ];
    let total = tallies.iter().fold(Tally::default(), |mut acc, t| {
        acc.optimal += t.optimal;
        acc.infeasible += t.infeasible;
        acc.active += t.active;
        acc.degenerate += t.degenerate;
        acc.almost += t.almost;
        acc
    });
    eprintln!("{total:?}");
    assert!(total.optimal >= 2500, "{total:?}");
    assert!(
        total.almost * 50 < total.optimal,
        "clarabel is rarely accurate: {total:?}"
    );
    assert!(
        total.infeasible >= 300,
        "too few infeasible problems: {total:?}"
    );
    assert!(
        total.active >= 2 * total.optimal,
        "too few active constraints: {total:?}"
    );
    assert!(
        total.degenerate * 20 < total.active,
        "too many degenerate rows: {total:?}"
    );
}

/// The contradictory pair alone is always detected, whatever else the problem holds.
#[test]
fn contradictory_pair_is_infeasible() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..200 {
        let mut p = feasible_qp::<5, 12>(&mut rng);
        p.a[3] = [0.0; 5];
        p.a[7] = [0.0; 5];
        p.a[3][0] = 1.0;
        p.a[7][0] = -1.0;
        p.b[3] = -1.0;
        p.b[7] = -1.0;
        let mut ws = Workspace::new();
        let ours = qp::solve(&p.h, &p.f, &p.a, &p.b, 1000, &mut ws);
        assert_eq!(ours.status, QpStatus::Infeasible);
        assert!(matches!(clarabel(&p), Reference::Infeasible));
    }
}

/// The generated controllers' own QPs (random states, random scheduled weights) against
/// clarabel.
#[test]
fn controller_qps_match_clarabel() {
    use generated::{vehicle, vehicle_zoh};
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut tally = Tally::default();
    for t in 0..300 {
        let scale = 10f64.powf(rng.random_range(-3.0..-1.0));
        let x: [f64; 4] = core::array::from_fn(|_| scale * normal(&mut rng));
        let u_prev = rng.random_range(-3000.0..3000.0);
        let input = vehicle::tsfo_mpc::Input { x, u_prev };
        let mut weights = vehicle::tsfo_mpc::NOMINAL_WEIGHTS;
        for w in weights.iter_mut() {
            *w *= rng.random_range(0.2..2.0);
        }
        let QpData { h, f, a, b } = vehicle::tsfo_mpc::qp_data(&input, &weights);
        compare(
            &Qp { h, f, a, b },
            &format!("vehicle::tsfo_mpc #{t}"),
            &mut tally,
        );
        let QpData { h, f, a, b } = vehicle::mpc::qp_data(&vehicle::mpc::Input { x, u_prev });
        compare(
            &Qp { h, f, a, b },
            &format!("vehicle::mpc #{t}"),
            &mut tally,
        );
        let preview: [f64; vehicle_zoh::tsfo_mpc::NP] = core::array::from_fn(|_| normal(&mut rng));
        let input = vehicle_zoh::tsfo_mpc::Input { x, u_prev, preview };
        let QpData { h, f, a, b } = vehicle_zoh::tsfo_mpc::qp_data(&input, &weights);
        compare(
            &Qp { h, f, a, b },
            &format!("vehicle_zoh::tsfo_mpc #{t}"),
            &mut tally,
        );
    }
    eprintln!("{tally:?}");
    assert!(tally.active > 0 && tally.infeasible > 0, "{tally:?}");
}

/// A sequence of slowly changing problems (as in closed loop): warm-started solves give the
/// cold answer with fewer iterations in total.
#[test]
fn warm_start_gives_the_same_answer_faster() {
    const NV: usize = generated::vehicle_zoh::mpc::N_VAR;
    const NC: usize = generated::vehicle_zoh::mpc::N_CON;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (mut cold_total, mut warm_total) = (0u64, 0u64);
    for _ in 0..100 {
        let mut p = feasible_qp::<NV, NC>(&mut rng);
        let mut warm = Workspace::<f64, NV, NC>::new();
        for _ in 0..20 {
            for e in p.f.iter_mut() {
                *e *= 1.0 + 0.01 * normal(&mut rng);
            }
            for e in p.b.iter_mut() {
                *e += 1e-3 * rng.random_range(0.0..1.0);
            }
            let mut cold = Workspace::<f64, NV, NC>::new();
            let rc = qp::solve(&p.h, &p.f, &p.a, &p.b, 1000, &mut cold);
            let rw = qp::solve(&p.h, &p.f, &p.a, &p.b, 1000, &mut warm);
            assert_eq!(rc.status, QpStatus::Optimal);
            assert_eq!(rw.status, QpStatus::Optimal);
            let scale = inf_norm(&rc.z).max(1.0);
            for k in 0..NV {
                assert!(
                    (rc.z[k] - rw.z[k]).abs() <= 1e-9 * scale,
                    "{:?} vs {:?}",
                    rc.z,
                    rw.z
                );
            }
            assert_eq!(cold.active(), warm.active());
            cold_total += u64::from(rc.iterations);
            warm_total += u64::from(rw.iterations);
        }
    }
    eprintln!("iterations: cold {cold_total}, warm {warm_total}");
    assert!(
        2 * warm_total < cold_total,
        "cold {cold_total}, warm {warm_total}"
    );
}

/// A warm start from a working set that no longer fits (constraints whose multipliers come
/// out negative) is repaired, not trusted.
#[test]
fn stale_warm_start_is_validated() {
    const NV: usize = 4;
    const NC: usize = 16;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for t in 0..300 {
        let p = feasible_qp::<NV, NC>(&mut rng);
        let mut q = feasible_qp::<NV, NC>(&mut rng);
        q.a = p.a;
        let mut ws = Workspace::<f64, NV, NC>::new();
        let _ = qp::solve(&p.h, &p.f, &p.a, &p.b, 1000, &mut ws);
        // Flip the gradient: the old active set now has negative multipliers.
        for e in q.f.iter_mut() {
            *e = -*e;
        }
        let mut tally = Tally::default();
        let warm = qp::solve(&q.h, &q.f, &q.a, &q.b, 1000, &mut ws);
        let mut cold_ws = Workspace::<f64, NV, NC>::new();
        let cold = qp::solve(&q.h, &q.f, &q.a, &q.b, 1000, &mut cold_ws);
        assert_eq!(warm.status, cold.status, "#{t}");
        if cold.status == QpStatus::Optimal {
            let scale = inf_norm(&cold.z).max(1.0);
            for k in 0..NV {
                assert!((cold.z[k] - warm.z[k]).abs() <= 1e-9 * scale, "#{t}");
            }
            compare(&q, &format!("stale #{t}"), &mut tally);
        }
    }
}
