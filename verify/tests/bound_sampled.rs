//! The as-simulated bounds (`verify::bound::SampledModel`: the road's noise held over its
//! noise step, the force chosen every T and held, without and with road preview) against
//! independent computations:
//!
//! - their variances against long runs of verify's own closed-loop simulator under the
//!   optimal linear gains (a controller that forms the model's state from the measurement and
//!   the preview sensor), to the statistical error of the runs — the continuous white-noise
//!   model's passive variances are rejected by the same test;
//! - the frontier (Riccati + Lagrangian dual) against a brute-force search over the gains of
//!   a first-order plant (Nelder–Mead on an augmented Lagrangian, which knows neither);
//! - random gains never beating a frontier, and each frontier point being the best at its
//!   own values of the other metrics.

use std::path::Path;

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use spec::{Road, Scenario, Spec};
use statrs::distribution::{ContinuousCDF, StudentsT};
use verify::bound::{self, METRICS, Model, RoadNoiseModel, SampledModel};
use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use verify::sim;

fn load(rel: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    spec::load(&path).unwrap_or_else(|d| panic!("{rel}: {d}"))
}

fn random_scenario(spec: &Spec) -> Scenario {
    spec.simulation
        .scenarios
        .iter()
        .find(|s| matches!(s.road, Road::Random { .. }))
        .expect("the spec has a random road")
        .clone()
}

/// `u = −K z`, `z = [x; zr(kT); ν_k … ν_{k+L−1}]`, built from what the simulator gives a
/// controller: the state, and the preview sensor's `w(k+j) = (zr_{k+j+1} − zr_{k+j})/T`
/// (the road height is their running sum from `zr(0) = 0`;
/// `ν_{k+j} = zr_{k+j+1} − e^{−aT} zr_{k+j}`).
struct LinearGain {
    k: Vec<f64>,
    preview: usize,
    period: f64,
    decay: f64,
    zr: f64,
}

impl LinearGain {
    fn new(spec: &Spec, road: &Road, k: &[f64], preview: usize) -> Self {
        let Road::Random { n00, speed, .. } = *road else {
            unreachable!()
        };
        let period = spec.sampling.t;
        LinearGain {
            k: k.to_vec(),
            preview,
            period,
            decay: (-std::f64::consts::TAU * n00 * speed * period).exp(),
            zr: 0.0,
        }
    }
}

impl Controller for LinearGain {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Lqr
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {
        self.zr = 0.0;
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let mut z: Vec<f64> = m.x.to_vec();
        z.push(self.zr);
        let mut zr = self.zr;
        for w in &m.preview[..self.preview] {
            let next = zr + self.period * w;
            z.push(next - self.decay * zr);
            zr = next;
        }
        assert_eq!(z.len(), self.k.len());
        let u = -self.k.iter().zip(&z).map(|(k, v)| k * v).sum::<f64>();
        self.zr += self.period * m.preview[0];
        Decision::force(vec![u], Status::Optimal)
    }
}

/// The mean square of each metric after `skip` seconds, one value per seed, of verify's
/// closed-loop simulation of `gain` on the spec's random road for `seconds`.
fn mean_squares(
    spec: &Spec,
    metrics: &[&str],
    gain: &[f64],
    preview: usize,
    seeds: std::ops::Range<u64>,
    seconds: f64,
    skip: f64,
) -> Vec<[f64; 3]> {
    let base = random_scenario(spec);
    let rows: Vec<usize> = metrics
        .iter()
        .map(|m| spec.plant.outputs.iter().position(|o| o == m).unwrap())
        .collect();
    seeds
        .into_par_iter()
        .map(|seed| {
            let scenario = Scenario {
                road: base.road.with_seed(seed),
                duration: seconds,
                ..base.clone()
            };
            let mut c = LinearGain::new(spec, &scenario.road, gain, preview);
            let run = sim::simulate(spec, &scenario, &mut c, None).unwrap();
            let kept: Vec<_> = run.samples.iter().filter(|s| s.t >= skip).collect();
            let mut out = [0.0; 3];
            for (o, &r) in out.iter_mut().zip(&rows) {
                *o = kept.iter().map(|s| s.y[r] * s.y[r]).sum::<f64>() / kept.len() as f64;
            }
            out
        })
        .collect()
}

