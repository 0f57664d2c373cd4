//! The achievable-performance bound on the random road: the best any controller with
//! full state information and an unlimited force could do (H2 / LQ theory).
//!
//! # The stochastic model
//! The random road of the spec is filtered white noise, `żr = −a zr + b w`, `a = 2π n00 v`,
//! `b = 2π n0 √(Gq v)`, with `w` white of intensity `P` (the spec's `noise_power`: the
//! band-limited noise of variance `P/Δ` held over `Δ` approximates it). The plant
//! `ẋ = A x + B u + F żr` and the road together are the augmented system
//!
//! ```text
//! ξ = [x; zr],   ξ̇ = Aξ ξ + Bξ u + G w,
//! Aξ = [[A, −a F], [0, −a]],   Bξ = [B; 0],   G = √P · [b F; b],
//! ```
//!
//! and each metric (body acceleration, suspension deflection, tire load) is an output
//! `y_m = C_m ξ + D_m u`.
//!
//! # Variances under state feedback
//! For `u = −K ξ` with `Acl = Aξ − Bξ K` stable, the stationary covariance `Σ` solves the
//! Lyapunov equation `Acl Σ + Σ Aclᵀ + G Gᵀ = 0`, and `var y_m = (C_m − D_m K) Σ (C_m − D_m K)ᵀ`.
//!
//! # The frontier
//! For metric `i`: minimize `var y_i` subject to `var y_j ≤ var_passive y_j` for the other two.
//! Over full-information controllers this is a convex problem (in the covariance
//! parametrization), so Lagrangian duality is exact: for multipliers `λ ≥ 0` the inner
//! minimum of `var y_i + Σ λ_j var y_j` is an LQ problem whose optimal gain is the stabilizing
//! solution of a continuous algebraic Riccati equation (solved here by Newton–Kleinman
//! iteration from the passive car, `K = 0`), and the outer problem maximizes a concave
//! function of `λ` whose gradient is `var y_j − var_passive y_j`. Linear-Gaussian: no causal
//! controller, linear or not, that sees the state but not the road ahead does better; the
//! generated controllers also sample at `T`, limit the force and do not measure `zr`, so they
//! can only be worse — up to the scatter of a finite simulation.
//!
//! Every metric is scaled by its passive variance, so the weights and multipliers are O(1).
//!
//! # The noise intensity
//! The variances are linear in the noise intensity and the optimal gains do not depend on
//! it — except through the force's small regularization (`FORCE_WEIGHT`, 1e-9 N⁻²), which
//! made the LQ problems of a smooth road (`gq = 1e-8`) ill posed and those of an absurd one
//! overflow. So the model is solved with its noise column scaled to the intensity of the
//! paper's road (`gq = 6.4e-5 m³`, `n0 = 0.1/m`, 72 km/h, `noise_power = 1`: scale 1 there,
//! whose numbers do not change), and every RMS scaled back ([`RoadNoiseModel::noise_scale`]):
//! the bound of a road is its intensity's square root times the bound of the same road at the
//! paper's intensity, for every `gq` the spec accepts.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use spec::{Plant, Road};

use crate::discrete::Lti;
use crate::error::{Result, VerifyError};

/// The three metrics of the paper's tables, as plant output names.
pub const METRICS: [&str; 3] = ["body_acc", "susp_defl", "tire_load"];

/// Regularization of the force in the LQ problems, relative to the scaled metrics: keeps
/// each Riccati equation well posed when a multiplier is zero; it changes the bound by a
/// relative amount of that order.
const FORCE_WEIGHT: f64 = 1e-9;

/// The quarter car with its random road as one stochastic LTI system.
#[derive(Debug, Clone)]
pub struct RoadNoiseModel {
    /// `Aξ` ((n+1) × (n+1)).
    pub a: DMatrix<f64>,
    /// `Bξ` (n+1).
    pub b: DVector<f64>,
    /// `G` (n+1): the white-noise column, intensity included.
    pub g: DVector<f64>,
    /// `C_m` of each metric (rows, in [`METRICS`] order), over `ξ`.
    pub c: DMatrix<f64>,
    /// `D_m` of each metric.
    pub d: DVector<f64>,
    /// How much larger every RMS of the road's model is than that of this one, whose noise
    /// column `g` is scaled to the paper road's intensity (see the module docs; 1 for that
    /// road). [`RoadNoiseModel::variances`] includes it (its square).
    pub noise_scale: f64,
}

