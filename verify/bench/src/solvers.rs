//! The QPs of a recorded run as plain data, the solvers they are handed to,
//! and the check that every solver's answer matches the generated one.

/// `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`, dense, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseQp {
    /// Number of variables.
    pub n: usize,
    /// Number of constraint rows.
    pub m: usize,
    /// `n × n` Hessian, row-major (symmetric).
    pub h: Vec<f64>,
    /// Gradient, `n`.
    pub f: Vec<f64>,
    /// `m × n` constraint matrix, row-major.
    pub a: Vec<f64>,
    /// Right-hand side, `m`.
    pub b: Vec<f64>,
}

impl DenseQp {
    /// From the generated module's `qp_data` arrays.
    pub fn from_arrays<const NV: usize, const NC: usize>(
        h: &[[f64; NV]; NV],
        f: &[f64; NV],
        a: &[[f64; NV]; NC],
        b: &[f64; NC],
    ) -> Self {
        DenseQp {
            n: NV,
            m: NC,
            h: h.iter().flatten().copied().collect(),
            f: f.to_vec(),
            a: a.iter().flatten().copied().collect(),
            b: b.to_vec(),
        }
    }

    /// `H[i][j]`.
    pub fn h(&self, i: usize, j: usize) -> f64 {
        self.h[i * self.n + j]
    }

    /// `A[i][j]`.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    /// Objective `½ zᵀHz + fᵀz`.
    pub fn objective(&self, z: &[f64]) -> f64 {
        let mut j = 0.0;
        for i in 0..self.n {
            j += self.f[i] * z[i];
            for k in 0..self.n {
                j += 0.5 * z[i] * self.h(i, k) * z[k];
            }
        }
        j
    }

    /// The size of the objective's terms at `z`, `1 + ½ Σ|Hᵢⱼ zᵢ zⱼ| + Σ|fᵢ zᵢ|`: the
    /// scale of the rounding and stopping errors of any solver (the optimum `J`
    /// itself can be near 0 by cancellation).
    pub fn objective_scale(&self, z: &[f64]) -> f64 {
        let mut s = 1.0;
        for i in 0..self.n {
            s += (self.f[i] * z[i]).abs();
            for k in 0..self.n {
                s += 0.5 * (z[i] * self.h(i, k) * z[k]).abs();
            }
        }
        s
    }

    /// Largest violation `max(0, max_i (A z − b)_i)`.
    pub fn violation(&self, z: &[f64]) -> f64 {
        (0..self.m)
            .map(|i| (0..self.n).map(|k| self.a(i, k) * z[k]).sum::<f64>() - self.b[i])
            .fold(0.0, f64::max)
    }
}

/// What a solver answered for one QP.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A minimizer.
    Solved(Vec<f64>),
    /// The solver proved (to its tolerance) that the constraints cannot hold.
    Infeasible,
    /// Anything else: iteration limit, inaccurate solve, numerical failure.
    Failed(String),
}

/// One solver's answer for one QP.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// The outcome.
    pub outcome: Outcome,
    /// The solver's own iteration count (active-set, interior-point or ADMM).
    pub iterations: u32,
}

/// What "the same answer" means for a solver with a given accuracy: its
/// point is within `z` of the generated minimizer in the max norm and
/// violates no constraint by more than `violation`. (The objective difference
/// is reported, not checked: a point outside the constraints by a solver's
/// tolerance can sit below the optimum by that violation times a multiplier.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// `‖z − z_generated‖∞`.
    pub z: f64,
    /// Constraint violation `max (A z − b)` (the rows of `A z ≤ b` are O(1)).
    pub violation: f64,
}

/// A solver that works through the QPs of one recorded run, in order (so a
/// warm-started solver carries its state from one QP to the next).
pub trait SequenceSolver {
    /// Name shown in the tables.
    fn name(&self) -> String;
    /// How close to the generated answer this solver's answers must be.
    fn tolerance(&self) -> Tolerance;
    /// Solve QP number `i` of the sequence the solver was built for.
    fn solve(&mut self, i: usize) -> Answer;
}

/// How a solver's answers compare with the generated ones.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Agreement {
    /// QPs both solved.
    pub solved: usize,
    /// QPs both found infeasible.
    pub infeasible: usize,
    /// Largest `‖z − z_generated‖∞` over the QPs both solved.
    pub max_dz: f64,
    /// Largest relative objective difference.
    pub max_objective_rel: f64,
    /// Largest constraint violation of the solver's points.
    pub max_violation: f64,
}

impl Agreement {
    /// Both agreements together.
    pub fn merge(self, other: Agreement) -> Agreement {
        Agreement {
            solved: self.solved + other.solved,
            infeasible: self.infeasible + other.infeasible,
            max_dz: self.max_dz.max(other.max_dz),
            max_objective_rel: self.max_objective_rel.max(other.max_objective_rel),
            max_violation: self.max_violation.max(other.max_violation),
        }
    }
}

