//! The independent QP rebuild (§5): from the spec alone, never from synth's bases.
//!
//! The predicted outputs are built as affine functions of the decision vector
//! by rolling the discrete model forward — once for the free response and once
//! per unit move — and the cost's Hessian and gradient are formed from those
//! rollouts, exactly per `synth/MATH.md`, for `m` inputs (move variable `i·m + r` is input
//! `r` of move `i`, `u_{i,r} = σ_r z_{i·m+r}`):
//!
//! ```text
//! z = [u_{0,1}/σ_1 … u_{0,m}/σ_m, …, u_{Nc,m}/σ_m, s_1 … s_ns]
//! J = Σ_j γ1_j Σ_l q_l (y_{j,l}/σ_l)² + Σ_i γ2_i Σ_r (qu_r u_{i,r}² + qΔu_r (u_{i,r} − u_{i−1,r})²)
//!     + Σ_c (ρ1 s_c + ρ2 s_c²)
//!   = ½ zᵀ H z + fᵀ z + constant
//! ```
//! [`QpSetup::cost`] evaluates the same `J` by direct rollout, so tests can compare.
//!
//! With references (`[mpc.cost] reference`, MATH.md "References") the cost is on the
//! distance from the steady state of the reference ([`crate::target`]): `y_{j,l} − ȳ_l` and
//! `u_{i,r} − ū_r`, `ȳ = C x̄ + D ū` of the reference held over the horizon, or with
//! `reference_preview` of sample `min(j, Np − 1)` for the output at step `j` and sample `i`
//! for move `i` (the samples `r(k) … r(k+Np−1)`).
//!
//! With `input_rate_max` (per second), `Δ_r = input_rate_max_r · T` bounds every change of
//! input `r`: `|u_{i,r} − u_{i−1,r}| ≤ Δ_r` for `i = 0 … Nc`, `u_{−1,r} = p_r` the previous
//! input clamped to its bound (MATH.md "Rate bounds") — rows after the input rows, move by
//! move, input by input, upper then lower, each divided by `Δ_r`.

use nalgebra::{DMatrix, DVector};
use spec::{MpcController, OutputConstraint, Softness, Spec};

use crate::discrete::Lti;
use crate::error::{Error, Result};
use crate::fractional;

/// Everything fixed for one MPC controller of one spec.
#[derive(Debug, Clone)]
pub struct QpSetup {
    /// The discrete prediction model (Euler or ZOH, built here).
    pub model: Lti,
    /// Prediction horizon Np.
    pub np: usize,
    /// Number of moves Nc + 1 (each of `m` inputs).
    pub n_moves: usize,
    /// Cost steps `(j, γ1_j)`.
    pub output_steps: Vec<(usize, f64)>,
    /// Move weights `γ2_i`.
    pub move_steps: Vec<f64>,
    /// Cost outputs (indices into the plant outputs), weight `q_k` for entry `k`.
    pub cost_outputs: Vec<usize>,
    /// Output scales `σ_l`.
    pub output_scale: Vec<f64>,
    /// `u_r = σ_r · z`, one per input.
    pub input_scale: Vec<f64>,
    /// Actuator bounds, one per input.
    pub input_max: Vec<f64>,
    /// Rate bounds per controller step `Δ_r = input_rate_max_r · T`, one per input (`None`:
    /// no rate bound).
    pub rate_max: Option<Vec<f64>>,
    /// Output constraints in spec order with their slack index (soft ones).
    pub constraints: Vec<(OutputConstraint, Option<usize>)>,
    /// Number of slack variables.
    pub n_slack: usize,
    /// Whether the road preview W enters the prediction.
    pub preview: bool,
    /// The steady state of the references, when the cost follows some.
    pub target: Option<crate::target::Target>,
}

/// The run-time data of one QP: measured state, last input, preview, weights.
#[derive(Debug, Clone, Copy)]
pub struct Params<'a> {
    /// Measured state x(k).
    pub x: &'a [f64],
    /// Previously applied inputs u(k−1), one per input.
    pub u_prev: &'a [f64],
    /// Disturbance preview `w(k … k+Np−1)`, step by step (`preview[j·d + q]` is disturbance
    /// `q` at step `k + j`; ignored without preview).
    pub preview: &'a [f64],
    /// Weights `[q1 … qN, qu of each input, qdu of each input]`.
    pub weights: &'a [f64],
    /// The reference of each referenced output (`nr` numbers), or with a reference preview
    /// `r(k) … r(k+Np−1)` step by step (`np·nr`); empty or missing entries are 0 (ignored
    /// without references).
    pub reference: &'a [f64],
}