/// `2π n0 √(Gq v) · √P` of the paper's road (§4.1: `Gq = 6.4e-5 m³`, `n0 = 0.1/m`, at the
/// 72 km/h of `spec/vehicle.toml`, `P = 1`), computed as [`RoadNoiseModel::new`] computes a
/// road's, so that the scale of that road is exactly 1.
fn paper_noise_gain() -> f64 {
    std::f64::consts::TAU * 0.1 * (6.4e-5f64 * (72.0 / 3.6)).sqrt() * 1.0f64.sqrt()
}

impl RoadNoiseModel {
    /// The augmented system of `plant` on the random `road`, metrics by output name.
    pub fn new(plant: &Plant, road: &Road, metrics: &[&str]) -> Result<Self> {
        let Road::Random {
            gq,
            n0,
            n00,
            speed,
            noise_power,
            ..
        } = *road
        else {
            return Err(VerifyError::Spec(
                "the achievable-performance bound needs a random road".into(),
            ));
        };
        let all = [gq, n0, n00, speed, noise_power];
        if all.iter().any(|v| !v.is_finite() || *v < 0.0) || n00 * speed <= 0.0 {
            return Err(VerifyError::Spec(format!(
                "random road parameters out of range for the bound: {all:?}"
            )));
        }
        let tau = std::f64::consts::TAU;
        let road_a = tau * n00 * speed;
        let road_b = tau * n0 * (gq * speed).sqrt();
        let lti = Lti::continuous(plant)?;
        let n = lti.n();
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&lti.a);
        for i in 0..n {
            a[(i, n)] = -road_a * lti.f[i];
        }
        a[(n, n)] = -road_a;
        let mut b = DVector::zeros(n + 1);
        b.rows_mut(0, n).copy_from(&lti.b);
        let mut g = DVector::zeros(n + 1);
        g.rows_mut(0, n).copy_from(&(&lti.f * road_b));
        g[n] = road_b;
        g *= noise_power.sqrt();
        let gain = road_b * noise_power.sqrt();
        let to_paper = paper_noise_gain() / gain;
        if !(to_paper.is_finite() && to_paper > 0.0) {
            return Err(VerifyError::Spec(format!(
                "the random road's noise gain 2π n0 √(Gq v) √P = {gain:e} is not a positive \
                 finite number: no bound"
            )));
        }
        g *= to_paper;
        let mut c = DMatrix::zeros(metrics.len(), n + 1);
        let mut d = DVector::zeros(metrics.len());
        for (row, name) in metrics.iter().enumerate() {
            let Some(k) = plant.outputs.iter().position(|o| o == name) else {
                return Err(VerifyError::Spec(format!(
                    "the bound needs a plant output `{name}`"
                )));
            };
            c.view_mut((row, 0), (1, n)).copy_from(&lti.c.row(k));
            d[row] = lti.d[k];
        }
        Ok(RoadNoiseModel {
            a,
            b,
            g,
            c,
            d,
            noise_scale: 1.0 / to_paper,
        })
    }

    /// Number of augmented states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The stationary variance of every metric under `u = −K ξ`, or `None` when the
    /// closed loop is not stable.
    pub fn variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        let s2 = self.noise_scale * self.noise_scale;
        self.scaled_variances(k).map(|v| v * s2)
    }

    /// [`RoadNoiseModel::variances`] at the paper road's intensity (the model's `g`): what
    /// the frontier is computed on.
    fn scaled_variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        let acl = &self.a - &self.b * k.transpose();
        if !is_hurwitz(&acl) {
            return None;
        }
        let sigma = lyapunov(&acl, &(&self.g * self.g.transpose()))?;
        let ck = &self.c - &self.d * k.transpose();
        Some(DVector::from_fn(self.c.nrows(), |m, _| {
            let row = ck.row(m);
            (row * &sigma * row.transpose())[(0, 0)]
        }))
    }

    /// The LQ-optimal gain for the cost `E[Σ ρ_m y_m² + r u²]`: the stabilizing solution of
    /// the Riccati equation with cross term, by Newton–Kleinman iteration from `k0`
    /// (which must stabilize), or `None` if it does not converge.
    pub fn lq_gain(&self, rho: &[f64], r: f64, k0: &DVector<f64>) -> Option<DVector<f64>> {
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(rho));
        let q = self.c.transpose() * &w * &self.c;
        let cross = self.c.transpose() * &w * &self.d; // N (n)
        let rr = (self.d.transpose() * &w * &self.d)[(0, 0)] + r;
        if rr.is_nan() || rr <= 0.0 {
            return None;
        }
        let mut k = k0.clone();
        for _ in 0..200 {
            let acl = &self.a - &self.b * k.transpose();
            if !is_hurwitz(&acl) {
                return None;
            }
            // closed-loop cost  [I; −K]ᵀ [[Q, N], [Nᵀ, R]] [I; −K]
            let nk = &cross * k.transpose();
            let cost = &q - &nk - nk.transpose() + &k * k.transpose() * rr;
            let p = lyapunov(&acl.transpose(), &cost)?;
            let next = (p * &self.b + &cross) / rr;
            let change = (&next - &k).norm();
            k = next;
            if change <= 1e-12 * (1.0 + k.norm()) {
                return Some(k);
            }
        }
        None
    }
}

