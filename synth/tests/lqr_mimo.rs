//! The LQR for several inputs (`synth::lqr::{LqrProblem::weighted, solve}`) on the half car of
//! `spec::vehicle` (two actuators), discretized here by the matrix exponential: the DARE's
//! residual vanishes, the closed loop is stable, the Riccati solution is the fixed point an
//! independent value iteration reaches, and in the decoupling case (pitch inertia `m·a·b`,
//! costs per corner) the two-input gain is the two corners' one-input gains, each solved on
//! its own quarter car.

use nalgebra::DMatrix;
use spec::vehicle::{Axle, HalfCar, Linear};
use synth::lqr::{LqrProblem, solve};

fn dense(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let (r, c) = (rows.len(), rows.first().map_or(0, Vec::len));
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

/// Exact zero-order hold: `exp([[A, B], [0, 0]]·T)`.
fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * t));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

fn axle(k: f64, c: f64, mw: f64, kt: f64) -> Axle {
    Axle {
        spring: k,
        damper: c,
        unsprung_mass: mw,
        tire_stiffness: kt,
    }
}

fn car(pitch_inertia: f64) -> HalfCar {
    HalfCar {
        sprung_mass: 1_200.0,
        pitch_inertia,
        cg_to_front: 1.2,
        cg_to_rear: 1.6,
        front: axle(35_000.0, 2_400.0, 45.0, 200_000.0),
        rear: axle(28_000.0, 2_100.0, 40.0, 190_000.0),
    }
}

/// The cost rows of the named outputs (road feedthrough dropped: the LQR sees `x` and `u`).
fn cost_rows(model: &Linear, names: &[&str]) -> (DMatrix<f64>, DMatrix<f64>) {
    let index = |name: &str| {
        model
            .outputs
            .iter()
            .position(|o| o.name == name)
            .unwrap_or_else(|| panic!("no output {name}"))
    };
    let rows: Vec<usize> = names.iter().map(|n| index(n)).collect();
    let c: Vec<Vec<f64>> = rows.iter().map(|&r| model.c[r].clone()).collect();
    let d: Vec<Vec<f64>> = rows.iter().map(|&r| model.d[r].clone()).collect();
    (dense(&c), dense(&d))
}

#[test]
fn the_two_input_dare_is_solved_and_is_the_value_iterations_fixed_point() {
    let model = car(1_900.0).model().unwrap();
    let (a, b) = zoh(&dense(&model.a), &dense(&model.b), 0.005);
    let (c, d) = cost_rows(
        &model,
        &[
            "heave_acc",
            "pitch_acc",
            "susp_defl_front",
            "susp_defl_rear",
            "tire_load_front",
            "tire_load_rear",
        ],
    );
    let q = [1.0, 2.0, 1e5, 1e5, 1e-6, 1e-6];
    let r = [1e-6, 2e-6];
    let pr = LqrProblem::weighted(&a, &b, &c, &d, &q, &r).unwrap();
    let design = solve(&pr).unwrap();
    assert_eq!(design.k.shape(), (2, 8));
    assert!(design.residual <= 1e-10, "residual {:e}", design.residual);
    assert!(design.spectral_radius < 1.0);
    // independently: iterate the Riccati map from P = Q̄ until it stops moving
    let mut p = pr.q.clone();
    let mut steps = 0;
    for _ in 0..200_000 {
        steps += 1;
        let s = &pr.r + pr.b.transpose() * &p * &pr.b;
        let m = pr.a.transpose() * &p * &pr.b + &pr.n;
        let next =
            pr.a.transpose() * &p * &pr.a - &m * s.try_inverse().unwrap() * m.transpose() + &pr.q;
        let done = (&next - &p).norm() <= 1e-15 * next.norm();
        p = (&next + next.transpose()) * 0.5;
        if done {
            break;
        }
    }
    assert!(steps < 200_000, "the value iteration did not settle");
    let gap = (&p - &design.p).norm() / design.p.norm();
    assert!(gap <= 1e-9, "value iteration vs doubling: {gap:e}");
    // a wrong-size weight list is refused
    assert!(LqrProblem::weighted(&a, &b, &c, &d, &q, &r[..1]).is_err());
}

