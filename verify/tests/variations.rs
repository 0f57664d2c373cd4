//! Plant variations (`[[simulation.variation]]`): the controllers designed on the spec's model
//! run against simulated plants that differ.
//!
//! - A zero variation (factor 1, lag 0, delay 0) reproduces the nominal rows bit for bit.
//! - A varied plant's matrices equal those of a spec written with the varied value (parsed
//!   from text: the independent build), for a quarter car, a half car and a Monte-Carlo draw;
//!   a speed variation runs what a spec written with that speed runs, bit for bit.
//! - The actuator's lag and delay against the closed-form response of an integrator to a
//!   step of the force.
//! - The report's worst case is the max over the variation's rows, and bold marks exactly the
//!   cells worse than passive.
//! - A varied plant that is unstable on its own is refused, located at its key.

use std::path::Path;

use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use verify::report::{self, Source};
use verify::sim::{self, Actuator};
use verify::variation;

fn shipped(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)).unwrap()
}

/// `spec/vehicle_tuned.toml` without its own variations, the random road over 3 seeds, and
/// `variations` appended.
fn tuned_with(variations: &str) -> String {
    let text = shipped("spec/vehicle_tuned.toml");
    let text = match text.find("\n[[simulation.variation]]") {
        Some(at) => text[..at].to_string(),
        None => text,
    };
    let text = text.replace("seeds = 10\n", "seeds = 3\n");
    assert!(text.contains("seeds = 3\n"));
    format!("{text}\n{variations}")
}

fn parse(text: &str) -> spec::Spec {
    spec::parse_str(text, "test.toml", None).unwrap_or_else(|d| panic!("{d}"))
}

/// Every RMS and change vs passive of the nominal report (`report::run_scenarios`) equals the
/// zero variation's, bit for bit: the same controllers on the same plant, rebuilt.
#[test]
fn a_zero_variation_reproduces_the_nominal_rows_bit_for_bit() {
    let spec = parse(&tuned_with(
        "[[simulation.variation]]\nname = \"zero\"\nplant = { mb = { factor = 1.0 }, kt = { factor_min = 1.0, factor_max = 1.0 } }\nactuator_lag = 0.0\nactuator_delay = 0\ngrid = 2\n",
    ));
    let cap = Some(1.0);
    let mut controllers = report::main_controllers(&spec, Source::Generated).unwrap();
    let (nominal, _) = report::run_scenarios(&spec, &mut controllers, cap).unwrap();
    let varied = variation::run(&spec, &mut controllers, cap).unwrap();
    assert_eq!(varied.len(), 1);
    let v = &varied[0];
    assert_eq!(v.scenarios.len(), spec.simulation.scenarios.len());
    for (sc, nominal) in v.scenarios.iter().zip(&nominal) {
        assert_eq!(sc.points.len(), 2, "a grid of 2 on a range of one value");
        for point in &sc.points {
            assert_eq!(point.rows.len(), nominal.runs.len());
            for (row, run) in point.rows.iter().zip(&nominal.runs) {
                assert_eq!((row.controller, &row.label), (run.controller, &run.label));
                for out in &row.outputs {
                    let (rms, vs) = match nominal.row_statistics(
                        run.controller,
                        run.label.as_deref(),
                        &out.output,
                    ) {
                        Some(st) => (st.rms.mean, st.vs_passive.unwrap().mean),
                        None => {
                            let passive = nominal
                                .runs
                                .iter()
                                .find(|r| r.controller == ControllerKind::Passive)
                                .unwrap();
                            let rms = run.output(&out.output).unwrap().rms;
                            let p = passive.output(&out.output).unwrap().rms;
                            (rms, verify::metrics::percent_change(rms, p))
                        }
                    };
                    assert_eq!(
                        out.rms.mean.to_bits(),
                        rms.to_bits(),
                        "{} {} {}",
                        sc.scenario,
                        row.name(),
                        out.output
                    );
                    assert!(
                        out.vs_passive.mean.to_bits() == vs.to_bits()
                            || (out.vs_passive.mean.is_nan() && vs.is_nan()),
                        "{} {} {}: {} vs {vs}",
                        sc.scenario,
                        row.name(),
                        out.output,
                        out.vs_passive.mean
                    );
                }
            }
        }
    }
}

