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

/// Builds the prediction at `steps` (each ≤ Np) by propagating the state maps
/// `x_j = Φ_j x + G_j U + E_j W` (eq. 6–10).
pub fn predict(model: &Discrete, h: Horizon, steps: &[usize]) -> Prediction {
    let (n, p, m) = (model.n(), model.p(), h.n_moves());
    let last = steps.iter().copied().max().unwrap_or(0).min(h.np);
    let mut phi = DMatrix::<f64>::identity(n, n);
    let mut g = DMatrix::<f64>::zeros(n, m);
    let mut e = DMatrix::<f64>::zeros(n, h.np);
    let mut out = Prediction {
        steps: steps.to_vec(),
        p,
        x: DMatrix::zeros(steps.len() * p, n),
        u: DMatrix::zeros(steps.len() * p, m),
        w: DMatrix::zeros(steps.len() * p, h.np),
    };
    for j in 0..=last {
        for (k, _) in steps.iter().enumerate().filter(|(_, s)| **s == j) {
            let rows = k * p;
            out.x
                .view_mut((rows, 0), (p, n))
                .copy_from(&(&model.c * &phi));
            let mut yu = &model.c * &g;
            let mut col = yu.column_mut(h.move_at(j));
            col += &model.d;
            out.u.view_mut((rows, 0), (p, m)).copy_from(&yu);
            out.w
                .view_mut((rows, 0), (p, h.np))
                .copy_from(&(&model.c * &e));
        }
        if j == last {
            break;
        }
        phi = &model.a * &phi;
        g = &model.a * &g;
        let mut gc = g.column_mut(h.move_at(j));
        gc += &model.b;
        e = &model.a * &e;
        if h.preview {
            let mut ec = e.column_mut(j);
            ec += &model.f;
        }
    }
    out
}