#[test]
fn decoupled_corners_get_their_own_one_input_gains() {
    let (a_cg, b_cg, m) = (1.2, 1.6, 1_200.0);
    let half = car(m * a_cg * b_cg);
    let model = half.model().unwrap();
    let t = 0.005;
    let (a, b) = zoh(&dense(&model.a), &dense(&model.b), t);
    // per-corner costs only: deflections and tire deflections of each corner
    let names = [
        "susp_defl_front",
        "tire_defl_front",
        "susp_defl_rear",
        "tire_defl_rear",
    ];
    let (c, d) = cost_rows(&model, &names);
    let (q, r) = ([2e5, 5e5, 1e5, 4e5], [1e-6, 3e-6]);
    let k = solve(&LqrProblem::weighted(&a, &b, &c, &d, &q, &r).unwrap())
        .unwrap()
        .k;

    // the corner coordinates [zbf, zwf, zbr, zwr, rates]: x = T⁻¹ x_c, so K_c = K·T⁻¹
    let mut t_map = DMatrix::zeros(8, 8);
    let tq = [
        [1.0, -a_cg, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [1.0, b_cg, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    for r in 0..4 {
        for c in 0..4 {
            t_map[(r, c)] = tq[r][c];
            t_map[(4 + r, 4 + c)] = tq[r][c];
        }
    }
    let k_corner = &k * t_map.try_inverse().unwrap();
    // each corner alone: a quarter car in position form [zb, zw, żb, żw], mass m·b/(a+b)
    // (front) or m·a/(a+b) (rear), its own two costs and input weight
    let masses = [m * b_cg / (a_cg + b_cg), m * a_cg / (a_cg + b_cg)];
    for (corner, (axle, mb)) in [half.front, half.rear].iter().zip(masses).enumerate() {
        let (k_s, c_s, mw, kt) = (
            axle.spring,
            axle.damper,
            axle.unsprung_mass,
            axle.tire_stiffness,
        );
        let ac = dense(&[
            vec![0.0, 0.0, 1.0, 0.0],
            vec![0.0, 0.0, 0.0, 1.0],
            vec![-k_s / mb, k_s / mb, -c_s / mb, c_s / mb],
            vec![k_s / mw, -(k_s + kt) / mw, c_s / mw, -c_s / mw],
        ]);
        let bc = dense(&[vec![0.0], vec![0.0], vec![1.0 / mb], vec![-1.0 / mw]]);
        let (ad, bd) = zoh(&ac, &bc, t);
        let cc = dense(&[vec![1.0, -1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0, 0.0]]);
        let dc = DMatrix::zeros(2, 1);
        let qc = [q[2 * corner], q[2 * corner + 1]];
        let one = solve(&LqrProblem::weighted(&ad, &bd, &cc, &dc, &qc, &[r[corner]]).unwrap())
            .unwrap()
            .k;
        // K_c's row `corner` at this corner's columns [z_b, z_w, ż_b, ż_w] is the one-input
        // gain; at the other corner's columns it is zero
        let cols = [2 * corner, 2 * corner + 1, 4 + 2 * corner, 5 + 2 * corner];
        let other = [
            2 * (1 - corner),
            2 * (1 - corner) + 1,
            4 + 2 * (1 - corner),
            5 + 2 * (1 - corner),
        ];
        let scale = one.abs().max();
        for (j, &col) in cols.iter().enumerate() {
            let (got, want) = (k_corner[(corner, col)], one[(0, j)]);
            assert!(
                (got - want).abs() <= 1e-7 * scale,
                "corner {corner} column {j}: {got:e} vs {want:e}"
            );
        }
        for &col in &other {
            let got = k_corner[(corner, col)];
            assert!(
                got.abs() <= 1e-7 * scale,
                "corner {corner} couples to column {col}: {got:e}"
            );
        }
    }
}
