//! Prediction matrices vs a brute-force rollout of the discrete model, and
//! B̂ vs the closed-form block structure of §3.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use spec::{Discretization, OutputIndexing};
use synth::discretize::{Continuous, discretize};
use synth::predict::{Horizon, constraint_steps, cost_steps, predict};

#[test]
fn prediction_matches_rollout() {
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let mut r = rng(3);
    for method in [Discretization::Euler, Discretization::Zoh] {
        let model = discretize(&cont, 0.01, method).unwrap();
        let ir_model = model.to_ir(&plant);
        for (np, nc) in [(10, 2), (7, 0), (5, 4)] {
            for preview in [false, true] {
                let h = Horizon { np, nc, preview };
                for steps in [
                    cost_steps(OutputIndexing::Next, np),
                    cost_steps(OutputIndexing::Current, np),
                    constraint_steps(np),
                ] {
                    let pred = predict(&model, h, &steps);
                    for _ in 0..5 {
                        let x = rand_vec(&mut r, 4, 0.3);
                        let u = rand_vec(&mut r, nc + 1, 3000.0);
                        let w = rand_vec(&mut r, np, 0.5);
                        let w_used = if preview { w.clone() } else { vec![0.0; np] };
                        let ys = rollout(&ir_model, &x, &u, &w_used, np);
                        let y_pred = &pred.x * DVector::from_vec(x.clone())
                            + &pred.u * DVector::from_vec(u.clone())
                            + &pred.w * DVector::from_vec(w.clone());
                        for (k, &j) in steps.iter().enumerate() {
                            for l in 0..4 {
                                let (a, b) = (y_pred[pred.row(k, l)], ys[j][l]);
                                let scale = ys.iter().map(|y| y[l].abs()).fold(0.0, f64::max);
                                assert!(
                                    (a - b).abs() <= 1e-10 * scale.max(1e-12),
                                    "{method:?} np={np} nc={nc} preview={preview} j={j} l={l}: {a} vs {b}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn input_map_has_the_block_structure_of_section_3() {
    // Row block j (paper indexing): [C̃Ã^{j−1}B̃, …, C̃B̃, D̃, 0…], the last
    // column accumulating the held input: D̃ + Σ_{i=1}^{j−Nc} C̃Ã^{i−1}B̃ for j ≥ Nc.
    let plant = paper_car().plant();
    let cont = Continuous::from_plant(&plant).unwrap();
    let m = discretize(&cont, 0.01, Discretization::Euler).unwrap();
    let (np, nc) = (10, 2);
    let pred = predict(
        &m,
        Horizon {
            np,
            nc,
            preview: false,
        },
        &cost_steps(OutputIndexing::Next, np),
    );
    let markov = |k: usize| &m.c * m.a.pow(k as u32) * &m.b; // C̃ Ã^k B̃
    for (kk, j) in (1..=np).enumerate() {
        for i in 0..=nc {
            let expected = if i < nc {
                if i < j {
                    markov(j - 1 - i)
                } else if i == j {
                    m.d.clone()
                } else {
                    DMatrix::zeros(4, 1)
                }
            } else if j < nc {
                DMatrix::zeros(4, 1)
            } else {
                (1..=j - nc).fold(m.d.clone(), |acc, s| acc + markov(s - 1))
            };
            for l in 0..4 {
                let got = pred.u[(pred.row(kk, l), i)];
                assert!(
                    (got - expected[l]).abs() <= 1e-12 * expected.amax().max(1e-9),
                    "j={j} i={i} l={l}: {got} vs {}",
                    expected[l]
                );
            }
        }
    }
}
