//! The achievable-performance bounds on the random road: the best any controller with a
//! given information and an unlimited force could do (H2 / LQ theory), for two experiments.
//!
//! - [`RoadNoiseModel`]: the road driven by ideal continuous white noise, the controller
//!   acting in continuous time on the state `[x; zr]` — the textbook problem, not what verify
//!   simulates (kept for comparison: "continuous white noise").
//! - [`SampledModel`]: the road **as simulated** (band-limited noise held over each noise
//!   step), the force chosen every `T` and held, the metrics averaged over the plant steps as
//!   verify measures them, and optionally the road preview of the spec's controllers: the
//!   experiment `verify report` runs (`synth/MATH.md`, "The achievable bound").
//!
//! Both are stochastic LTI models under linear state feedback ([`Model`]); the frontier
//! and its Lagrangian dual below are the same for both.
//!
//! # The continuous stochastic model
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
//! For `u = −K ξ` with `Acl = Aξ − Bξ K` stable, the stationary covariance `Σ` solves the
//! Lyapunov equation `Acl Σ + Σ Aclᵀ + G Gᵀ = 0`, and `var y_m = (C_m − D_m K) Σ (C_m − D_m K)ᵀ`.
//!
//! # The frontier
//! For metric `i`: minimize `var y_i` subject to `var y_j ≤ ℓ_j` for the other two — `ℓ_j`
//! their passive variances for the frontier of each metric alone, or a controller's own
//! values for the best that metric could be beside that controller ([`best_holding`]).
//! Over the controllers with the model's information this is a convex problem (in the
//! covariance parametrization), so Lagrangian duality is exact: for multipliers `λ ≥ 0` the
//! inner minimum of `var y_i + Σ λ_j var y_j` is an LQ problem whose optimal gain is the
//! stabilizing solution of a Riccati equation (continuous: Newton–Kleinman iteration from the
//! passive car, `K = 0`; sampled: the discrete one, by doubling), and the outer problem
//! maximizes a concave function of `λ` whose gradient is `var y_j − ℓ_j`. Linear-Gaussian: no
//! causal controller, linear or not, with the same information does better; the generated
//! controllers also limit the force and do not measure `zr`, so they can only be worse — up
//! to the scatter of a finite simulation. Levels no controller of that information reaches
//! are reported as infeasible (no multiplier up to 1e8 meets them).
//!
//! Every metric is scaled by its passive variance, so the weights and multipliers are O(1).
//!
//! # The noise intensity
//! The variances are linear in the noise intensity and the optimal gains do not depend on
//! it — except through the force's small regularization (`FORCE_WEIGHT`, 1e-9 N⁻²), which
//! made the LQ problems of a smooth road (`gq = 1e-8`) ill posed and those of an absurd one
//! overflow. So the model is solved with its noise column scaled to the intensity of the
//! paper's road (`gq = 6.4e-5 m³`, `n0 = 0.1/m`, 72 km/h, `noise_power = 1`: scale 1 there,
//! whose numbers do not change), and every RMS scaled back ([`Model::noise_scale`]):
//! the bound of a road is its intensity's square root times the bound of the same road at the
//! paper's intensity, for every `gq` the spec accepts.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use spec::{Plant, Road};

use crate::discrete::Lti;
use crate::error::{Result, VerifyError};

mod sampled;
pub use sampled::{SampledModel, spec_preview};

/// The three metrics of the paper's tables, as plant output names.
pub const METRICS: [&str; 3] = ["body_acc", "susp_defl", "tire_load"];

/// Regularization of the force in the LQ problems, relative to the scaled metrics: keeps
/// each Riccati equation well posed when a multiplier is zero; it changes the bound by a
/// relative amount of that order.
const FORCE_WEIGHT: f64 = 1e-9;

/// The largest multiplier the dual tries before it calls a level infeasible.
const MAX_MULTIPLIER_DECADES: f64 = 8.0;

