//! Hand-built IRs for the emitter's own tests (codegen cannot depend on synth): plausible
//! shapes and values, random positive semidefinite Hessian bases, the constraint layout of
//! synth/MATH.md. They also cover the branch combinations the shipped specs do not: an MPC
//! module without a fuzzy layer, a spec without LQR, a spec without MPC.

#![allow(dead_code)]

use codegen::ir::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a fixture contains.
#[derive(Clone, Copy)]
pub struct Shape {
    pub nx: usize,
    pub np: usize,
    pub n_moves: usize,
    /// Soft output constraint groups (each has a slack); the others are hard.
    pub soft: usize,
    pub hard: usize,
    pub preview: bool,
    pub lqr: bool,
    pub mpc: bool,
    pub tsfo: bool,
    pub fuzzy: bool,
}

pub fn matrix(name: &str, rows: usize, cols: usize, data: Vec<f64>) -> Matrix {
    assert_eq!(data.len(), rows * cols);
    Matrix {
        name: name.to_string(),
        doc: format!("{name} ({rows} × {cols})."),
        rows,
        cols,
        data,
    }
}

fn random(rng: &mut ChaCha8Rng, rows: usize, cols: usize, scale: f64) -> Vec<f64> {
    (0..rows * cols)
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect()
}

/// `GᵀG` on the move block of an `n_var × n_var` matrix (slack rows and columns zero).
fn psd_on_moves(rng: &mut ChaCha8Rng, n_moves: usize, n_var: usize, scale: f64) -> Vec<f64> {
    let g = random(rng, n_moves, n_moves, 1.0);
    let mut h = vec![0.0; n_var * n_var];
    for i in 0..n_moves {
        for j in 0..n_moves {
            h[i * n_var + j] = scale
                * (0..n_moves)
                    .map(|k| g[k * n_moves + i] * g[k * n_moves + j])
                    .sum::<f64>();
        }
    }
    h
}

/// Rows `rows` of the row-major `a` (`cols` wide) divided by their largest absolute entry,
/// and the reciprocals (0 for a zero row): what synth puts in `A_HAT`, `ROW_SCALE`.
fn normalized(a: &[f64], cols: usize, rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let mut a_hat = Vec::new();
    let mut scale = Vec::new();
    for &i in rows {
        let row = &a[i * cols..(i + 1) * cols];
        let nrm = row.iter().fold(0.0f64, |n, e| n.max(e.abs()));
        if nrm > 0.0 {
            a_hat.extend(row.iter().map(|e| e / nrm));
            scale.push(1.0 / nrm);
        } else {
            a_hat.extend(row.iter().map(|_| 0.0));
            scale.push(0.0);
        }
    }
    (a_hat, scale)
}

/// `start + Σ q_k bases[k]`, entry by entry in weight order (what synth does for `mpc`).
pub fn combine(start: &Matrix, q: &[f64], bases: &[Matrix]) -> Matrix {
    let mut sum = start.clone();
    for (basis, &qk) in bases.iter().zip(q) {
        for (o, v) in sum.data.iter_mut().zip(&basis.data) {
            *o += qk * v;
        }
    }
    sum
}

/// `(L, D⁻¹)` of `H = L D Lᵀ`, from the Cholesky factor `H = C Cᵀ` (a different algorithm
/// from the one synth uses): `L = C diag(C)⁻¹`, `D = diag(C)²`.
pub fn ldl(h: &Matrix) -> Ldl {
    let n = h.rows;
    let mut c = vec![0.0; n * n];
    for j in 0..n {
        let mut s = h.get(j, j);
        for k in 0..j {
            s -= c[j * n + k] * c[j * n + k];
        }
        let cjj = s.sqrt();
        c[j * n + j] = cjj;
        for i in j + 1..n {
            let mut s = h.get(i, j);
            for k in 0..j {
                s -= c[i * n + k] * c[j * n + k];
            }
            c[i * n + j] = s / cjj;
        }
    }
    let l = (0..n * n).map(|k| c[k] / c[(k % n) * n + k % n]).collect();
    let d_inv = (0..n)
        .map(|j| 1.0 / (c[j * n + j] * c[j * n + j]))
        .collect();
    Ldl {
        l: matrix("H_L", n, n, l),
        d_inv: matrix("H_D_INV", n, 1, d_inv),
    }
}

