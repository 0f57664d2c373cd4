//! The steady state of a reference (`synth/MATH.md`, "References"), computed here on the
//! reference's own discrete model and by another method than synth's: `x̄`, `ū` with
//! `x̄ = Ã x̄ + B̃ ū`, `C_t x̄ + D_t ū = r` (`C_t`, `D_t` the referenced outputs' rows), the one
//! of least `‖(x̄, ū/σ)‖` — the minimum-norm solution of `M v = (0, r)` in the variables
//! `v = (x̄, ū/σ)`, here from its normal equations `v = Mᵀ (M Mᵀ)⁻¹ (0, r)` by an LU solve
//! (synth takes the SVD's pseudo-inverse). Linear in `r`: `x̄ = X r`, `ū = U r`.

use nalgebra::DMatrix;
use spec::Spec;

use crate::discrete::Lti;
use crate::error::{Error, Result};

/// The steady-state maps of the spec's references.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Plant output index of each referenced output, in the order of `r`.
    pub outputs: Vec<usize>,
    /// `X` (n × nr).
    pub x: DMatrix<f64>,
    /// `U` (m × nr).
    pub u: DMatrix<f64>,
    /// Whether the controllers take the reference over the horizon (`reference_preview`).
    pub preview: bool,
}

impl Target {
    /// The steady state of `spec`'s references on `model` (its discrete prediction model);
    /// `None` without references.
    pub fn new(spec: &Spec, model: &Lti) -> Result<Option<Self>> {
        let cost = &spec.mpc.cost;
        if cost.reference.is_empty() {
            return Ok(None);
        }
        let outputs: Vec<usize> = cost
            .reference
            .iter()
            .map(|&k| cost.outputs.get(k).copied())
            .collect::<Option<_>>()
            .ok_or_else(|| Error::Spec("a reference that is not a cost output".into()))?;
        let (n, m, nr) = (model.n(), model.m(), outputs.len());
        let sigma = &cost.input_scale;
        if sigma.len() != m || outputs.iter().any(|&o| o >= model.p()) {
            return Err(Error::Spec("references inconsistent with the plant".into()));
        }
        let mut mat = DMatrix::zeros(n + nr, n + m);
        for i in 0..n {
            for j in 0..n {
                mat[(i, j)] = model.a[(i, j)] - if i == j { 1.0 } else { 0.0 };
            }
            for j in 0..m {
                mat[(i, n + j)] = model.b[(i, j)] * sigma[j];
            }
        }
        for (k, &o) in outputs.iter().enumerate() {
            for j in 0..n {
                mat[(n + k, j)] = model.c[(o, j)];
            }
            for j in 0..m {
                mat[(n + k, n + j)] = model.d[(o, j)] * sigma[j];
            }
        }
        let rhs = DMatrix::from_fn(n + nr, nr, |i, k| if i == n + k { 1.0 } else { 0.0 });
        let normal = &mat * mat.transpose();
        let y = normal.lu().solve(&rhs).ok_or_else(|| {
            Error::Spec("no steady state holds the references (singular equations)".into())
        })?;
        let v = mat.transpose() * y;
        let residual = (&mat * &v - &rhs).norm();
        if residual.is_nan() || residual > 1e-8 {
            return Err(Error::Spec(format!(
                "no steady state holds the references (residual {residual:e})"
            )));
        }
        let x = v.rows(0, n).into_owned();
        let u = DMatrix::from_fn(m, nr, |j, k| v[(n + j, k)] * sigma[j]);
        Ok(Some(Target {
            outputs,
            x,
            u,
            preview: cost.reference_preview,
        }))
    }

    /// Referenced outputs `nr`.
    pub fn nr(&self) -> usize {
        self.outputs.len()
    }

    /// The numbers of the reference a controller takes over a horizon of `np`: `nr`, or
    /// `np·nr` with the preview.
    pub fn len(&self, np: usize) -> usize {
        if self.preview {
            np * self.nr()
        } else {
            self.nr()
        }
    }

    /// Whether the steady state of every sample of `reference` (`nr` numbers each) is within
    /// the input bounds `u_max`.
    pub fn reachable(&self, reference: &[f64], u_max: &[f64]) -> bool {
        self.margin(reference, u_max) >= 0.0
    }

    /// How far within the input bounds the steady state of every sample of `reference` is:
    /// the smallest `(u_max_r − |ū_r|) / u_max_r` (negative beyond a bound, NaN for a NaN).
    pub fn margin(&self, reference: &[f64], u_max: &[f64]) -> f64 {
        let nr = self.nr().max(1);
        let mut margin = f64::INFINITY;
        for r in reference.chunks(nr) {
            for (j, max) in u_max.iter().enumerate().take(self.u.nrows()) {
                let u: f64 = (0..r.len()).map(|k| self.u[(j, k)] * r[k]).sum();
                let m = (max - u.abs()) / max;
                if m.is_nan() {
                    return f64::NAN;
                }
                margin = margin.min(m);
            }
        }
        margin
    }
}
