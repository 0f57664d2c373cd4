//! Stacked output prediction over the horizon (§3, eq. 6–10).
//!
//! Moves `U = [u_0 … u_Nc]` (held after Nc), preview `W = [w_0 … w_{Np−1}]`:
//! `x_{j+1} = Ã x_j + B̃ u_j + F̃ w_j`, `y_j = C x_j + D u_j`. The stacked
//! outputs at the chosen steps are `Ŷ = Â x + B̂ U + F̂ W`.

use crate::discretize::Discrete;
use nalgebra::DMatrix;
use spec::OutputIndexing;

/// Horizon setup shared by every prediction of one controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Horizon {
    /// Prediction horizon Np.
    pub np: usize,
    /// Control horizon Nc (`Nc + 1` moves).
    pub nc: usize,
    /// Whether `w_j = W[j]` (road preview) or `w_j = 0`.
    pub preview: bool,
}

impl Horizon {
    /// Number of moves `Nc + 1`.
    pub fn n_moves(&self) -> usize {
        self.nc + 1
    }

    /// The move applied at step `j` (held input after Nc).
    pub fn move_at(&self, j: usize) -> usize {
        j.min(self.nc)
    }
}

/// The steps whose outputs enter the cost: `next` j = 1…Np, `current` j = 0…Np−1.
pub fn cost_steps(indexing: OutputIndexing, np: usize) -> Vec<usize> {
    match indexing {
        OutputIndexing::Next => (1..=np).collect(),
        OutputIndexing::Current => (0..np).collect(),
    }
}

/// The steps whose outputs are constrained: always j = 1…Np.
pub fn constraint_steps(np: usize) -> Vec<usize> {
    (1..=np).collect()
}

/// `Ŷ = Â x + B̂ U + F̂ W` at a list of steps; row `k·p + l` is output `l` at
/// `steps[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The predicted steps.
    pub steps: Vec<usize>,
    /// Outputs per step.
    pub p: usize,
    /// Â (steps·p × n).
    pub x: DMatrix<f64>,
    /// B̂ (steps·p × Nc+1), the last column accumulating the held input.
    pub u: DMatrix<f64>,
    /// F̂ (steps·p × Np); zero without preview.
    pub w: DMatrix<f64>,
}

impl Prediction {
    /// Row of output `l` at `steps[k]`.
    pub fn row(&self, k: usize, l: usize) -> usize {
        k * self.p + l
    }
}

/// Builds the prediction at `steps` (each ≤ Np) of the discrete model by propagating the
/// state maps `x_j = Φ_j x + G_j U + E_j W` (eq. 6–10): [`predict_inputs`] of its matrices.
pub fn predict(model: &Discrete, h: Horizon, steps: &[usize]) -> Prediction {
    predict_inputs(&model.model(), h, steps)
}

/// The model of [`predict_inputs`]: `x⁺ = A x + B u + F w`, `y = C x + D u + E w` with `m`
/// inputs and `d` disturbances (`B`: `n × m`, `F`: `n × d`, `D`: `p × m`, `E`: `p × d`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// `A` (n × n).
    pub a: DMatrix<f64>,
    /// `B` (n × m).
    pub b: DMatrix<f64>,
    /// `F` (n × d).
    pub f: DMatrix<f64>,
    /// `C` (p × n).
    pub c: DMatrix<f64>,
    /// `D` (p × m).
    pub d: DMatrix<f64>,
    /// `E` (p × d): the disturbance's direct effect on the outputs.
    pub e: DMatrix<f64>,
}

/// [`predict`] for `m` inputs and `d` disturbances: `Ŷ = Â x + B̂ U + F̂ W` with the moves
/// `U = [u_0 … u_Nc]` stacked move by move (`u_j` its `m` inputs, column `j·m + i`; each input
/// held after Nc) and the preview `W = [w_0 … w_{Np−1}]` stacked step by step (column `j·d + r`;
/// zero without preview). Row `k·p + l` is output `l` at `steps[k]`; `y_j` reads `w_j` through
/// `E` (step `j = Np` has no preview sample and reads none). [`predict`] is it with one input,
/// one disturbance and `E = 0` (the quarter car).
pub fn predict_inputs(model: &Model, h: Horizon, steps: &[usize]) -> Prediction {
    let (n, p) = (model.a.nrows(), model.c.nrows());
    let (m, d) = (model.b.ncols(), model.f.ncols());
    let (nu, nw) = (h.n_moves() * m, h.np * d);
    let last = steps.iter().copied().max().unwrap_or(0).min(h.np);
    let mut phi = DMatrix::<f64>::identity(n, n);
    let mut g = DMatrix::<f64>::zeros(n, nu);
    let mut e = DMatrix::<f64>::zeros(n, nw);
    let mut out = Prediction {
        steps: steps.to_vec(),
        p,
        x: DMatrix::zeros(steps.len() * p, n),
        u: DMatrix::zeros(steps.len() * p, nu),
        w: DMatrix::zeros(steps.len() * p, nw),
    };
    for j in 0..=last {
        for (k, _) in steps.iter().enumerate().filter(|(_, s)| **s == j) {
            let rows = k * p;
            out.x
                .view_mut((rows, 0), (p, n))
                .copy_from(&(&model.c * &phi));
            let mut yu = &model.c * &g;
            let mut block = yu.columns_mut(h.move_at(j) * m, m);
            block += &model.d;
            out.u.view_mut((rows, 0), (p, nu)).copy_from(&yu);
            let mut yw = &model.c * &e;
            if h.preview && j < h.np {
                let mut block = yw.columns_mut(j * d, d);
                block += &model.e;
            }
            out.w.view_mut((rows, 0), (p, nw)).copy_from(&yw);
        }
        if j == last {
            break;
        }
        phi = &model.a * &phi;
        g = &model.a * &g;
        let mut block = g.columns_mut(h.move_at(j) * m, m);
        block += &model.b;
        e = &model.a * &e;
        if h.preview {
            let mut block = e.columns_mut(j * d, d);
            block += &model.f;
        }
    }
    out
}
