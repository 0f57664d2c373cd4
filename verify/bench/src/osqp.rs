//! OSQP (feature `osqp`) on the recorded QPs: one problem set up once, then,
//! before each solve, `update_P` (only when H varies along the run),
//! `update_lin_cost`, `update_A` (only when A varies) and `update_upper_bound`;
//! OSQP warm-starts from the previous primal–dual solution (its default).
//!
//! `A z ≤ b` is given to OSQP as `−∞ ≤ A z ≤ b` (−1e30 is OSQP's infinity).
//!
//! The `osqp` crate 0.6 (OSQP 0.6.3) is used: its sources include the QDLDL
//! factorization, whereas `osqp-sys` 1.0 clones QDLDL from GitHub while it
//! builds, which an offline build cannot do.

use osqp::{CscMatrix, Problem, Settings, Status};

use super::solvers::{Answer, DenseQp, Outcome, SequenceSolver, Tolerance};

/// OSQP's representation of −∞.
const MINUS_INFINITY: f64 = -1e30;

/// Which settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// OSQP's defaults (eps_abs = eps_rel = 1e-3, no polishing), warm start.
    Default,
    /// eps_abs = eps_rel = 1e-6 with solution polishing, warm start.
    Tight,
}

impl Accuracy {
    fn settings(self) -> Settings {
        let s = Settings::default().verbose(false).warm_start(true);
        match self {
            Accuracy::Default => s,
            Accuracy::Tight => s.eps_abs(1e-6).eps_rel(1e-6).polish(true),
        }
    }
}

/// The upper triangle of `H`, every entry stored.
fn upper_triangle(qp: &DenseQp) -> CscMatrix<'static> {
    CscMatrix::from_row_iter_dense(qp.n, qp.n, qp.h.iter().copied()).into_upper_tri()
}

/// `A`, every entry stored.
fn dense_a(qp: &DenseQp) -> CscMatrix<'static> {
    CscMatrix::from_row_iter_dense(qp.m, qp.n, qp.a.iter().copied())
}

/// One OSQP problem for the whole run.
pub struct Osqp {
    accuracy: Accuracy,
    qps: Vec<DenseQp>,
    p: Vec<CscMatrix<'static>>,
    a: Vec<CscMatrix<'static>>,
    problem: Problem,
    p_varies: bool,
    a_varies: bool,
}

impl Osqp {
    /// For the QPs of one recorded run (`None` when there are none or OSQP
    /// rejects the setup).
    pub fn new(qps: &[DenseQp], accuracy: Accuracy) -> Option<Self> {
        let first = qps.first()?;
        let p: Vec<_> = qps.iter().map(upper_triangle).collect();
        let a: Vec<_> = qps.iter().map(dense_a).collect();
        let lower = vec![MINUS_INFINITY; first.m];
        let problem = Problem::new(
            &p[0],
            &first.f,
            &a[0],
            &lower,
            &first.b,
            &accuracy.settings(),
        )
        .ok()?;
        Some(Osqp {
            accuracy,
            p_varies: qps.iter().any(|q| q.h != first.h),
            a_varies: qps.iter().any(|q| q.a != first.a),
            qps: qps.to_vec(),
            p,
            a,
            problem,
        })
    }
}

impl SequenceSolver for Osqp {
    fn name(&self) -> String {
        match self.accuracy {
            Accuracy::Default => "OSQP, default eps 1e-3, warm".into(),
            Accuracy::Tight => "OSQP, eps 1e-6 + polish, warm".into(),
        }
    }
    fn tolerance(&self) -> Tolerance {
        // OSQP stops when the primal and dual residuals are below
        // eps_abs + eps_rel · (size of the terms): the rows of A are O(1), but
        // the dual residual scales with ‖H z‖ and H is ill-conditioned (cond(H)
        // up to 2e3 with the slack columns of vehicle_zoh), so at eps 1e-3 the
        // minimizer is only good to a few percent of the input range (seen:
        // 7e-2, i.e. 220 N; OSQP's default rho adaptation is timed, so the
        // error varies from run to run). With polishing the answer is exact.
        match self.accuracy {
            Accuracy::Default => Tolerance {
                z: 1.5e-1,
                violation: 1e-2,
            },
            Accuracy::Tight => Tolerance {
                z: 1e-4,
                violation: 1e-5,
            },
        }
    }
    fn solve(&mut self, i: usize) -> Answer {
        let qp = &self.qps[i];
        if self.p_varies {
            self.problem.update_P(&self.p[i]);
        }
        self.problem.update_lin_cost(&qp.f);
        if self.a_varies {
            self.problem.update_A(&self.a[i]);
        }
        self.problem.update_upper_bound(&qp.b);
        let status = self.problem.solve();
        let iterations = status.iter();
        let outcome = match status {
            Status::Solved(s) => Outcome::Solved(s.x().to_vec()),
            Status::PrimalInfeasible(_) => Outcome::Infeasible,
            Status::SolvedInaccurate(_) => Outcome::Failed("solved inaccurate".into()),
            Status::MaxIterationsReached(_) => Outcome::Failed("iteration limit".into()),
            Status::PrimalInfeasibleInaccurate(_) => {
                Outcome::Failed("primal infeasible (inaccurate)".into())
            }
            other => Outcome::Failed(format!("{other:?}")),
        };
        Answer {
            outcome,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Box QP with the closed-form answer `clamp(−f/h)`, solved twice in a row
    /// (the second after updates of H, f and b).
    #[test]
    fn box_qp_closed_form() {
        let qp = |h: [f64; 2], f: [f64; 2]| {
            DenseQp::from_arrays(
                &[[h[0], 0.0], [0.0, h[1]]],
                &f,
                &[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                &[1.0; 4],
            )
        };
        let qps = [qp([2.0, 1.0], [-10.0, 0.3]), qp([4.0, 2.0], [1.0, -1.0])];
        let exact = [[1.0, -0.3], [-0.25, 0.5]];
        let mut s = Osqp::new(&qps, Accuracy::Tight).unwrap();
        for (i, e) in exact.iter().enumerate() {
            let a = s.solve(i);
            let Outcome::Solved(z) = a.outcome else {
                panic!("{a:?}")
            };
            assert!(
                (z[0] - e[0]).abs() < 1e-6 && (z[1] - e[1]).abs() < 1e-6,
                "{z:?}"
            );
        }
    }
}
