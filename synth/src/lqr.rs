//! The LQR baseline on the discrete model (MATH.md "LQR"), for any number of inputs.
//!
//! `J = Σ_k yᵀ Q y + uᵀ R u`, `y = C x + D u` the cost outputs, `Q`, `R` diagonal, so
//! `Q̄ = CᵀQC`, `N = CᵀQD`, `R̄ = R + DᵀQD`, and
//! `P = ÃᵀPÃ − (ÃᵀPB̃ + N)(R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ) + Q̄`,
//! `K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ)`.

use crate::discretize::Discrete;
use crate::error::SynthError;
use crate::linalg::spectral_radius;
use nalgebra::{DMatrix, DVector};

/// Doubling steps allowed; SDA converges quadratically, so 64 is generous.
const MAX_DOUBLINGS: usize = 64;
/// Relative change of P at which the doubling stops.
const TOLERANCE: f64 = 1e-14;

/// The weighted problem `(Ã, B̃, Q̄, N, R̄)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrProblem {
    /// Ã (n × n).
    pub a: DMatrix<f64>,
    /// B̃ (n × m).
    pub b: DMatrix<f64>,
    /// Q̄ = CᵀQC (n × n).
    pub q: DMatrix<f64>,
    /// N = CᵀQD (n × m).
    pub n: DMatrix<f64>,
    /// R̄ = R + DᵀQD (m × m).
    pub r: DMatrix<f64>,
}

/// The solved baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrDesign {
    /// Gain K (m × n), `u = −K x`.
    pub k: DMatrix<f64>,
    /// Riccati solution P.
    pub p: DMatrix<f64>,
    /// ρ(Ã − B̃K).
    pub spectral_radius: f64,
    /// Relative DARE residual ‖res‖/‖P‖.
    pub residual: f64,
    /// Doubling steps used.
    pub iterations: usize,
}

impl LqrProblem {
    /// Forms the weights for cost outputs `outputs` (plant output indices)
    /// with weights `q` and input weights `r` (one per input).
    pub fn new(
        model: &Discrete,
        outputs: &[usize],
        q: &[f64],
        r: &[f64],
    ) -> Result<Self, SynthError> {
        if outputs.len() != q.len() || outputs.iter().any(|&o| o >= model.p()) {
            return Err(SynthError::Dimension {
                what: "LQR output weights".into(),
                expected: format!("{} weights on outputs < {}", outputs.len(), model.p()),
                found: format!("{} weights", q.len()),
            });
        }
        let (n, m) = (model.n(), model.m());
        let mut c = DMatrix::zeros(outputs.len(), n);
        let mut d = DMatrix::zeros(outputs.len(), m);
        for (k, &o) in outputs.iter().enumerate() {
            c.row_mut(k).copy_from(&model.c.row(o));
            d.row_mut(k).copy_from(&model.d.row(o));
        }
        Self::weighted(&model.a, &model.b, &c, &d, q, r)
    }

    /// The weights of `J = Σ yᵀ diag(q) y + uᵀ diag(r) u` for `y = c x + d u` (the cost
    /// outputs' rows), any number of inputs (`b`: `n × m`, `d`: `p × m`, `r`: `m` weights).
    pub fn weighted(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: &DMatrix<f64>,
        q: &[f64],
        r: &[f64],
    ) -> Result<Self, SynthError> {
        let (n, m) = (a.nrows(), b.ncols());
        let sizes_agree = a.ncols() == n
            && b.nrows() == n
            && c.ncols() == n
            && c.nrows() == q.len()
            && d.nrows() == q.len()
            && d.ncols() == m
            && r.len() == m;
        if !sizes_agree {
            return Err(SynthError::Dimension {
                what: "LQR weights".into(),
                expected: format!(
                    "{} output weights and {m} input weights for A {n} × {n}",
                    c.nrows()
                ),
                found: format!("{} and {}", q.len(), r.len()),
            });
        }
        let qm = DMatrix::from_diagonal(&DVector::from_column_slice(q));
        let rm = DMatrix::from_diagonal(&DVector::from_column_slice(r));
        let ct_q = c.transpose() * &qm;
        Ok(Self {
            a: a.clone(),
            b: b.clone(),
            q: &ct_q * c,
            n: &ct_q * d,
            r: d.transpose() * &qm * d + rm,
        })
    }