/// `(bx, bw)` rows of output `c` (`(g/M)·C_l` = `bounded`) at step `j` (1-based), upper
/// bound: `−bounded·Ã^j` and `−bounded·Σ_{i<j} Ã^{j−1−i} F̃ e_i` (the free response the
/// emitted `bounds` propagates).
fn free_rows(model: &DiscreteModel, bounded: &[f64], j: usize, np: usize) -> (Vec<f64>, Vec<f64>) {
    let nx = bounded.len();
    // r = bounded·Ã^k, for k = 0 … j, newest last.
    let mut powers = vec![bounded.to_vec()];
    for _ in 0..j {
        let prev = powers.last().cloned().unwrap_or_default();
        powers.push(
            (0..nx)
                .map(|q| (0..nx).map(|r| prev[r] * model.a.get(r, q)).sum())
                .collect(),
        );
    }
    let bx = powers[j].iter().map(|v| -v).collect();
    let mut bw = vec![0.0; np];
    for (i, w) in bw.iter_mut().enumerate().take(j) {
        let r = &powers[j - 1 - i];
        *w = -(0..nx).map(|q| r[q] * model.f.get(q, 0)).sum::<f64>();
    }
    (bx, bw)
}

fn mpc_ir(
    rng: &mut ChaCha8Rng,
    s: Shape,
    kind: ControllerKind,
    fuzzy: bool,
    model: &DiscreteModel,
) -> MpcIr {
    let name = kind.module_name();
    let n_slack = s.soft;
    let n_var = s.n_moves + n_slack;
    let groups = s.soft + s.hard;
    let n_con = 2 * s.n_moves + 2 * groups * s.np + n_slack;
    let weight_names: Vec<String> = ["q1", "q2", "qu", "qdu"]
        .iter()
        .map(|w| w.to_string())
        .collect();
    let nominal_weights = vec![50.0, 20.0, 0.01, 1.5];
    let nw = weight_names.len();
    let h_basis: Vec<Matrix> = (0..nw)
        .map(|k| {
            let mut h = psd_on_moves(rng, s.n_moves, n_var, 1e3);
            if weight_names[k] == "qu" {
                for i in 0..s.n_moves {
                    h[i * n_var + i] += 1e4;
                }
            }
            matrix(
                &format!("H_BASIS_{}", weight_names[k].to_uppercase()),
                n_var,
                n_var,
                h,
            )
        })
        .collect();
    let on_moves = |rng: &mut ChaCha8Rng, cols: usize, scale: f64| {
        let mut m = random(rng, n_var, cols, scale);
        for v in m[s.n_moves * cols..].iter_mut() {
            *v = 0.0;
        }
        m
    };
    let fx_basis: Vec<Matrix> = (0..nw)
        .map(|k| matrix(&format!("FX_{k}"), n_var, s.nx, on_moves(rng, s.nx, 100.0)))
        .collect();
    let fu_basis: Vec<Matrix> = (0..nw)
        .map(|k| matrix(&format!("FU_{k}"), n_var, 1, on_moves(rng, 1, 0.1)))
        .collect();
    let fw_basis: Vec<Matrix> = (0..nw)
        .map(|k| {
            let data = if s.preview {
                on_moves(rng, s.np, 10.0)
            } else {
                vec![0.0; n_var * s.np]
            };
            matrix(&format!("FW_{k}"), n_var, s.np, data)
        })
        .collect();
    let mut h_const = vec![0.0; n_var * n_var];
    let mut f_const = vec![0.0; n_var];
    for c in 0..n_slack {
        let i = s.n_moves + c;
        h_const[i * n_var + i] = 2.0 * 1e3;
        f_const[i] = 1e4;
    }
    // Constraint rows in MATH.md order: inputs, output groups, slacks.
    let mut a = Vec::new();
    let mut b_const = Vec::new();
    let mut bx = Vec::new();
    let mut bw = Vec::new();
    let mut bounded = Vec::new();
    let mut first_rows = Vec::new();
    let mut rows = Vec::new();
    for i in 0..s.n_moves {
        for (bound, sign) in [(Bound::Upper, 1.0), (Bound::Lower, -1.0)] {
            let mut r = vec![0.0; n_var];
            r[i] = sign;
            a.extend(r);
            b_const.push(1.0);
            bx.extend(vec![0.0; s.nx]);
            bw.extend(vec![0.0; s.np]);
            rows.push(ConstraintRow::Input {
                bound,
                step: i,
                input: 0,
            });
        }
    }
    for g in 0..groups {
        let slack = (g < s.soft).then_some(g);
        let out = random(rng, 1, s.nx, 20.0);
        bounded.extend(out.iter().copied());
        first_rows.push(rows.len());
        for j in 1..=s.np {
            let gain: Vec<f64> = (0..s.n_moves)
                .map(|i| {
                    if i < j {
                        rng.random_range(-0.5..0.5)
                    } else {
                        0.0
                    }
                })
                .collect();
            let (free_x, free_w) = free_rows(model, &out, j, s.np);
            for (bound, sign) in [(Bound::Upper, 1.0), (Bound::Lower, -1.0)] {
                let mut r: Vec<f64> = gain.iter().map(|v| sign * v).collect();
                r.resize(n_var, 0.0);
                if let Some(c) = slack {
                    r[s.n_moves + c] = -1.0;
                }
                a.extend(r);
                b_const.push(1.0);
                bx.extend(free_x.iter().map(|v| sign * v));
                bw.extend(
                    free_w
                        .iter()
                        .map(|v| if s.preview { sign * v } else { 0.0 }),
                );
                rows.push(ConstraintRow::Output {
                    signal: format!("out{g}"),
                    bound,
                    step: j,
                    slack,
                });
            }
        }
    }
    for c in 0..n_slack {
        let mut r = vec![0.0; n_var];
        r[s.n_moves + c] = -1.0;
        a.extend(r);
        b_const.push(0.0);
        bx.extend(vec![0.0; s.nx]);
        bw.extend(vec![0.0; s.np]);
        rows.push(ConstraintRow::Slack { slack: c });
    }
    let peaks = |lo: f64, hi: f64, n: usize| {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let fuzzy = fuzzy.then(|| FuzzyIr {
        rows: FuzzyInputIr {
            signal: "y0".into(),
            c: (0..s.nx).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect(),
            d: vec![0.0],
            peaks: peaks(-0.1, 0.1, 3),
            width: 0.1,
        },
        columns: FuzzyInputIr {
            signal: "y1".into(),
            c: random(rng, 1, s.nx, 1.0),
            d: vec![1e-3],
            peaks: peaks(-1.0, 1.0, 4),
            width: 2.0 / 3.0,
        },
        tables: vec![
            FuzzyTableIr {
                weight: 0,
                gain: 50.0,
                values: matrix(
                    "T0",
                    3,
                    4,
                    (0..12).map(|_| rng.random_range(0.0..1.0)).collect(),
                ),
            },
            FuzzyTableIr {
                weight: 3,
                gain: 1.5,
                values: matrix(
                    "T3",
                    3,
                    4,
                    (0..12).map(|_| rng.random_range(0.0..1.0)).collect(),
                ),
            },
        ],
    });
    let h_const = matrix("H_CONST", n_var, n_var, h_const);
    let weighting = match kind {
        ControllerKind::Mpc => Weighting::Fixed(Box::new({
            let h = combine(&h_const, &nominal_weights, &h_basis);
            let h_factor = Some(ldl(&h));
            FixedCost {
                h,
                h_factor,
                fx: combine(
                    &matrix("FX", n_var, s.nx, vec![0.0; n_var * s.nx]),
                    &nominal_weights,
                    &fx_basis,
                ),
                fu: combine(
                    &matrix("FU", n_var, 1, vec![0.0; n_var]),
                    &nominal_weights,
                    &fu_basis,
                ),
                fw: combine(
                    &matrix("FW", n_var, s.np, vec![0.0; n_var * s.np]),
                    &nominal_weights,
                    &fw_basis,
                ),
                fr: None,
            }
        })),
        ControllerKind::TsfoMpc => Weighting::Scheduled { fuzzy },
    };
    let all: Vec<usize> = (0..n_con).collect();
    let fallback_rows: Vec<usize> = (0..n_con).filter(|&i| rows[i].in_fallback()).collect();
    let (a_hat, row_scale) = normalized(&a, n_var, &all);
    let (fallback_a_hat, fallback_row_scale) = normalized(&a, n_var, &fallback_rows);
    let n_fallback = fallback_rows.len();
    MpcIr {
        kind,
        summary: format!("fixture controller `{name}`"),
        nx: s.nx,
        np: s.np,
        n_inputs: 1,
        n_moves: s.n_moves,
        n_slack,
        n_var,
        n_con,
        preview: s.preview,
        input_scale: vec![1000.0],
        input_max: vec![1000.0],
        rate_max: None,
        max_iterations: 40,
        weight_names,
        nominal_weights,
        h_const,
        h_basis,
        f_const: matrix("F_CONST", n_var, 1, f_const),
        fx_basis,
        fu_basis,
        fw_basis,
        reference: None,
        constraints: ConstraintMap {
            a: matrix("A", n_con, n_var, a),
            a_hat: matrix("A_HAT", n_con, n_var, a_hat),
            row_scale: matrix("ROW_SCALE", n_con, 1, row_scale),
            fallback_rows,
            fallback_a_hat: matrix("FALLBACK_A_HAT", n_fallback, n_var, fallback_a_hat),
            fallback_row_scale: matrix("FALLBACK_ROW_SCALE", n_fallback, 1, fallback_row_scale),
            b_const: matrix("B_CONST", n_con, 1, b_const),
            bx: matrix("BX", n_con, s.nx, bx),
            bw: matrix("BW", n_con, s.np, bw),
            bu: matrix("BU", n_con, 1, vec![0.0; n_con]),
            bounded_outputs: matrix("BOUND_C", groups, s.nx, bounded),
            bounded_feedthrough: matrix("BOUND_E", groups, 1, vec![0.0; groups]),
            bound_first_rows: first_rows,
            rows,
        },
        weighting,
    }
}

/// A complete IR named `name`, built here (this file is the "spec" its header names),
/// deterministic for a given seed.
pub fn ir(name: &str, seed: u64, s: Shape) -> Ir {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nx = s.nx;
    let a = {
        let mut m = random(&mut rng, nx, nx, 0.05);
        for i in 0..nx {
            m[i * nx + i] += 0.9;
        }
        m
    };
    let model = DiscreteModel {
        t: 0.01,
        discretization: Discretization::Euler,
        inputs: vec![Signal::new("u", Some("V"))],
        disturbances: vec![Signal::new("w", None)],
        states: (0..nx)
            .map(|i| Signal::new(&format!("x{i}"), None))
            .collect(),
        outputs: vec![Signal::new("y0", None), Signal::new("y1", None)],
        a: matrix("A", nx, nx, a),
        b: matrix("B", nx, 1, random(&mut rng, nx, 1, 0.01)),
        f: matrix("F", nx, 1, random(&mut rng, nx, 1, 0.01)),
        c: matrix("C", 2, nx, random(&mut rng, 2, nx, 1.0)),
        d: matrix("D", 2, 1, vec![0.0, 1e-3]),
        e: matrix("E", 2, 1, vec![0.0, 0.0]),
    };
    let lqr = s.lqr.then(|| LqrIr {
        k: matrix("K", 1, nx, random(&mut rng, 1, nx, 500.0)),
        p: matrix(
            "P",
            nx,
            nx,
            (0..nx * nx)
                .map(|i| if i % (nx + 1) == 0 { 1.0 } else { 0.0 })
                .collect(),
        ),
        u_max: vec![1000.0],
        rate_max: None,
        reference: None,
    });
    let mut mpc = Vec::new();
    if s.mpc {
        mpc.push(mpc_ir(&mut rng, s, ControllerKind::Mpc, false, &model));
    }
    if s.tsfo {
        let mut tsfo = mpc_ir(&mut rng, s, ControllerKind::TsfoMpc, s.fuzzy, &model);
        // The controllers of one file share one QP layout (synth builds both from `[mpc]`).
        if let Some(first) = mpc.first() {
            tsfo.constraints = first.constraints.clone();
        }
        mpc.push(tsfo);
    }
    Ir {
        name: name.to_string(),
        spec_path: "codegen/tests/common/mod.rs".to_string(),
        description: format!("Hand-built fixture `{name}` for the emitter's tests."),
        model,
        lqr,
        mpc,
        estimator: None,
        precision: Default::default(),
        runtime: Default::default(),
        c_api: false,
        wheelbase: None,
        diagnostics: vec![Diagnostic {
            severity: Severity::Warning,
            code: "fixture".into(),
            message: "values are random, not a design".into(),
            hint: None,
            key: None,
        }],
    }
}

/// The fixtures written to `generated/src/` so that their code is compiled and tested.
pub fn shipped() -> Vec<Ir> {
    let base = Shape {
        nx: 3,
        np: 4,
        n_moves: 2,
        soft: 0,
        hard: 1,
        preview: true,
        lqr: false,
        mpc: false,
        tsfo: true,
        fuzzy: false,
    };
    vec![
        // An MPC with hard constraints and preview, scheduled module without a fuzzy layer, no
        // LQR, and its first input bound's rows in the order lower, upper (so not read as
        // pairs: the dense `ROWS = A_HAT` path).
        lower_row_first(ir("fixture_plain", 11, base)),
        // LQR only: no QP solver module.
        ir(
            "fixture_lqr",
            12,
            Shape {
                lqr: true,
                tsfo: false,
                ..base
            },
        ),
    ]
}

/// `ir` with rows 0 and 1 (the upper and lower bound of the first move) swapped everywhere.
pub fn lower_row_first(mut ir: Ir) -> Ir {
    fn swap(m: &mut Matrix) {
        for j in 0..m.cols {
            m.data.swap(j, m.cols + j);
        }
    }
    for m in &mut ir.mpc {
        let c = &mut m.constraints;
        for t in [
            &mut c.a,
            &mut c.a_hat,
            &mut c.row_scale,
            &mut c.b_const,
            &mut c.bx,
            &mut c.bw,
            &mut c.fallback_a_hat,
            &mut c.fallback_row_scale,
        ] {
            swap(t);
        }
        c.rows.swap(0, 1);
        assert_eq!(&c.fallback_rows[..2], &[0, 1]);
    }
    ir
}

/// Everything at once (not written out; for determinism and error tests).
pub fn full() -> Ir {
    ir(
        "fixture_full",
        13,
        Shape {
            nx: 4,
            np: 5,
            n_moves: 3,
            soft: 1,
            hard: 1,
            preview: true,
            lqr: true,
            mpc: true,
            tsfo: true,
            fuzzy: true,
        },
    )
}
