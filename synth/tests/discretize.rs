//! Discretization against its definition (Euler) and a fine RK4 integration
//! of the continuous model with u, w held (ZOH).

mod common;

use common::*;
use nalgebra::DVector;
use spec::Discretization;
use synth::discretize::{Continuous, discretize};

/// RK4 of ẋ = A x + B u + F w over T with `steps` substeps.
fn rk4(
    plant: &spec::Plant,
    x0: &DVector<f64>,
    u: f64,
    w: f64,
    t: f64,
    steps: usize,
) -> DVector<f64> {
    let (a, b, f, _, _) = continuous(plant);
    let h = t / steps as f64;
    let d = |x: &DVector<f64>| &a * x + &b * u + &f * w;
    let mut x = x0.clone();
    for _ in 0..steps {
        let k1 = d(&x);
        let k2 = d(&(&x + &k1 * (h / 2.0)));
        let k3 = d(&(&x + &k2 * (h / 2.0)));
        let k4 = d(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[test]
fn zoh_matches_fine_rk4() {
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let mut r = rng(1);
    for t in [0.001, 0.01, 0.05] {
        let d = discretize(&cont, t, Discretization::Zoh).unwrap();
        for _ in 0..5 {
            let x0 = DVector::from_vec(vec![
                rand_vec(&mut r, 1, 0.5)[0],
                rand_vec(&mut r, 1, 0.5)[0],
                rand_vec(&mut r, 1, 0.05)[0],
                rand_vec(&mut r, 1, 0.01)[0],
            ]);
            let u = rand_vec(&mut r, 1, 3000.0)[0];
            let w = rand_vec(&mut r, 1, 0.5)[0];
            let exact = &d.a * &x0 + &d.b * u + &d.f * w;
            let reference = rk4(&plant, &x0, u, w, t, 2000);
            let err = (&exact - &reference).norm() / reference.norm();
            assert!(err < 1e-10, "T = {t}: relative error {err:e}");
        }
    }
}

#[test]
fn euler_is_its_definition() {
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let t = 0.01;
    let d = discretize(&cont, t, Discretization::Euler).unwrap();
    let mut r = rng(2);
    let x = rand_vec(&mut r, 4, 1.0);
    let (u, w) = (123.0, -0.4);
    for i in 0..4 {
        // x⁺_i = x_i + T (Σ_k A_ik x_k + B_i u + F_i w), written out.
        let dx: f64 = (0..4).map(|k| plant.a[i][k] * x[k]).sum::<f64>()
            + plant.b[i][0] * u
            + plant.f[i][0] * w;
        let expected = x[i] + t * dx;
        let got: f64 =
            (0..4).map(|k| d.a[(i, k)] * x[k]).sum::<f64>() + d.b[(i, 0)] * u + d.f[(i, 0)] * w;
        assert!(
            close(got, expected, 1e-13),
            "state {i}: {got} vs {expected}"
        );
    }
    assert_eq!(d.c.nrows(), plant.outputs.len());
    assert_eq!(d.d.as_slice(), plant.d_column(0).as_slice());
}

#[test]
fn euler_spectral_radius_is_one_plus_t_lambda() {
    // §2: the paper's Euler model at T = 0.01 s has ρ(Ã) ≈ 1.0046. Euler maps
    // each eigenvalue λ of A to 1 + Tλ.
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let d = discretize(&cont, 0.01, Discretization::Euler).unwrap();
    let rho = synth::linalg::spectral_radius(&d.a).unwrap();
    let ev = synth::linalg::eigenvalues(&cont.a).unwrap();
    // Each λ makes A − λI singular: its smallest singular value vanishes.
    for l in &ev {
        let m = cont.a.map(nalgebra::Complex::from) - nalgebra::DMatrix::identity(4, 4) * *l;
        let smin = m.singular_values().min();
        assert!(smin < 1e-11 * cont.a.norm(), "σ_min(A − λI) = {smin:e}");
    }
    let expected = ev
        .iter()
        .map(|l| (nalgebra::Complex::new(1.0, 0.0) + *l * 0.01).norm())
        .fold(0.0, f64::max);
    assert!(close(rho, expected, 1e-10));
    assert!((rho - 1.0046).abs() < 5e-4, "ρ = {rho}");
}

#[test]
fn bad_plant_is_an_error_not_a_panic() {
    let mut plant = paper_car().plant();
    plant.a[2].pop();
    assert!(Continuous::from_plant(&plant).is_err());
    let mut plant = paper_car().plant();
    plant.b[0] = vec![f64::NAN];
    assert!(Continuous::from_plant(&plant).is_err());
    let cont = Continuous::from_plant(&paper_car().plant()).unwrap();
    assert!(discretize(&cont, 0.0, Discretization::Zoh).is_err());
    assert!(discretize(&cont, f64::INFINITY, Discretization::Euler).is_err());
}