    /// DARE residual `ÃᵀPÃ − (ÃᵀPB̃ + N)(R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ) + Q̄ − P`.
    pub fn residual(&self, p: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let s = &self.r + self.b.transpose() * p * &self.b;
        let m = self.a.transpose() * p * &self.b + &self.n;
        let s_inv = s.try_inverse()?;
        Some(self.a.transpose() * p * &self.a - &m * s_inv * m.transpose() + &self.q - p)
    }

    /// `K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ)`.
    pub fn gain(&self, p: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let s = &self.r + self.b.transpose() * p * &self.b;
        Some(s.try_inverse()? * (self.b.transpose() * p * &self.a + self.n.transpose()))
    }
}

/// Solves the DARE by the structured doubling algorithm (Chu, Fan, Lin 2005)
/// after removing the cross term: `A₀ = Ã − B̃R̄⁻¹Nᵀ`, `G₀ = B̃R̄⁻¹B̃ᵀ`,
/// `H₀ = Q̄ − NR̄⁻¹Nᵀ`; `H_k → P`.
pub fn dare(pr: &LqrProblem) -> Result<(DMatrix<f64>, usize), SynthError> {
    let singular = || SynthError::Singular {
        what: "LQR input weight R̄ = r + DᵀQD".into(),
    };
    let r_inv = pr.r.clone().try_inverse().ok_or_else(singular)?;
    let nn = pr.a.nrows();
    let eye = DMatrix::<f64>::identity(nn, nn);
    let mut a = &pr.a - &pr.b * &r_inv * pr.n.transpose();
    let mut g = &pr.b * &r_inv * pr.b.transpose();
    let mut h = &pr.q - &pr.n * &r_inv * pr.n.transpose();
    let mut change = f64::INFINITY;
    for it in 1..=MAX_DOUBLINGS {
        let lu = (&eye + &g * &h).lu();
        let (wa, wg) = match (lu.solve(&a), lu.solve(&g)) {
            (Some(wa), Some(wg)) => (wa, wg),
            _ => {
                return Err(SynthError::Singular {
                    what: "I + G·H in the doubling step".into(),
                });
            }
        };
        let h_next = &h + a.transpose() * &h * &wa;
        let g_next = &g + &a * wg * a.transpose();
        a = &a * wa;
        let h_next = (&h_next + h_next.transpose()) * 0.5;
        g = (&g_next + g_next.transpose()) * 0.5;
        change = (&h_next - &h).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        h = h_next;
        if !change.is_finite() {
            break;
        }
        if change <= TOLERANCE {
            return Ok((h, it));
        }
    }
    Err(SynthError::LqrNotConverged {
        iterations: MAX_DOUBLINGS,
        change,
    })
}

/// Solves the baseline: P, K and the closed-loop check ρ(Ã − B̃K) < 1.
pub fn lqr(
    model: &Discrete,
    outputs: &[usize],
    q: &[f64],
    r: &[f64],
) -> Result<LqrDesign, SynthError> {
    solve(&LqrProblem::new(model, outputs, q, r)?)
}

/// P (the DARE by [`dare`]), K, the relative residual and the closed-loop check
/// ρ(Ã − B̃K) < 1 of a weighted problem, any number of inputs.
pub fn solve(pr: &LqrProblem) -> Result<LqrDesign, SynthError> {
    let (p, iterations) = dare(pr)?;
    let singular = || SynthError::Singular {
        what: "R̄ + B̃ᵀPB̃".into(),
    };
    let k = pr.gain(&p).ok_or_else(singular)?;
    let res = pr.residual(&p).ok_or_else(singular)?;
    let residual = res.norm() / p.norm().max(f64::MIN_POSITIVE);
    let closed = &pr.a - &pr.b * &k;
    let rho = spectral_radius(&closed).unwrap_or(f64::INFINITY);
    let stable = rho < 1.0; // NaN counts as unstable
    if !stable {
        return Err(SynthError::LqrUnstable {
            spectral_radius: rho,
        });
    }
    Ok(LqrDesign {
        k,
        p,
        spectral_radius: rho,
        residual,
        iterations,
    })
}