/// A stochastic LTI model of a plant on its random road under linear state feedback
/// `u = −K z` (`z` the model's state): what a frontier is computed on. The noise is at the
/// paper road's intensity ("scaled"); [`Model::noise_scale`] gives the road's own.
pub trait Model {
    /// Dimension of the state `z` the gain acts on.
    fn n(&self) -> usize;
    /// The metrics' names (plant outputs), in the order of every variance vector.
    fn names(&self) -> &[String];
    /// The stationary variance (mean square) of every metric under `u = −K z` at the
    /// paper road's intensity, or `None` when the closed loop is not stable.
    fn scaled_variances(&self, k: &DVector<f64>) -> Option<DVector<f64>>;
    /// The mean square of the force under `u = −K z`, same intensity.
    fn scaled_force_variance(&self, k: &DVector<f64>) -> Option<f64>;
    /// The gain minimizing `Σ ρ_m var y_m + r E[u²]`, or `None` when the Riccati equation
    /// has no stabilizing solution the solver finds.
    fn optimal_gain(&self, rho: &[f64], r: f64) -> Option<DVector<f64>>;
    /// How much larger every RMS of the road is than at the paper road's intensity.
    fn noise_scale(&self) -> f64;
    /// The variances of [`Model::scaled_variances`] at the road's own intensity.
    fn variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        let s2 = self.noise_scale() * self.noise_scale();
        self.scaled_variances(k).map(|v| v * s2)
    }
}

/// The first-order filter of a random road, its parameters checked.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RoadFilter {
    /// `a = 2π n00 v`, 1/s.
    pub a: f64,
    /// `b √P = 2π n0 √(Gq v) √P`: the gain of unit-intensity noise.
    pub gain: f64,
    /// The noise step Δ, s.
    pub noise_step: f64,
    /// `paper_noise_gain() / gain`: what the noise is multiplied by to reach the paper road's
    /// intensity.
    pub to_paper: f64,
}

impl RoadFilter {
    /// The filter of `road`, which must be a random road with usable parameters.
    pub fn new(road: &Road) -> Result<Self> {
        let Road::Random {
            gq,
            n0,
            n00,
            speed,
            noise_step,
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
        let gain = tau * n0 * (gq * speed).sqrt() * noise_power.sqrt();
        let to_paper = paper_noise_gain() / gain;
        if !(to_paper.is_finite() && to_paper > 0.0) {
            return Err(VerifyError::Spec(format!(
                "the random road's noise gain 2π n0 √(Gq v) √P = {gain:e} is not a positive \
                 finite number: no bound"
            )));
        }
        Ok(RoadFilter {
            a: tau * n00 * speed,
            gain,
            noise_step,
            to_paper,
        })
    }
}

/// The continuous model of a plant of one input (the bounds are computed for one force;
/// the reference `Lti` holds `B` and `D` as matrices of one column then).
fn one_input(plant: &Plant) -> Result<Lti> {
    let lti = Lti::continuous(plant)?;
    if lti.m() != 1 {
        return Err(VerifyError::Spec(format!(
            "the achievable bound is computed for plants of one input; this one has {}",
            lti.m()
        )));
    }
    Ok(lti)
}

/// The rows `C_m` and feedthroughs `D_m` of the named outputs of `lti` (one input).
fn metric_rows(plant: &Plant, lti: &Lti, metrics: &[&str]) -> Result<(DMatrix<f64>, DVector<f64>)> {
    let n = lti.n();
    let mut c = DMatrix::zeros(metrics.len(), n);
    let mut d = DVector::zeros(metrics.len());
    for (row, name) in metrics.iter().enumerate() {
        let Some(k) = plant.outputs.iter().position(|o| o == name) else {
            return Err(VerifyError::Spec(format!(
                "the bound needs a plant output `{name}`"
            )));
        };
        c.row_mut(row).copy_from(&lti.c.row(k));
        d[row] = lti.d[(k, 0)];
    }
    Ok((c, d))
}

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
    /// The metrics' names.
    pub names: Vec<String>,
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
        let filter = RoadFilter::new(road)?;
        let road_a = filter.a;
        // the noise gain at the paper road's intensity
        let road_b = filter.gain * filter.to_paper;
        let lti = one_input(plant)?;
        let n = lti.n();
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&lti.a);
        for i in 0..n {
            a[(i, n)] = -road_a * lti.f[i];
        }
        a[(n, n)] = -road_a;
        let mut b = DVector::zeros(n + 1);
        b.rows_mut(0, n).copy_from(&lti.b.column(0));
        let mut g = DVector::zeros(n + 1);
        g.rows_mut(0, n).copy_from(&(&lti.f * road_b));
        g[n] = road_b;
        let (cx, d) = metric_rows(plant, &lti, metrics)?;
        let mut c = DMatrix::zeros(metrics.len(), n + 1);
        c.view_mut((0, 0), (metrics.len(), n)).copy_from(&cx);
        Ok(RoadNoiseModel {
            a,
            b,
            g,
            c,
            d,
            noise_scale: 1.0 / filter.to_paper,
            names: metrics.iter().map(|m| m.to_string()).collect(),
        })
    }

    /// Number of augmented states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The stationary variance of every metric under `u = −K ξ`, or `None` when the
    /// closed loop is not stable.
    pub fn variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        Model::variances(self, k)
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

    /// The stationary covariance of `ξ` under `u = −K ξ` (paper intensity).
    fn covariance(&self, k: &DVector<f64>) -> Option<DMatrix<f64>> {
        let acl = &self.a - &self.b * k.transpose();
        if !is_hurwitz(&acl) {
            return None;
        }
        lyapunov(&acl, &(&self.g * self.g.transpose()))
    }
}

