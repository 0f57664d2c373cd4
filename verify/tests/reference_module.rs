//! References (`[mpc.cost] reference`, synth/MATH.md "References") in the emitted modules,
//! probed through a process that serves them (`tracking/mod.rs`): specs this test writes —
//! the mass–spring of `spec/examples/state_space.toml` following its stroke (its `lqr`, `mpc`
//! and `tsfo_mpc`), the same with a reference preview (`reference_preview = true`) and with a
//! disturbance preview (`preview = "look_ahead"`), and the two-mass pair of `pair/mod.rs`
//! following both strokes with rate bounds, in `f64` and `f32`.
//!
//! Over random states, previous inputs and references (within and beyond what the inputs can
//! hold, NaN, infinite, absurdly large): the first move must equal clarabel's solution of the
//! QP the IR states (`f = f_const + Fx x + Fu u_prev + Fr r`, at the weights the module
//! reports) whenever the module solved it, or a move of no higher cost (a flat optimum); the
//! LQR must answer `clamp(U r − K (x − X r))`; `reachable` must be `|U r| ≤ U_MAX` for every
//! input (at every step of a preview) computed from the IR; a reference that is not finite
//! must give `InvalidInput`. On the prediction model, every controller must hold a constant
//! reference without offset (to 1e-9 where no bound acts), one no bounded input holds must be
//! flagged and fall short, and with the preview the MPC must move before a step of the
//! reference it sees coming.

#[allow(dead_code)] // the one-mass specs are `inputs_module`'s
mod pair;
mod tracking;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use synth::ir::{Ir, MpcIr, Weighting};
use synth::linalg::from_ir;
use verify_reference::solve::{Outcome, solve};

const STATE_SPACE: &str = include_str!("../../spec/examples/state_space.toml");

/// The mass–spring following its stroke, with a fixed-weight `tsfo_mpc` beside its `mpc`
/// (`extra`: more `[mpc.cost]` keys).
fn spring(name: &str, extra: &str) -> String {
    let text = STATE_SPACE
        .replace("name = \"mass_spring\"", &format!("name = \"{name}\""))
        .replace(
            "qdu = 1e-3\n",
            &format!("qdu = 1e-3\nreference = [\"stroke\"]\n{extra}"),
        )
        .replace(
            "[controllers.mpc]\n",
            "[controllers.mpc]\n[controllers.tsfo_mpc]\nalpha1 = 0.9\nalpha2 = 0.8\nfuzzy = false\n",
        )
        .replace("c_api = true", "c_api = false");
    assert!(text.contains("reference = [\"stroke\"]") && text.contains("tsfo_mpc"));
    text
}

/// The pair following `s2` and `s1` (in that order), with rate bounds, its `tsfo_mpc`
/// scheduled by the T–S layer.
fn pair_spec(name: &str, precision: &str) -> String {
    let text = pair::pair(name, precision)
        .replace(
            "input_max = [50, 80]",
            "input_max = [50, 80]\ninput_rate_max = [4000.0, 3200.0]",
        )
        .replace(
            "[mpc.constraints]",
            "reference = [\"s2\", \"s1\"]\n\n[mpc.constraints]",
        );
    assert!(text.contains("input_rate_max") && text.contains("reference ="));
    text
}

/// The references of `ir`: `(NR, samples, U, U_MAX)`.
fn reference_of(ir: &Ir) -> (usize, usize, DMatrix<f64>, Vec<f64>) {
    let m = &ir.mpc[0];
    let r = m.reference.as_ref().expect("a referenced design");
    (r.nr(), r.samples(m.np), from_ir(&r.u), m.input_max.clone())
}

/// Whether the steady state of every sample of `reference` is within the input bounds.
fn reachable(ir: &Ir, reference: &[f64]) -> bool {
    let (nr, _, u, u_max) = reference_of(ir);
    reference.chunks(nr).all(|r| {
        let ss = &u * DVector::from_column_slice(r);
        ss.iter().zip(&u_max).all(|(v, max)| v.abs() <= *max)
    })
}

/// The length of `ir`'s disturbance preview (0 without one).
fn preview_len(ir: &Ir) -> usize {
    let m = &ir.mpc[0];
    if m.preview { m.fw_basis[0].cols } else { 0 }
}