/// Mean and standard error over the seeds.
fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The two-sided 99.9 % Student t quantile.
fn t9995(dof: usize) -> f64 {
    StudentsT::new(0.0, 1.0, dof as f64)
        .unwrap()
        .inverse_cdf(0.9995)
}

const SEEDS: std::ops::Range<u64> = 100..132;
const SECONDS: f64 = 100.0;
const SKIP: f64 = 4.0;

/// Every optimal gain of both as-simulated frontiers of `spec/vehicle_tuned.toml` (no
/// preview, and the 20 periods of preview of its MPCs) and the passive car: the model's
/// variance of every metric lies within the 99.9 % interval of the simulated mean square
/// over 32 seeds × 96 s. The continuous white-noise model's passive variances fail the same
/// test (its tire load is 2.9 % off in RMS), so the test tells the two roads apart.
#[test]
fn sampled_variances_match_long_simulations() {
    let spec = load("spec/vehicle_tuned.toml");
    let road = random_scenario(&spec).road;
    let np = bound::spec_preview(&spec);
    assert_eq!(np, 20);
    let mut cases: Vec<(String, usize, Vec<f64>, Vec<f64>)> = Vec::new();
    for l in [0, np] {
        let model = SampledModel::new(&spec, &road, l, &METRICS).unwrap();
        if l == 0 {
            let zero = DVector::zeros(model.n());
            let v = model.variances(&zero).unwrap();
            cases.push((
                "passive".into(),
                0,
                vec![0.0; model.n()],
                v.iter().copied().collect(),
            ));
        }
        for p in bound::frontier(&model).unwrap() {
            let k = DVector::from_column_slice(&p.gain);
            let v = model.variances(&k).unwrap();
            // the point's RMS values are the model's variances of its gain
            for (r, v) in p.rms.iter().zip(v.iter()) {
                assert!((r * r / v - 1.0).abs() < 1e-12);
            }
            cases.push((
                format!("preview {l}, best {}", p.metric),
                l,
                p.gain,
                v.iter().copied().collect(),
            ));
        }
    }
    let t = t9995(SEEDS.end as usize - SEEDS.start as usize - 1);
    for (name, l, gain, predicted) in &cases {
        let sims = mean_squares(&spec, &METRICS, gain, *l, SEEDS, SECONDS, SKIP);
        for (m, metric) in METRICS.iter().enumerate() {
            let values: Vec<f64> = sims.iter().map(|s| s[m]).collect();
            let (mean, se) = mean_se(&values);
            // the runs resolve every mean square to a few per cent, the tire load's to well
            // under the 5.9 % that separates the two roads' passive values
            let resolution = if *metric == "tire_load" { 0.01 } else { 0.03 };
            assert!(
                se < resolution * mean,
                "{name}: {metric} standard error {se} of {mean}"
            );
            assert!(
                (mean - predicted[m]).abs() <= t * se,
                "{name}: {metric} model {} vs simulated {mean} ± {} (99.9 %)",
                predicted[m],
                t * se
            );
            if name == "passive" && *metric == "tire_load" {
                let continuous = RoadNoiseModel::new(&spec.plant, &road, &METRICS).unwrap();
                let white = continuous
                    .variances(&DVector::zeros(continuous.n()))
                    .unwrap();
                assert!(
                    (mean - white[m]).abs() > t * se,
                    "the continuous model's passive {metric} {} is within the interval \
                     {mean} ± {}: the test cannot tell the roads apart",
                    white[m],
                    t * se
                );
            }
        }
    }
}

/// A first-order plant `ẋ = −50x + u + żr` (time constant 20 ms) with three outputs `x`,
/// `u/50 − x`, `u/50 + 2x` on a
/// random road, `T = 10 ms` = two noise steps of 5 ms, plant step 2 ms (a noise step is not
/// a whole number of plant steps: the filter is split inside a plant step).
fn first_order() -> Spec {
    spec::parse_str(FIRST_ORDER_SPEC, "first_order.toml", None).unwrap_or_else(|d| panic!("{d}"))
}

const FIRST_ORDER_SPEC: &str = r#"
name = "first_order"

[plant]
kind = "state_space"
states = ["x"]
outputs = ["x", "u_minus_x", "u_plus_2x"]
a = [[-50.0]]
b = [1.0]
f = [1.0]
c = [[1.0], [-1.0], [2.0]]
d = [0.0, 0.02, 0.02]

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 2
control_horizon = 1

[mpc.cost]
outputs = ["x"]
q = [1.0]
qu = 1e-4
qdu = 0.0