/// A varied plant is the plant of the spec written with the varied value: the quarter car's
/// sprung mass × 1.2, a half car's front spring × 0.9 and its pitch inertia, every plant of a
/// Monte-Carlo draw.
#[test]
fn a_varied_plant_is_the_plant_of_a_spec_written_with_its_value() {
    let text = tuned_with(
        "[[simulation.variation]]\nname = \"heavy\"\nplant = { mb = { factor = 1.2 } }\n\n[[simulation.variation]]\nname = \"draw\"\nplant = { ks = { factor_min = 0.7, factor_max = 1.3 }, cs = { min = 1000.0, max = 3000.0 }, mw = 45.0 }\nsamples = 6\nseed = 3\n",
    );
    let spec = parse(&text);
    let heavy = variation::plants(&spec, &spec.simulation.variations[0]).unwrap();
    assert_eq!(heavy.len(), 1);
    let mb = 390.0 * 1.2;
    assert_eq!(heavy[0].values, [mb]);
    let written = parse(&text.replace("mb = 390.0", &format!("mb = {mb:?}")));
    assert_eq!(heavy[0].plant, written.plant);
    assert_ne!(heavy[0].plant, spec.plant);
    assert_eq!(heavy[0].label, format!("mb = 468.0 (×1.2)"));

    let draw = variation::plants(&spec, &spec.simulation.variations[1]).unwrap();
    assert_eq!(draw.len(), 6);
    let mut seen = Vec::new();
    for p in &draw {
        let [ks, cs, mw] = p.values[..] else {
            panic!("{:?}", p.values)
        };
        assert!((0.7 * 19500.0..=1.3 * 19500.0).contains(&ks), "{ks}");
        assert!((1000.0..=3000.0).contains(&cs), "{cs}");
        assert_eq!(mw, 45.0);
        let written = parse(
            &text
                .replace("ks = 19500.0", &format!("ks = {ks:?}"))
                .replace("cs = 1900.0", &format!("cs = {cs:?}"))
                .replace("mw = 40.0", "mw = 45.0"),
        );
        assert_eq!(p.plant, written.plant);
        seen.push(ks);
    }
    seen.dedup();
    assert_eq!(seen.len(), 6, "six different plants");
    // the same seed draws the same plants
    let again = variation::plants(&spec, &spec.simulation.variations[1]).unwrap();
    assert!(draw.iter().zip(&again).all(|(a, b)| a.values == b.values));

    let half = shipped("spec/half_car.toml");
    let half = match half.find("\n[[simulation.variation]]") {
        Some(at) => half[..at].to_string(),
        None => half,
    };
    let text = format!(
        "{half}\n[[simulation.variation]]\nname = \"soft\"\nplant = {{ front.spring = {{ factor = 0.9 }}, pitch_inertia = 1500.0 }}\n"
    );
    let spec = parse(&text);
    let soft = variation::plants(&spec, &spec.simulation.variations[0]).unwrap();
    let spring = match &spec.plant.kind {
        spec::PlantKind::HalfCar(car) => car.front.spring,
        other => panic!("{other:?}"),
    };
    let written = spec::parse_str(
        &text
            .replacen(
                &format!("spring = {spring:?}"),
                &format!("spring = {:?}", spring * 0.9),
                1,
            )
            .replace(
                &format!(
                    "pitch_inertia = {:?}",
                    match &spec.plant.kind {
                        spec::PlantKind::HalfCar(car) => car.pitch_inertia,
                        _ => unreachable!(),
                    }
                ),
                "pitch_inertia = 1500.0",
            ),
        "half.toml",
        None,
    )
    .unwrap();
    assert_eq!(soft[0].plant, written.plant);
    assert_ne!(soft[0].plant, spec.plant);
}

/// A speed variation runs what the spec written with that speed runs: the bump at 40 km/h.
#[test]
fn a_speed_variation_is_the_scenario_at_that_speed() {
    let text = tuned_with(
        "[[simulation.variation]]\nname = \"fast_bump\"\nscenarios = [\"bump\"]\nspeed_kmh = 40.0\n",
    );
    let spec = parse(&text);
    let mut controllers = report::main_controllers(&spec, Source::Generated).unwrap();
    let varied = variation::run(&spec, &mut controllers, Some(1.5)).unwrap();
    let sc = &varied[0].scenarios[0];
    assert_eq!(sc.scenario, "bump");
    let written = parse(&text.replace("speed_kmh = 20.0", "speed_kmh = 40.0"));
    let bump = &written.simulation.scenarios[0];
    for (c, row) in controllers.iter_mut().zip(&sc.points[0].rows) {
        let run = sim::simulate(&written, bump, c.as_mut(), Some(1.5)).unwrap();
        let m = verify::metrics::RunMetrics::of(&written, &run);
        for out in &row.outputs {
            assert_eq!(
                out.rms.mean.to_bits(),
                m.output(&out.output).unwrap().rms.to_bits(),
                "{} {}",
                row.name(),
                out.output
            );
        }
    }
}