/// `(H, f, A, b)` of `m`'s QP at `x`, previous input `p` (clamped to its bound), reference
/// `r`, preview `w` (empty without one) and weights `q`, from the IR.
fn qp(
    m: &MpcIr,
    x: &[f64],
    p: &[f64],
    r: &[f64],
    w: &[f64],
    q: &[f64],
) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>) {
    let x = DVector::from_column_slice(x);
    let p = DVector::from_column_slice(p);
    let r = DVector::from_column_slice(r);
    let w = if m.preview {
        DVector::from_column_slice(w)
    } else {
        DVector::zeros(m.fw_basis[0].cols)
    };
    let reference = m.reference.as_ref().unwrap();
    let (h, f) = match &m.weighting {
        Weighting::Fixed(cost) => (
            from_ir(&cost.h),
            from_ir(&m.f_const).column(0)
                + from_ir(&cost.fx) * &x
                + from_ir(&cost.fu) * &p
                + from_ir(&cost.fw) * &w
                + from_ir(cost.fr.as_ref().unwrap()) * &r,
        ),
        Weighting::Scheduled { .. } => {
            let mut h = from_ir(&m.h_const);
            let mut f: DVector<f64> = from_ir(&m.f_const).column(0).into_owned();
            for (k, qk) in q.iter().enumerate() {
                h += from_ir(&m.h_basis[k]) * *qk;
                f += (from_ir(&m.fx_basis[k]) * &x
                    + from_ir(&m.fu_basis[k]) * &p
                    + from_ir(&m.fw_basis[k]) * &w
                    + from_ir(&reference.fr_basis[k]) * &r)
                    * *qk;
            }
            (h, f)
        }
    };
    let c = &m.constraints;
    let b = from_ir(&c.b_const).column(0)
        + from_ir(&c.bx) * &x
        + from_ir(&c.bu) * &p
        + from_ir(&c.bw) * &w;
    (h, f, from_ir(&c.a), b)
}

/// `clamp(u, ±max)`, NaN as 0.
fn clamp(u: f64, max: f64) -> f64 {
    if u.is_nan() { 0.0 } else { u.clamp(-max, max) }
}

#[derive(Default, Debug)]
struct Counts {
    steps: usize,
    compared: usize,
    flat: usize,
    unreachable: usize,
    invalid: usize,
}

