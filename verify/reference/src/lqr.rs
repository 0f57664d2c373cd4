//! An independent LQR gain (`synth/MATH.md`, "LQR"): the discrete algebraic
//! Riccati equation solved by fixed-point iteration and checked by its residual.

use nalgebra::{DMatrix, DVector};
use spec::Spec;

use crate::discrete::Lti;
use crate::error::{Error, Result};

/// `K` of `u = clamp(−K x, ±u_max)` for the spec's LQR weights on its discrete model.
pub fn gain(spec: &Spec) -> Result<DVector<f64>> {
    let lqr = spec
        .controllers
        .lqr
        .as_ref()
        .ok_or_else(|| Error::Spec("no LQR in spec".into()))?;
    let model =
        Lti::continuous(&spec.plant)?.discretize(spec.sampling.t, spec.sampling.discretization);
    let outputs = &spec.mpc.cost.outputs;
    if outputs.len() != lqr.q.len() || outputs.iter().any(|&l| l >= model.p()) {
        return Err(Error::Spec(
            "LQR weights do not match the cost outputs".into(),
        ));
    }
    let c = DMatrix::from_fn(outputs.len(), model.n(), |i, j| model.c[(outputs[i], j)]);
    let d = DVector::from_fn(outputs.len(), |i, _| model.d[outputs[i]]);
    let q = DMatrix::from_diagonal(&DVector::from_column_slice(&lqr.q));
    dare_gain(
        &model.a,
        &model.b,
        &(c.transpose() * &q * &c),
        &(c.transpose() * &q * &d),
        lqr.r.first().copied().unwrap_or(f64::NAN) + d.dot(&(&q * &d)),
    )
}

/// `K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ)` with P the stabilizing DARE solution of
/// `P = ÃᵀPÃ − (ÃᵀPB̃ + N)(R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ) + Q̄`.
pub fn dare_gain(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DMatrix<f64>,
    n: &DVector<f64>,
    r: f64,
) -> Result<DVector<f64>> {
    let riccati = |p: &DMatrix<f64>| {
        let pb = p * b;
        let s = r + b.dot(&pb);
        let g = a.transpose() * &pb + n; // ÃᵀPB̃ + N
        let k = &g / s;
        (a.transpose() * p * a - &g * g.transpose() / s + q, k)
    };
    let mut p = q.clone();
    for _ in 0..200_000 {
        let (next, k) = riccati(&p);
        let change = (&next - &p).amax();
        p = (&next + next.transpose()) * 0.5;
        if change <= 1e-13 * p.amax().max(1e-300) {
            let (residual, _) = riccati(&p);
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
            &DVector::from_element(1, b),
            &DMatrix::from_element(1, 1, q),
            &DVector::zeros(1),
            r,
        )
        .unwrap();
        let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
        let p = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let exact = a * b * p / (r + b * b * p);
        assert!((k[0] - exact).abs() < 1e-10, "{} vs {exact}", k[0]);
    }

    /// The LQR of the fixture stabilizes the (unstable Euler) prediction model.
    #[test]
    fn fixture_gain_stabilizes() {
        let spec = crate::fixture::paper_vehicle();
        let k = gain(&spec).unwrap();
        let m = Lti::continuous(&spec.plant).unwrap().euler(spec.sampling.t);
        let closed = &m.a - &m.b * k.transpose();
        let rho = closed
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        assert!(rho < 1.0, "closed-loop spectral radius {rho}");
    }
}