/// `min ½ zᵀ H z + fᵀ z  s.t.  A z ≤ b`, and `J(z) − (½zᵀHz + fᵀz)`.
#[derive(Debug, Clone)]
pub struct Qp {
    /// Hessian of J.
    pub h: DMatrix<f64>,
    /// Gradient of J at z = 0.
    pub f: DVector<f64>,
    /// Constraint rows (MATH.md order: input, rate, output constraints, slacks).
    pub a: DMatrix<f64>,
    /// Right-hand sides.
    pub b: DVector<f64>,
    /// `J(0)`.
    pub constant: f64,
    /// Number of move variables (the first variables).
    pub n_moves: usize,
    /// Number of rows the fallback keeps: the input rows and the rate rows (the first
    /// `2·n_moves`, or `4·n_moves` with rate bounds).
    pub n_input_rows: usize,
}

impl QpSetup {
    /// The QP structure of `controller` (`[controllers.mpc]` or `[controllers.tsfo_mpc]`) of `spec`.
    pub fn new(spec: &Spec, controller: &MpcController) -> Result<Self> {
        let mpc = &spec.mpc;
        let t = spec.sampling.t;
        let model = Lti::continuous(&spec.plant)?.discretize(t, spec.sampling.discretization);
        let (p, m) = (model.p(), model.m());
        let cost = &mpc.cost;
        if cost.outputs.len() != cost.q.len()
            || cost.output_scale.len() != cost.q.len()
            || cost.outputs.iter().any(|&l| l >= p)
            || mpc.constraints.outputs.iter().any(|c| c.output >= p)
            || mpc.np == 0
            || mpc.nc >= mpc.np
        {
            return Err(Error::Spec(
                "cost, constraints or horizons inconsistent".into(),
            ));
        }
        let per_input = [
            &cost.qu,
            &cost.qdu,
            &cost.input_scale,
            &mpc.constraints.input_max,
        ];
        let rate_max: Option<Vec<f64>> = mpc
            .constraints
            .input_rate_max
            .as_ref()
            .map(|rates| rates.iter().map(|r| r * t).collect());
        if per_input.iter().any(|v| v.len() != m) || rate_max.as_ref().is_some_and(|d| d.len() != m)
        {
            return Err(Error::Spec(format!(
                "the per-input values do not have one entry per input ({m})"
            )));
        }
        let mut n_slack = 0;
        let constraints = mpc
            .constraints
            .outputs
            .iter()
            .map(|c| {
                let slack = matches!(c.softness, Softness::Soft { .. }).then(|| {
                    n_slack += 1;
                    n_slack - 1
                });
                (c.clone(), slack)
            })
            .collect();
        let target = crate::target::Target::new(spec, &model)?;
        Ok(QpSetup {
            target,
            model,
            np: mpc.np,
            n_moves: mpc.nc + 1,
            output_steps: fractional::output_weights(
                t,
                controller.alpha1,
                controller.scheme,
                mpc.np,
                mpc.output_indexing,
            ),
            move_steps: fractional::move_weights(t, controller.alpha2, controller.scheme, mpc.nc),
            cost_outputs: cost.outputs.clone(),
            output_scale: cost.output_scale.clone(),
            input_scale: cost.input_scale.clone(),
            input_max: mpc.constraints.input_max.clone(),
            rate_max,
            constraints,
            n_slack,
            preview: mpc.road_preview,
        })
    }

    /// Number of inputs `m`.
    pub fn m(&self) -> usize {
        self.input_scale.len()
    }

    /// Number of move variables, `(Nc + 1)·m`.
    pub fn n_move_vars(&self) -> usize {
        self.n_moves * self.m()
    }

    /// Number of decision variables.
    pub fn n_var(&self) -> usize {
        self.n_move_vars() + self.n_slack
    }

    /// Number of weights `[q1 … qN, qu…, qdu…]`.
    pub fn n_weights(&self) -> usize {
        self.cost_outputs.len() + 2 * self.m()
    }

    /// The moves `u_{i,r} = σ_r z_{i·m+r}` of the decision vector `z`, move by move.
    pub fn moves(&self, z: &[f64]) -> Vec<f64> {
        let m = self.m();
        z[..self.n_move_vars()]
            .iter()
            .enumerate()
            .map(|(v, z)| z * self.input_scale[v % m])
            .collect()
    }