/// Checks one answer of controller `kind` of `ir` to `(x, u_prev, reference)` (`tol`: the
/// first move's agreement with clarabel, relative to the bound).
#[allow(clippy::too_many_arguments)]
fn check(
    ir: &Ir,
    kind: &str,
    x: &[f64],
    u_prev: &[f64],
    reference: &[f64],
    preview: &[f64],
    r: &tracking::Reply,
    tol: f64,
    counts: &mut Counts,
) {
    let what = format!(
        "{} {kind} at x = {x:?}, u_prev = {u_prev:?}, r = {reference:?}: {r:?}",
        ir.name
    );
    counts.steps += 1;
    let (nr, samples, _, u_max) = reference_of(ir);
    let nu = u_max.len();
    // the LQR takes the first sample (its reference is `NR` numbers)
    let reference = if kind == "lqr" {
        &reference[..nr]
    } else {
        &reference[..samples]
    };
    for (i, u) in r.u.iter().enumerate() {
        assert!(u.abs() <= u_max[i], "input {i} beyond its bound: {what}");
    }
    let finite = reference.iter().chain(x).all(|v| v.is_finite());
    if !finite {
        assert_eq!(r.status, "InvalidInput", "{what}");
        assert!(!r.reachable, "{what}");
        counts.invalid += 1;
        return;
    }
    assert_eq!(r.reachable, reachable(ir, reference), "{what}");
    counts.unreachable += usize::from(!r.reachable);
    let p: Vec<f64> = (0..nu).map(|i| clamp(u_prev[i], u_max[i])).collect();
    let rate = ir.mpc[0].rate_max.clone();
    if kind == "lqr" {
        let lqr = ir.lqr.as_ref().unwrap();
        let target = lqr.reference.as_ref().unwrap();
        let rv = DVector::from_column_slice(reference);
        let e = DVector::from_column_slice(x) - from_ir(&target.x) * &rv;
        let u = from_ir(&target.u) * &rv - from_ir(&lqr.k) * e;
        if u.iter().any(|v| !v.is_finite()) {
            assert_eq!(r.status, "InvalidInput", "{what}");
            return;
        }
        for i in 0..nu {
            let (lo, hi) = match &rate {
                Some(d) => ((p[i] - d[i]).max(-u_max[i]), (p[i] + d[i]).min(u_max[i])),
                None => (-u_max[i], u_max[i]),
            };
            let expected = u[i].clamp(lo, hi);
            assert!(
                (r.u[i] - expected).abs() <= tol * u_max[i],
                "lqr {i}: {expected} expected: {what}"
            );
        }
        assert_eq!(r.status, "Optimal", "{what}");
        return;
    }
    let m = ir.mpc.iter().find(|m| m.module_name() == kind).unwrap();
    let moderate = x.iter().chain(reference).all(|v| v.abs() < 1e3);
    match r.status.as_str() {
        "Optimal" | "SoftConstraintsActive" => {}
        // data so large that `f` overflows, or that the solver's rounding breaks down
        "Infeasible" | "IterationLimit" | "InvalidInput" if !moderate => return,
        other => panic!("status {other}: {what}"),
    }
    if !moderate {
        return;
    }
    let (h, f, a, b) = qp(m, x, &p, reference, preview, &r.weights);
    let z = match solve(&h, &f, &a, &b) {
        Outcome::Solved { z, .. } => z,
        other => panic!("clarabel: {other:?}: {what}"),
    };
    let first: Vec<f64> = (0..nu).map(|i| z[i] * m.input_scale[i]).collect();
    let same = (0..nu).all(|i| (r.u[i] - first[i]).abs() <= tol * u_max[i]);
    if !same {
        // a flat optimum: the module's whole answer feasible, its cost no higher
        let mut zm = DVector::zeros(m.n_var);
        for v in 0..m.n_moves {
            zm[v] = r.moves[v] / m.input_scale[v % nu];
        }
        for (c, s) in r.slack.iter().enumerate() {
            zm[m.n_moves + c] = *s;
        }
        let cost = |z: &DVector<f64>| 0.5 * z.dot(&(&h * z)) + f.dot(z);
        let (ours, theirs) = (cost(&zm), cost(&z));
        let violation = (&a * &zm - &b).iter().fold(0.0f64, |v, e| v.max(*e));
        assert!(
            violation <= 10.0 * tol && ours <= theirs + tol * theirs.abs().max(1.0),
            "first move differs from clarabel's {first:?} (cost {ours} vs {theirs}, \
             violation {violation:e}): {what}"
        );
        counts.flat += 1;
    }
    counts.compared += 1;
}

