//! An independent LQR gain (`synth/MATH.md`, "LQR"): the discrete algebraic
//! Riccati equation solved by fixed-point iteration and checked by its residual.

use nalgebra::{DMatrix, DVector};
use spec::Spec;

use crate::discrete::Lti;
use crate::error::{Error, Result};

/// The LQR gain `K` (`m × n`, `u = −K x`) of the spec's `[controllers.lqr]` on the discrete
/// prediction model: `J = Σ yᵀ diag(q) y + uᵀ diag(r) u` over the cost outputs
/// `y = C x + D u`.
pub fn gain(spec: &Spec) -> Result<DMatrix<f64>> {
    let lqr = spec
        .controllers
        .lqr
        .as_ref()
        .ok_or_else(|| Error::Spec("no LQR in spec".into()))?;
    let model =
        Lti::continuous(&spec.plant)?.discretize(spec.sampling.t, spec.sampling.discretization);
    let outputs = &spec.mpc.cost.outputs;
    if outputs.len() != lqr.q.len()
        || outputs.iter().any(|&l| l >= model.p())
        || lqr.r.len() != model.m()
    {
        return Err(Error::Spec(
            "LQR weights do not match the cost outputs and the inputs".into(),
        ));
    }
    let c = DMatrix::from_fn(outputs.len(), model.n(), |i, j| model.c[(outputs[i], j)]);
    let d = DMatrix::from_fn(outputs.len(), model.m(), |i, j| model.d[(outputs[i], j)]);
    let q = DMatrix::from_diagonal(&DVector::from_column_slice(&lqr.q));
    let r = DMatrix::from_diagonal(&DVector::from_column_slice(&lqr.r));
    dare_gain(
        &model.a,
        &model.b,
        &(c.transpose() * &q * &c),
        &(c.transpose() * &q * &d),
        &(r + d.transpose() * &q * &d),
    )
}

/// `K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ)` with P the stabilizing DARE solution of
/// `P = ÃᵀPÃ − (ÃᵀPB̃ + N)(R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ) + Q̄`, by fixed-point iteration of the
/// Riccati map from `P = Q̄` (any number of inputs: `b` is `n × m`, `n` `n × m`, `r` `m × m`).
pub fn dare_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    n: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let riccati = |p: &DMatrix<f64>| {
        let pb = p * b;
        let s = r + b.transpose() * &pb;
        let g = a.transpose() * &pb + n; // ÃᵀPB̃ + N
        let s_inv = s.try_inverse()?;
        let k = &s_inv * g.transpose();
        Some((a.transpose() * p * a - &g * &s_inv * g.transpose() + q, k))
    };
    let singular = || Error::Spec("R̄ + B̃ᵀPB̃ is singular".into());
    let mut p = q.clone();
    for _ in 0..200_000 {
        let (next, k) = riccati(&p).ok_or_else(singular)?;
        let change = (&next - &p).amax();
        p = (&next + next.transpose()) * 0.5;
        if change <= 1e-13 * p.amax().max(1e-300) {
            let (residual, _) = riccati(&p).ok_or_else(singular)?;
            if (residual - &p).amax() > 1e-9 * p.amax() {
                break;
            }
            return Ok(k);
        }
    }
    Err(Error::Spec("Riccati iteration did not converge".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar DARE has a closed form: for x⁺ = a x + b u, cost q x² + r u²,
    /// P solves b²P² + (r − a²r − q b²)P − q r = 0.
    #[test]
    fn scalar_closed_form() {
        let (a, b, q, r) = (1.2, 0.5, 2.0, 0.3);
        let k = dare_gain(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::zeros(1, 1),
            &DMatrix::from_element(1, 1, r),
        )
        .unwrap();
        let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
        let p = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let exact = a * b * p / (r + b * b * p);
        assert!(
            (k[(0, 0)] - exact).abs() < 1e-10,
            "{} vs {exact}",
            k[(0, 0)]
        );
    }

    /// The LQR of the fixture stabilizes the (unstable Euler) prediction model.
    #[test]
    fn fixture_gain_stabilizes() {
        let spec = crate::fixture::paper_vehicle();
        let k = gain(&spec).unwrap();
        let m = Lti::continuous(&spec.plant).unwrap().euler(spec.sampling.t);
        let closed = &m.a - &m.b * k;
        let rho = closed
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        assert!(rho < 1.0, "closed-loop spectral radius {rho}");
    }
}
