//! Hessian and gradient bases of the fractional-order cost (§4–5, eq. 11–18).
//!
//! `J = Σ_j γ1_j Σ_l q_l ((y_{j,l} − ȳ_l)/σ_l)² + Σ_i γ2_i Σ_r (qu_r (u_{i,r} − ū_r)²
//!      + qΔu_r (u_{i,r} − u_{i−1,r})²) + Σ_c (ρ1_c s_c + ρ2_c s_c²)` over moves `i`, inputs `r`,
//! `u_{i,r} = σ_r z_{i·m+r}`, the steady state `ȳ = Y r`, `ū = U r` of the reference `r`
//! (zero without references: regulation), so that `J(z) = ½ zᵀ H z + fᵀ z + const` with
//! `H = h_const + Σ q_k H_k` and `f = f_const + Σ q_k (Fx_k x + Fu_k u(k−1) + Fw_k W + Fr_k r)`.

use crate::predict::Prediction;
use nalgebra::{DMatrix, DVector};

/// What the cost needs besides the prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct CostSetup {
    /// Plant output index of each cost output (weight `q{k+1}`).
    pub outputs: Vec<usize>,
    /// Scale σ_l of each cost output.
    pub output_scale: Vec<f64>,
    /// Input scale σ_r of each input (`u_r = σ_r z`).
    pub input_scale: Vec<f64>,
    /// γ1 per cost step, in the prediction's step order.
    pub gamma1: Vec<f64>,
    /// γ2 per move, i = 0…Nc.
    pub gamma2: Vec<f64>,
    /// `(ρ1, ρ2)` per slack.
    pub slack_penalties: Vec<(f64, f64)>,
    /// `Y` restricted to the cost outputs (n_cost × nr): each cost output at the steady state
    /// of a unit reference (nr = 0 without references).
    pub target_y: DMatrix<f64>,
    /// `U` (m × nr): the inputs at that steady state.
    pub target_u: DMatrix<f64>,
    /// With a reference preview, its samples `Np` (`r(k) … r(k+Np−1)`: the output of cost
    /// step `s` is weighed from the steady state of sample `min(s, Np − 1)`, move `i` from
    /// that of sample `i`); 0: one reference, held over the horizon.
    pub reference_samples: usize,
}

/// The cost bases, one per weight in order `q1 … qN, qu of each input, qdu of each input`.
#[derive(Debug, Clone, PartialEq)]
pub struct CostBases {
    /// Weight-independent Hessian: `2ρ2` on the slack diagonal.
    pub h_const: DMatrix<f64>,
    /// Weight-independent gradient: `ρ1` on the slacks.
    pub f_const: DVector<f64>,
    /// `H_k` (n_var × n_var).
    pub h: Vec<DMatrix<f64>>,
    /// `Fx_k` (n_var × n).
    pub fx: Vec<DMatrix<f64>>,
    /// `Fu_k` (n_var × m).
    pub fu: Vec<DMatrix<f64>>,
    /// `Fw_k` (n_var × Np·d).
    pub fw: Vec<DMatrix<f64>>,
    /// `Fr_k` (n_var × nr, or n_var × Np·nr with a reference preview, the columns of sample
    /// `j` at `j·nr …`): the reference's part of the gradient.
    pub fr: Vec<DMatrix<f64>>,
}