/// Random probes of controller `module/kind` of `ir`, then the caller's garbage.
fn probe(
    server: &mut tracking::Server,
    ir: &Ir,
    module: &str,
    kind: &str,
    f32: bool,
    seed: u64,
) -> Counts {
    let id = format!("{module}/{kind}");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = Counts::default();
    let tol = if f32 { 2e-3 } else { 1e-6 };
    let (nr, samples, u_ss, u_max) = reference_of(ir);
    let nx = ir.model.a.rows;
    let nu = u_max.len();
    // the numbers as the module sees them (an `f32` module rounds them first)
    let seen = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .map(|a| if f32 { f64::from(*a as f32) } else { *a })
            .collect()
    };
    // a reference the inputs can hold up to `reach` times over (0.5: always within)
    let references = |rng: &mut ChaCha8Rng, reach: f64| -> Vec<f64> {
        let scale: f64 = (0..nu)
            .map(|i| {
                let row: f64 = (0..nr).map(|k| u_ss[(i, k)].abs()).sum();
                u_max[i] / row.max(1e-300)
            })
            .fold(f64::INFINITY, f64::min);
        let base: Vec<f64> = (0..nr)
            .map(|_| reach * scale * rng.random_range(-1.0..1.0))
            .collect();
        // a preview's samples wander around the first
        (0..samples)
            .map(|j| base[j % nr] * (1.0 + 0.3 * rng.random_range(-1.0..1.0)))
            .collect()
    };
    for i in 0..200 {
        let x: Vec<f64> = (0..nx)
            .map(|j| {
                let scale = if j % 2 == 0 { 0.02 } else { 0.2 };
                scale * rng.random_range(-1.0..1.0)
            })
            .collect();
        let u_prev: Vec<f64> = (0..nu)
            .map(|r| u_max[r] * rng.random_range(-1.0..1.0))
            .collect();
        let reach = if i % 4 == 0 { 2.0 } else { 0.8 };
        let reference = references(&mut rng, reach);
        let preview: Vec<f64> = (0..preview_len(ir))
            .map(|_| 0.1 * rng.random_range(-1.0..1.0))
            .collect();
        let (x, u_prev, reference) = (seen(&x), seen(&u_prev), seen(&reference));
        let preview = seen(&preview);
        let reply = server.step(&id, &x, &u_prev, &reference, &preview);
        check(
            ir,
            kind,
            &x,
            &u_prev,
            &reference,
            &preview,
            &reply,
            tol,
            &mut counts,
        );
    }
    // references that are not finite, and absurd ones (beyond `INPUT_LIMIT`): defined,
    // flagged, within every bound
    let x = vec![0.0; nx];
    let u_prev = vec![0.0; nu];
    let preview = vec![0.0; preview_len(ir)];
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e30] {
        let mut reference = references(&mut rng, 0.5);
        reference[samples - 1] = bad;
        reference[0] = bad;
        let reference = seen(&reference);
        let reply = server.step(&id, &x, &u_prev, &reference, &preview);
        check(
            ir,
            kind,
            &x,
            &u_prev,
            &reference,
            &preview,
            &reply,
            tol,
            &mut counts,
        );
    }
    // too short a reference: no input
    assert!(
        server
            .try_step(&id, &x, &u_prev, &vec![0.0; nr - 1], &preview)
            .is_none(),
        "{id}"
    );
    counts
}

/// Runs controller `module/kind` of `ir` on its prediction model from rest, the reference
/// `reference(k)` at step `k` (the samples `k … k+Np−1` with a preview); returns the last
/// state, input and every input.
fn closed_loop(
    server: &mut tracking::Server,
    ir: &Ir,
    id: &str,
    steps: usize,
    reference: impl Fn(usize) -> Vec<f64>,
) -> (DVector<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let (nr, samples, _, u_max) = reference_of(ir);
    let (a, b) = (from_ir(&ir.model.a), from_ir(&ir.model.b));
    let mut x = DVector::zeros(a.nrows());
    let mut u = vec![0.0; u_max.len()];
    let mut inputs = Vec::new();
    server.reset(id);
    for k in 0..steps {
        let r: Vec<f64> = (0..samples / nr).flat_map(|j| reference(k + j)).collect();
        let reply = server.step(id, x.as_slice(), &u, &r, &vec![0.0; preview_len(ir)]);
        assert!(
            matches!(reply.status.as_str(), "Optimal" | "SoftConstraintsActive"),
            "{id} at {k}: {reply:?}"
        );
        u = reply.u;
        x = &a * &x + &b * DVector::from_column_slice(&u);
        inputs.push(u.clone());
    }
    (x, u, inputs)
}

/// The plant outputs `C x + D u` of `ir`'s model.
fn outputs(ir: &Ir, x: &DVector<f64>, u: &[f64]) -> DVector<f64> {
    from_ir(&ir.model.c) * x + from_ir(&ir.model.d) * DVector::from_column_slice(u)
}