/// Compare a solver's answers with the generated solver's, QP by QP: both
/// must solve, with the solver's point within `tol` ([`Tolerance`]), or both
/// must find the QP infeasible. The error names the first QP that differs.
pub fn compare(
    qps: &[DenseQp],
    generated: &[Answer],
    other: &[Answer],
    tol: Tolerance,
) -> Result<Agreement, String> {
    if generated.len() != qps.len() || other.len() != qps.len() {
        return Err(format!(
            "{} QPs, {} generated answers, {} from the solver",
            qps.len(),
            generated.len(),
            other.len()
        ));
    }
    let mut agreement = Agreement::default();
    for (i, ((qp, g), o)) in qps.iter().zip(generated).zip(other).enumerate() {
        match (&g.outcome, &o.outcome) {
            (Outcome::Solved(zg), Outcome::Solved(zo)) => {
                if zg.len() != qp.n || zo.len() != qp.n {
                    return Err(format!("QP {i}: minimizer of the wrong length"));
                }
                let objective_rel =
                    (qp.objective(zo) - qp.objective(zg)).abs() / qp.objective_scale(zg);
                let violation = qp.violation(zo);
                let dz = zg
                    .iter()
                    .zip(zo)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let finite = zg.iter().chain(zo).all(|v| v.is_finite());
                if !(finite && dz <= tol.z && violation <= tol.violation) {
                    return Err(format!(
                        "QP {i}: ‖Δz‖∞ {dz:.3e} (≤ {:.1e} accepted), violation {violation:.3e} \
                         (≤ {:.1e}), relative objective difference {objective_rel:.3e}: \
                         generated {zg:?}, solver {zo:?}",
                        tol.z, tol.violation
                    ));
                }
                agreement = agreement.merge(Agreement {
                    solved: 1,
                    infeasible: 0,
                    max_dz: dz,
                    max_objective_rel: objective_rel,
                    max_violation: violation,
                });
            }
            (Outcome::Infeasible, Outcome::Infeasible) => agreement.infeasible += 1,
            (g, o) => {
                return Err(format!("QP {i}: generated {g:?}, solver {o:?}"));
            }
        }
    }
    Ok(agreement)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solved(z: &[f64]) -> Answer {
        Answer {
            outcome: Outcome::Solved(z.to_vec()),
            iterations: 1,
        }
    }

    /// `min ½‖z‖² − z₁ s.t. z₁ ≤ 0.5`: minimizer (0.5, 0), objective −0.375.
    fn qp() -> DenseQp {
        DenseQp::from_arrays(
            &[[1.0, 0.0], [0.0, 1.0]],
            &[-1.0, 0.0],
            &[[1.0, 0.0]],
            &[0.5],
        )
    }

    const TOL: Tolerance = Tolerance {
        z: 1e-3,
        violation: 1e-6,
    };

    #[test]
    fn compare_accepts_within_tolerance_and_reports_the_gap() {
        let qps = [qp(), qp()];
        let infeasible = |iterations| Answer {
            outcome: Outcome::Infeasible,
            iterations,
        };
        let g = [solved(&[0.5, 0.0]), infeasible(3)];
        // 1e-4 off along z₂: objective up by ½·1e-8, on a scale of
        // 1 + ½·0.25 + 0.5 = 1.625
        let o = [solved(&[0.5, 1e-4]), infeasible(9)];
        let a = compare(&qps, &g, &o, TOL).unwrap();
        assert_eq!((a.solved, a.infeasible), (1, 1));
        assert!((a.max_dz - 1e-4).abs() < 1e-15);
        assert!((a.max_objective_rel - 0.5e-8 / 1.625).abs() < 1e-15);
        assert_eq!(a.max_violation, 0.0);
        let near = Tolerance { z: 1e-5, ..TOL };
        let err = compare(&qps, &g, &o, near).unwrap_err();
        assert!(err.contains("‖Δz‖∞ 1.000e-4"), "{err}");
    }

    /// A point below the optimum is only possible outside the constraints.
    #[test]
    fn compare_rejects_infeasible_points() {
        let qps = [qp()];
        let g = [solved(&[0.5, 0.0])];
        let o = [solved(&[0.51, 0.0])];
        assert!(
            compare(&qps, &g, &o, TOL)
                .unwrap_err()
                .contains("violation 1.000e-2")
        );
    }

    #[test]
    fn compare_rejects_status_differences() {
        let qps = [qp()];
        let g = [solved(&[0.5, 0.0])];
        let o = [Answer {
            outcome: Outcome::Infeasible,
            iterations: 1,
        }];
        assert!(compare(&qps, &g, &o, TOL).is_err());
        let nan = [solved(&[f64::NAN, 0.0])];
        assert!(compare(&qps, &g, &nan, TOL).is_err());
        assert!(compare(&qps, &g, &[], TOL).is_err());
    }

    /// Objective and violation against hand-computed values.
    #[test]
    fn dense_qp_objective_and_violation() {
        let qp = DenseQp::from_arrays(
            &[[2.0, 1.0], [1.0, 4.0]],
            &[1.0, -1.0],
            &[[1.0, 0.0], [0.0, -1.0]],
            &[0.5, 0.0],
        );
        let z = [1.0, 2.0];
        // ½(2 + 2·1·2 + 4·4) + 1 − 2 = 11 − 1
        assert_eq!(qp.objective(&z), 10.0);
        assert_eq!(qp.violation(&z), 0.5);
        assert_eq!(qp.violation(&[0.0, 1.0]), 0.0);
    }
}