/// Builds every basis from the cost-step prediction `pred`.
pub fn cost_bases(pred: &Prediction, setup: &CostSetup) -> CostBases {
    let nu = pred.u.ncols();
    let m = setup.input_scale.len();
    let (n, nw) = (pred.x.ncols(), pred.w.ncols());
    let n_slack = setup.slack_penalties.len();
    let n_var = nu + n_slack;
    // σ of every move variable: variable `i·m + r` is input `r` of move `i`.
    let sigma = DVector::from_fn(nu, |c, _| setup.input_scale[c % m]);
    let mut bases = CostBases {
        h_const: DMatrix::zeros(n_var, n_var),
        f_const: DVector::zeros(n_var),
        h: Vec::new(),
        fx: Vec::new(),
        fu: Vec::new(),
        fw: Vec::new(),
        fr: Vec::new(),
    };
    let nr = setup.target_u.ncols();
    let samples = setup.reference_samples;
    // the reference's columns: `(first column, sample)` of the reference at time offset `s`
    let column = |s: usize| {
        if samples == 0 {
            0
        } else {
            s.min(samples - 1) * nr
        }
    };
    let n_ref = if samples == 0 { nr } else { samples * nr };
    for (c, &(rho1, rho2)) in setup.slack_penalties.iter().enumerate() {
        bases.h_const[(nu + c, nu + c)] = 2.0 * rho2;
        bases.f_const[nu + c] = rho1;
    }
    // With one scale for every input (always so with one input), σ multiplies the weight:
    // the same floating-point operations as a scalar σ, so a one-input design keeps its bits.
    let common = setup
        .input_scale
        .iter()
        .all(|&s| s.to_bits() == setup.input_scale[0].to_bits());
    // Output weights: J_l = Σ_j γ1_j (y_{j,l}/σ_l)², y = Â x + B̂ diag(σ) z + F̂ W.
    // With a reference, y − ȳ: the gradient gains −weight·σ B̂ᵀ ȳ_l, ȳ_l = Y_l r.
    for (c, (&l, &scale)) in setup.outputs.iter().zip(&setup.output_scale).enumerate() {
        let mut h = DMatrix::zeros(n_var, n_var);
        let mut fx = DMatrix::zeros(n_var, n);
        let mut fw = DMatrix::zeros(n_var, nw);
        let mut fr = DMatrix::zeros(n_var, n_ref);
        let target = setup.target_y.row(c);
        for (k, &g) in setup.gamma1.iter().enumerate() {
            let r = pred.row(k, l);
            let weight = 2.0 * g / (scale * scale);
            let (bu, su) = if common {
                (pred.u.row(r).transpose(), setup.input_scale[0])
            } else {
                (pred.u.row(r).transpose().component_mul(&sigma), 1.0)
            };
            h.view_mut((0, 0), (nu, nu))
                .gemm(weight * su * su, &bu, &bu.transpose(), 1.0);
            fx.view_mut((0, 0), (nu, n))
                .gemm(weight * su, &bu, &pred.x.row(r), 1.0);
            fw.view_mut((0, 0), (nu, nw))
                .gemm(weight * su, &bu, &pred.w.row(r), 1.0);
            if nr > 0 {
                let step = pred.steps.get(k).copied().unwrap_or(0);
                fr.view_mut((0, column(step)), (nu, nr))
                    .gemm(-weight * su, &bu, &target, 1.0);
            }
        }
        bases.h.push(h);
        bases.fx.push(fx);
        bases.fu.push(DMatrix::zeros(n_var, m));
        bases.fw.push(fw);
        bases.fr.push(fr);
    }
    let moves = nu / m.max(1);
    // qu_r: Σ_i γ2_i u_{i,r}² = σ_r² Σ_i γ2_i z_{i·m+r}².
    // With a reference, u − ū: the gradient gains −2γ2_i σ_r ū_r at move i, ū_r = U_r r.
    for r in 0..m {
        let mut h_qu = DMatrix::zeros(n_var, n_var);
        let mut fr = DMatrix::zeros(n_var, n_ref);
        for (i, &g) in setup.gamma2.iter().enumerate().take(moves) {
            let v = i * m + r;
            h_qu[(v, v)] = 2.0 * sigma[v] * sigma[v] * g;
            for k in 0..nr {
                fr[(v, column(i) + k)] = -2.0 * sigma[v] * g * setup.target_u[(r, k)];
            }
        }
        bases.h.push(h_qu);
        bases.fx.push(DMatrix::zeros(n_var, n));
        bases.fu.push(DMatrix::zeros(n_var, m));
        bases.fw.push(DMatrix::zeros(n_var, nw));
        bases.fr.push(fr);
    }
    // qdu_r: Δu_{·,r} = σ_r M z_{·,r} − e_0 u_r(k−1), M the first-difference matrix over the
    // moves of input r.
    let mut diff = DMatrix::<f64>::zeros(moves, moves);
    for i in 0..moves {
        diff[(i, i)] = 1.0;
        if i > 0 {
            diff[(i, i - 1)] = -1.0;
        }
    }
    let gamma2 = DMatrix::from_diagonal(&DVector::from_column_slice(&setup.gamma2[..moves]));
    for r in 0..m {
        let su = setup.input_scale[r];
        let block = diff.transpose() * &gamma2 * &diff * (2.0 * su * su);
        let mut h_qdu = DMatrix::zeros(n_var, n_var);
        for i in 0..moves {
            for j in 0..moves {
                h_qdu[(i * m + r, j * m + r)] = block[(i, j)];
            }
        }
        let mut fu_qdu = DMatrix::zeros(n_var, m);
        fu_qdu[(r, r)] = -2.0 * su * setup.gamma2[0];
        bases.h.push(h_qdu);
        bases.fx.push(DMatrix::zeros(n_var, n));
        bases.fu.push(fu_qdu);
        bases.fw.push(DMatrix::zeros(n_var, nw));
        bases.fr.push(DMatrix::zeros(n_var, n_ref));
    }
    bases
}

impl CostBases {
    /// `H(q) = h_const + Σ q_k H_k`.
    pub fn hessian(&self, q: &[f64]) -> DMatrix<f64> {
        let mut h = self.h_const.clone();
        for (hk, &qk) in self.h.iter().zip(q) {
            h += hk * qk;
        }
        h
    }
}
