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

use std::any::type_name;

use codegen_fixtures::fixture_plain;
use generated::vehicle_zoh_f32;
use generated::{dc_motor_servo, mass_spring, vehicle, vehicle_f32, vehicle_tuned, vehicle_zoh};
use synth_runtime::{Controller, Decision, QpData, Real, Scheduled, Status};

/// `lower::input_limit::HEADROOM` (this crate depends on nothing).
const HEADROOM: f64 = 1024.0;

/// The largest finite value of a float type of the generated modules, as `f64`.
trait Largest: Real {
    const MAX: f64;
}

impl Largest for f64 {
    const MAX: f64 = f64::MAX;
}

impl Largest for f32 {
    const MAX: f64 = f32::MAX as f64;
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

/// The numbers of a controller's input: the state, `u(k−1)`, the reference and the preview (if
/// it takes them).
fn n_input<C: Controller>() -> usize {
    C::NX + 1 + C::N_REFERENCE + C::N_PREVIEW
}

/// The input `(x, u(k−1)[, r][, W])` packed as one vector of [`n_input`] numbers.
fn input<C: Controller>(v: &[f64]) -> C::Input {
    let v: Vec<C::Real> = v.iter().map(|&x| C::Real::from_f64(x)).collect();
    let (x, rest) = v.split_at(C::NX);
    let (u_prev, rest) = rest.split_at(1);
    let (reference, preview) = rest.split_at(C::N_REFERENCE);
    C::tracking_input(x, u_prev, reference, preview).expect("an input of the module's sizes")
}

/// `f` and `b` as one vector.
fn flat<T: Real, const NV: usize, const NC: usize>(data: QpData<T, NV, NC>) -> Vec<f64> {
    data.f.iter().chain(&data.b).map(|v| v.to_f64()).collect()
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `generated::vehicle::mpc::Controller` → `vehicle::mpc`.
fn label<C>() -> &'static str {
    let name = type_name::<C>();
    let name = name.strip_prefix("generated::").unwrap_or(name);
    name.strip_suffix("::Controller").unwrap_or(name)
}

fn tol<T: Largest>() -> f64 {
    if T::MAX == f64::MAX { 1e-9 } else { 1e-5 }
}

/// A fixed-weight controller `C`: its module's `FREE_RESPONSE_BY_TABLE`, its `INPUT_LIMIT`
/// and its `qp_data`.
fn fixed<C, const NV: usize, const NC: usize>(
    by_table: bool,
    input_limit: C::Real,
    qp_data: fn(&C::Input) -> QpData<C::Real, NV, NC>,
) -> Found
where
    C: Controller + Default,
    C::Real: Largest,
{
    let n = n_input::<C>();
    let data = |v: &[f64]| flat(qp_data(&input::<C>(v)));
    let probed = probe(n, data);
    let (l, tightest) = limit(&gains(&probed), C::Real::MAX);
    let emitted = input_limit.to_f64();
    let found = Found {
        label: label::<C>(),
        emitted,
        probed: l,
        tight: by_table,
        tol: tol::<C::Real>(),
    };
    found.check();
    let at = aligned(&probed[tightest].1, emitted);
    assert!(finite(&data(&at)), "{}: data at the limit", found.label);
    let out = C::default().step(&input::<C>(&at));
    assert_ne!(out.status(), Status::InvalidInput, "{}", found.label);
    // Past the limit `step` checks: passive exactly when its data is not finite, which it
    // is not past the headroom, where the limit is tight.
    for scale in [2.0, HEADROOM * 1.2, HEADROOM * HEADROOM] {
        let past: Vec<f64> = at.iter().map(|v| v * scale).collect();
        let out = C::default().step(&input::<C>(&past));
        let overflows = !finite(&data(&past));
        assert_eq!(
            out.status() == Status::InvalidInput,
            overflows,
            "{} at {scale}×",
            found.label
        );
        if by_table && scale > HEADROOM {
            assert!(overflows, "{}: data {scale} × past the limit", found.label);
        }
    }
    found
}

/// The largest weights a T–S fuzzy `schedule` gives: the nominal ones, and for a weight a
/// table schedules, |gain| times the largest entry of its table (its module's
/// `NOMINAL_WEIGHTS`, `TABLES`, `TABLE_WEIGHTS`, `TABLE_GAINS`).
fn largest_weights<T: Real, const NW: usize, const NT: usize, const R: usize, const S: usize>(
    nominal: &[T; NW],
    tables: &[[[T; S]; R]; NT],
    table_weights: &[usize; NT],
    table_gains: &[T; NT],
) -> [f64; NW] {
    let mut q = nominal.map(|w| w.to_f64().abs());
    for t in 0..NT {
        let largest = tables[t]
            .as_flattened()
            .iter()
            .fold(0.0f64, |s, p| s.max(p.to_f64().abs()));
        let k = table_weights[t];
        q[k] = q[k].max(table_gains[t].to_f64().abs() * largest);
    }
    q
}

/// A scheduled controller's `qp_data`: the QP at the caller's weights.
type ScheduledQp<C, const NW: usize, const NV: usize, const NC: usize> =
    fn(
        &<C as Controller>::Input,
        &[<C as Controller>::Real; NW],
    ) -> QpData<<C as Controller>::Real, NV, NC>;

/// A scheduled controller `C`: its module's `FREE_RESPONSE_BY_TABLE`, its `INPUT_LIMIT`, its
/// `qp_data`, and the largest weights its `schedule` gives (`q`).
fn scheduled<C, const NV: usize, const NC: usize, const NW: usize>(
    by_table: bool,
    input_limit: C::Real,
    qp_data: ScheduledQp<C, NW, NV, NC>,
    q: [f64; NW],
) -> Found
where
    C: Scheduled + Default,
    C::Real: Largest,
{
    let n = n_input::<C>();
    let data = |v: &[f64], w: &[f64; NW]| {
        let w = w.map(C::Real::from_f64);
        flat(qp_data(&input::<C>(v), &w))
    };
    // b at no weight, then f weight by weight: Σ_k q_k |coefficients at weight e_k|.
    let mut probed = probe(n, |v| data(v, &[0.0; NW]));
    for k in 0..NW {
        let mut unit = [0.0; NW];
        unit[k] = 1.0;
        // f at weight e_k minus f at no weight: that weight's gradient `g_k` alone
        let by_weight = probe(n, |v| {
            let mut d = data(v, &unit);
            for (x, y) in d.iter_mut().zip(data(v, &[0.0; NW])) {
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
    let (l, _) = limit(&gains(&probed), C::Real::MAX);
    let emitted = input_limit.to_f64();
    let found = Found {
        label: label::<C>(),
        emitted,
        probed: l,
        tight: by_table,
        tol: tol::<C::Real>(),
    };
    found.check();
    // At the limit, every sign pattern of the tightest entry's inputs and the largest
    // weights give finite data; `step` (its own weights, within those) is not passive.
    let at: Vec<f64> = vec![emitted; n];
    for w_sign in [1.0, -1.0] {
        let w: [f64; NW] = q.map(|q| w_sign * q);
        assert!(finite(&data(&at, &w)), "{}: data at the limit", found.label);
    }
    let out = C::default().step(&input::<C>(&at));
    assert_ne!(out.status(), Status::InvalidInput, "{}", found.label);
    // Past the limit `step` checks: passive exactly when its data is not finite.
    for scale in [2.0, HEADROOM * 1.2, HEADROOM * HEADROOM] {
        let past: Vec<f64> = at.iter().map(|v| v * scale).collect();
        let out = C::default().step(&input::<C>(&past));
        let w: [f64; NW] = core::array::from_fn(|k| out.weights()[k].to_f64());
        assert_eq!(
            out.status() == Status::InvalidInput,
            !finite(&data(&past, &w)),
            "{} at {scale} × the limit",
            found.label
        );
    }
    found
}

#[test]
fn every_input_limit_is_sound_and_as_large_as_its_tables_allow() {
    let found = [
        fixed::<vehicle::mpc::Controller, _, _>(
            vehicle::shared::FREE_RESPONSE_BY_TABLE,
            vehicle::mpc::INPUT_LIMIT,
            vehicle::mpc::qp_data,
        ),
        {
            use vehicle::tsfo_mpc as m;
            let q = largest_weights(
                &m::NOMINAL_WEIGHTS,
                &m::TABLES,
                &m::TABLE_WEIGHTS,
                &m::TABLE_GAINS,
            );
            scheduled::<m::Controller, _, _, _>(
                vehicle::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
        fixed::<vehicle_f32::mpc::Controller, _, _>(
            vehicle_f32::shared::FREE_RESPONSE_BY_TABLE,
            vehicle_f32::mpc::INPUT_LIMIT,
            vehicle_f32::mpc::qp_data,
        ),
        {
            use vehicle_f32::tsfo_mpc as m;
            let q = largest_weights(
                &m::NOMINAL_WEIGHTS,
                &m::TABLES,
                &m::TABLE_WEIGHTS,
                &m::TABLE_GAINS,
            );
            scheduled::<m::Controller, _, _, _>(
                vehicle_f32::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
        fixed::<vehicle_zoh::mpc::Controller, _, _>(
            vehicle_zoh::shared::FREE_RESPONSE_BY_TABLE,
            vehicle_zoh::mpc::INPUT_LIMIT,
            vehicle_zoh::mpc::qp_data,
        ),
        {
            use vehicle_zoh::tsfo_mpc as m;
            let q = largest_weights(
                &m::NOMINAL_WEIGHTS,
                &m::TABLES,
                &m::TABLE_WEIGHTS,
                &m::TABLE_GAINS,
            );
            scheduled::<m::Controller, _, _, _>(
                vehicle_zoh::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
        fixed::<vehicle_zoh_f32::mpc::Controller, _, _>(
            vehicle_zoh_f32::shared::FREE_RESPONSE_BY_TABLE,
            vehicle_zoh_f32::mpc::INPUT_LIMIT,
            vehicle_zoh_f32::mpc::qp_data,
        ),
        {
            use vehicle_zoh_f32::tsfo_mpc as m;
            let q = largest_weights(
                &m::NOMINAL_WEIGHTS,
                &m::TABLES,
                &m::TABLE_WEIGHTS,
                &m::TABLE_GAINS,
            );
            scheduled::<m::Controller, _, _, _>(
                vehicle_zoh_f32::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
        fixed::<vehicle_tuned::mpc::Controller, _, _>(
            vehicle_tuned::shared::FREE_RESPONSE_BY_TABLE,
            vehicle_tuned::mpc::INPUT_LIMIT,
            vehicle_tuned::mpc::qp_data,
        ),
        {
            use vehicle_tuned::tsfo_mpc as m;
            let q = largest_weights(
                &m::NOMINAL_WEIGHTS,
                &m::TABLES,
                &m::TABLE_WEIGHTS,
                &m::TABLE_GAINS,
            );
            scheduled::<m::Controller, _, _, _>(
                vehicle_tuned::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
        fixed::<mass_spring::mpc::Controller, _, _>(
            mass_spring::shared::FREE_RESPONSE_BY_TABLE,
            mass_spring::mpc::INPUT_LIMIT,
            mass_spring::mpc::qp_data,
        ),
        // a reference in the input: its gradient terms in the proof
        fixed::<dc_motor_servo::mpc::Controller, _, _>(
            dc_motor_servo::shared::FREE_RESPONSE_BY_TABLE,
            dc_motor_servo::mpc::INPUT_LIMIT,
            dc_motor_servo::mpc::qp_data,
        ),
        {
            use fixture_plain::tsfo_mpc as m;
            let q = m::NOMINAL_WEIGHTS.map(f64::abs);
            scheduled::<m::Controller, _, _, _>(
                fixture_plain::shared::FREE_RESPONSE_BY_TABLE,
                m::INPUT_LIMIT,
                m::qp_data,
                q,
            )
        },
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