[mpc.constraints]
input_max = 100.0

[controllers]
passive = true

[controllers.lqr]
q = [1.0]
r = 1e-4

[simulation]
plant_step = 0.002

[[simulation.scenario]]
name = "random"
road = "random"
gq = 6.4e-5
n0 = 0.1
n00 = 0.011
speed_kmh = 72.0
noise_step = 0.005
noise_power = 1.0
duration = 10.0
seed = 1
"#;

const FIRST_ORDER: [&str; 3] = ["x", "u_minus_x", "u_plus_2x"];

/// The first-order plant's model (a noise step ending inside a plant step) against verify's
/// simulator: the passive car and the optimal gains of both frontiers, 32 seeds × 56 s, each
/// variance inside the 99.9 % interval of the simulated mean square.
#[test]
fn first_order_variances_match_a_simulation_with_noise_steps_inside_plant_steps() {
    let spec = first_order();
    let road = random_scenario(&spec).road;
    let t = t9995(31);
    let mut checked = 0;
    for preview in [0, 2] {
        let model = SampledModel::new(&spec, &road, preview, &FIRST_ORDER).unwrap();
        let mut gains = vec![vec![0.0; model.n()]];
        gains.extend(bound::frontier(&model).unwrap().into_iter().map(|p| p.gain));
        for gain in &gains {
            let predicted = model.variances(&DVector::from_column_slice(gain)).unwrap();
            let sims = mean_squares(&spec, &FIRST_ORDER, gain, preview, 200..232, 60.0, 4.0);
            for (m, metric) in FIRST_ORDER.iter().enumerate() {
                let values: Vec<f64> = sims.iter().map(|s| s[m]).collect();
                let (mean, se) = mean_se(&values);
                assert!(se < 0.02 * mean, "{metric}: standard error {se} of {mean}");
                assert!(
                    (mean - predicted[m]).abs() <= t * se,
                    "preview {preview}, gain {gain:?}: {metric} model {} vs simulated \
                     {mean} ± {} (99.9 %)",
                    predicted[m],
                    t * se
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 24);
}

/// Nelder–Mead (reflection 1, expansion 2, contractions ½, shrink ½) from `x0`, simplex
/// edges `step`, restarted from its best point until a restart no longer improves.
fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: f64) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut best = (x0.to_vec(), f(x0));
    let mut edge = step;
    for _restart in 0..8 {
        let mut simplex: Vec<(Vec<f64>, f64)> = (0..=n)
            .map(|i| {
                let mut x = best.0.clone();
                if i > 0 {
                    x[i - 1] += edge;
                }
                let v = f(&x);
                (x, v)
            })
            .collect();
        for _ in 0..1000 * n {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let (lo, hi) = (simplex[0].1, simplex[n].1);
            if (hi - lo).abs() <= 1e-14 * lo.abs().max(1e-300) {
                break;
            }
            let centroid: Vec<f64> = (0..n)
                .map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
                .collect();
            let toward = |t: f64| -> Vec<f64> {
                (0..n)
                    .map(|j| centroid[j] + t * (simplex[n].0[j] - centroid[j]))
                    .collect()
            };
            let r = toward(-1.0);
            let fr = f(&r);
            if fr < simplex[0].1 {
                let e = toward(-2.0);
                let fe = f(&e);
                simplex[n] = if fe < fr { (e, fe) } else { (r, fr) };
            } else if fr < simplex[n - 1].1 {
                simplex[n] = (r, fr);
            } else {
                let c = if fr < simplex[n].1 {
                    toward(-0.5)
                } else {
                    toward(0.5)
                };
                let fc = f(&c);
                if fc < simplex[n].1.min(fr) {
                    simplex[n] = (c, fc);
                } else {
                    let x0 = simplex[0].0.clone();
                    for p in simplex.iter_mut().skip(1) {
                        for (v, b) in p.0.iter_mut().zip(&x0) {
                            *v = b + 0.5 * (*v - b);
                        }
                        p.1 = f(&p.0);
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let improved = simplex[0].1 < best.1 * (1.0 - 1e-13);
        let spread = simplex
            .iter()
            .map(|p| (p.0[0] - simplex[0].0[0]).abs())
            .fold(0.0, f64::max);
        best = simplex.swap_remove(0);
        if !improved {
            break;
        }
        edge = (spread * 10.0).clamp(1e-9, step);
    }
    best
}

/// Minimize metric `i` of `model` over the gains with every other metric `j` at most
/// `ratio[j]²` times its passive variance, by the augmented Lagrangian method (PHR) with
/// Nelder–Mead on each subproblem, from the passive car: the objective value
/// `var_i / var_passive_i`, the gain, the multipliers of the held metrics (in the scale of
/// the bound's: constraint `var_j / ℓ_j − 1 ≤ 0`) and whether the end point holds them.
fn brute_force(model: &SampledModel, i: usize, ratio: &[f64]) -> (f64, Vec<f64>, Vec<f64>, bool) {
    let zero = DVector::zeros(model.n());
    let passive = model.scaled_variances(&zero).unwrap();
    let held: Vec<usize> = (0..3).filter(|&j| j != i).collect();
    let levels: Vec<f64> = held
        .iter()
        .map(|&j| passive[j] * ratio[j] * ratio[j])
        .collect();
    let evaluate = |k: &[f64]| -> Option<(f64, Vec<f64>)> {
        let v = model.scaled_variances(&DVector::from_column_slice(k))?;
        let g = held
            .iter()
            .zip(&levels)
            .map(|(&j, l)| v[j] / l - 1.0)
            .collect();
        Some((v[i] / passive[i], g))
    };
    let (mut y, mut mu) = (vec![0.0; held.len()], 10.0);
    let mut k = vec![0.0; model.n()];
    let mut violation = f64::INFINITY;
    for outer in 0..60 {
        let lagrangian = |k: &[f64]| match evaluate(k) {
            Some((obj, g)) => {
                obj + g
                    .iter()
                    .zip(&y)
                    .map(|(g, y)| ((y + mu * g).max(0.0).powi(2) - y * y) / (2.0 * mu))
                    .sum::<f64>()
            }
            None => 1e300,
        };
        let step = if outer == 0 { 1.0 } else { 0.05 };
        k = nelder_mead(&lagrangian, &k, step).0;
        let (_, g) = evaluate(&k).unwrap();
        for (y, g) in y.iter_mut().zip(&g) {
            *y = (*y + mu * g).max(0.0);
        }
        let now = g.iter().map(|g| g.max(0.0)).fold(0.0, f64::max);
        if now > 0.25 * violation {
            mu *= 4.0;
        }
        violation = now;
        if outer > 5 && violation < 1e-11 {
            break;
        }
    }
    let (obj, g) = evaluate(&k).unwrap();
    (obj, k, y, g.iter().all(|g| *g < 1e-9))
}

/// The frontier of the first-order plant — Riccati and the Lagrangian dual — equals a
/// brute-force minimization over the gains that knows neither, without preview and with two
/// periods of it, each metric alone with the others at passive and at other levels: the
/// optimal values to 1e-7, the multipliers to 1e-3; levels the dual calls out of reach are
/// out of reach of the brute force too.
#[test]
fn the_frontier_equals_a_brute_force_search_over_the_gains() {
    let spec = first_order();
    let road = random_scenario(&spec).road;
    let (mut improvements, mut infeasible) = (0, 0);
    for preview in [0, 2] {
        let model = SampledModel::new(&spec, &road, preview, &FIRST_ORDER).unwrap();
        assert_eq!(model.n(), 2 + preview);
        assert_eq!((model.plant_steps, model.noise_steps), (5, 2));
        for ratio in [[1.0, 1.0, 1.0], [0.9, 1.2, 1.05], [0.8, 0.9, 0.85]] {
            for i in 0..3 {
                let Some(point) = bound::best_holding(&model, i, &ratio).unwrap() else {
                    // out of reach: the brute force's best of one held metric with the other
                    // held (and the minimized one free) misses its level
                    infeasible += 1;
                    let (j1, j2) = match i {
                        0 => (1, 2),
                        1 => (0, 2),
                        _ => (0, 1),
                    };
                    let alone: Vec<f64> = (0..3).map(|j| if j == j1 { 1.0 } else { 1e3 }).collect();
                    let (best_j1, _, _, _) = brute_force(&model, j1, &alone);
                    if best_j1 <= ratio[j1] * ratio[j1] {
                        let mut relaxed = ratio;
                        relaxed[i] = 1e3;
                        let (best_j2, _, _, feasible) = brute_force(&model, j2, &relaxed);
                        assert!(
                            feasible && best_j2 > ratio[j2] * ratio[j2] * (1.0 + 1e-6),
                            "preview {preview}: {} at {} and {} at {} called infeasible, but \
                             the brute force reaches {} at {}",
                            FIRST_ORDER[j1],
                            ratio[j1],
                            FIRST_ORDER[j2],
                            ratio[j2],
                            FIRST_ORDER[j2],
                            best_j2.sqrt()
                        );
                    }
                    continue;
                };
                let dual = (point.rms[i] / point.passive_rms[i]).powi(2);
                let (brute, gain, y, feasible) = brute_force(&model, i, &ratio);
                assert!(
                    feasible,
                    "brute force ends infeasible where the dual found {point:?}"
                );
                assert!(
                    (brute / dual - 1.0).abs() < 1e-7,
                    "preview {preview}, {}, held {ratio:?}: dual {dual}, brute force {brute} \
                     (gains {:?} and {gain:?})",
                    FIRST_ORDER[i],
                    point.gain
                );
                for (l, y) in point.multipliers.iter().zip(&y) {
                    assert!(
                        (l - y).abs() < 1e-3 * (1.0 + l),
                        "preview {preview}, {}: multipliers {:?} vs {y:?}",
                        FIRST_ORDER[i],
                        point.multipliers
                    );
                }
                if ratio == [1.0; 3] && dual < 0.99 {
                    improvements += 1;
                }
            }
        }
    }
    assert!(
        infeasible >= 1,
        "no infeasible case: the test does not check that claim"
    );
    // a frontier that never improves on passive would test little
    assert!(
        improvements >= 4,
        "only {improvements} points improve on passive"
    );
}

/// Random gains around each optimum and around the passive car that hold the other two
/// metrics to passive never beat the frontier point, without preview and with the tuned
/// spec's 20 periods.
#[test]
fn no_random_gain_beats_the_sampled_frontiers() {
    let spec = load("spec/vehicle_tuned.toml");
    let road = random_scenario(&spec).road;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for preview in [0, 20] {
        let model = SampledModel::new(&spec, &road, preview, &METRICS).unwrap();
        let passive = model.variances(&DVector::zeros(model.n())).unwrap();
        let mut feasible = 0;
        for (i, p) in bound::frontier(&model).unwrap().iter().enumerate() {
            let best = p.rms[i] * p.rms[i];
            let k_opt = DVector::from_column_slice(&p.gain);
            for trial in 0..240 {
                let scale = [1e-3, 1e-2, 1e-1, 0.5][trial % 4];
                let base = if trial % 2 == 0 {
                    k_opt.clone()
                } else {
                    DVector::zeros(model.n())
                };
                let k = DVector::from_fn(model.n(), |r, _| {
                    base[r] + scale * (k_opt[r].abs() + 1.0) * rng.random_range(-1.0..1.0)
                });
                let Some(v) = model.variances(&k) else {
                    continue;
                };
                if (0..3).filter(|&j| j != i).all(|j| v[j] <= passive[j]) {
                    feasible += 1;
                    assert!(
                        v[i] >= best * (1.0 - 1e-9),
                        "preview {preview}, {}: gain {k:?} gives {} below the bound {best}",
                        p.metric,
                        v[i]
                    );
                }
            }
        }
        assert!(
            feasible > 60,
            "preview {preview}: only {feasible} feasible random gains: the test is too weak"
        );
    }
}

/// A frontier point is the best each of its binding metrics can be at its own values of the
/// other two, and no better than the best of the others (the held levels of `best_holding`
/// are the controller-row comparison of the report);
/// the preview does not change the passive car; levels beyond the information's reach are
/// infeasible, and the same levels are reachable with preview.
#[test]
fn a_frontier_point_is_the_best_at_its_own_values() {
    let spec = load("spec/vehicle_tuned.toml");
    let road = random_scenario(&spec).road;
    let plain = SampledModel::new(&spec, &road, 0, &METRICS).unwrap();
    let preview = SampledModel::new(&spec, &road, 20, &METRICS).unwrap();
    let a = plain.variances(&DVector::zeros(plain.n())).unwrap();
    let b = preview.variances(&DVector::zeros(preview.n())).unwrap();
    for (a, b) in a.iter().zip(&b) {
        assert!((a / b - 1.0).abs() < 1e-12, "passive {a} vs {b}");
    }
    let mut binding = 0;
    for model in [&plain, &preview] {
        for p in bound::frontier(model).unwrap() {
            let ratio: Vec<f64> = p
                .rms
                .iter()
                .zip(&p.passive_rms)
                .map(|(r, q)| r / q)
                .collect();
            let held = (0..3).filter(|&j| j != p.index);
            for (j, &lambda) in held.zip(&p.multipliers) {
                let again = bound::best_holding(model, j, &ratio).unwrap().unwrap();
                // the point itself holds those values, so the best is at most its value; a
                // binding metric (λ > 0) cannot be lowered without raising another: equal
                let change = again.rms[j] / p.rms[j] - 1.0;
                assert!(
                    change < 1e-6 && (lambda == 0.0 || change > -1e-5),
                    "best {} at the values of the best {} (λ = {lambda}): {} vs {}",
                    METRICS[j],
                    p.metric,
                    again.rms[j],
                    p.rms[j]
                );
                binding += usize::from(lambda > 0.0);
            }
        }
    }
    assert!(
        binding >= 6,
        "only {binding} binding metrics: the equality is hardly tested"
    );
    // −50 % body acceleration at passive deflection and tire load: only with preview
    let ratio = [0.5, 1.0, 1.0];
    assert!(bound::best_holding(&plain, 1, &ratio).unwrap().is_none());
    assert!(bound::best_holding(&plain, 2, &ratio).unwrap().is_none());
    let with = bound::best_holding(&preview, 1, &ratio).unwrap().unwrap();
    assert!(with.rms[0] <= 0.5 * with.passive_rms[0] * (1.0 + 1e-6));
}

#[test]
fn the_sampled_bound_refuses_a_period_that_is_not_a_whole_number_of_noise_steps() {
    let mut spec = load("spec/vehicle_tuned.toml");
    let with_noise_step = |step: f64| {
        let mut road = random_scenario(&spec).road;
        let Road::Random { noise_step, .. } = &mut road else {
            unreachable!()
        };
        *noise_step = step;
        road
    };
    let err = SampledModel::new(&spec, &with_noise_step(0.004), 0, &METRICS).unwrap_err();
    assert!(
        err.to_string().contains("whole number of noise steps"),
        "{err}"
    );
    // a noise step longer than the period, too; the period itself is fine
    assert!(SampledModel::new(&spec, &with_noise_step(0.02), 0, &METRICS).is_err());
    assert!(SampledModel::new(&spec, &with_noise_step(0.01), 0, &METRICS).is_ok());
    // the tables print the continuous frontier and say why the sampled ones are missing
    let mut scenario = random_scenario(&spec);
    scenario.road = with_noise_step(0.004);
    let frontiers = verify::distance::frontiers(&spec, &scenario).unwrap();
    assert_eq!(frontiers.len(), 3);
    assert!(frontiers[0].points.is_ok());
    for f in &frontiers[1..] {
        let why = f.points.as_ref().unwrap_err();
        assert!(why.contains("whole number of noise steps"), "{why}");
    }
    let mut text = String::new();
    verify::distance::frontier_table(&scenario.name, &frontiers, &mut text);
    assert!(
        text.contains("| as simulated, no preview | not computed |"),
        "{text}"
    );
    // a plant of two inputs: refused, not misread
    let two = FIRST_ORDER_SPEC
        .replace("b = [1.0]", "input = [\"u1\", \"u2\"]\nb = [[1.0, 0.5]]")
        .replace(
            "d = [0.0, 0.02, 0.02]",
            "d = [[0.0, 0.0], [0.02, 0.0], [0.02, 0.0]]",
        );
    let two = spec::parse_str(&two, "two_inputs.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let road = random_scenario(&two).road;
    for preview in [0, 2] {
        let err = SampledModel::new(&two, &road, preview, &FIRST_ORDER).unwrap_err();
        assert!(
            err.to_string().contains("one input; this one has 2"),
            "{err}"
        );
    }
    let err = RoadNoiseModel::new(&two.plant, &road, &FIRST_ORDER).unwrap_err();
    assert!(err.to_string().contains("one input"), "{err}");
    // and a bump has no bound
    spec.simulation
        .scenarios
        .retain(|s| matches!(s.road, Road::Bump { .. }));
    let bump = spec.simulation.scenarios[0].road.clone();
    let err = SampledModel::new(&spec, &bump, 0, &METRICS).unwrap_err();
    assert!(err.to_string().contains("random road"), "{err}");
}
