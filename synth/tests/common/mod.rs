//! Shared test fixtures: the paper's spec built in Rust, a seeded RNG, and
//! independent reference computations (rollout, GL closed form).
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spec::*;

/// Seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform vector in [−scale, scale].
pub fn rand_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..=scale)).collect()
}

/// Table 6.
pub fn paper_car() -> QuarterCar {
    QuarterCar {
        mb: 390.0,
        mw: 40.0,
        ks: 19500.0,
        cs: 1900.0,
        kt: 185000.0,
    }
}

fn table(rows: [[f64; 5]; 5]) -> Vec<Vec<f64>> {
    rows.iter().map(|r| r.to_vec()).collect()
}

/// The paper's fuzzy layer (§6, Tables 2–5).
pub fn paper_fuzzy() -> Fuzzy {
    let input = |output: usize, lim: f64| FuzzyInput {
        output,
        min: -lim,
        max: lim,
        sets: 5,
        membership: Membership::Triangular,
    };
    Fuzzy {
        rows: input(1, 0.085),
        columns: input(0, 1.2),
        tables: vec![
            FuzzyTable {
                weight: Weight::Q(0),
                gain: 50.0,
                values: table([
                    [0.66, 0.55, 0.28, 0.55, 0.66],
                    [0.85, 0.55, 0.28, 0.55, 0.85],
                    [0.98, 0.66, 0.55, 0.66, 0.98],
                    [0.85, 0.55, 0.28, 0.55, 0.85],
                    [0.66, 0.55, 0.28, 0.55, 0.66],
                ]),
            },
            FuzzyTable {
                weight: Weight::Q(1),
                gain: 50.0,
                values: table([
                    [0.75, 0.35, 0.23, 0.35, 0.75],
                    [0.94, 0.75, 0.35, 0.75, 0.94],
                    [0.94, 0.94, 0.35, 0.94, 0.94],
                    [0.94, 0.75, 0.35, 0.75, 0.94],
                    [0.75, 0.35, 0.23, 0.35, 0.75],
                ]),
            },
            FuzzyTable {
                weight: Weight::Q(2),
                gain: 60.0,
                values: table([
                    [0.0, 0.25, 0.53, 0.25, 0.0],
                    [0.0, 0.25, 0.53, 0.25, 0.0],
                    [0.25, 0.53, 0.89, 0.53, 0.25],
                    [0.0, 0.25, 0.53, 0.25, 0.0],
                    [0.0, 0.25, 0.53, 0.25, 0.0],
                ]),
            },
            FuzzyTable {
                weight: Weight::Qdu(0),
                gain: 1.5,
                values: table([
                    [0.58, 0.58, 0.4, 0.58, 0.58],
                    [0.4, 0.4, 0.3, 0.4, 0.4],
                    [0.4, 0.3, 0.3, 0.3, 0.4],
                    [0.4, 0.4, 0.3, 0.4, 0.4],
                    [0.58, 0.58, 0.4, 0.58, 0.58],
                ]),
            },
        ],
    }
}

