//! The random road as verify simulates it, the force chosen every `T` and held, the
//! metrics averaged over the plant steps: the stochastic model of the experiment
//! `verify report` runs, without or with road preview (`synth/MATH.md`, "The achievable
//! bound").
//!
//! # The period map
//! Within the controller period `k` (`t_k = kT`, `T = M h`, `h` the plant step) the road
//! is driven by the `q = T/Δ` noise samples `w_k ∈ ℝ^q` held over the noise steps `Δ`
//! (i.i.d., variance `P/Δ`), so the road at each plant step is
//! `zr(t_k + i h) = α_i zr_k + β_iᵀ w_k` (the filter's exact solution,
//! `α_i = e^{−a i h}`, `β_i,j = b ∫ e^{−a(ih − s)} ds` over the part of noise step `j` before
//! `ih`), and the simulator's plant step `x⁺ = Ad x + Bd u + Fd (zr⁺ − zr)/h` gives
//! `x(t_k + i h) = X_i x_k + Z_i zr_k + U_i u_k + W_i w_k` by recursion. The metric at that
//! plant step is `C x + D u`; verify's RMS is over the plant steps, so the period's cost of
//! metric `m` is the mean of `E[y_m²]` over `i = 0 … M−1`.
//!
//! # The information
//! With a preview of `L` periods the controller knows at `t_k` the road up to `t_{k+L}`, i.e.
//! the innovations `ν_{k+j} = zr_{k+j+1} − α_M zr_{k+j} = β_Mᵀ w_{k+j}`, `j < L` (the preview
//! sensor's `w(k+j) = (zr_{k+j+1} − zr_{k+j})/T` and `zr_k` give them). Splitting
//! `w_k = ν_k β_M/|β_M|² + r_k` with `r_k` independent of `ν_k` (Gaussian, covariance
//! `(P/Δ)(I − β_M β_Mᵀ/|β_M|²)`), the state `z_k = [x_k; zr_k; ν_k … ν_{k+L−1}]` has the
//! dynamics `z_{k+1} = Φ z_k + Γ u_k + e_k` with `e_k = [W_M r_k; 0; 0 … 0; ν_{k+L}]`
//! independent of `z_k` and of everything the controller knew: a full-information LQ
//! problem, `u = −K z` optimal. Without preview (`L = 0`), `z_k = [x_k; zr_k]` and the whole
//! `w_k` is the new noise.

use nalgebra::{DMatrix, DVector};
use spec::{Road, Spec};

use super::{Model, RoadFilter, metric_rows, one_input, stein};
use crate::error::{Result, VerifyError};
use crate::sim::Timing;

/// The quarter car (any plant of the spec) on the road as simulated, controlled every `T`.
#[derive(Debug, Clone)]
pub struct SampledModel {
    /// `Φ`: the state one period later, `z = [x; zr; ν_k … ν_{k+L−1}]`.
    pub phi: DMatrix<f64>,
    /// `Γ`: the held force's column.
    pub gamma: DVector<f64>,
    /// The covariance of the period's new noise `e_k` (paper road's intensity).
    pub noise: DMatrix<f64>,
    /// Per metric: the period's mean of `y²` over the plant steps, as a quadratic form of
    /// `[z; u]` (its part that depends on what the controller knows).
    pub cost: Vec<DMatrix<f64>>,
    /// Per metric: what the noise the controller cannot know adds to that mean (paper
    /// road's intensity).
    pub floor: Vec<f64>,
    /// `T`, s.
    pub period: f64,
    /// Plant steps per period, `M = T/h`.
    pub plant_steps: usize,
    /// Noise steps per period, `q = T/Δ`.
    pub noise_steps: usize,
    /// Preview length `L`, periods.
    pub preview: usize,
    /// As [`super::RoadNoiseModel::noise_scale`].
    pub noise_scale: f64,
    /// The metrics' names.
    pub names: Vec<String>,
}

/// The preview the spec's MPC controllers receive: `Np` periods with `mpc.road_preview`,
/// none without.
pub fn spec_preview(spec: &Spec) -> usize {
    if spec.mpc.road_preview {
        spec.mpc.np
    } else {
        0
    }
}

