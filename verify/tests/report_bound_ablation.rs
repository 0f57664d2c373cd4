//! Two rows of `verify report`: each controller's distance to the achievable bound on a
//! random road, and the ablation of the fuzzy layer (`tsfo_fixed`).
//!
//! - No linear controller without preview (LQR designs of a car the test writes) is
//!   below the bound on a metric whose other two metrics are at most passive, beyond the
//!   scatter of the seeds; at least one design is such a case, so the test has teeth.
//! - The ablation row of the generated module (`step_with_weights` at the weights the
//!   generated `schedule` gives at rest) agrees with the reference ablation (clarabel on the
//!   QP rebuilt from the spec, weights from the independent fuzzy evaluation at rest) on
//!   every metric, and its weights never move.

use std::path::Path;

use verify::controllers::ControllerKind;
use verify::metrics::RunMetrics;
use verify::reference_controllers::ReferenceMpc;
use verify::report::{self, Options, Source};
use verify::sim;

/// A quarter car with only passive and an LQR of output weights `q`, `r`, on a random road
/// over `seeds` seeds.
fn lqr_car(q: [f64; 3], r: f64, seeds: usize) -> String {
    format!(
        r#"
name = "lqr_car"

[plant]
kind = "quarter_car"
mb = 390.0
mw = 40.0
ks = 19500.0
cs = 1900.0
kt = 185000.0

[sampling]
period = 0.005
discretization = "zoh"

[mpc]
prediction_horizon = 5
control_horizon = 1

[mpc.cost]
outputs = ["body_acc", "susp_defl", "tire_defl"]
q = [1.0, 1.0, 1.0]
qu = 0.0
qdu = 0.0

[mpc.constraints]
input_max = 100000.0

[controllers]
passive = true

[controllers.lqr]
q = [{}, {}, {}]
r = {r:e}

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "bump"
road = "bump"
height = 0.02
length = 0.8
speed_kmh = 20.0
duration = 1.0

[[simulation.scenario]]
name = "random"
road = "random"
gq = 6.4e-5
n0 = 0.1
n00 = 0.011
speed_kmh = 72.0
noise_step = 0.005
noise_power = 1.0
duration = 20.0
seed = 1
seeds = {seeds}
"#,
        q[0], q[1], q[2]
    )
}

fn reference(spec: &spec::Spec) -> report::Report {
    let options = Options {
        source: Source::Reference,
        cap: None,
        sweep: false,
    };
    report::build(spec, options, |_, _, _, _| {}).unwrap().0
}

#[test]
fn no_linear_controller_without_preview_is_below_the_bound() {
    // comfort-, stroke- and tire-oriented LQR designs (weights on z̈b, zb − zw, zw − zr)
    let designs = [
        ([1.0, 1.4e4, 9.3e4], 1e-7),
        ([1.0, 2e5, 1e4], 1e-7),
        ([1.0, 1e3, 1e6], 1e-7),
        ([1.0, 5e4, 5e5], 1e-6),
        ([1.0, 0.0, 0.0], 1e-5),
    ];
    let mut applied = 0;
    for (q, r) in designs {
        let spec = spec::parse_str(&lqr_car(q, r, 6), "lqr_car.toml", None).unwrap();
        let report = reference(&spec);
        let bump = &report.scenarios[0];
        assert!(bump.bound.is_none(), "a bump road has no bound");
        let d = report.scenarios[1]
            .bound
            .as_ref()
            .expect("a quarter car's random road has a bound");
        assert_eq!(d.metrics, ["body_acc", "susp_defl", "tire_load"]);
        // the bound improves on passive in every metric (each alone)
        assert!(d.bound_percent.iter().all(|p| *p < -5.0), "{d:?}");
        let row = d
            .rows
            .iter()
            .find(|r| r.controller == ControllerKind::Lqr)
            .expect("an LQR row");
        for i in 0..3 {
            assert!((row.distance[i] - (row.percent[i] - d.bound_percent[i])).abs() < 1e-12);
            let others_held = (0..3).filter(|&j| j != i).all(|j| row.percent[j] <= 0.0);
            assert_eq!(row.applies[i], others_held, "{row:?}");
            if row.applies[i] {
                applied += 1;
                // 6 seeds of 20 s: the mean ratio scatters by about a percent
                assert!(
                    row.distance[i] > -1.5,
                    "LQR {q:?}, r = {r}: {} at {:+.1}% is below the bound {:+.1}%",
                    d.metrics[i],
                    row.percent[i],
                    d.bound_percent[i]
                );
            }
        }
        let text = report.tables(&spec);
        assert!(
            text.contains("Distance to the achievable bound on `random`"),
            "{text}"
        );
    }
    assert!(
        applied >= 2,
        "the bound applied to only {applied} (design, metric) pairs: the test is too weak"
    );
}

