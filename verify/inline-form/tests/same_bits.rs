//! The inline form of every shipped controller gives the crate form's answers bit for bit
//! (moves, slacks, weights, status, iterations) over a warm-started run of inputs from calm
//! to saturating, with NaN and huge values among them — each form stepped through its own
//! `runtime::Controller` trait.

use synth_runtime::Decision as _;

/// A deterministic stream of numbers in [−1, 1) (64-bit LCG).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The `k`-th input of the run: entries of magnitude 1e-3 … 1e3 (scaled by `u_max` for the
/// previous inputs, one per plant input), every `97·rarity`-th entry NaN and every
/// `89·rarity`-th 1e300 (`rarity` 1 for the quarter cars; more for an input of many numbers,
/// the cars' previews, so that most steps still solve a QP).
fn numbers(rng: &mut Lcg, k: usize, n: usize, rarity: usize) -> Vec<f64> {
    let scale = [1e-3, 1e-2, 0.1, 1.0, 1e3][k % 5];
    (0..n)
        .map(|i| {
            let j = k * 7 + i;
            if j.is_multiple_of(97 * rarity) {
                f64::NAN
            } else if j.is_multiple_of(89 * rarity) {
                1e300
            } else {
                scale * rng.next()
            }
        })
        .collect()
}

macro_rules! compare {
    ($spec:ident, $controller:ident) => {{
        use generated::$spec::$controller as crate_form;
        use inline_form::$spec::runtime::Decision as _;
        use inline_form::$spec::$controller as inline;
        let label = concat!(stringify!($spec), "::", stringify!($controller));
        let mut a = crate_form::Controller::new();
        let mut b = inline::Controller::new();
        let nx = <crate_form::Controller as synth_runtime::Controller>::NX;
        let np = <crate_form::Controller as synth_runtime::Controller>::N_PREVIEW;
        assert_eq!(
            nx,
            <inline::Controller as inline_form::$spec::runtime::Controller>::NX
        );
        // the plant's inputs: the one length of `u_prev` the module's `input` takes
        let nu = (1..=16)
            .find(|&n| {
                <crate_form::Controller as synth_runtime::Controller>::input(
                    &vec![synth_runtime::Real::from_f64(0.0); nx],
                    &vec![synth_runtime::Real::from_f64(0.0); n],
                    &vec![synth_runtime::Real::from_f64(0.0); np],
                )
                .is_some()
            })
            .expect(label);
        let rarity = ((nx + nu + np) / 16).max(1);
        let mut rng = Lcg(17);
        let mut solved = 0;
        for k in 0..600 {
            let x = numbers(&mut rng, k, nx, rarity);
            let u: Vec<f64> = numbers(&mut rng, k + 1, nu, rarity)
                .iter()
                .map(|v| v * 1e3)
                .collect();
            let w = numbers(&mut rng, k + 2, np, rarity);
            let conv_a = |v: &[f64]| {
                v.iter()
                    .map(|&x| synth_runtime::Real::from_f64(x))
                    .collect::<Vec<_>>()
            };
            let conv_b = |v: &[f64]| {
                v.iter()
                    .map(|&x| inline_form::$spec::runtime::Real::from_f64(x))
                    .collect::<Vec<_>>()
            };
            let ia = <crate_form::Controller as synth_runtime::Controller>::input(
                &conv_a(&x),
                &conv_a(&u),
                &conv_a(&w),
            )
            .expect(label);
            let ib = <inline::Controller as inline_form::$spec::runtime::Controller>::input(
                &conv_b(&x),
                &conv_b(&u),
                &conv_b(&w),
            )
            .expect(label);
            let oa = synth_runtime::Controller::step(&mut a, &ia);
            let ob = inline_form::$spec::runtime::Controller::step(&mut b, &ib);
            let bits_a = |v: &[_]| {
                v.iter()
                    .map(|x: &_| synth_runtime::Real::to_f64(*x).to_bits())
                    .collect::<Vec<u64>>()
            };
            let bits_b = |v: &[_]| {
                v.iter()
                    .map(|x: &_| inline_form::$spec::runtime::Real::to_f64(*x).to_bits())
                    .collect::<Vec<u64>>()
            };
            assert_eq!(bits_a(oa.u()), bits_b(ob.u()), "{label} step {k}: u");
            assert_eq!(
                bits_a(oa.moves()),
                bits_b(ob.moves()),
                "{label} step {k}: moves"
            );
            assert_eq!(
                bits_a(oa.slack()),
                bits_b(ob.slack()),
                "{label} step {k}: slack"
            );
            assert_eq!(
                bits_a(oa.weights()),
                bits_b(ob.weights()),
                "{label} step {k}: weights"
            );
            assert_eq!(
                format!("{:?}", oa.status()),
                format!("{:?}", ob.status()),
                "{label} step {k}"
            );
            assert_eq!(
                oa.iterations(),
                ob.iterations(),
                "{label} step {k}: iterations"
            );
            solved += usize::from(oa.status() != synth_runtime::Status::InvalidInput);
        }
        assert!(
            solved > 300,
            "{label}: only {solved} of 600 steps had valid input"
        );
        synth_runtime::Controller::reset(&mut a);
        inline_form::$spec::runtime::Controller::reset(&mut b);
    }};
}

#[test]
fn the_inline_form_gives_the_crate_forms_bits_on_every_shipped_controller() {
    include!(concat!(env!("OUT_DIR"), "/compare.rs"));
}