#[test]
fn emitted_references_are_the_ir_s_qp_and_track_without_offset() {
    let specs = [
        ("ref_spring", spring("ref_spring", ""), false),
        (
            "ref_spring_preview",
            spring("ref_spring_preview", "reference_preview = true\n"),
            false,
        ),
        (
            "ref_spring_road",
            spring("ref_spring_road", "").replace(
                "control_horizon = 4\n",
                "control_horizon = 4\npreview = \"look_ahead\"\n",
            ),
            false,
        ),
        ("ref_pair", pair_spec("ref_pair", "f64"), false),
        ("ref_pair_f32", pair_spec("ref_pair_f32", "f32"), true),
    ];
    let kinds = vec!["lqr", "mpc", "tsfo_mpc"];
    let built: Vec<(String, String, Ir, bool)> = specs
        .iter()
        .map(|(name, text, f32)| {
            let (code, ir) = tracking::module(text, name);
            (name.to_string(), code, ir, *f32)
        })
        .collect();
    let modules: Vec<(String, String, Vec<&str>)> = built
        .iter()
        .map(|(name, code, _, _)| (name.clone(), code.clone(), kinds.clone()))
        .collect();
    let binary = tracking::build("reference_module", &modules);
    let mut server = tracking::Server::start(&binary);
    for (seed, (name, _, ir, f32)) in built.iter().enumerate() {
        for kind in &kinds {
            let counts = probe(&mut server, ir, name, kind, *f32, seed as u64);
            eprintln!("{name}/{kind}: {counts:?}");
            assert!(counts.unreachable >= 10, "{name}/{kind}: {counts:?}");
            assert!(counts.invalid >= 3, "{name}/{kind}: {counts:?}");
            if *kind != "lqr" {
                assert!(
                    counts.compared >= 150 && counts.flat * 20 <= counts.compared,
                    "{name}/{kind}: {counts:?}"
                );
            }
        }
    }
    // a constant reference the inputs hold and no bound touches, on the model: no offset
    for (name, _, ir, f32) in &built {
        let (nr, _, u_ss, _) = reference_of(ir);
        let target: Vec<f64> = [0.01, -0.008][..nr].to_vec();
        let referenced: Vec<usize> = {
            let m = &ir.mpc[0];
            let r = m.reference.as_ref().unwrap();
            r.signals
                .iter()
                .map(|s| {
                    ir.model
                        .outputs
                        .iter()
                        .position(|o| o.name == s.name)
                        .unwrap()
                })
                .collect()
        };
        let steady = &u_ss * DVector::from_column_slice(&target);
        let tol = if *f32 { 1e-5 } else { 1e-9 };
        for kind in &kinds {
            let id = format!("{name}/{kind}");
            let (x, u, _) = closed_loop(&mut server, ir, &id, 4000, |_| target.clone());
            let y = outputs(ir, &x, &u);
            for (k, &o) in referenced.iter().enumerate() {
                assert!(
                    (y[o] - target[k]).abs() <= tol * target[k].abs(),
                    "{id}: output {o} = {} vs {}",
                    y[o],
                    target[k]
                );
            }
            for (i, ui) in u.iter().enumerate() {
                assert!(
                    (ui - steady[i]).abs() <= 1e3 * tol * steady[i].abs().max(1.0),
                    "{id}: u[{i}] = {ui} vs ū = {}",
                    steady[i]
                );
            }
        }
    }
    // a set-point no bounded input holds (the spring holds 0.07 m with 70 N, beyond 50 N):
    // flagged at every step, the input within its bound, the stroke short of the set-point
    let spring_ir = &built[0].2;
    for kind in &kinds {
        let id = format!("ref_spring/{kind}");
        let (x, u, _) = closed_loop(&mut server, spring_ir, &id, 2000, |_| vec![0.07]);
        let reply = server.step(&id, x.as_slice(), &u, &[0.07], &[]);
        assert!(
            !reply.reachable && reply.u[0].abs() <= 50.0,
            "{id}: {reply:?}"
        );
        assert!(x[0] < 0.06, "{id}: stroke {}", x[0]);
    }
    // the preview sees a step of the reference coming: its MPC moves before the step, the
    // MPC without it does not
    let step = |k: usize| vec![if k >= 100 { 0.01 } else { 0.0 }];
    let (_, _, with) = closed_loop(
        &mut server,
        &built[1].2,
        "ref_spring_preview/mpc",
        101,
        step,
    );
    let (_, _, without) = closed_loop(&mut server, &built[0].2, "ref_spring/mpc", 101, step);
    assert!(
        with[95][0].abs() > 1e-3 && without[95][0] == 0.0,
        "before the step: {} with the preview, {} without",
        with[95][0],
        without[95][0]
    );
    assert!(
        built[2].2.mpc[0].preview && built[2].2.mpc[0].reference.is_some(),
        "ref_spring_road previews its disturbance and follows a reference"
    );
}