    /// `y_0 … y_Np` of the rollout `x_{j+1} = Ã x_j + B̃ u_j + F̃ w_j`,
    /// `y_j = C x_j + D u_j + E w_j`, `u_j` the inputs of move `min(j, Nc)` (`moves`: move by
    /// move), `w_j` the `d` entries `preview[j·d …]` (0 without preview and at `j = Np`, past
    /// the preview).
    pub fn rollout(&self, x0: &[f64], moves: &[f64], preview: &[f64]) -> Vec<DVector<f64>> {
        let (m, d) = (self.m(), self.model.nd());
        let mut x = DVector::from_column_slice(x0);
        let mut ys = Vec::with_capacity(self.np + 1);
        for j in 0..=self.np {
            let i = j.min(self.n_moves - 1);
            let u = &moves[i * m..(i + 1) * m];
            let previewed = self.preview && j < self.np;
            let w: Vec<f64> = (0..d)
                .map(|q| {
                    if previewed {
                        preview.get(j * d + q).copied().unwrap_or(0.0)
                    } else {
                        0.0
                    }
                })
                .collect();
            ys.push(self.model.output_with(&x, u, &w));
            x = self.model.next(&x, u, &w);
        }
        ys
    }

    /// The preview's length, `Np·d` (the model's `d` disturbances at every step).
    pub fn preview_len(&self) -> usize {
        self.np * self.model.nd()
    }

    /// The numbers of reference the controller takes (0 without references).
    pub fn reference_len(&self) -> usize {
        self.target.as_ref().map_or(0, |t| t.len(self.np))
    }

    /// The steady state `(ȳ, ū)` the output at step `step` and the move `step` are weighed
    /// from: of the reference's sample `min(step, Np − 1)` with a preview, else of the one
    /// reference (zero without references).
    pub fn steady(&self, p: &Params, step: usize) -> (nalgebra::DVector<f64>, Vec<f64>) {
        let m = self.m();
        let Some(t) = &self.target else {
            return (DVector::zeros(self.model.p()), vec![0.0; m]);
        };
        let nr = t.nr();
        let sample = if t.preview { step.min(self.np - 1) } else { 0 };
        let r = DVector::from_fn(nr, |k, _| {
            p.reference.get(sample * nr + k).copied().unwrap_or(0.0)
        });
        let (x, u) = (&t.x * &r, &t.u * &r);
        let y = self.model.output(&x, u.as_slice());
        (y, u.iter().copied().collect())
    }

    /// `J(z)` evaluated by direct rollout (the brute-force definition).
    pub fn cost(&self, p: &Params, z: &[f64]) -> f64 {
        let m = self.m();
        let moves = self.moves(z);
        let ys = self.rollout(p.x, &moves, p.preview);
        let mut j = 0.0;
        for &(step, gamma) in &self.output_steps {
            let (y_ss, _) = self.steady(p, step);
            for (k, &l) in self.cost_outputs.iter().enumerate() {
                j +=
                    gamma * p.weights[k] * ((ys[step][l] - y_ss[l]) / self.output_scale[k]).powi(2);
            }
        }
        for (i, gamma) in self.move_steps.iter().enumerate() {
            let (_, u_ss) = self.steady(p, i);
            for r in 0..m {
                let (qu, qdu) = self.input_weights(p.weights, r);
                let u = moves[i * m + r];
                let prev = if i == 0 {
                    p.u_prev[r]
                } else {
                    moves[(i - 1) * m + r]
                };
                j += gamma * (qu * (u - u_ss[r]).powi(2) + qdu * (u - prev).powi(2));
            }
        }
        let nv = self.n_move_vars();
        for (c, slack) in &self.constraints {
            if let (Softness::Soft { linear, quadratic }, Some(s)) = (c.softness, slack) {
                let s = z[nv + s];
                j += linear * s + quadratic * s * s;
            }
        }
        j
    }

    /// The previous inputs the rate bounds start from: each clamped to its bound (NaN as 0).
    pub fn rate_start(&self, u_prev: &[f64]) -> Vec<f64> {
        u_prev
            .iter()
            .zip(&self.input_max)
            .map(|(u, max)| if u.is_nan() { 0.0 } else { u.clamp(-max, *max) })
            .collect()
    }

