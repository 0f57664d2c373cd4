//! The prediction for several inputs and disturbances (`synth::predict::predict_inputs`)
//! against a brute-force rollout of the model (two inputs, three disturbances, an output
//! feedthrough of the disturbance, held moves past Nc, with and without preview), and the
//! one-input `predict` the controllers use against the quarter car's rollout.

mod common;

use common::*;
use nalgebra::DMatrix;
use synth::discretize::{Continuous, discretize};
use synth::predict::{Horizon, Model, predict, predict_inputs};

fn random(rng: &mut rand_chacha::ChaCha8Rng, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
    DMatrix::from_vec(r, c, rand_vec(rng, r * c, scale))
}

/// `pred` (of `model` at steps `0 … Np`) against the model rolled out from random `x`, `U`, `W`.
fn assert_is_the_rollout(model: &Model, h: Horizon, pred: &synth::predict::Prediction, seed: u64) {
    let mut rng = rng(seed);
    let (n, p) = (model.a.nrows(), model.c.nrows());
    let (m, d) = (model.b.ncols(), model.f.ncols());
    let x0 = rand_vec(&mut rng, n, 1.0);
    let u = rand_vec(&mut rng, h.n_moves() * m, 1.0);
    let w = rand_vec(&mut rng, h.np * d, 1.0);
    let mut x = nalgebra::DVector::from_vec(x0.clone());
    let stacked = &pred.x * nalgebra::DVector::from_vec(x0)
        + &pred.u * nalgebra::DVector::from_vec(u.clone())
        + &pred.w * nalgebra::DVector::from_vec(w.clone());
    for (k, &j) in pred.steps.iter().enumerate() {
        let uj = nalgebra::DVector::from_fn(m, |i, _| u[h.move_at(j) * m + i]);
        let wj = nalgebra::DVector::from_fn(d, |r, _| {
            if h.preview && j < h.np {
                w[j * d + r]
            } else {
                0.0
            }
        });
        let y = &model.c * &x + &model.d * &uj + &model.e * &wj;
        for l in 0..p {
            let got = stacked[pred.row(k, l)];
            assert!(
                (got - y[l]).abs() <= 1e-12 * (1.0 + y[l].abs()),
                "preview {}, step {j}, output {l}: {got} vs {}",
                h.preview,
                y[l]
            );
        }
        x = &model.a * &x + &model.b * &uj + &model.f * &wj;
    }
}

#[test]
fn the_prediction_is_the_rollout_for_two_inputs_and_three_disturbances() {
    let mut rng = rng(24);
    let (n, m, d, p) = (5, 2, 3, 4);
    let model = Model {
        a: random(&mut rng, n, n, 0.4),
        b: random(&mut rng, n, m, 1.0),
        f: random(&mut rng, n, d, 1.0),
        c: random(&mut rng, p, n, 1.0),
        d: random(&mut rng, p, m, 1.0),
        e: random(&mut rng, p, d, 1.0),
    };
    for (seed, preview) in [(1, true), (2, false)] {
        let h = Horizon {
            np: 6,
            nc: 2,
            preview,
        };
        let steps: Vec<usize> = (0..=h.np).collect();
        assert_is_the_rollout(&model, h, &predict_inputs(&model, h, &steps), seed);
    }
}

/// The one-input `predict` the controllers use (built on `predict_inputs`) is the quarter
/// car's rollout.
#[test]
fn one_input_is_the_rollout_of_the_controllers_model() {
    let spec = paper_spec();
    let cont = Continuous::from_plant(&spec.plant).unwrap();
    let disc = discretize(&cont, spec.sampling.t, spec.sampling.discretization).unwrap();
    let (n, p) = (disc.a.nrows(), disc.c.nrows());
    let model = Model {
        a: disc.a.clone(),
        b: DMatrix::from_column_slice(n, 1, disc.b.as_slice()),
        f: DMatrix::from_column_slice(n, 1, disc.f.as_slice()),
        c: disc.c.clone(),
        d: DMatrix::from_column_slice(p, 1, disc.d.as_slice()),
        e: DMatrix::zeros(p, 1),
    };
    for (seed, preview) in [(3, true), (4, false)] {
        let h = Horizon {
            np: 10,
            nc: 2,
            preview,
        };
        let steps: Vec<usize> = (0..=10).collect();
        assert_is_the_rollout(&model, h, &predict(&disc, h, &steps), seed);
    }
}