impl Model for RoadNoiseModel {
    fn n(&self) -> usize {
        self.a.nrows()
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn scaled_variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        let sigma = self.covariance(k)?;
        let ck = &self.c - &self.d * k.transpose();
        Some(DVector::from_fn(self.c.nrows(), |m, _| {
            let row = ck.row(m);
            (row * &sigma * row.transpose())[(0, 0)]
        }))
    }

    fn scaled_force_variance(&self, k: &DVector<f64>) -> Option<f64> {
        let sigma = self.covariance(k)?;
        Some((k.transpose() * sigma * k)[(0, 0)])
    }

    fn optimal_gain(&self, rho: &[f64], r: f64) -> Option<DVector<f64>> {
        self.lq_gain(rho, r, &DVector::zeros(self.n()))
    }

    fn noise_scale(&self) -> f64 {
        self.noise_scale
    }
}

/// One point of the frontier: the best variance of one metric with the others held at or
/// below given levels (their passive values, or a controller's).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontierPoint {
    /// The metric minimized.
    pub metric: String,
    /// Its index in the model's metrics.
    pub index: usize,
    /// RMS of every metric at the optimum, in the model's order.
    pub rms: Vec<f64>,
    /// The passive RMS values, same order.
    pub passive_rms: Vec<f64>,
    /// The RMS each metric was held to, relative to passive (1 = passive; the minimized
    /// metric's entry is NaN).
    pub held: Vec<f64>,
    /// The Lagrange multipliers of the held metrics at the optimum, model order, the
    /// minimized metric left out (0 = not binding).
    pub multipliers: Vec<f64>,
    /// RMS of the force the optimal controller applies, N (unlimited here).
    pub rms_force: f64,
    /// The optimal gain `u = −K z` over the model's state `z` (continuous: `[x; zr]`).
    pub gain: Vec<f64>,
}

impl FrontierPoint {
    /// RMS of the minimized metric relative to passive, as a % change.
    pub fn percent_vs_passive(&self) -> f64 {
        self.percent(self.index)
    }

    /// RMS of metric `j` at the optimum relative to passive, as a % change.
    pub fn percent(&self, j: usize) -> f64 {
        100.0 * (self.rms[j] / self.passive_rms[j] - 1.0)
    }
}

/// The frontier point of every metric (each alone, the others at most passive), in the
/// model's order.
pub fn frontier(model: &impl Model) -> Result<Vec<FrontierPoint>> {
    (0..model.names().len()).map(|i| best(model, i)).collect()
}