impl SampledModel {
    /// The model of `spec`'s plant on the random `road` with a preview of `preview` periods,
    /// metrics by output name. The sampling period must be a whole number of noise steps.
    pub fn new(spec: &Spec, road: &Road, preview: usize, metrics: &[&str]) -> Result<Self> {
        let filter = RoadFilter::new(road)?;
        let period = spec.sampling.t;
        let timing = Timing::new(spec, period)?;
        let (h, steps) = (timing.h, timing.per_period);
        let delta = filter.noise_step;
        let ratio = period / delta;
        let q = ratio.round();
        if !(delta > 0.0 && q >= 1.0 && (ratio - q).abs() <= 1e-6 * ratio) {
            return Err(VerifyError::Spec(format!(
                "the sampled bound needs the sampling period T = {period} s to be a whole \
                 number of noise steps (noise_step = {delta} s): a noise sample held across a \
                 sampling instant is not modelled"
            )));
        }
        let q = q as usize;
        let lti = one_input(&spec.plant)?;
        let (c, d) = metric_rows(&spec.plant, &lti, metrics)?;
        let step = lti.zoh(h);
        let n = lti.n();
        let a = filter.a;
        let gain = filter.gain * filter.to_paper;
        let var_w = 1.0 / delta; // unit intensity, held over Δ
        // zr(t) = α zr_k + βᵀ w_k, t from the period's start
        let road_at = |t: f64| -> (f64, DVector<f64>) {
            let beta = DVector::from_fn(q, |j, _| {
                let s0 = j as f64 * delta;
                let s1 = ((j + 1) as f64 * delta).min(t);
                if s1 <= s0 {
                    0.0
                } else {
                    gain * (-a * (t - s1)).exp() * -(-a * (s1 - s0)).exp_m1() / a
                }
            });
            ((-a * t).exp(), beta)
        };
        // x(t_k + i h) = X x_k + Z zr_k + U u_k + W w_k, i = 0 … M
        let mut x_map = DMatrix::<f64>::identity(n, n);
        let mut z_map = DVector::<f64>::zeros(n);
        let mut u_map = DVector::<f64>::zeros(n);
        let mut w_map = DMatrix::<f64>::zeros(n, q);
        let (mut alpha, mut beta) = road_at(0.0);
        let mut sub_steps = Vec::with_capacity(steps);
        for i in 0..steps {
            sub_steps.push((x_map.clone(), z_map.clone(), u_map.clone(), w_map.clone()));
            let (alpha_next, beta_next) = road_at((i + 1) as f64 * h);
            x_map = &step.a * &x_map;
            z_map = &step.a * &z_map + &step.f * ((alpha_next - alpha) / h);
            u_map = &step.a * &u_map + step.b.column(0);
            w_map = &step.a * &w_map + &step.f * ((&beta_next - &beta).transpose() / h);
            (alpha, beta) = (alpha_next, beta_next);
        }
        // the period's road: zr_{k+1} = α zr_k + ν_k, ν_k = βᵀ w_k
        let bb = beta.norm_squared();
        if !(bb.is_finite() && bb > 0.0) {
            return Err(VerifyError::Spec(
                "the random road's noise does not move the road: no bound".into(),
            ));
        }
        let l = preview;
        let nz = n + 1 + l;
        let known = &beta / bb; // w_k = known ν_k + r_k
        let unknown = if l == 0 {
            DMatrix::identity(q, q) * var_w
        } else {
            (DMatrix::identity(q, q) - &beta * beta.transpose() / bb) * var_w
        };
        let mut cost = vec![DMatrix::zeros(nz + 1, nz + 1); metrics.len()];
        let mut floor = vec![0.0; metrics.len()];
        let mean = 1.0 / steps as f64;
        for (x_i, z_i, u_i, w_i) in &sub_steps {
            for m in 0..metrics.len() {
                let cm = c.row(m);
                let cw = cm * w_i; // 1 × q
                let mut row = DVector::zeros(nz + 1);
                row.rows_mut(0, n).copy_from(&(cm * x_i).transpose());
                row[n] = (cm * z_i)[(0, 0)];
                if l > 0 {
                    row[n + 1] = (&cw * &known)[(0, 0)];
                }
                row[nz] = (cm * u_i)[(0, 0)] + d[m];
                cost[m] += &row * row.transpose() * mean;
                floor[m] += (&cw * &unknown * cw.transpose())[(0, 0)] * mean;
            }
        }
        let mut phi = DMatrix::zeros(nz, nz);
        phi.view_mut((0, 0), (n, n)).copy_from(&x_map);
        phi.view_mut((0, n), (n, 1)).copy_from(&z_map);
        phi[(n, n)] = alpha;
        let mut noise = DMatrix::zeros(nz, nz);
        if l == 0 {
            let mut g = DMatrix::zeros(nz, q);
            g.view_mut((0, 0), (n, q)).copy_from(&w_map);
            g.row_mut(n).copy_from(&beta.transpose());
            noise = &g * g.transpose() * var_w;
        } else {
            phi.view_mut((0, n + 1), (n, 1))
                .copy_from(&(&w_map * &known));
            phi[(n, n + 1)] = 1.0;
            for j in 0..l - 1 {
                phi[(n + 1 + j, n + 2 + j)] = 1.0;
            }
            noise
                .view_mut((0, 0), (n, n))
                .copy_from(&(&w_map * &unknown * w_map.transpose()));
            noise[(nz - 1, nz - 1)] = var_w * bb;
        }
        let mut gamma = DVector::zeros(nz);
        gamma.rows_mut(0, n).copy_from(&u_map);
        Ok(SampledModel {
            phi,
            gamma,
            noise,
            cost,
            floor,
            period,
            plant_steps: steps,
            noise_steps: q,
            preview: l,
            noise_scale: 1.0 / filter.to_paper,
            names: metrics.iter().map(|m| m.to_string()).collect(),
        })
    }

