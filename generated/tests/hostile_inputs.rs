//! The fuzz harness's checks, on every shipped controller: many seeded random and hostile
//! inputs (ordinary states, huge finite ones up to the float type's largest, tiny and
//! subnormal ones, mixed signs, NaN and infinities, and for a T–S fuzzy controller hostile
//! weights too), one controller warm-started through each sequence. Whatever the input:
//! no panic, `|u| ≤ U_MAX` (and `u` is the first move); a solved status (`Optimal`,
//! `SoftConstraintsActive`) has every move and slack finite and every slack ≥ 0, and agrees
//! with the slacks (`SLACK_TOL`); `InvalidInput` (which NaN or an infinity in what the
//! controller reads always gives) answers `u = 0`; every status other than `InvalidInput`
//! returns finite moves and slacks ≥ 0.

use std::any::type_name;

use generated::{mass_spring, vehicle, vehicle_f32, vehicle_tuned, vehicle_zoh, vehicle_zoh_f32};
use synth_runtime::{Controller, Decision, Kind, Real, Scheduled, Status};

/// A small deterministic generator (xorshift64; the crate has no dependencies).
struct Rng(u64);

impl Rng {
    fn bits(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        (self.bits() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[−1, 1)`.
    fn signed(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    fn below(&mut self, n: u64) -> u64 {
        self.bits() % n
    }

    fn sign(&mut self) -> f64 {
        if self.bits() & 1 == 0 { 1.0 } else { -1.0 }
    }
}

/// One number of an input, of a random class; `normal` the scale of an ordinary state.
fn number(rng: &mut Rng, class: u64, normal: f64) -> f64 {
    let s = rng.sign();
    match class {
        // ordinary: a few decades around the state's scale
        0..=3 => normal * 10f64.powf(2.0 * rng.signed()) * rng.signed(),
        // large to huge, log-uniform up to f64's largest
        4 => s * 10f64.powf(3.0 + 305.0 * rng.unit()),
        5 => {
            s * [f64::MAX, f64::MAX / 2.0, 1e308, 1e307, 1e304, 1e303, 1e300][rng.below(7) as usize]
        }
        6 => s * [f32::MAX as f64, 3e38, 1e38, 1e36, 1e34, 4e33, 1e33][rng.below(7) as usize],
        // tiny and subnormal
        7 => {
            s * [
                5e-324,
                1e-310,
                f64::MIN_POSITIVE,
                1e-300,
                1e-45,
                1e-40,
                1e-30,
            ][rng.below(7) as usize]
        }
        8 => [0.0, -0.0][rng.below(2) as usize],
        // not finite
        9 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3) as usize],
        _ => unreachable!(),
    }
}

/// A vector of `n` numbers: ordinary (half the time), one class throughout, or each entry
/// of its own class.
fn numbers(rng: &mut Rng, n: usize, normal: f64) -> Vec<f64> {
    match rng.below(4) {
        0 | 1 => (0..n).map(|_| number(rng, 0, normal)).collect(),
        2 => {
            let class = rng.below(10);
            (0..n).map(|_| number(rng, class, normal)).collect()
        }
        _ => (0..n)
            .map(|_| {
                let class = rng.below(10);
                number(rng, class, normal)
            })
            .collect(),
    }
}

/// `generated::vehicle::mpc::Controller` → `vehicle::mpc`.
fn label<C>() -> &'static str {
    let name = type_name::<C>();
    let name = name.strip_prefix("generated::").unwrap_or(name);
    name.strip_suffix("::Controller").unwrap_or(name)
}

/// What the checks counted over one controller's steps.
#[derive(Default, Debug)]
struct Tally {
    steps: usize,
    solved: usize,
    invalid: usize,
    flagged: usize,
}

/// The checks of one answer. `read_finite`: every number the controller reads is finite
/// (the state; for an MPC also `u(k−1)`, the preview and the caller's weights).
fn check<T: Real>(
    label: &str,
    step: usize,
    out: &impl Decision<T>,
    u_max: T,
    read_finite: bool,
    slack_tol: f64,
    tally: &mut Tally,
) {
    let at = || format!("{label}, step {step}");
    let u = out.u();
    assert_eq!(u.len(), 1, "{}", at());
    let u = u[0];
    assert!(
        u.to_f64().abs() <= u_max.to_f64(),
        "{}: |u| = {u:?} above U_MAX",
        at()
    );
    if let Some(first) = out.moves().first() {
        assert_eq!(
            u.to_f64().to_bits(),
            first.to_f64().to_bits(),
            "{}: u is not the first move",
            at()
        );
    }
    tally.steps += 1;
    match out.status() {
        Status::InvalidInput => {
            assert_eq!(u.to_f64(), 0.0, "{}: InvalidInput with u = {u:?}", at());
            tally.invalid += 1;
            return;
        }
        status @ (Status::Optimal | Status::SoftConstraintsActive) => {
            assert!(
                read_finite,
                "{}: {status:?} on an input that is not finite",
                at()
            );
            tally.solved += 1;
            if !out.slack().is_empty() {
                let softened = out.slack().iter().any(|s| s.to_f64() > slack_tol);
                assert_eq!(
                    status == Status::SoftConstraintsActive,
                    softened,
                    "{}: {status:?} with slacks {:?}",
                    at(),
                    out.slack()
                );
            }
        }
        Status::Infeasible | Status::IterationLimit => {
            assert!(
                read_finite,
                "{}: {:?} on an input that is not finite",
                at(),
                out.status()
            );
            tally.flagged += 1;
        }
    }
    for m in out.moves() {
        assert!(
            m.is_finite() && m.to_f64().abs() <= u_max.to_f64(),
            "{}: {:?} with the move {m:?} (moves {:?})",
            at(),
            out.status(),
            out.moves()
        );
    }
    for s in out.slack() {
        assert!(
            s.is_finite() && s.to_f64() >= 0.0,
            "{}: {:?} with the slack {s:?} (slacks {:?})",
            at(),
            out.status(),
            out.slack()
        );
    }
}

/// The input from numbers, in the controller's float type (a number past its range becomes
/// an infinity of that type, which is what the controller then sees).
fn input<C: Controller>(x: &[f64], u_prev: f64, preview: &[f64]) -> C::Input {
    let conv = |v: &[f64]| v.iter().map(|&x| C::Real::from_f64(x)).collect::<Vec<_>>();
    C::input(&conv(x), &conv(&[u_prev]), &conv(preview)).expect("an input of the module's sizes")
}

fn all_finite<T: Real>(v: &[f64]) -> bool {
    v.iter().all(|&x| T::from_f64(x).is_finite())
}

/// Steps per controller (a third of them for the hostile weights).
const STEPS: usize = 20_000;

/// A controller driven through [`STEPS`] hostile inputs; `normal`: the scale of an ordinary
/// state, `u_max` its `U_MAX`, `slack_tol` its `SLACK_TOL` (0 without a QP).
fn drive<C: Controller + Default>(normal: f64, u_max: C::Real, slack_tol: f64, seed: u64) -> Tally {
    let label = label::<C>();
    let mut rng = Rng(seed);
    let mut c = C::default();
    let mut tally = Tally::default();
    let mut u_prev = 0.0;
    for step in 0..STEPS {
        if rng.below(50) == 0 {
            c.reset();
        }
        let x = numbers(&mut rng, C::NX, normal);
        let preview = numbers(&mut rng, C::N_PREVIEW, 0.1);
        // mostly the last answer, as in closed loop; sometimes anything
        let u_prev_now = if rng.below(3) == 0 {
            numbers(&mut rng, 1, u_max.to_f64())[0]
        } else {
            u_prev
        };
        let read_finite = all_finite::<C::Real>(&x)
            && (C::KIND == Kind::Lqr
                || (all_finite::<C::Real>(&[u_prev_now]) && all_finite::<C::Real>(&preview)));
        let out = c.step(&input::<C>(&x, u_prev_now, &preview));
        check(label, step, &out, u_max, read_finite, slack_tol, &mut tally);
        u_prev = out.u()[0].to_f64();
    }
    tally
}

/// A T–S fuzzy controller at hostile weights of the caller's: scaled, negative, zero, tiny,
/// huge, NaN and infinite, around its own schedule.
fn drive_weights<C: Scheduled + Default>(
    normal: f64,
    u_max: C::Real,
    slack_tol: f64,
    seed: u64,
    from: impl Fn(&[C::Real]) -> C::Weights,
) -> Tally {
    let label = label::<C>();
    let mut rng = Rng(seed);
    let mut c = C::default();
    let mut tally = Tally::default();
    for step in 0..STEPS / 3 {
        let x: Vec<f64> = (0..C::NX).map(|_| number(&mut rng, 0, normal)).collect();
        let preview: Vec<f64> = (0..C::N_PREVIEW)
            .map(|_| number(&mut rng, 0, 0.1))
            .collect();
        let inp = input::<C>(&x, 0.0, &preview);
        let scheduled: Vec<f64> = C::schedule(&inp)
            .as_ref()
            .iter()
            .map(|w| w.to_f64())
            .collect();
        let w: Vec<f64> = scheduled
            .iter()
            .map(|&w| match rng.below(8) {
                0..=2 => w,
                3 => w * 10f64.powf(6.0 * rng.signed()),
                4 => -w,
                5 => number(&mut rng, 7, 1.0).abs(),
                _ => {
                    let class = rng.below(10);
                    number(&mut rng, class, w)
                }
            })
            .collect();
        let weights = from(&w.iter().map(|&x| C::Real::from_f64(x)).collect::<Vec<_>>());
        let out = c.step_with_weights(&inp, &weights);
        check(
            label,
            step,
            &out,
            u_max,
            all_finite::<C::Real>(&w),
            slack_tol,
            &mut tally,
        );
    }
    tally
}

fn array<T: Copy, const N: usize>(v: &[T]) -> [T; N] {
    v.try_into().expect("one weight per name")
}

/// Every controller of one module: its LQR, its MPC and (when it has one) its T–S fuzzy MPC;
/// `normal` the scale of an ordinary state.
macro_rules! module {
    ($m:ident, $normal:expr, $seed:expr, $tallies:ident) => {{
        use $m as m;
        $tallies.push((
            label::<m::lqr::Controller>().to_string(),
            drive::<m::lqr::Controller>($normal, m::lqr::U_MAX, 0.0, $seed),
        ));
        $tallies.push((
            label::<m::mpc::Controller>().to_string(),
            drive::<m::mpc::Controller>(
                $normal,
                m::mpc::U_MAX,
                m::mpc::SLACK_TOL.to_f64(),
                $seed + 1,
            ),
        ));
    }};
    ($m:ident, $normal:expr, $seed:expr, $tallies:ident, tsfo) => {{
        module!($m, $normal, $seed, $tallies);
        use $m::tsfo_mpc as t;
        $tallies.push((
            label::<t::Controller>().to_string(),
            drive::<t::Controller>($normal, t::U_MAX, t::SLACK_TOL.to_f64(), $seed + 2),
        ));
        $tallies.push((
            format!("{} (weights)", label::<t::Controller>()),
            drive_weights::<t::Controller>(
                $normal,
                t::U_MAX,
                t::SLACK_TOL.to_f64(),
                $seed + 3,
                array,
            ),
        ));
    }};
}

#[test]
fn every_controller_answers_hostile_inputs_within_its_promises() {
    let mut tallies = Vec::new();
    module!(vehicle, 0.05, 1, tallies, tsfo);
    module!(vehicle_f32, 0.05, 11, tallies, tsfo);
    module!(vehicle_tuned, 0.05, 21, tallies, tsfo);
    module!(vehicle_zoh, 0.05, 31, tallies, tsfo);
    module!(vehicle_zoh_f32, 0.05, 41, tallies, tsfo);
    module!(mass_spring, 0.02, 51, tallies);
    for (label, t) in &tallies {
        println!("{label}: {t:?}");
        // Every sequence reaches each kind of answer.
        assert!(t.solved > t.steps / 10, "{label}: few solved steps, {t:?}");
        assert!(t.invalid > 0, "{label}: no InvalidInput, {t:?}");
    }
    // The MPCs' huge finite inputs reach the flagged fallback.
    for (label, t) in &tallies {
        assert!(
            !label.ends_with("mpc") || t.flagged > 0,
            "{label}: never flagged, {t:?}"
        );
    }
}

#[test]
fn huge_finite_states_of_the_issue_saturate_and_are_flagged() {
    // Finite QP data (the first within INPUT_LIMIT, 3.5e303; the second past it, checked),
    // yet the solver's products overflow: the full QP's "optimum" (u = 0, slack inf or NaN:
    // SoftConstraintsActive and Optimal before) is refused, the input-bounds optimum
    // returned.
    use mass_spring::mpc;
    const { assert!(1e303 <= mpc::INPUT_LIMIT) };
    for (x, u) in [([1e303, 0.0], mpc::U_MAX), ([0.0, 1e304], -mpc::U_MAX)] {
        let data = mpc::qp_data(&mpc::Input { x, u_prev: 0.0 });
        assert!(synth_runtime::qp::data_finite(&data.f, &data.b));
        let out = mpc::Controller::new().step(&mpc::Input { x, u_prev: 0.0 });
        assert_eq!(out.status, Status::Infeasible, "x = {x:?}: {out:?}");
        assert_eq!(out.u, u, "x = {x:?}: {out:?}");
        assert_eq!(out.slack, [0.0; mpc::N_SLACK], "x = {x:?}: {out:?}");
    }
}