/// Minimize metric `i` with the others at most passive (see the module docs).
pub fn best(model: &impl Model, i: usize) -> Result<FrontierPoint> {
    let ones = vec![1.0; model.names().len()];
    best_holding(model, i, &ones)?.ok_or_else(|| {
        VerifyError::Spec(format!(
            "no multiplier up to 1e8 holds the other metrics to passive while minimizing `{}`",
            model.names().get(i).map_or("?", |s| s.as_str())
        ))
    })
}

/// Minimize metric `i` with every other metric `j` at most `ratio[j]` times its passive RMS
/// (`ratio[i]` is ignored), or `None` when no controller of the model's information reaches
/// those levels (infeasible).
pub fn best_holding(model: &impl Model, i: usize, ratio: &[f64]) -> Result<Option<FrontierPoint>> {
    let m = model.names().len();
    if i >= m || ratio.len() != m {
        return Err(VerifyError::Spec(format!(
            "metric {i} and {} held ratios for a model of {m} metrics",
            ratio.len()
        )));
    }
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
    if let Some(&j) = held
        .iter()
        .find(|&&j| !(ratio[j].is_finite() && ratio[j] > 0.0))
    {
        return Err(VerifyError::Spec(format!(
            "metric `{}` cannot be held to {} times its passive RMS",
            model.names()[j],
            ratio[j]
        )));
    }
    let levels: Vec<f64> = held
        .iter()
        .map(|&j| passive[j] * ratio[j] * ratio[j])
        .collect();
    let dual = Dual {
        model,
        passive: &passive,
        i,
        held: &held,
        levels: &levels,
    };
    let Some(lambda) = dual.maximize()? else {
        return Ok(None);
    };
    let solution = dual.solve(&lambda)?;
    let force = model
        .scaled_force_variance(&solution.gain)
        .ok_or_else(|| VerifyError::Spec("the optimal closed loop is not stable".into()))?;
    let scale = model.noise_scale();
    Ok(Some(FrontierPoint {
        metric: model.names()[i].clone(),
        index: i,
        rms: solution
            .variances
            .iter()
            .map(|v| v.sqrt() * scale)
            .collect(),
        passive_rms: passive.iter().map(|v| v.sqrt() * scale).collect(),
        held: (0..m)
            .map(|j| if j == i { f64::NAN } else { ratio[j] })
            .collect(),
        multipliers: lambda,
        rms_force: force.sqrt() * scale,
        gain: solution.gain.iter().copied().collect(),
    }))
}

/// The LQ solution at given multipliers.
struct Solution {
    gain: DVector<f64>,
    variances: DVector<f64>,
}

/// The dual problem of one frontier point, in metrics scaled by their passive variance
/// (the minimized one) and by their levels (the held ones).
struct Dual<'a, M: Model> {
    model: &'a M,
    passive: &'a DVector<f64>,
    i: usize,
    held: &'a [usize],
    /// The variance each held metric may reach, paper intensity.
    levels: &'a [f64],
}