    /// The stationary covariance of `z` under `u = −K z` (paper intensity).
    fn covariance(&self, k: &DVector<f64>) -> Option<DMatrix<f64>> {
        if k.len() != self.phi.nrows() {
            return None;
        }
        stein(&(&self.phi - &self.gamma * k.transpose()), &self.noise)
    }
}

impl Model for SampledModel {
    fn n(&self) -> usize {
        self.phi.nrows()
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn scaled_variances(&self, k: &DVector<f64>) -> Option<DVector<f64>> {
        let sigma = self.covariance(k)?;
        let nz = self.n();
        // E[[z; u][z; u]ᵀ] with u = −Kᵀz
        let mut e = DMatrix::zeros(nz + 1, nz);
        e.view_mut((0, 0), (nz, nz)).fill_with_identity();
        e.row_mut(nz).copy_from(&(-k.transpose()));
        let joint = &e * sigma * e.transpose();
        Some(DVector::from_fn(self.cost.len(), |m, _| {
            self.cost[m].component_mul(&joint).sum() + self.floor[m]
        }))
    }

    fn scaled_force_variance(&self, k: &DVector<f64>) -> Option<f64> {
        let sigma = self.covariance(k)?;
        Some((k.transpose() * sigma * k)[(0, 0)])
    }

    fn optimal_gain(&self, rho: &[f64], r: f64) -> Option<DVector<f64>> {
        let nz = self.n();
        let mut w = DMatrix::zeros(nz + 1, nz + 1);
        for (c, &weight) in self.cost.iter().zip(rho) {
            if weight != 0.0 {
                w += c * weight;
            }
        }
        let problem = synth::lqr::LqrProblem {
            a: self.phi.clone(),
            b: DMatrix::from_column_slice(nz, 1, self.gamma.as_slice()),
            q: w.view((0, 0), (nz, nz)).into_owned(),
            n: w.view((0, nz), (nz, 1)).into_owned(),
            r: DMatrix::from_element(1, 1, w[(nz, nz)] + r),
        };
        let design = synth::lqr::solve(&problem).ok()?;
        Some(design.k.row(0).transpose())
    }

    fn noise_scale(&self) -> f64 {
        self.noise_scale
    }
}