/// One point of the frontier: the best variance of one metric with the others held to
/// their passive values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontierPoint {
    /// The metric minimized.
    pub metric: String,
    /// RMS of every metric at the optimum, in [`METRICS`] order.
    pub rms: Vec<f64>,
    /// The passive RMS values, same order.
    pub passive_rms: Vec<f64>,
    /// The Lagrange multipliers of the held metrics at the optimum (0 = not binding).
    pub multipliers: Vec<f64>,
    /// RMS of the force the optimal controller applies, N (unlimited here).
    pub rms_force: f64,
    /// The optimal gain `u = −K ξ`, `ξ = [x; zr]`.
    pub gain: Vec<f64>,
}

impl FrontierPoint {
    /// RMS of the minimized metric relative to passive, as a % change.
    pub fn percent_vs_passive(&self) -> f64 {
        let i = METRICS.iter().position(|m| *m == self.metric).unwrap_or(0);
        100.0 * (self.rms[i] / self.passive_rms[i] - 1.0)
    }
}

/// The frontier point of every metric, in [`METRICS`] order.
pub fn frontier(model: &RoadNoiseModel) -> Result<Vec<FrontierPoint>> {
    (0..model.c.nrows()).map(|i| best(model, i)).collect()
}

/// Minimize metric `i` with the others at most passive (see the module docs).
pub fn best(model: &RoadNoiseModel, i: usize) -> Result<FrontierPoint> {
    let m = model.c.nrows();
    let zero = DVector::zeros(model.n());
    let passive = model
        .scaled_variances(&zero)
        .ok_or_else(|| VerifyError::Spec("the passive plant is not stable: no bound".into()))?;
    if passive.iter().any(|v| v.is_nan() || *v <= 0.0) {
        return Err(VerifyError::Spec(
            "a metric has zero passive variance: no bound relative to passive".into(),
        ));
    }
    let held: Vec<usize> = (0..m).filter(|&j| j != i).collect();
    let dual = Dual {
        model,
        passive: &passive,
        i,
        held: &held,
    };
    let lambda = dual.maximize()?;
    let solution = dual.solve(&lambda)?;
    let rms_force = force_rms(model, &solution.gain)?;
    let scale = model.noise_scale;
    Ok(FrontierPoint {
        metric: METRICS.get(i).unwrap_or(&"?").to_string(),
        rms: solution
            .variances
            .iter()
            .map(|v| v.sqrt() * scale)
            .collect(),
        passive_rms: passive.iter().map(|v| v.sqrt() * scale).collect(),
        multipliers: lambda,
        rms_force: rms_force * scale,
        gain: solution.gain.iter().copied().collect(),
    })
}