impl<M: Model> Dual<'_, M> {
    /// The inner LQ problem at multipliers `lambda` (one per held metric).
    fn solve(&self, lambda: &[f64]) -> Result<Solution> {
        let mut rho = vec![0.0; self.passive.len()];
        rho[self.i] = 1.0 / self.passive[self.i];
        for ((&j, &l), level) in self.held.iter().zip(lambda).zip(self.levels) {
            rho[j] = l / level;
        }
        let fail =
            || VerifyError::Spec(format!("the LQ problem at λ = {lambda:?} has no solution"));
        let gain = self
            .model
            .optimal_gain(&rho, FORCE_WEIGHT)
            .ok_or_else(fail)?;
        let variances = self.model.scaled_variances(&gain).ok_or_else(fail)?;
        Ok(Solution { gain, variances })
    }

    /// `var y_j / ℓ_j − 1` of the held metrics (the dual gradient, scaled).
    fn slack(&self, lambda: &[f64]) -> Result<Vec<f64>> {
        let s = self.solve(lambda)?;
        Ok(self
            .held
            .iter()
            .zip(self.levels)
            .map(|(&j, level)| s.variances[j] / level - 1.0)
            .collect())
    }

    /// The maximizing multipliers, `None` when the levels are infeasible. The dual function
    /// is concave, so along each multiplier its derivative (the slack) is nonincreasing:
    /// nested root searches on the slacks (the outer one on the envelope derivative) find
    /// the maximizer, with a multiplier of 0 when its constraint holds there without it.
    fn maximize(&self) -> Result<Option<Vec<f64>>> {
        match self.held.len() {
            0 => Ok(Some(Vec::new())),
            1 => Ok(root(|l| Ok(Some(self.slack(&[l])?[0])))?.map(|l| vec![l])),
            2 => {
                let inner = |l0: f64| root(|l1| Ok(Some(self.slack(&[l0, l1])?[1])));
                let outer = root(|l0| match inner(l0)? {
                    Some(l1) => Ok(Some(self.slack(&[l0, l1])?[0])),
                    None => Ok(None),
                })?;
                let Some(l0) = outer else {
                    return Ok(None);
                };
                Ok(inner(l0)?.map(|l1| vec![l0, l1]))
            }
            _ => Err(VerifyError::Spec(
                "the bound holds at most two metrics".into(),
            )),
        }
    }
}