/// The paper's design (spec/vehicle.toml) built directly.
pub fn paper_spec() -> Spec {
    let plant = paper_car().plant();
    Spec {
        name: "vehicle".into(),
        description: "paper".into(),
        plant,
        sampling: Sampling {
            t: 0.01,
            discretization: Discretization::Euler,
        },
        mpc: MpcSetup {
            np: 10,
            nc: 2,
            output_indexing: OutputIndexing::Next,
            road_preview: false,
            preview: PreviewSource::None,
            cost: Cost {
                outputs: vec![0, 1, 2],
                q: vec![50.0, 50.0, 60.0],
                qu: vec![0.01],
                qdu: vec![1.5],
                output_scale: vec![1.0, 1.0, 1.0],
                input_scale: vec![3000.0],
                reference: Vec::new(),
                reference_preview: false,
                reference_range: Vec::new(),
            },
            constraints: Constraints {
                input_max: vec![3000.0],
                input_rate_max: None,
                outputs: vec![
                    OutputConstraint {
                        name: "susp_defl".into(),
                        output: 1,
                        gain: 1.0,
                        max: 0.06,
                        softness: Softness::Hard,
                    },
                    OutputConstraint {
                        name: "tire_load".into(),
                        output: 3,
                        gain: 1.0,
                        max: 4300.0,
                        softness: Softness::Hard,
                    },
                ],
            },
            max_iterations: 50,
            max_iterations_stated: true,
        },
        controllers: Controllers {
            passive: true,
            passive_stated: false,
            lqr: Some(Lqr {
                q: vec![50.0, 50.0, 60.0],
                r: vec![0.01],
            }),
            mpc: Some(MpcController {
                alpha1: 1.0,
                alpha2: 1.0,
                scheme: FractionalScheme::Window,
                fuzzy: false,
            }),
            tsfo_mpc: Some(MpcController {
                alpha1: 0.9,
                alpha2: 0.9,
                scheme: FractionalScheme::Window,
                fuzzy: true,
            }),
        },
        fuzzy: Some(paper_fuzzy()),
        estimator: None,
        simulation: Simulation {
            plant_step: 0.001,
            scenarios: vec![Scenario {
                name: "bump".into(),
                duration: 3.0,
                road: Road::Bump {
                    height: 0.07,
                    length: 0.8,
                    speed: 20.0 / 3.6,
                    start: 0.5,
                },
                options: Default::default(),
            }],
            sweep: None,
            variations: Vec::new(),
        },
        codegen: Default::default(),
        target: None,
    }
}

/// Continuous matrices of a plant.
/// `(A, B, F, C, D)` of a continuous plant.
pub type StateSpace = (
    DMatrix<f64>,
    DVector<f64>,
    DVector<f64>,
    DMatrix<f64>,
    DVector<f64>,
);

pub fn continuous(p: &Plant) -> StateSpace {
    let n = p.n();
    let a = DMatrix::from_fn(n, n, |i, j| p.a[i][j]);
    let c = DMatrix::from_fn(p.outputs.len(), n, |i, j| p.c[i][j]);
    (
        a,
        DVector::from_vec(p.b_column(0)),
        DVector::from_vec(p.f_column(0)),
        c,
        DVector::from_vec(p.d_column(0)),
    )
}

/// Brute-force rollout of the discrete IR model: outputs `y_j`, j = 0…Np,
/// with moves `u` (held after the last) and road velocities `w` (zero past
/// its end).
pub fn rollout(
    model: &synth::ir::DiscreteModel,
    x0: &[f64],
    u: &[f64],
    w: &[f64],
    np: usize,
) -> Vec<Vec<f64>> {
    let n = x0.len();
    let p = model.c.rows;
    let mut x = x0.to_vec();
    let mut ys = Vec::new();
    for j in 0..=np {
        let uj = u[j.min(u.len() - 1)];
        let wj = w.get(j).copied().unwrap_or(0.0);
        let y: Vec<f64> = (0..p)
            .map(|l| (0..n).map(|i| model.c.get(l, i) * x[i]).sum::<f64>() + model.d.get(l, 0) * uj)
            .collect();
        ys.push(y);
        let next: Vec<f64> = (0..n)
            .map(|i| {
                (0..n).map(|k| model.a.get(i, k) * x[k]).sum::<f64>()
                    + model.b.get(i, 0) * uj
                    + model.f.get(i, 0) * wj
            })
            .collect();
        x = next;
    }
    ys
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// ω_i(α) = Γ(i + α) / (Γ(α) · i!) (closed form of the GL recursion).
pub fn gl_closed(alpha: f64, i: usize) -> f64 {
    (ln_gamma(i as f64 + alpha) - ln_gamma(alpha) - ln_gamma(i as f64 + 1.0)).exp()
}

/// Step weight `X_i` from the closed form: window `ω_i`, paper `ω_i − ω_{i−S+1}`.
pub fn x_closed(alpha: f64, s: usize, i: usize, scheme: FractionalScheme) -> f64 {
    let w = gl_closed(alpha, i);
    match scheme {
        FractionalScheme::Window => w,
        FractionalScheme::Paper => {
            if i + 1 >= s {
                w - gl_closed(alpha, i + 1 - s)
            } else {
                w
            }
        }
    }
}

/// Relative closeness.
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}