/// The frontier of every random-road scenario of `spec`, as Markdown.
pub fn report(spec: &spec::Spec) -> Result<String> {
    use std::fmt::Write;
    let mut s = String::new();
    let randoms: Vec<_> = spec
        .simulation
        .scenarios
        .iter()
        .filter(|sc| matches!(sc.road, Road::Random { .. }))
        .collect();
    if randoms.is_empty() {
        return Err(VerifyError::Spec(
            "the spec has no random-road scenario to bound".into(),
        ));
    }
    for sc in randoms {
        let model = RoadNoiseModel::new(&spec.plant, &sc.road, &METRICS)?;
        let points = frontier(&model)?;
        let _ = writeln!(
            s,
            "Achievable bound on `{}` (full-state linear feedback, no preview, unlimited force):\n",
            sc.name
        );
        let _ = writeln!(
            s,
            "| minimized | {} | RMS force (N) |",
            METRICS.map(|m| format!("RMS {m}")).join(" | ")
        );
        let _ = writeln!(s, "| --- |{} ---: |", " ---: |".repeat(METRICS.len()));
        let passive = points
            .first()
            .map(|p| p.passive_rms.clone())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| passive | {} | 0 |",
            passive
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        for p in &points {
            let cells: Vec<String> = p
                .rms
                .iter()
                .zip(&p.passive_rms)
                .map(|(v, q)| format!("{v:.4} ({:+.1}%)", 100.0 * (v / q - 1.0)))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} |",
                p.metric,
                cells.join(" | "),
                p.rms_force
            );
        }
        let _ = writeln!(s);
    }
    Ok(s)
}

/// RMS of `u = −K ξ` in closed loop, at the paper road's intensity (the model's `g`).
fn force_rms(model: &RoadNoiseModel, k: &DVector<f64>) -> Result<f64> {
    let acl = &model.a - &model.b * k.transpose();
    let sigma = lyapunov(&acl, &(&model.g * model.g.transpose()))
        .ok_or_else(|| VerifyError::Spec("singular Lyapunov equation".into()))?;
    Ok((k.transpose() * sigma * k)[(0, 0)].sqrt())
}

/// The LQ solution at given multipliers.
struct Solution {
    gain: DVector<f64>,
    variances: DVector<f64>,
}

/// The dual problem of one frontier point, in metrics scaled by their passive variance.
struct Dual<'a> {
    model: &'a RoadNoiseModel,
    passive: &'a DVector<f64>,
    i: usize,
    held: &'a [usize],
}

impl Dual<'_> {
    /// The inner LQ problem at multipliers `lambda` (one per held metric).
    fn solve(&self, lambda: &[f64]) -> Result<Solution> {
        let mut rho = vec![0.0; self.model.c.nrows()];
        rho[self.i] = 1.0 / self.passive[self.i];
        for (&j, &l) in self.held.iter().zip(lambda) {
            rho[j] = l / self.passive[j];
        }
        let zero = DVector::zeros(self.model.n());
        let fail =
            || VerifyError::Spec(format!("the LQ problem at λ = {lambda:?} has no solution"));
        let gain = self
            .model
            .lq_gain(&rho, FORCE_WEIGHT, &zero)
            .ok_or_else(fail)?;
        let variances = self.model.scaled_variances(&gain).ok_or_else(fail)?;
        Ok(Solution { gain, variances })
    }

    /// `var y_j / var_passive y_j − 1` of the held metrics (the dual gradient).
    fn slack(&self, lambda: &[f64]) -> Result<Vec<f64>> {
        let s = self.solve(lambda)?;
        Ok(self
            .held
            .iter()
            .map(|&j| s.variances[j] / self.passive[j] - 1.0)
            .collect())
    }

    /// The maximizing multipliers. The dual function is concave, so along each multiplier
    /// its derivative (the slack) is nonincreasing: nested bisections on the sign of the
    /// slacks (the outer one on the envelope derivative) find the maximizer, with a
    /// multiplier of 0 when its constraint holds there without it.
    fn maximize(&self) -> Result<Vec<f64>> {
        match self.held.len() {
            0 => Ok(Vec::new()),
            1 => Ok(vec![root(|l| Ok(self.slack(&[l])?[0]))?]),
            2 => {
                let inner = |l0: f64| root(|l1| Ok(self.slack(&[l0, l1])?[1]));
                let l0 = root(|l0| {
                    let l1 = inner(l0)?;
                    Ok(self.slack(&[l0, l1])?[0])
                })?;
                Ok(vec![l0, inner(l0)?])
            }
            _ => Err(VerifyError::Spec(
                "the bound holds at most two metrics to passive".into(),
            )),
        }
    }
}

