//! Every MPC controller's `INPUT_LIMIT` held to the QP data its own module computes. `step`
//! skips the NaN/infinity check of `f` and `b` for an input within the limit, so the limit
//! must keep them finite. The data is affine in the input (and, T–S fuzzy MPC, linear in the
//! weights), so probing `qp_data` at unit inputs gives each entry's constant and coefficients,
//! whatever the module computes them from. The limit this gives — each entry's bound
//! `|c| + Σ|coefficients|·L` kept `HEADROOM` below the float type's largest value — must be at
//! least the emitted one (sound) and, where the module sums tables (not the free response's
//! recursion, whose bound runs on magnitudes), equal to it (as large as it can be). At the
//! limit, with the signs of the tightest entry, the data is finite and `step` is not
//! passive; past the headroom the data overflows and `step` (which checks there) is.

use codegen_fixtures::fixture_plain;
use generated::vehicle_zoh_f32;
use generated::{mass_spring, vehicle, vehicle_f32, vehicle_tuned, vehicle_zoh};
use synth_runtime::QpData;

/// `lower::input_limit::HEADROOM` (this crate depends on nothing).
const HEADROOM: f64 = 1024.0;

/// A float type of the generated modules.
trait Float: Copy {
    const MAX: f64;
    fn to_f64(self) -> f64;
    fn of(x: f64) -> Self;
}

impl Float for f64 {
    const MAX: f64 = f64::MAX;
    fn to_f64(self) -> f64 {
        self
    }
    fn of(x: f64) -> Self {
        x
    }
}

impl Float for f32 {
    const MAX: f64 = f32::MAX as f64;
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn of(x: f64) -> Self {
        x as f32
    }
}

/// `(|constant|, coefficients)` of each entry of `data` (the concatenated `f` and `b` at an
/// input vector of `n` numbers), from its values at zero and at `PROBE` times each unit input
/// (large enough that the constant's rounding does not blur the coefficient).
fn probe(n: usize, data: impl Fn(&[f64]) -> Vec<f64>) -> Vec<(f64, Vec<f64>)> {
    const PROBE: f64 = 1048576.0;
    let zero = data(&vec![0.0; n]);
    let mut coefficients = vec![Vec::with_capacity(n); zero.len()];
    for k in 0..n {
        let mut v = vec![0.0; n];
        v[k] = PROBE;
        for (c, (a, z)) in coefficients.iter_mut().zip(data(&v).iter().zip(&zero)) {
            c.push((a - z) / PROBE);
        }
    }
    zero.iter().map(|z| z.abs()).zip(coefficients).collect()
}

/// The limit of entries `(constant, gain)`, and the index of the tightest entry.
fn limit(entries: &[(f64, f64)], max: f64) -> (f64, usize) {
    let room = max / HEADROOM;
    let mut best = (max, 0);
    for (i, &(c, g)) in entries.iter().enumerate() {
        assert!(c <= room, "entry {i}: constant {c:e} past the room");
        if g > 0.0 && (room - c) / g < best.0 {
            best = ((room - c) / g, i);
        }
    }
    best
}

fn gains(probed: &[(f64, Vec<f64>)]) -> Vec<(f64, f64)> {
    probed
        .iter()
        .map(|(c, k)| (*c, k.iter().map(|x| x.abs()).sum()))
        .collect()
}

/// The input vector `L · sign(coefficients of the tightest entry)` (zero coefficients +).
fn aligned(coefficients: &[f64], l: f64) -> Vec<f64> {
    coefficients
        .iter()
        .map(|&c| if c < 0.0 { -l } else { l })
        .collect()
}

/// What the test found of one controller, for the assertions and the failure messages.
struct Found {
    label: &'static str,
    emitted: f64,
    probed: f64,
    tight: bool,
    tol: f64,
}

impl Found {
    fn check(&self) {
        let Found {
            label,
            emitted,
            probed,
            tight,
            tol,
        } = *self;
        assert!(emitted > 0.0, "{label}: INPUT_LIMIT is 0");
        assert!(
            emitted <= probed * (1.0 + tol),
            "{label}: INPUT_LIMIT {emitted:e} above the probed bound {probed:e}"
        );
        if tight {
            assert!(
                emitted >= probed * (1.0 - tol),
                "{label}: INPUT_LIMIT {emitted:e} below the probed bound {probed:e}"
            );
        }
    }
}

