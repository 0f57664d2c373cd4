//! LQR: DARE residual, closed-loop stability, K vs the limit of a long
//! finite-horizon Riccati recursion (independent code), and P as the
//! closed-loop cost-to-go by simulation.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use spec::Discretization;
use synth::discretize::{Continuous, Discrete, discretize};
use synth::lqr::{LqrProblem, lqr};

fn model(method: Discretization) -> Discrete {
    let cont = Continuous::from_plant(&paper_car().plant()).unwrap();
    discretize(&cont, 0.01, method).unwrap()
}

/// Output weights written out: y = C_o x + D_o u for outputs `outs`.
fn weights(m: &Discrete, outs: &[usize], q: &[f64], r: f64) -> (DMatrix<f64>, DMatrix<f64>, f64) {
    let mut qbar = DMatrix::zeros(4, 4);
    let mut n = DMatrix::zeros(4, 1);
    let mut rbar = r;
    for (&o, &w) in outs.iter().zip(q) {
        let c = m.c.row(o).transpose();
        qbar += &c * c.transpose() * w;
        n += &c * (w * m.d[o]);
        rbar += w * m.d[o] * m.d[o];
    }
    (qbar, n, rbar)
}

/// The finite-horizon Riccati recursion from P = 0, written in the
/// numerically stable "cost of the policy" (Joseph) form:
/// `K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ)`,
/// `P⁺ = Q̄ − NK − KᵀNᵀ + KᵀR̄K + (Ã − B̃K)ᵀP(Ã − B̃K)`
/// (the plain form amplifies rounding through the unstable Euler model).
fn riccati_limit(
    m: &Discrete,
    qbar: &DMatrix<f64>,
    n: &DMatrix<f64>,
    rbar: f64,
    steps: usize,
) -> DMatrix<f64> {
    let b = DMatrix::from_column_slice(4, 1, m.b.as_slice());
    let mut p = DMatrix::zeros(4, 4);
    for _ in 0..steps {
        let s = rbar + (b.transpose() * &p * &b)[(0, 0)];
        let k = (b.transpose() * &p * &m.a + n.transpose()) / s;
        let acl = &m.a - &b * &k;
        let next = qbar - n * &k - k.transpose() * n.transpose()
            + k.transpose() * &k * rbar
            + acl.transpose() * &p * &acl;
        p = (&next + next.transpose()) * 0.5;
    }
    p
}

#[test]
fn gain_is_the_limit_of_the_finite_horizon_recursion() {
    let outs = [0, 1, 2];
    for method in [Discretization::Euler, Discretization::Zoh] {
        for (q, r) in [([50.0, 50.0, 60.0], 0.01), ([1.0, 1e4, 1e5], 1e-6)] {
            let m = model(method);
            let d = lqr(&m, &outs, &q, &[r]).unwrap();
            let (qbar, n, rbar) = weights(&m, &outs, &q, r);
            let p_lim = riccati_limit(&m, &qbar, &n, rbar, 20_000);
            let rel = (&d.p - &p_lim).norm() / p_lim.norm();
            assert!(
                rel <= 1e-8,
                "{method:?} q={q:?}: P differs by {rel:e}, rho {}, {} vs {}",
                d.spectral_radius,
                d.p.norm(),
                p_lim.norm()
            );
            let b = DMatrix::from_column_slice(4, 1, m.b.as_slice());
            let s = rbar + (b.transpose() * &p_lim * &b)[(0, 0)];
            let k_lim = (b.transpose() * &p_lim * &m.a + n.transpose()) / s;
            assert!(
                (&d.k - &k_lim).norm() <= 1e-8 * k_lim.norm(),
                "{method:?}: K differs"
            );
            assert!(d.spectral_radius < 1.0);
            assert!(d.residual < 1e-12, "residual {}", d.residual);
        }
    }
}

#[test]
fn dare_residual_vanishes_and_closed_loop_is_stable() {
    let m = model(Discretization::Euler);
    let pr = LqrProblem::new(&m, &[0, 1, 2], &[50.0, 50.0, 60.0], &[0.01]).unwrap();
    let d = lqr(&m, &[0, 1, 2], &[50.0, 50.0, 60.0], &[0.01]).unwrap();
    let res = pr.residual(&d.p).unwrap();
    assert!(res.norm() <= 1e-10 * d.p.norm());
    // Closed-loop stability by simulation: the state decays.
    let b = DMatrix::from_column_slice(4, 1, m.b.as_slice());
    let acl = &m.a - &b * &d.k;
    let mut x = DVector::from_vec(vec![0.3, -0.2, 0.02, 0.005]);
    let x0 = x.norm();
    for _ in 0..2000 {
        x = &acl * x;
    }
    assert!(x.norm() < 1e-6 * x0);
    // P is symmetric positive definite.
    assert!((&d.p - d.p.transpose()).amax() <= 1e-9 * d.p.amax());
    assert!(d.p.clone().symmetric_eigenvalues().min() > 0.0);
}

#[test]
fn p_is_the_closed_loop_cost_to_go() {
    // Σ_k yᵀQy + r u² along u = −Kx equals x0ᵀ P x0.
    let m = model(Discretization::Zoh);
    let (outs, q, r) = ([0usize, 1, 2], [50.0, 50.0, 60.0], 0.01);
    let d = lqr(&m, &outs, &q, &[r]).unwrap();
    let mut x = DVector::from_vec(vec![0.1, 0.4, -0.03, 0.01]);
    let expected = (x.transpose() * &d.p * &x)[(0, 0)];
    let mut total = 0.0;
    for _ in 0..20_000 {
        let u = -(&d.k * &x)[(0, 0)];
        for (&o, &w) in outs.iter().zip(&q) {
            let y = m.c.row(o).dot(&x.transpose()) + m.d[o] * u;
            total += w * y * y;
        }
        total += r * u * u;
        x = &m.a * x + &m.b * u;
    }
    assert!(close(total, expected, 1e-9), "{total} vs {expected}");
}

#[test]
fn bad_weights_are_errors() {
    let m = model(Discretization::Zoh);
    assert!(lqr(&m, &[0, 1], &[1.0], &[1.0]).is_err());
    assert!(lqr(&m, &[7], &[1.0], &[1.0]).is_err());
    // No weight at all: R̄ = 0 is singular.
    assert!(lqr(&m, &[1], &[1.0], &[0.0]).is_err());
}