/// The multiplier `λ ≥ 0` where a nonincreasing slack `s(λ)` crosses zero, or 0 when
/// `s(0) ≤ 0`: a decade bracket found outward from `λ = 1` (the metrics are scaled, so the
/// answer is O(1) unless a constraint barely binds), then bisection on `log λ`.
fn root(s: impl Fn(f64) -> Result<f64>) -> Result<f64> {
    if s(0.0)? <= 0.0 {
        return Ok(0.0);
    }
    let at = |e: f64| s(10f64.powf(e));
    let (mut lo, mut hi);
    if at(0.0)? > 0.0 {
        hi = 1.0;
        while at(hi)? > 0.0 {
            if hi >= 8.0 {
                return Err(VerifyError::Spec(
                    "no multiplier up to 1e8 holds a metric to passive".into(),
                ));
            }
            hi += 1.0;
        }
        lo = hi - 1.0;
    } else {
        lo = -1.0;
        while at(lo)? <= 0.0 {
            if lo <= -12.0 {
                return Ok(10f64.powf(lo));
            }
            lo -= 1.0;
        }
        hi = lo + 1.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if at(mid)? > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(10f64.powf(hi))
}

/// Whether every eigenvalue of `a` has a negative real part (false when `a`
/// is not finite or its Schur iteration does not converge within its bound).
fn is_hurwitz(a: &DMatrix<f64>) -> bool {
    if !a.iter().all(|v| v.is_finite()) {
        return false;
    }
    nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
        .is_some_and(|s| s.complex_eigenvalues().iter().all(|e| e.re < 0.0))
}

/// The solution `X` of `A X + X Aᵀ + Q = 0` (unique when `A` is Hurwitz), by the
/// Kronecker form `(I ⊗ A + A ⊗ I) vec X = −vec Q`, symmetrized.
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let op = eye.kronecker(a) + a.kronecker(&eye);
    let rhs = -DVector::from_column_slice(q.as_slice());
    let x = op.lu().solve(&rhs)?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&x + x.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_residual_vanishes() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -3.0, -0.5, 1.0, 0.0, 0.2, -4.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.3, 0.0, 0.3, 3.0]);
        let x = lyapunov(&a, &q).unwrap();
        let residual = &a * &x + &x * a.transpose() + &q;
        assert!(residual.norm() < 1e-12 * q.norm(), "{residual}");
    }

    #[test]
    fn first_order_variance_is_closed_form() {
        // ẋ = −a x + g w: var x = g²/(2a)
        let a = DMatrix::from_element(1, 1, -3.0);
        let q = DMatrix::from_element(1, 1, 0.25);
        let x = lyapunov(&a, &q).unwrap();
        assert!((x[(0, 0)] - 0.25 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn root_finds_the_crossing_and_zero() {
        let l = root(|l| Ok(2.0 - l)).unwrap();
        assert!((l - 2.0).abs() < 1e-9, "{l}");
        assert_eq!(root(|l| Ok(-1.0 - l)).unwrap(), 0.0);
    }
}