/// One module: `(x, u(k−1)[, W])` packed as one vector, its fixed and scheduled controllers.
macro_rules! input_of {
    ($m:ident, $t:ty, preview) => {
        |v: &[f64]| $m::Input {
            x: core::array::from_fn(|k| <$t>::of(v[k])),
            u_prev: <$t>::of(v[$m::NX]),
            preview: core::array::from_fn(|k| <$t>::of(v[$m::NX + 1 + k])),
        }
    };
    ($m:ident, $t:ty, none) => {
        |v: &[f64]| $m::Input {
            x: core::array::from_fn(|k| <$t>::of(v[k])),
            u_prev: <$t>::of(v[$m::NX]),
        }
    };
}

fn n_input(nx: usize, np: usize, preview: bool) -> usize {
    nx + 1 + if preview { np } else { 0 }
}

fn flat<T: Float, const NV: usize, const NC: usize>(f: &[T; NV], b: &[T; NC]) -> Vec<f64> {
    f.iter().chain(b).map(|v| v.to_f64()).collect()
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

macro_rules! fixed {
    ($file:ident, $t:ty, $preview:ident) => {{
        use $file::mpc as m;
        let by_table = $file::shared::FREE_RESPONSE_BY_TABLE;
        let input = input_of!(m, $t, $preview);
        let n = n_input(m::NX, m::NP, stringify!($preview) == "preview");
        let data = |v: &[f64]| {
            let QpData { f, b, .. } = m::qp_data(&input(v));
            flat(&f, &b)
        };
        let probed = probe(n, data);
        let (l, tightest) = limit(&gains(&probed), <$t as Float>::MAX);
        let emitted = m::INPUT_LIMIT.to_f64();
        let found = Found {
            label: concat!(stringify!($file), "::mpc"),
            emitted,
            probed: l,
            tight: by_table,
            tol: if <$t as Float>::MAX == f64::MAX {
                1e-9
            } else {
                1e-5
            },
        };
        found.check();
        let at = aligned(&probed[tightest].1, emitted);
        assert!(finite(&data(&at)), "{}: data at the limit", found.label);
        let out = m::Controller::new().step(&input(&at));
        assert_ne!(out.status, $file::Status::InvalidInput, "{}", found.label);
        // Past the limit `step` checks: passive exactly when its data is not finite, which it
        // is not past the headroom, where the limit is tight.
        for scale in [2.0, HEADROOM * 1.2, HEADROOM * HEADROOM] {
            let past: Vec<f64> = at.iter().map(|v| v * scale).collect();
            let out = m::Controller::new().step(&input(&past));
            let overflows = !finite(&data(&past));
            assert_eq!(
                out.status == $file::Status::InvalidInput,
                overflows,
                "{} at {scale}×",
                found.label
            );
            if by_table && scale > HEADROOM {
                assert!(overflows, "{}: data {scale} × past the limit", found.label);
            }
        }
        found
    }};
}

macro_rules! scheduled {
    ($file:ident, $t:ty, $preview:ident, fuzzy: $fuzzy:tt) => {{
        use $file::tsfo_mpc as m;
        let by_table = $file::shared::FREE_RESPONSE_BY_TABLE;
        let input = input_of!(m, $t, $preview);
        let n = n_input(m::NX, m::NP, stringify!($preview) == "preview");
        // The largest weights `schedule` gives: the nominal ones, and for a scheduled weight
        // |gain| times the largest entry of its table.
        let q: [f64; m::N_WEIGHTS] = scheduled!(@weights m, $fuzzy);
        let data = |v: &[f64], w: &[f64; m::N_WEIGHTS]| {
            let w: [$t; m::N_WEIGHTS] = core::array::from_fn(|k| <$t>::of(w[k]));
            let QpData { f, b, .. } = m::qp_data(&input(v), &w);
            flat(&f, &b)
        };
        // b at no weight, then f weight by weight: Σ_k q_k |coefficients at weight e_k|.
        let mut probed = probe(n, |v| data(v, &[0.0; m::N_WEIGHTS]));
        for k in 0..m::N_WEIGHTS {
            let mut unit = [0.0; m::N_WEIGHTS];
            unit[k] = 1.0;
            // f at weight e_k minus f at no weight: that weight's gradient `g_k` alone
            let by_weight = probe(n, |v| {
                let mut d = data(v, &unit);
                for (x, y) in d.iter_mut().zip(data(v, &[0.0; m::N_WEIGHTS])) {
                    *x -= y;
                }
                d
            });
            for ((c, co), (ck, cok)) in probed.iter_mut().zip(by_weight) {
                *c += q[k] * ck;
                for (a, b) in co.iter_mut().zip(cok) {
                    // magnitudes add: the signs of different weights need not agree
                    *a = a.abs() + q[k] * b.abs();
                }
            }
        }
        let (l, _) = limit(&gains(&probed), <$t as Float>::MAX);
        let emitted = m::INPUT_LIMIT.to_f64();
        let found = Found {
            label: concat!(stringify!($file), "::tsfo_mpc"),
            emitted,
            probed: l,
            tight: by_table,
            tol: if <$t as Float>::MAX == f64::MAX { 1e-9 } else { 1e-5 },
        };
        found.check();
        // At the limit, every sign pattern of the tightest entry's inputs and the largest
        // weights give finite data; `step` (its own weights, within those) is not passive.
        let at: Vec<f64> = vec![emitted; n];
        for w_sign in [1.0, -1.0] {
            let w: [f64; m::N_WEIGHTS] = core::array::from_fn(|k| w_sign * q[k]);
            assert!(finite(&data(&at, &w)), "{}: data at the limit", found.label);
        }
        let out = m::Controller::new().step(&input(&at));
        assert_ne!(out.status, $file::Status::InvalidInput, "{}", found.label);
        // Past the limit `step` checks: passive exactly when its data is not finite.
        for scale in [2.0, HEADROOM * 1.2, HEADROOM * HEADROOM] {
            let past: Vec<f64> = at.iter().map(|v| v * scale).collect();
            let out = m::Controller::new().step(&input(&past));
            let w: [f64; m::N_WEIGHTS] = core::array::from_fn(|k| out.weights[k].to_f64());
            assert_eq!(
                out.status == $file::Status::InvalidInput,
                !finite(&data(&past, &w)),
                "{} at {scale} × the limit",
                found.label
            );
        }
        found
    }};
    (@weights $m:ident, yes) => {{
        let mut q: [f64; $m::N_WEIGHTS] =
            core::array::from_fn(|k| $m::NOMINAL_WEIGHTS[k].to_f64().abs());
        for t in 0..$m::N_TABLES {
            let largest = $m::TABLES[t]
                .iter()
                .flatten()
                .fold(0.0f64, |s, p| s.max(p.to_f64().abs()));
            let k = $m::TABLE_WEIGHTS[t];
            q[k] = q[k].max($m::TABLE_GAINS[t].to_f64().abs() * largest);
        }
        q
    }};
    (@weights $m:ident, no) => {
        core::array::from_fn(|k| $m::NOMINAL_WEIGHTS[k].to_f64().abs())
    };
}

#[test]
fn every_input_limit_is_sound_and_as_large_as_its_tables_allow() {
    let found = [
        fixed!(vehicle, f64, none),
        scheduled!(vehicle, f64, none, fuzzy: yes),
        fixed!(vehicle_f32, f32, none),
        scheduled!(vehicle_f32, f32, none, fuzzy: yes),
        fixed!(vehicle_zoh, f64, preview),
        scheduled!(vehicle_zoh, f64, preview, fuzzy: yes),
        fixed!(vehicle_zoh_f32, f32, preview),
        scheduled!(vehicle_zoh_f32, f32, preview, fuzzy: yes),
        fixed!(vehicle_tuned, f64, preview),
        scheduled!(vehicle_tuned, f64, preview, fuzzy: yes),
        fixed!(mass_spring, f64, none),
        scheduled!(fixture_plain, f64, preview, fuzzy: no),
    ];
    // The free response by its recursion (vehicle_tuned) is bounded on magnitudes: below the
    // tables' bound, but not by orders of magnitude for these well-damped models.
    for f in &found {
        assert!(
            f.emitted >= 1e-6 * f.probed,
            "{}: {:e} vs {:e}",
            f.label,
            f.emitted,
            f.probed
        );
    }
    assert!(
        found.iter().any(|f| !f.tight),
        "a module whose bounds move by the recursion"
    );
}
