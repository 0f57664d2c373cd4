//! Hessian and gradient bases of the fractional-order cost (§4–5, eq. 11–18).
//!
//! `J = Σ_j γ1_j Σ_l q_l (y_{j,l}/σ_l)² + Σ_i γ2_i (qu u_i² + qΔu (u_i − u_{i−1})²)
//!      + Σ_c (ρ1_c s_c + ρ2_c s_c²)`, `u = σ_u z_u`, so that
//! `J(z) = ½ zᵀ H z + fᵀ z + const` with `H = h_const + Σ q_k H_k` and
//! `f = f_const + Σ q_k (Fx_k x + Fu_k u(k−1) + Fw_k W)`.

use crate::predict::Prediction;
use nalgebra::{DMatrix, DVector};

/// What the cost needs besides the prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct CostSetup {
    /// Plant output index of each cost output (weight `q{k+1}`).
    pub outputs: Vec<usize>,
    /// Scale σ_l of each cost output.
    pub output_scale: Vec<f64>,
    /// Input scale σ_u (`u = σ_u z`).
    pub input_scale: f64,
    /// γ1 per cost step, in the prediction's step order.
    pub gamma1: Vec<f64>,
    /// γ2 per move, i = 0…Nc.
    pub gamma2: Vec<f64>,
    /// `(ρ1, ρ2)` per slack.
    pub slack_penalties: Vec<(f64, f64)>,
}

/// The cost bases, one per weight in order `q1 … qN, qu, qdu`.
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
    /// `Fu_k` (n_var × 1).
    pub fu: Vec<DMatrix<f64>>,
    /// `Fw_k` (n_var × Np).
    pub fw: Vec<DMatrix<f64>>,
}

/// Builds every basis from the cost-step prediction `pred`.
pub fn cost_bases(pred: &Prediction, setup: &CostSetup) -> CostBases {
    let m = pred.u.ncols();
    let (n, np) = (pred.x.ncols(), pred.w.ncols());
    let n_slack = setup.slack_penalties.len();
    let n_var = m + n_slack;
    let su = setup.input_scale;
    let mut bases = CostBases {
        h_const: DMatrix::zeros(n_var, n_var),
        f_const: DVector::zeros(n_var),
        h: Vec::new(),
        fx: Vec::new(),
        fu: Vec::new(),
        fw: Vec::new(),
    };
    for (c, &(rho1, rho2)) in setup.slack_penalties.iter().enumerate() {
        bases.h_const[(m + c, m + c)] = 2.0 * rho2;
        bases.f_const[m + c] = rho1;
    }
    // Output weights: J_l = Σ_j γ1_j (y_{j,l}/σ_l)², y = Â x + σ_u B̂ z + F̂ W.
    for (&l, &scale) in setup.outputs.iter().zip(&setup.output_scale) {
        let mut h = DMatrix::zeros(n_var, n_var);
        let mut fx = DMatrix::zeros(n_var, n);
        let mut fw = DMatrix::zeros(n_var, np);
        for (k, &g) in setup.gamma1.iter().enumerate() {
            let r = pred.row(k, l);
            let weight = 2.0 * g / (scale * scale);
            let bu = pred.u.row(r).transpose();
            h.view_mut((0, 0), (m, m))
                .gemm(weight * su * su, &bu, &bu.transpose(), 1.0);
            fx.view_mut((0, 0), (m, n))
                .gemm(weight * su, &bu, &pred.x.row(r), 1.0);
            fw.view_mut((0, 0), (m, np))
                .gemm(weight * su, &bu, &pred.w.row(r), 1.0);
        }
        bases.h.push(h);
        bases.fx.push(fx);
        bases.fu.push(DMatrix::zeros(n_var, 1));
        bases.fw.push(fw);
    }
    // qu: Σ_i γ2_i u_i² = σ_u² Σ_i γ2_i z_i².
    let mut h_qu = DMatrix::zeros(n_var, n_var);
    for (i, &g) in setup.gamma2.iter().enumerate() {
        h_qu[(i, i)] = 2.0 * su * su * g;
    }
    bases.h.push(h_qu);
    bases.fx.push(DMatrix::zeros(n_var, n));
    bases.fu.push(DMatrix::zeros(n_var, 1));
    bases.fw.push(DMatrix::zeros(n_var, np));
    // qdu: Δu = σ_u M z − e_0 u(k−1), M the first-difference matrix.
    let mut diff = DMatrix::<f64>::zeros(m, m);
    for i in 0..m {
        diff[(i, i)] = 1.0;
        if i > 0 {
            diff[(i, i - 1)] = -1.0;
        }
    }
    let gamma2 = DMatrix::from_diagonal(&DVector::from_column_slice(&setup.gamma2));
    let mut h_qdu = DMatrix::zeros(n_var, n_var);
    h_qdu
        .view_mut((0, 0), (m, m))
        .copy_from(&(diff.transpose() * gamma2 * &diff * (2.0 * su * su)));
    let mut fu_qdu = DMatrix::zeros(n_var, 1);
    fu_qdu[(0, 0)] = -2.0 * su * setup.gamma2[0];
    bases.h.push(h_qdu);
    bases.fx.push(DMatrix::zeros(n_var, n));
    bases.fu.push(fu_qdu);
    bases.fw.push(DMatrix::zeros(n_var, np));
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
