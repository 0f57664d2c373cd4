//! The vehicle plants (`spec::vehicle`) against independent derivations:
//!
//! - the classic decoupling case of the half car (pitch inertia `m·a·b`) is exactly two
//!   quarter cars of the masses `m·b/(a+b)` and `m·a/(a+b)`, written here from Newton's law;
//! - a full car driven the same on both sides is the half car of its axle sums, and does not
//!   roll;
//! - a brute-force Newton–Euler rollout of the full car (the exact rotation of each corner,
//!   its lever arms by finite differences, every force from its own deflection, anti-roll bars
//!   included) follows the linear model, outputs included, to the order of the amplitude;
//! - impossible geometry and parameters are refused at their key.

use spec::vehicle::{Axle, FullCar, HalfCar, Linear};

type Mat = Vec<Vec<f64>>;

fn mul(a: &Mat, b: &Mat) -> Mat {
    (0..a.len())
        .map(|i| {
            (0..b[0].len())
                .map(|j| (0..b.len()).map(|k| a[i][k] * b[k][j]).sum())
                .collect()
        })
        .collect()
}

fn mat_vec(a: &Mat, x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|row| row.iter().zip(x).map(|(r, v)| r * v).sum())
        .collect()
}

/// `a ≈ b` entry by entry, to `rel` of the largest entry of either.
fn assert_close(a: &Mat, b: &Mat, rel: f64, what: &str) {
    let scale = a
        .iter()
        .chain(b)
        .flatten()
        .fold(0.0f64, |s, v| s.max(v.abs()));
    for (i, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                (x - y).abs() <= rel * scale,
                "{what}[{i}][{j}]: {x:e} vs {y:e} (scale {scale:e})"
            );
        }
    }
}

fn axle(k: f64, c: f64, mw: f64, kt: f64) -> Axle {
    Axle {
        spring: k,
        damper: c,
        unsprung_mass: mw,
        tire_stiffness: kt,
    }
}

/// One corner of a quarter car in position form, `[zb, zw, żb, żw]`, from Newton's law:
/// `mb·z̈b = −k(zb − zw) − c(żb − żw) + u`, `mw·z̈w = k(zb − zw) + c(żb − żw) − kt(zw − zr) − u`.
fn quarter(mb: f64, a: &Axle) -> (Mat, Vec<f64>, Vec<f64>) {
    let (k, c, mw, kt) = (a.spring, a.damper, a.unsprung_mass, a.tire_stiffness);
    let am = vec![
        vec![0.0, 0.0, 1.0, 0.0],
        vec![0.0, 0.0, 0.0, 1.0],
        vec![-k / mb, k / mb, -c / mb, c / mb],
        vec![k / mw, -(k + kt) / mw, c / mw, -c / mw],
    ];
    (
        am,
        vec![0.0, 0.0, 1.0 / mb, -1.0 / mw],
        vec![0.0, 0.0, 0.0, kt / mw],
    )
}