    /// Whether a step with `u_prev` is answered at all: without rate bounds any finite
    /// `u_prev`; with them, each within its input's bound.
    pub fn u_prev_valid(&self, u_prev: &[f64]) -> bool {
        u_prev.iter().all(|u| u.is_finite())
            && (self.rate_max.is_none()
                || u_prev
                    .iter()
                    .zip(&self.input_max)
                    .all(|(u, max)| u.abs() <= *max))
    }

    /// The inputs the controller returns for the moves `moves` (move by move) after `u_prev`:
    /// each move clamped to its bound and, with rate bounds, then to within `Δ_r` of the
    /// input before it (the first: of [`QpSetup::rate_start`]; none from a NaN `u_prev`).
    pub fn limited(&self, moves: &[f64], u_prev: &[f64]) -> Vec<f64> {
        let m = self.m();
        let mut last: Vec<Option<f64>> = self
            .rate_start(u_prev)
            .into_iter()
            .zip(u_prev)
            .map(|(p, u)| (!u.is_nan()).then_some(p))
            .collect();
        moves
            .iter()
            .enumerate()
            .map(|(v, u)| {
                let r = v % m;
                let max = self.input_max[r];
                let mut u = if u.is_nan() { 0.0 } else { u.clamp(-max, max) };
                if let (Some(delta), Some(prev)) = (&self.rate_max, last[r]) {
                    let lo = (prev - delta[r]).max(-max);
                    let hi = (prev + delta[r]).min(max);
                    u = u.clamp(lo, hi);
                }
                last[r] = Some(u);
                u
            })
            .collect()
    }

    /// `A z − b` evaluated by direct rollout, row for row (feasible when all ≤ 0).
    pub fn constraint_residuals(&self, p: &Params, z: &[f64]) -> Vec<f64> {
        let (m, nv) = (self.m(), self.n_move_vars());
        let moves = self.moves(z);
        let ys = self.rollout(p.x, &moves, p.preview);
        let mut r = Vec::new();
        for (v, u) in moves.iter().enumerate() {
            let max = self.input_max[v % m];
            r.push(u / max - 1.0);
            r.push(-u / max - 1.0);
        }
        if let Some(delta) = &self.rate_max {
            let start = self.rate_start(p.u_prev);
            for (v, u) in moves.iter().enumerate() {
                let prev = if v < m { start[v] } else { moves[v - m] };
                let du = (u - prev) / delta[v % m];
                r.push(du - 1.0);
                r.push(-du - 1.0);
            }
        }
        for (c, slack) in &self.constraints {
            let s = slack.map_or(0.0, |s| z[nv + s]);
            for y in &ys[1..] {
                let v = c.gain * y[c.output] / c.max;
                r.push(v - s - 1.0);
                r.push(-v - s - 1.0);
            }
        }
        r.extend(z[nv..].iter().map(|s| -s));
        r
    }

    /// `(qu_r, qdu_r)` of input `r` from the weight vector.
    fn input_weights(&self, weights: &[f64], r: usize) -> (f64, f64) {
        let (n, m) = (self.cost_outputs.len(), self.m());
        (weights[n + r], weights[n + m + r])
    }