/// The multiplier `λ ≥ 0` where a nonincreasing slack `s(λ)` crosses zero, 0 when
/// `s(0) ≤ 0`, or `None` when `s` stays positive up to `λ = 1e8` (or `s` itself says
/// `None`): the level is out of reach. A decade bracket is found outward from `λ = 1` (the
/// metrics are scaled, so the answer is O(1) unless a constraint barely binds), then the
/// crossing by the Illinois variant of regula falsi on `log λ`, keeping the bracket; the
/// answer is the bracket's end where the constraint holds (`s ≤ 0`).
fn root(s: impl Fn(f64) -> Result<Option<f64>>) -> Result<Option<f64>> {
    match s(0.0)? {
        None => return Ok(None),
        Some(v) if v <= 0.0 => return Ok(Some(0.0)),
        Some(_) => {}
    }
    let at = |e: f64| s(10f64.powf(e));
    let Some(f_mid) = at(0.0)? else {
        return Ok(None);
    };
    // bracket [lo, hi] in log10 λ with s(lo) > 0 ≥ s(hi)
    let (mut lo, mut hi, mut f_lo, mut f_hi);
    if f_mid > 0.0 {
        (lo, f_lo) = (0.0, f_mid);
        hi = 1.0;
        loop {
            let Some(f) = at(hi)? else {
                return Ok(None);
            };
            if f <= 0.0 {
                f_hi = f;
                break;
            }
            if hi >= MAX_MULTIPLIER_DECADES {
                return Ok(None);
            }
            (lo, f_lo) = (hi, f);
            hi += 1.0;
        }
    } else {
        (hi, f_hi) = (0.0, f_mid);
        lo = -1.0;
        loop {
            let Some(f) = at(lo)? else {
                return Ok(None);
            };
            if f > 0.0 {
                f_lo = f;
                break;
            }
            if lo <= -12.0 {
                return Ok(Some(10f64.powf(lo)));
            }
            (hi, f_hi) = (lo, f);
            lo -= 1.0;
        }
    }
    // Illinois: the end that stays twice in a row has its value halved
    let (mut side, mut true_hi) = (0i8, f_hi);
    for _ in 0..100 {
        if hi - lo <= 1e-12 || true_hi.abs() <= 1e-13 {
            break;
        }
        let mut e = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(e > lo && e < hi) {
            e = 0.5 * (lo + hi);
        }
        let Some(f) = at(e)? else {
            return Ok(None);
        };
        if f > 0.0 {
            (lo, f_lo) = (e, f);
            if side == 1 {
                f_hi *= 0.5;
            }
            side = 1;
        } else {
            (hi, f_hi, true_hi) = (e, f, f);
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        }
    }
    Ok(Some(10f64.powf(hi)))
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

/// The solution `X` of the Stein equation `X = A X Aᵀ + Q` (the discrete Lyapunov
/// equation: the stationary covariance of `z⁺ = A z + e`, `cov e = Q`), by doubling,
/// `X = Σ_j A^j Q A^jᵀ` summed as `X ← X + A_k X A_kᵀ`, `A_{k+1} = A_k²`; `None` when
/// the series does not converge (`A` not Schur stable, or too close to the unit circle
/// for 64 doublings).
pub fn stein(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let mut x = q.clone();
    let mut ak = a.clone();
    for _ in 0..64 {
        let increment = &ak * &x * ak.transpose();
        x += &increment;
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        // largest entries (a norm of huge finite entries overflows to ∞ ≤ ∞)
        if increment.amax() <= 1e-16 * x.amax() {
            return Some((&x + x.transpose()) * 0.5);
        }
        ak = &ak * &ak;
    }
    None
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
        for target in [2.0, 3e-7, 4.5e5] {
            let l = root(|l| Ok(Some(target - l))).unwrap().unwrap();
            assert!((l / target - 1.0).abs() < 1e-9, "{l} vs {target}");
            // the constraint holds at the answer
            assert!(target - l <= 0.0);
        }
        // a steep, curved slack
        let l = root(|l| Ok(Some(1.0 / (1.0 + l).powi(3) - 0.01)))
            .unwrap()
            .unwrap();
        let exact = 100f64.cbrt() - 1.0;
        assert!((l / exact - 1.0).abs() < 1e-9, "{l} vs {exact}");
        assert_eq!(root(|l| Ok(Some(-1.0 - l))).unwrap(), Some(0.0));
        // a level no multiplier reaches: the slack tends to 0.5 > 0
        assert_eq!(root(|l| Ok(Some(0.5 + 1.0 / (1.0 + l)))).unwrap(), None);
    }

    /// `x⁺ = a x + e`: var x = q/(1 − a²); a matrix case against the Kronecker form
    /// `(I − A ⊗ A) vec X = vec Q`.
    #[test]
    fn stein_matches_closed_forms() {
        let x = stein(
            &DMatrix::from_element(1, 1, 0.9),
            &DMatrix::from_element(1, 1, 2.0),
        );
        assert!((x.unwrap()[(0, 0)] - 2.0 / (1.0 - 0.81)).abs() < 1e-12);
        let a = DMatrix::from_row_slice(3, 3, &[0.5, 0.4, 0.0, -0.3, 0.6, 0.2, 0.1, 0.0, 0.95]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.3, 0.0, 0.3, 3.0]);
        let x = stein(&a, &q).unwrap();
        let op = DMatrix::<f64>::identity(9, 9) - a.kronecker(&a);
        let v = op
            .lu()
            .solve(&DVector::from_column_slice(q.as_slice()))
            .unwrap();
        let exact = DMatrix::from_column_slice(3, 3, v.as_slice());
        assert!(
            (&x - &exact).norm() < 1e-11 * exact.norm(),
            "{x} vs {exact}"
        );
        assert!(max_abs_eigenvalue(&a) < 1.0);
        // unstable, scalar and slightly (ρ ≈ 1.014: the entries grow huge but finite before
        // they overflow): no answer
        let unstable = DMatrix::from_element(1, 1, 1.01);
        assert!(stein(&unstable, &DMatrix::from_element(1, 1, 1.0)).is_none());
        let slightly =
            DMatrix::from_row_slice(3, 3, &[0.5, 0.4, 0.0, -0.3, 0.6, 0.2, 0.1, 0.0, 0.99]);
        assert!(max_abs_eigenvalue(&slightly) > 1.0);
        assert!(stein(&slightly, &q).is_none());
    }

    fn max_abs_eigenvalue(a: &DMatrix<f64>) -> f64 {
        a.complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }
}