#[test]
fn the_decoupled_half_car_is_two_quarter_cars() {
    let (a, b, m) = (1.2, 1.6, 1200.0);
    let car = HalfCar {
        sprung_mass: m,
        pitch_inertia: m * a * b,
        cg_to_front: a,
        cg_to_rear: b,
        front: axle(35_000.0, 2_400.0, 45.0, 200_000.0),
        rear: axle(28_000.0, 2_100.0, 40.0, 190_000.0),
    };
    let model = car.model().unwrap();
    // q = [z, θ, zwf, zwr] → [zbf, zwf, zbr, zwr]: zbf = z − aθ, zbr = z + bθ (and rates)
    let tq = [
        [1.0, -a, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [1.0, b, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    let mut t = vec![vec![0.0; 8]; 8];
    for r in 0..4 {
        for c in 0..4 {
            t[r][c] = tq[r][c];
            t[4 + r][4 + c] = tq[r][c];
        }
    }
    // the two quarter cars in the order [zbf, zwf, zbr, zwr, żbf, żwf, żbr, żwr]
    let (mf, mr) = (m * b / (a + b), m * a / (a + b));
    let corners = [quarter(mf, &car.front), quarter(mr, &car.rear)];
    let at = |corner: usize, i: usize| {
        if i < 2 {
            2 * corner + i
        } else {
            4 + 2 * corner + i - 2
        }
    };
    let mut aq = vec![vec![0.0; 8]; 8];
    let mut bq = vec![vec![0.0; 2]; 8];
    let mut fq = vec![vec![0.0; 2]; 8];
    for (k, (am, bm, fm)) in corners.iter().enumerate() {
        for i in 0..4 {
            for j in 0..4 {
                aq[at(k, i)][at(k, j)] = am[i][j];
            }
            bq[at(k, i)][k] = bm[i];
            fq[at(k, i)][k] = fm[i];
        }
    }
    // T·A = A_q·T (same dynamics in the corner coordinates), T·B = B_q, T·F = F_q
    assert_close(&mul(&t, &model.a), &mul(&aq, &t), 1e-12, "T·A vs A_q·T");
    assert_close(&mul(&t, &model.b), &bq, 1e-12, "T·B");
    assert_close(&mul(&t, &model.f), &fq, 1e-12, "T·F");
    // and without the decoupling inertia they are coupled: the front force moves the rear
    let coupled = HalfCar {
        pitch_inertia: 0.8 * m * a * b,
        ..car
    }
    .model()
    .unwrap();
    let tb = mul(&t, &coupled.b);
    assert!(tb[6][0].abs() > 1e-6, "{tb:?}");
}

/// `ẋ = A x + B u + F w` over `steps` RK4 steps of `dt`, inputs held per step; every state.
fn simulate(m: &Linear, x0: &[f64], u: &[Vec<f64>], w: &[Vec<f64>], dt: f64) -> Vec<Vec<f64>> {
    let deriv = |x: &[f64], u: &[f64], w: &[f64]| -> Vec<f64> {
        let (ax, bu, fw) = (mat_vec(&m.a, x), mat_vec(&m.b, u), mat_vec(&m.f, w));
        (0..x.len()).map(|i| ax[i] + bu[i] + fw[i]).collect()
    };
    rk4(x0, u, w, dt, deriv)
}

fn rk4(
    x0: &[f64],
    u: &[Vec<f64>],
    w: &[Vec<f64>],
    dt: f64,
    deriv: impl Fn(&[f64], &[f64], &[f64]) -> Vec<f64>,
) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut out = vec![x.clone()];
    for (uk, wk) in u.iter().zip(w) {
        let step = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        let k1 = deriv(&x, uk, wk);
        let k2 = deriv(&step(&x, &k1, dt / 2.0), uk, wk);
        let k3 = deriv(&step(&x, &k2, dt / 2.0), uk, wk);
        let k4 = deriv(&step(&x, &k3, dt), uk, wk);
        x = (0..x.len())
            .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect();
        out.push(x.clone());
    }
    out
}

/// A deterministic pseudo-random sequence in [−1, 1].
fn noise(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn full_car(front_bar: f64, rear_bar: f64) -> FullCar {
    FullCar {
        sprung_mass: 1_400.0,
        pitch_inertia: 2_100.0,
        roll_inertia: 480.0,
        cg_to_front: 1.1,
        cg_to_rear: 1.5,
        front_track: 1.55,
        rear_track: 1.50,
        front: axle(30_000.0, 2_500.0, 40.0, 210_000.0),
        rear: axle(25_000.0, 2_200.0, 38.0, 200_000.0),
        front_anti_roll: front_bar,
        rear_anti_roll: rear_bar,
    }
}

#[test]
fn a_full_car_driven_alike_on_both_sides_is_its_half_car_and_does_not_roll() {
    let car = full_car(15_000.0, 8_000.0);
    let sum = |a: &Axle| {
        axle(
            2.0 * a.spring,
            2.0 * a.damper,
            2.0 * a.unsprung_mass,
            2.0 * a.tire_stiffness,
        )
    };
    let half = HalfCar {
        sprung_mass: car.sprung_mass,
        pitch_inertia: car.pitch_inertia,
        cg_to_front: car.cg_to_front,
        cg_to_rear: car.cg_to_rear,
        front: sum(&car.front),
        rear: sum(&car.rear),
    };
    let (full, half) = (car.model().unwrap(), half.model().unwrap());
    let steps = 2_000;
    let (uf, ur) = (noise(1, steps), noise(2, steps));
    let (wf, wr) = (noise(3, steps), noise(4, steps));
    let u_full: Vec<Vec<f64>> = (0..steps)
        .map(|k| vec![500.0 * uf[k], 500.0 * uf[k], 400.0 * ur[k], 400.0 * ur[k]])
        .collect();
    let w_full: Vec<Vec<f64>> = (0..steps)
        .map(|k| vec![0.01 * wf[k], 0.01 * wf[k], 0.01 * wr[k], 0.01 * wr[k]])
        .collect();
    let u_half: Vec<Vec<f64>> = u_full
        .iter()
        .map(|u| vec![2.0 * u[0], 2.0 * u[2]])
        .collect();
    let w_half: Vec<Vec<f64>> = w_full.iter().map(|w| vec![w[0], w[2]]).collect();
    let xf = simulate(&full, &[0.0; 14], &u_full, &w_full, 1e-3);
    let xh = simulate(&half, &[0.0; 8], &u_half, &w_half, 1e-3);
    // full [z, θ, φ, zFL, zFR, zRL, zRR, rates…] against half [z, θ, zf, zr, rates…]
    let pairs = [(0, 0), (1, 1), (3, 2), (4, 2), (5, 3), (6, 3)];
    let scale = xh.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    for (k, (f, h)) in xf.iter().zip(&xh).enumerate() {
        for (i, j) in pairs {
            for (fi, hj) in [(i, j), (7 + i, 4 + j)] {
                assert!(
                    (f[fi] - h[hj]).abs() <= 1e-9 * scale,
                    "step {k}: {fi} vs {hj}"
                );
            }
        }
        assert!(
            f[2].abs() <= 1e-15 && f[9].abs() <= 1e-15,
            "step {k}: roll {}",
            f[2]
        );
    }
}

/// The full car by Newton–Euler, brute force: the exact height of each corner of the rotated
/// body (`R = R_y(θ)·R_x(φ)` applied to `(x, y, 0)`), its lever arms by central differences,
/// every suspension, damper, bar and tire force from its own deflection, the body's rates
/// integrated with the small-rotation inertia `diag(m, I_y, I_x)`. Returns the state rates and
/// the outputs `[heave_acc, pitch_acc, roll_acc, then per corner susp_defl, tire_defl,
/// tire_load]`.
fn newton_euler(car: &FullCar, x: &[f64], u: &[f64], w: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (car.cg_to_front, car.cg_to_rear);
    let (tf, tr) = (car.front_track / 2.0, car.rear_track / 2.0);
    let corners = [
        (a, tf, car.front),
        (a, -tf, car.front),
        (-b, tr, car.rear),
        (-b, -tr, car.rear),
    ];
    let height = |q: &[f64], (px, py): (f64, f64)| {
        let (z, th, ph) = (q[0], q[1], q[2]);
        z - px * th.sin() + py * th.cos() * ph.sin()
    };
    let (q, qd) = (&x[..7], &x[7..]);
    let mut s = [0.0; 4];
    let mut sd = [0.0; 4];
    let mut levers = [[0.0; 3]; 4];
    for (i, &(px, py, _)) in corners.iter().enumerate() {
        let h = 1e-6;
        for j in 0..3 {
            let (mut up, mut down) = (q.to_vec(), q.to_vec());
            up[j] += h;
            down[j] -= h;
            levers[i][j] = (height(&up, (px, py)) - height(&down, (px, py))) / (2.0 * h);
        }
        s[i] = height(q, (px, py)) - q[3 + i];
        sd[i] = (0..3).map(|j| levers[i][j] * qd[j]).sum::<f64>() - qd[3 + i];
    }
    let mut force = [0.0; 4];
    for (i, &(_, _, axle)) in corners.iter().enumerate() {
        force[i] = -axle.spring * s[i] - axle.damper * sd[i] + u[i];
    }
    for (l, r, k) in [(0, 1, car.front_anti_roll), (2, 3, car.rear_anti_roll)] {
        let twist = s[l] - s[r];
        force[l] -= k * twist;
        force[r] += k * twist;
    }
    let inertia = [car.sprung_mass, car.pitch_inertia, car.roll_inertia];
    let mut acc = [0.0; 7];
    for j in 0..3 {
        acc[j] = (0..4).map(|i| levers[i][j] * force[i]).sum::<f64>() / inertia[j];
    }
    let mut outputs = acc[..3].to_vec();
    for (i, &(_, _, axle)) in corners.iter().enumerate() {
        let tire = q[3 + i] - w[i];
        acc[3 + i] = (-force[i] - axle.tire_stiffness * tire) / axle.unsprung_mass;
        outputs.extend([s[i], tire, axle.tire_stiffness * tire]);
    }
    let rates = qd.iter().copied().chain(acc).collect();
    (rates, outputs)
}

#[test]
fn the_full_car_follows_a_brute_force_newton_euler_rollout() {
    let car = full_car(15_000.0, 8_000.0);
    let model = car.model().unwrap();
    assert_eq!(
        (model.a.len(), model.b[0].len(), model.f[0].len()),
        (14, 4, 4)
    );
    assert_eq!(model.outputs.len(), 3 + 4 * 3);
    // amplitude ε: the linear model is right to O(ε) relative
    let eps = 1e-5;
    let steps = 1_500;
    let (dt, n) = (2e-4, steps);
    let u: Vec<Vec<f64>> = (0..n)
        .map(|k| (0..4).map(|i| 2e3 * eps * noise(10 + i, n)[k]).collect())
        .collect();
    let w: Vec<Vec<f64>> = (0..n)
        .map(|k| (0..4).map(|i| 0.05 * eps * noise(20 + i, n)[k]).collect())
        .collect();
    let mut x0 = vec![0.0; 14];
    for (i, v) in noise(30, 14).into_iter().enumerate() {
        x0[i] = eps * v;
    }
    let linear = simulate(&model, &x0, &u, &w, dt);
    let brute = rk4(&x0, &u, &w, dt, |x, u, w| newton_euler(&car, x, u, w).0);
    let scale = linear.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    assert!(scale > 0.0);
    let mut worst = 0.0f64;
    for (k, (l, b)) in linear.iter().zip(&brute).enumerate().step_by(50) {
        for (i, (p, q)) in l.iter().zip(b).enumerate() {
            let err = (p - q).abs() / scale;
            worst = worst.max(err);
            assert!(err <= 1e-3, "step {k}, state {i}: {p:e} vs {q:e}");
        }
        // the outputs at the sample: y = C x + D u + E w
        let kk = k.min(n - 1);
        let y = {
            let (cx, du, ew) = (
                mat_vec(&model.c, l),
                mat_vec(&model.d, &u[kk]),
                mat_vec(&model.e, &w[kk]),
            );
            (0..cx.len())
                .map(|i| cx[i] + du[i] + ew[i])
                .collect::<Vec<f64>>()
        };
        let (_, want) = newton_euler(&car, l, &u[kk], &w[kk]);
        for (i, (p, q)) in y.iter().zip(&want).enumerate() {
            let tol = 1e-6 * q.abs().max(p.abs()) + 1e-12;
            assert!(
                (p - q).abs() <= tol.max(1e-5 * eps),
                "step {k}, output {i} ({}): {p:e} vs {q:e}",
                model.outputs[i].name
            );
        }
    }
    // the rollout is not trivially zero: the check has something to compare
    assert!(worst > 0.0);
}

#[test]
fn impossible_parameters_are_refused_at_their_key() {
    let car = full_car(0.0, 0.0);
    let cases: [(&str, FullCar); 8] = [
        (
            "cg_to_front",
            FullCar {
                cg_to_front: -0.2,
                ..car
            },
        ),
        (
            "cg_to_rear",
            FullCar {
                cg_to_rear: 0.0,
                ..car
            },
        ),
        (
            "pitch_inertia",
            FullCar {
                pitch_inertia: 0.0,
                ..car
            },
        ),
        (
            "roll_inertia",
            FullCar {
                roll_inertia: f64::NAN,
                ..car
            },
        ),
        (
            "front_track",
            FullCar {
                front_track: -1.0,
                ..car
            },
        ),
        (
            "front.spring",
            FullCar {
                front: axle(0.0, 1.0, 40.0, 2e5),
                ..car
            },
        ),
        (
            "rear.tire_stiffness",
            FullCar {
                rear: axle(1e4, 1.0, 40.0, f64::INFINITY),
                ..car
            },
        ),
        (
            "rear.anti_roll",
            FullCar {
                rear_anti_roll: -5.0,
                ..car
            },
        ),
    ];
    for (key, bad) in cases {
        let e = bad.model().unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.to_string().starts_with(&format!("`{key}`")), "{e}");
    }
    // zero damping and no anti-roll bar are fine
    assert!(
        FullCar {
            front: axle(3e4, 0.0, 40.0, 2e5),
            ..car
        }
        .model()
        .is_ok()
    );
    let half = HalfCar {
        sprung_mass: 600.0,
        pitch_inertia: 700.0,
        cg_to_front: 1.0,
        cg_to_rear: -0.1,
        front: car.front,
        rear: car.rear,
    };
    assert_eq!(half.model().unwrap_err().key, "cg_to_rear");
}

#[test]
fn every_signal_is_named_with_its_unit() {
    let model = full_car(1e4, 0.0).model().unwrap();
    let names: Vec<&str> = model.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names[..7],
        [
            "heave",
            "pitch",
            "roll",
            "wheel_front_left",
            "wheel_front_right",
            "wheel_rear_left",
            "wheel_rear_right"
        ]
    );
    assert_eq!(model.inputs[3].name, "force_rear_right");
    assert_eq!(model.disturbances[0].name, "road_front_left");
    assert_eq!(model.outputs[1].unit, "rad/s²");
    assert_eq!(model.outputs[5].name, "tire_load_front_left");
    assert!(model.outputs.iter().all(|s| !s.unit.is_empty()));
}