fn workspace_spec(rel: &str) -> spec::Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    spec::load(&path).unwrap_or_else(|d| panic!("{rel}: {d}"))
}

#[test]
fn generated_ablation_agrees_with_the_reference_one() {
    let spec = workspace_spec("spec/vehicle_zoh.toml");
    // the report puts the ablation between plain MPC and the scheduled controller
    let options = Options {
        source: Source::Generated,
        cap: Some(0.3),
        sweep: false,
    };
    let report = report::build(&spec, options, |_, _, _, _| {}).unwrap().0;
    let order: Vec<ControllerKind> = report.scenarios[0]
        .runs
        .iter()
        .map(|r| r.controller)
        .collect();
    assert_eq!(
        order,
        [
            ControllerKind::Passive,
            ControllerKind::Lqr,
            ControllerKind::Mpc,
            ControllerKind::TsfoFixed,
            ControllerKind::TsfoMpc
        ]
    );
    // the bump, 1.5 s: enough for the fuzzy layer to move
    let mut bump = spec
        .simulation
        .scenarios
        .iter()
        .find(|s| s.name == "bump")
        .unwrap()
        .clone();
    bump.duration = 1.5;
    let mut generated = verify::registry::ablation_for("vehicle_zoh").expect("a tsfo_mpc module");
    let mut reference = ReferenceMpc::unscheduled(&spec)
        .unwrap()
        .expect("a fuzzy tsfo_mpc");
    let g = RunMetrics::of(
        &spec,
        &sim::simulate(&spec, &bump, generated.as_mut(), None).unwrap(),
    );
    let r = RunMetrics::of(
        &spec,
        &sim::simulate(&spec, &bump, &mut reference, None).unwrap(),
    );
    assert_eq!(
        (g.controller, r.controller),
        (ControllerKind::TsfoFixed, ControllerKind::TsfoFixed)
    );
    for output in ["body_acc", "susp_defl", "tire_load"] {
        let (a, b) = (g.output(output).unwrap().rms, r.output(output).unwrap().rms);
        assert!(
            (a / b - 1.0).abs() < 1e-6,
            "{output}: generated {a}, reference {b}"
        );
    }
    // fixed weights: min = max, equal to the fuzzy layer at rest
    let scheduler = verify::fuzzy::Scheduler::new(&spec).unwrap();
    let rest = scheduler.weights(&[0.0; 4], &[0.0]);
    assert_eq!(g.weights.len(), rest.len());
    for (w, expected) in g.weights.iter().zip(&rest) {
        assert_eq!(w.min, w.max, "{}", w.name);
        assert!(
            (w.min / expected - 1.0).abs() < 1e-12,
            "{}: {} vs {expected}",
            w.name,
            w.min
        );
    }
    // while the scheduled controller's weights move on the same road
    let mut scheduled = ReferenceMpc::new(&spec, ControllerKind::TsfoMpc).unwrap();
    let s = RunMetrics::of(
        &spec,
        &sim::simulate(&spec, &bump, &mut scheduled, None).unwrap(),
    );
    assert!(s.weights.iter().any(|w| w.max > w.min));
}