/// A controller that asks for the force `u` at every step.
struct Constant(f64);

impl Controller for Constant {
    fn kind(&self) -> ControllerKind {
        ControllerKind::Lqr
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {}
    fn step(&mut self, _: &Measurement<'_>) -> Decision {
        Decision::force(vec![self.0], Status::Optimal)
    }
}

/// An integrator `ẋ = u`, `y = x + 2 u` at rest, sampled every 10 ms.
const INTEGRATOR: &str = r#"
name = "integrator"

[plant]
kind = "state_space"
states = ["x"]
outputs = ["y"]
a = [[0.0]]
b = [1.0]
c = [[1.0]]
d = [2.0]

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 5
control_horizon = 1

[mpc.cost]
outputs = ["y"]
q = [1.0]
qu = 1e-3
qdu = 0.0

[mpc.constraints]
input_max = 10.0

[controllers]
passive = true

[controllers.lqr]
q = [1.0]
r = 1e-3

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "rest"
disturbance = "none"
x0 = [0.0]
duration = 0.3
"#;

/// A step of the force through the lag and the delay, against the closed form: with the force
/// `1` from `t₀ = d·T` on and `s = t − t₀`, the lag's force is `1 − e^{−s/τ}` and the
/// integrator's state `s − τ (1 − e^{−s/τ})` (0 before `t₀`); the output adds twice the
/// force the plant feels.
#[test]
fn the_actuator_lag_and_delay_follow_the_closed_form() {
    let spec = parse(INTEGRATOR);
    let scenario = &spec.simulation.scenarios[0];
    for (lag, delay) in [(0.005, 0), (0.0, 3), (0.02, 2), (0.0, 0)] {
        let actuator = Actuator { lag, delay };
        let run = sim::simulate_on(
            &spec,
            &spec.plant,
            actuator,
            scenario,
            &mut Constant(1.0),
            None,
        )
        .unwrap();
        assert_eq!(run.samples.len(), 300);
        let t0 = delay as f64 * 0.01;
        let mut worst = 0.0f64;
        for s in &run.samples {
            let since = s.t - t0;
            let (force, x) = if since < -1e-12 {
                (0.0, 0.0)
            } else if lag == 0.0 {
                (1.0, since)
            } else {
                let e = (-since / lag).exp();
                (1.0 - e, since - lag * (1.0 - e))
            };
            worst = worst
                .max((s.x[0] - x).abs())
                .max((s.u[0] - force).abs())
                .max((s.y[0] - (x + 2.0 * force)).abs());
        }
        assert!(worst < 1e-12, "lag {lag}, delay {delay}: off by {worst}");
        // the controller always sees the state, never the lag's
        assert!(run.samples.iter().all(|s| s.x.len() == 1));
    }
    // the variation's own plant goes the same way
    let text = format!(
        "{INTEGRATOR}\n[[simulation.variation]]\nname = \"slow\"\nactuator_lag = 0.005\nactuator_delay = 2\n"
    );
    let spec = parse(&text);
    let plants = variation::plants(&spec, &spec.simulation.variations[0]).unwrap();
    assert_eq!(
        plants[0].actuator,
        Actuator {
            lag: 0.005,
            delay: 2
        }
    );
    assert_eq!(plants[0].label, "lag 5.000 ms, delay 2 T");
    assert_eq!(plants[0].plant, spec.plant);
}

/// The worst row of every controller is the max over the plants' rows of its change vs
/// passive, where it occurs; a cell is bold in the tables exactly when it is worse than
/// passive.
#[test]
fn the_worst_case_is_the_max_over_the_variation_s_rows() {
    let text = tuned_with(
        "[[simulation.variation]]\nname = \"mass\"\nscenarios = [\"bump\"]\nplant = { mb = { factor_min = 0.8, factor_max = 1.2 } }\nactuator_lag = { min = 0.0, max = 0.02 }\ngrid = 2\n",
    );
    let spec = parse(&text);
    let mut controllers = report::main_controllers(&spec, Source::Generated).unwrap();
    let varied = variation::run(&spec, &mut controllers, Some(1.5)).unwrap();
    let sc = &varied[0].scenarios[0];
    assert_eq!(sc.points.len(), 4);
    let mut labels: Vec<&str> = sc.points.iter().map(|p| p.label.as_str()).collect();
    labels.dedup();
    assert_eq!(labels.len(), 4);
    assert_eq!(
        sc.worst.len(),
        sc.points[0].rows.len() - 1,
        "all but passive"
    );
    let mut some_worse = false;
    for worst in &sc.worst {
        let c = sc.points[0]
            .rows
            .iter()
            .position(|r| r.name() == worst.name())
            .unwrap();
        for out in &worst.outputs {
            let (at, max) = sc
                .points
                .iter()
                .map(|p| {
                    (
                        p.label.as_str(),
                        p.rows[c].output(&out.output).unwrap().vs_passive.mean,
                    )
                })
                .fold(
                    ("", f64::NEG_INFINITY),
                    |a, b| if b.1 > a.1 { b } else { a },
                );
            assert_eq!(out.vs_passive, max, "{} {}", worst.name(), out.output);
            assert_eq!(out.at, at);
            assert_eq!(out.worse, max > 0.0);
            some_worse |= out.worse;
        }
    }
    assert!(some_worse, "a 20 ms lag makes something worse than passive");
    let mut report_text = String::new();
    variation::tables(&report::columns(&spec), &varied, &mut report_text);
    // bold marks exactly the cells worse than passive: the plants' and the worst rows'
    let columns = report::columns(&spec);
    let mut worse = 0;
    for p in &sc.points {
        for row in p.rows.iter().skip(1) {
            for c in &columns {
                let o = row.output(&c.output).unwrap();
                assert_eq!(o.worse, o.vs_passive.mean > 0.0);
                worse += usize::from(o.worse);
                if o.worse {
                    let bold = format!("**{:+.1}%**", o.vs_passive.mean);
                    assert!(report_text.contains(&bold), "{bold} not in\n{report_text}");
                }
            }
        }
    }
    for row in &sc.worst {
        for c in &columns {
            worse += usize::from(row.output(&c.output).unwrap().worse);
        }
    }
    // (and the legend's `**Bold**`)
    assert_eq!(
        report_text.matches("**").count(),
        2 * worse + 2,
        "{report_text}"
    );
    assert!(report_text.contains("Worst over the 4 plants"));
}

/// A variation whose plant is unstable on its own is refused at its key: the mass–spring
/// example with its stiffness's sign flipped.
#[test]
fn an_unstable_varied_plant_is_a_located_error() {
    let base = shipped("spec/examples/state_space.toml");
    let text = format!(
        "{base}\n[[simulation.variation]]\nname = \"flipped\"\nplant = {{ \"a[1][0]\" = {{ factor = -1.0 }} }}\n"
    );
    let spec = parse(&text);
    let e = variation::check(&spec).unwrap_err();
    let source = spec::SourceFile {
        name: "test.toml".into(),
        text: text.clone(),
        base_dir: ".".into(),
    };
    let d = e.located(&source).expect("a located error");
    assert!(d.message.contains("unstable on its own"), "{d}");
    // at the variation's `plant` table (a quoted key holds brackets the locator does not split)
    let line = text
        .lines()
        .position(|l| l.starts_with("plant = {"))
        .unwrap()
        + 1;
    assert_eq!(d.line, line, "{d}");
    assert_eq!(d.column, "plant = ".len() + 1, "{d}");
    assert_eq!(d.file, "test.toml");
    // the report refuses it too, before running anything
    let mut controllers = report::main_controllers(&spec, Source::Reference).unwrap();
    assert!(matches!(
        variation::run(&spec, &mut controllers, Some(0.1)),
        Err(verify::VerifyError::Located { .. })
    ));
    // a stable variation of the same plant is fine
    let stable = text.replace("factor = -1.0", "factor = 1.5");
    assert!(variation::check(&parse(&stable)).is_ok());
}