    /// The QP at `p`; `p.x` must have `n` entries, `p.u_prev` `m` and `p.weights`
    /// `N + 2m`.
    pub fn build(&self, p: &Params) -> Qp {
        let (m, nm, nv) = (self.m(), self.n_move_vars(), self.n_var());
        // y_j(z) = free_j + Σ_v z_v · phi[v]_j
        let free = self.rollout(p.x, &vec![0.0; nm], p.preview);
        let zero_x = vec![0.0; self.model.n()];
        let phi: Vec<Vec<DVector<f64>>> = (0..nm)
            .map(|v| {
                let mut unit = vec![0.0; nm];
                unit[v] = self.input_scale[v % m];
                self.rollout(&zero_x, &unit, &[])
            })
            .collect();
        let row = |j: usize, l: usize| {
            DVector::from_fn(nv, |i, _| if i < nm { phi[i][j][l] } else { 0.0 })
        };

        let mut h = DMatrix::zeros(nv, nv);
        let mut f = DVector::zeros(nv);
        let mut constant = 0.0;
        for &(j, gamma) in &self.output_steps {
            let (y_ss, _) = self.steady(p, j);
            for (k, &l) in self.cost_outputs.iter().enumerate() {
                let c = gamma * p.weights[k] / self.output_scale[k].powi(2);
                // the free response's distance from the steady state
                let (g, r) = (row(j, l), free[j][l] - y_ss[l]);
                h += &g * g.transpose() * (2.0 * c);
                f += &g * (2.0 * c * r);
                constant += c * r * r;
            }
        }
        for (i, &gamma) in self.move_steps.iter().enumerate() {
            let (_, u_ss) = self.steady(p, i);
            #[allow(clippy::needless_range_loop)] // `r` indexes the inputs' weights and scales
            for r in 0..m {
                let (qu, qdu) = self.input_weights(p.weights, r);
                let sigma = self.input_scale[r];
                let v = i * m + r;
                // qu (σ z − ū)²
                h[(v, v)] += 2.0 * gamma * qu * sigma * sigma;
                f[v] -= 2.0 * gamma * qu * sigma * u_ss[r];
                constant += gamma * qu * u_ss[r] * u_ss[r];
                // Δu_{i,r} = σ_r z_{i,r} − σ_r z_{i−1,r}, or σ_r z_{0,r} − u_r(k−1)
                let mut d = DVector::zeros(nv);
                d[v] = sigma;
                let offset = if i == 0 { -p.u_prev[r] } else { 0.0 };
                if i > 0 {
                    d[v - m] = -sigma;
                }
                h += &d * d.transpose() * (2.0 * gamma * qdu);
                f += &d * (2.0 * gamma * qdu * offset);
                constant += gamma * qdu * offset * offset;
            }
        }
        for (c, slack) in &self.constraints {
            if let (Softness::Soft { linear, quadratic }, Some(s)) = (c.softness, slack) {
                h[(nm + s, nm + s)] += 2.0 * quadratic;
                f[nm + s] += linear;
            }
        }
        let (a, b) = self.constraint_rows(&free, &phi, p.u_prev);
        let per_move = if self.rate_max.is_some() { 4 } else { 2 };
        Qp {
            h,
            f,
            a,
            b,
            constant,
            n_moves: nm,
            n_input_rows: per_move * nm,
        }
    }

    /// `A`, `b` in MATH.md order from the free response, the unit-move responses and the
    /// previous inputs (the first move's rate rows).
    fn constraint_rows(
        &self,
        free: &[DVector<f64>],
        phi: &[Vec<DVector<f64>>],
        u_prev: &[f64],
    ) -> (DMatrix<f64>, DVector<f64>) {
        let (m, nm, nv) = (self.m(), self.n_move_vars(), self.n_var());
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for v in 0..nm {
            let scale = self.input_scale[v % m] / self.input_max[v % m];
            for sign in [1.0, -1.0] {
                let mut a = vec![0.0; nv];
                a[v] = sign * scale;
                rows.push((a, 1.0));
            }
        }
        if let Some(delta) = &self.rate_max {
            // ±(u_v − u_{v−m})/Δ ≤ 1 with u = σ z; the first move's predecessor, the
            // previous input, is data: ±σ z_v/Δ ≤ 1 ± p/Δ
            let start = self.rate_start(u_prev);
            for v in 0..nm {
                let r = v % m;
                let per = self.input_scale[r] / delta[r];
                for sign in [1.0, -1.0] {
                    let mut a = vec![0.0; nv];
                    a[v] = sign * per;
                    let b = if v < m {
                        1.0 + sign * start[r] / delta[r]
                    } else {
                        a[v - m] = -sign * per;
                        1.0
                    };
                    rows.push((a, b));
                }
            }
        }
        for (c, slack) in &self.constraints {
            let g = c.gain / c.max;
            for j in 1..=self.np {
                for sign in [1.0, -1.0] {
                    let mut a = vec![0.0; nv];
                    for (i, resp) in phi.iter().enumerate() {
                        a[i] = sign * g * resp[j][c.output];
                    }
                    if let Some(s) = slack {
                        a[nm + s] = -1.0;
                    }
                    rows.push((a, 1.0 - sign * g * free[j][c.output]));
                }
            }
        }
        for s in 0..self.n_slack {
            let mut a = vec![0.0; nv];
            a[nm + s] = -1.0;
            rows.push((a, 0.0));
        }
        let a = DMatrix::from_fn(rows.len(), nv, |r, c| rows[r].0[c]);
        let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        (a, b)
    }
}

impl Qp {
    /// `½ zᵀ H z + fᵀ z + J(0)`.
    pub fn objective(&self, z: &DVector<f64>) -> f64 {
        0.5 * z.dot(&(&self.h * z)) + self.f.dot(z) + self.constant
    }
}
