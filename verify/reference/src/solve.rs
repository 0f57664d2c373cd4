//! Solving a dense QP `min ½zᵀHz + fᵀz s.t. Az ≤ b` with clarabel (tight
//! tolerances), then polishing the interior-point answer on its active set.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};

/// What clarabel concluded.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A minimizer and its multipliers (`λ ≥ 0`, one per row).
    Solved {
        /// The minimizer.
        z: DVector<f64>,
        /// Constraint multipliers.
        duals: DVector<f64>,
        /// Interior-point iterations.
        iterations: u32,
    },
    /// The constraints cannot all hold.
    Infeasible,
    /// Anything else (numerical trouble, non-convexity, iteration limit).
    Failed(String),
}

/// Solve with clarabel; on success the answer is refined by [`polish`].
pub fn solve(h: &DMatrix<f64>, f: &DVector<f64>, a: &DMatrix<f64>, b: &DVector<f64>) -> Outcome {
    let n = h.nrows();
    let m = a.nrows();
    if h.iter()
        .chain(f.iter())
        .chain(a.iter())
        .chain(b.iter())
        .any(|v| !v.is_finite())
    {
        return Outcome::Failed("non-finite QP data".into());
    }
    let upper: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { h[(i, j)] } else { 0.0 })
                .collect()
        })
        .collect();
    let rows: Vec<Vec<f64>> = (0..m).map(|i| a.row(i).iter().copied().collect()).collect();
    let p = CscMatrix::from(&upper);
    let a_csc = if m == 0 {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(&rows)
    };
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 400,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(m)];
    let mut solver =
        match DefaultSolver::new(&p, f.as_slice(), &a_csc, b.as_slice(), &cones, settings) {
            Ok(s) => s,
            Err(e) => return Outcome::Failed(format!("setup: {e}")),
        };
    solver.solve();
    let sol = &solver.solution;
    let z = DVector::from_column_slice(&sol.x);
    let duals = DVector::from_column_slice(&sol.z);
    let iterations = sol.iterations;
    match sol.status {
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Outcome::Infeasible
        }
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let z = polish(h, f, a, b, &z, &duals).unwrap_or(z);
            Outcome::Solved {
                z,
                duals,
                iterations,
            }
        }
        // stalled close to the answer: accept it only with an optimality certificate
        other => match polish(h, f, a, b, &z, &duals) {
            Some(z) => Outcome::Solved {
                z,
                duals,
                iterations,
            },
            None => Outcome::Failed(format!("{other:?}")),
        },
    }
}

/// Re-solve the KKT system on the active set of an interior-point answer
/// (rows whose multiplier exceeds their slack): `[H A_Sᵀ; A_S 0][z; λ] = [−f; b_S]`.
/// The polished point is returned only when it is feasible and its multipliers
/// are non-negative: then it satisfies the KKT conditions, a certificate of
/// global optimality for a convex QP. When the first guess of the active set is off (a
/// row whose interior-point multiplier and slack are both small, e.g. 3e-5 against 9e-7,
/// guessed active but with a negative multiplier once polished), the guess is corrected a
/// row at a time — the most negative multiplier dropped, else the most violated row added —
/// for at most `2·rows + 1` solves. `None` keeps the interior-point answer.
pub fn polish(
    h: &DMatrix<f64>,
    f: &DVector<f64>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    z: &DVector<f64>,
    duals: &DVector<f64>,
) -> Option<DVector<f64>> {
    let n = h.nrows();
    let slack = b - a * z;
    let mut active: Vec<usize> = (0..a.nrows()).filter(|&i| duals[i] > slack[i]).collect();
    let scale = 1.0 + b.amax();
    for _ in 0..=2 * a.nrows() {
        let k = active.len();
        let mut kkt = DMatrix::zeros(n + k, n + k);
        let mut rhs = DVector::zeros(n + k);
        kkt.view_mut((0, 0), (n, n)).copy_from(h);
        rhs.rows_mut(0, n).copy_from(&(-f));
        for (r, &i) in active.iter().enumerate() {
            for c in 0..n {
                kkt[(n + r, c)] = a[(i, c)];
                kkt[(c, n + r)] = a[(i, c)];
            }
            rhs[n + r] = b[i];
        }
        let sol = kkt.lu().solve(&rhs)?;
        if sol.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let zp = sol.rows(0, n).into_owned();
        let lambda = sol.rows(n, k);
        let dual_tol = 1e-9 * (1.0 + lambda.amax());
        let most_negative = (0..k)
            .filter(|&r| lambda[r] < -dual_tol)
            .min_by(|&p, &q| lambda[p].total_cmp(&lambda[q]));
        if let Some(r) = most_negative {
            active.remove(r);
            continue;
        }
        let residual = a * &zp - b;
        let most_violated = (0..a.nrows())
            .filter(|&i| residual[i] > 1e-9 * scale && !active.contains(&i))
            .max_by(|&p, &q| residual[p].total_cmp(&residual[q]));
        match most_violated {
            Some(i) => active.push(i),
            None if residual.iter().all(|v| *v <= 1e-9 * scale) => return Some(zp),
            None => return None,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box-constrained separable QP has a closed-form answer: clamp(−f/h).
    #[test]
    fn box_qp_closed_form() {
        let h = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 1.0, 4.0]));
        let f = DVector::from_vec(vec![-10.0, 0.3, 8.0]);
        let mut a = DMatrix::zeros(6, 3);
        for i in 0..3 {
            a[(2 * i, i)] = 1.0;
            a[(2 * i + 1, i)] = -1.0;
        }
        let b = DVector::from_element(6, 1.0);
        let Outcome::Solved { z, .. } = solve(&h, &f, &a, &b) else {
            panic!("not solved")
        };
        let exact = [1.0, -0.3, -1.0];
        for i in 0..3 {
            assert!((z[i] - exact[i]).abs() < 1e-12, "{z}");
        }
    }

    #[test]
    fn detects_infeasibility() {
        let h = DMatrix::identity(1, 1);
        let f = DVector::zeros(1);
        let a = DMatrix::from_row_slice(2, 1, &[1.0, -1.0]);
        let b = DVector::from_vec(vec![-1.0, -1.0]); // z ≤ −1 and z ≥ 1
        assert!(matches!(solve(&h, &f, &a, &b), Outcome::Infeasible));
    }

    #[test]
    fn non_finite_data_fails_cleanly() {
        let h = DMatrix::identity(1, 1);
        let f = DVector::from_vec(vec![f64::NAN]);
        let a = DMatrix::zeros(0, 1);
        let b = DVector::zeros(0);
        assert!(matches!(solve(&h, &f, &a, &b), Outcome::Failed(_)));
    }
}
