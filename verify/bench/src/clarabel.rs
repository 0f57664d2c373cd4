//! clarabel on the recorded QPs: a new solver per QP ("one-shot"), or one
//! solver whose P, q, A, b are overwritten before each solve ("reused").
//!
//! Both use clarabel's default settings (tolerances 1e-8) with the console
//! output off and presolve off (clarabel refuses data updates after presolve;
//! with finite `b` presolve would change nothing anyway). An interior-point
//! method cannot warm-start: reuse saves only the setup (allocation, symbolic
//! factorization, equilibration).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};

use super::solvers::{Answer, DenseQp, Outcome, SequenceSolver, Tolerance};

/// Accepted difference from the generated answer: clarabel stops at a relative
/// duality gap and residuals of 1e-8; near a weakly active constraint the
/// interior-point iterate is then ~1e-5 from the vertex (seen: 2.3e-5).
pub const TOLERANCE: Tolerance = Tolerance {
    z: 1e-4,
    violation: 1e-7,
};

/// The settings both variants use.
pub fn settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        ..DefaultSettings::default()
    }
}

/// The upper triangle of `H` with every entry stored (a fixed pattern, so
/// that any `H` of the sequence can overwrite it).
pub fn upper_triangle(qp: &DenseQp) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..qp.n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(qp.h(i, j));
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(qp.n, qp.n, colptr, rowval, nzval)
}

/// `A` with every entry stored, column by column.
pub fn dense_a(qp: &DenseQp) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..qp.n {
        for i in 0..qp.m {
            rowval.push(i);
            nzval.push(qp.a(i, j));
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(qp.m, qp.n, colptr, rowval, nzval)
}

/// The answer in a solver after `solve()`.
fn answer(solver: &DefaultSolver<f64>) -> Answer {
    let sol = &solver.solution;
    let outcome = match sol.status {
        SolverStatus::Solved => Outcome::Solved(sol.x.clone()),
        SolverStatus::PrimalInfeasible => Outcome::Infeasible,
        other => Outcome::Failed(format!("{other:?}")),
    };
    Answer {
        outcome,
        iterations: sol.iterations,
    }
}

/// The matrices of every QP, built before anything is timed.
struct Data {
    qps: Vec<DenseQp>,
    p: Vec<CscMatrix<f64>>,
    a: Vec<CscMatrix<f64>>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Data {
    fn new(qps: &[DenseQp]) -> Self {
        Data {
            qps: qps.to_vec(),
            p: qps.iter().map(upper_triangle).collect(),
            a: qps.iter().map(dense_a).collect(),
            cones: vec![NonnegativeConeT(qps.first().map_or(0, |q| q.m))],
        }
    }
}

/// A new clarabel solver (setup + solve) for every QP.
pub struct OneShot {
    data: Data,
}

impl OneShot {
    /// For the QPs of one recorded run.
    pub fn new(qps: &[DenseQp]) -> Self {
        OneShot {
            data: Data::new(qps),
        }
    }
}

impl SequenceSolver for OneShot {
    fn name(&self) -> String {
        "clarabel, new solver per QP".into()
    }
    fn tolerance(&self) -> Tolerance {
        TOLERANCE
    }
    fn solve(&mut self, i: usize) -> Answer {
        let d = &self.data;
        let qp = &d.qps[i];
        match DefaultSolver::new(&d.p[i], &qp.f, &d.a[i], &qp.b, &d.cones, settings()) {
            Ok(mut solver) => {
                solver.solve();
                answer(&solver)
            }
            Err(e) => Answer {
                outcome: Outcome::Failed(format!("setup: {e}")),
                iterations: 0,
            },
        }
    }
}

/// One clarabel solver for the whole run; before each solve, `update_P`
/// (only when H varies along the run), `update_q`, `update_A` (only when A
/// varies) and `update_b` overwrite its data in place.
pub struct Reused {
    data: Data,
    solver: DefaultSolver<f64>,
    p_varies: bool,
    a_varies: bool,
}

impl Reused {
    /// For the QPs of one recorded run (`None` when there are none or clarabel
    /// rejects the first one's setup).
    pub fn new(qps: &[DenseQp]) -> Option<Self> {
        let data = Data::new(qps);
        let first = data.qps.first()?;
        let solver = DefaultSolver::new(
            &data.p[0],
            &first.f,
            &data.a[0],
            &first.b,
            &data.cones,
            settings(),
        )
        .ok()?;
        let p_varies = qps.iter().any(|q| q.h != first.h);
        let a_varies = qps.iter().any(|q| q.a != first.a);
        Some(Reused {
            data,
            solver,
            p_varies,
            a_varies,
        })
    }
}

impl SequenceSolver for Reused {
    fn name(&self) -> String {
        "clarabel, one solver, data updates".into()
    }
    fn tolerance(&self) -> Tolerance {
        TOLERANCE
    }
    fn solve(&mut self, i: usize) -> Answer {
        let d = &self.data;
        let qp = &d.qps[i];
        let updated = (|| {
            if self.p_varies {
                self.solver.update_P(&d.p[i].nzval)?;
            }
            self.solver.update_q(&qp.f)?;
            if self.a_varies {
                self.solver.update_A(&d.a[i].nzval)?;
            }
            self.solver.update_b(&qp.b)
        })();
        if let Err(e) = updated {
            return Answer {
                outcome: Outcome::Failed(format!("data update: {e}")),
                iterations: 0,
            };
        }
        self.solver.solve();
        answer(&self.solver)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Box QP with the closed-form answer `clamp(−f/h)`, then a second QP with a
    /// different `H`, `f`, `A`, `b` solved by the reused solver after updates.
    #[test]
    fn one_shot_and_reused_agree_with_closed_form() {
        let qp = |h: [f64; 2], f: [f64; 2], s: f64| {
            DenseQp::from_arrays(
                &[[h[0], 0.0], [0.0, h[1]]],
                &f,
                &[[s, 0.0], [-s, 0.0], [0.0, s], [0.0, -s]],
                &[1.0; 4],
            )
        };
        let qps = [
            qp([2.0, 1.0], [-10.0, 0.3], 1.0),
            qp([4.0, 2.0], [1.0, -1.5], 2.0),
        ];
        // clamp(−f/h, ±1/s)
        let exact = [[1.0, -0.3], [-0.25, 0.5]];
        let mut one = OneShot::new(&qps);
        let mut reused = Reused::new(&qps).unwrap();
        for (i, e) in exact.iter().enumerate() {
            for s in [one.solve(i), reused.solve(i)] {
                let Outcome::Solved(z) = s.outcome else {
                    panic!("{s:?}")
                };
                assert!(
                    (z[0] - e[0]).abs() < 1e-7 && (z[1] - e[1]).abs() < 1e-7,
                    "{z:?}"
                );
            }
        }
    }

    #[test]
    fn reports_infeasibility() {
        let qps = [DenseQp::from_arrays(
            &[[1.0]],
            &[0.0],
            &[[1.0], [-1.0]],
            &[-1.0, -1.0],
        )];
        assert_eq!(OneShot::new(&qps).solve(0).outcome, Outcome::Infeasible);
    }
}
