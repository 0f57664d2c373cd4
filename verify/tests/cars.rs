//! The shipped cars (`spec/half_car.toml`, `spec/full_car.toml`, issue #24 item 6), their
//! generated T–SFO MPC with the wheelbase preview in closed loop on the spec's roads: every
//! body acceleration the issue names (heave, pitch, and roll for the full car) and every tire
//! load lower than the passive car's on the bump, and on the random road over its 10 seeds
//! with the 95 % interval of the change below zero; every corner's stroke within the
//! designs' ±0.08 m on every seed; and the wheelbase preview between none and a look-ahead
//! sensor on the random road's body accelerations (what the README's rows say).

use std::path::Path;

use verify::controllers::ControllerKind;
use verify::metrics::RunMetrics;
use verify::report::{self, Options, Source};
use verify::{registry, sim};

/// The stroke bound both designs are held to (the half car's soft constraint; the full car
/// costs its strokes per this bound).
const STROKE: f64 = 0.08;

fn check(rel: &str, metrics: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    let spec = spec::load(&path).unwrap_or_else(|d| panic!("{rel}: {d}"));
    let options = Options {
        source: Source::Generated,
        cap: None,
        sweep: false,
    };
    let (report, _) = report::build(&spec, options, |_, _, _, _| {}).unwrap();
    let mut checked = 0;
    for sc in &report.scenarios {
        let passive = &sc.runs[0];
        assert_eq!(passive.controller, ControllerKind::Passive);
        let tsfo = sc
            .runs
            .iter()
            .find(|r| r.controller == ControllerKind::TsfoMpc && r.label.is_none())
            .unwrap();
        for name in metrics {
            let rms = |r: &RunMetrics| r.outputs.iter().find(|o| o.name == *name).unwrap().rms;
            if sc.seeds.len() > 1 {
                let s = sc
                    .output_statistics(ControllerKind::TsfoMpc, name)
                    .and_then(|s| s.vs_passive)
                    .unwrap();
                assert!(
                    s.mean + s.half_width < 0.0,
                    "{rel} {}: {name} {:+.1} ± {:.1} %",
                    sc.scenario,
                    s.mean,
                    s.half_width
                );
            } else {
                assert!(
                    rms(tsfo) < rms(passive),
                    "{rel} {}: {name} {} vs passive {}",
                    sc.scenario,
                    rms(tsfo),
                    rms(passive)
                );
            }
            checked += 1;
        }
        if sc.seeds.len() > 1 {
            // on the random road's body accelerations the wheelbase preview sits between no
            // preview and a look-ahead sensor
            for name in metrics.iter().filter(|m| m.ends_with("_acc")) {
                let change = |label: Option<&str>| {
                    sc.row_statistics(ControllerKind::TsfoMpc, label, name)
                        .and_then(|s| s.vs_passive)
                        .unwrap()
                        .mean
                };
                let none = change(Some("tsfo_mpc, preview none (reference)"));
                let wheelbase = change(None);
                let look_ahead = change(Some("tsfo_mpc, preview look_ahead"));
                assert!(
                    look_ahead < wheelbase && wheelbase < none,
                    "{rel}: {name}: none {none:+.1}, wheelbase {wheelbase:+.1}, look-ahead {look_ahead:+.1} %"
                );
            }
        }
    }
    assert_eq!(
        checked,
        2 * metrics.len(),
        "{rel}: a bump and a random road"
    );
    // every corner's stroke, every seed
    let tsfo = || {
        registry::generated_controllers(&spec)
            .unwrap()
            .into_iter()
            .find(|c| c.kind() == ControllerKind::TsfoMpc)
            .unwrap()
    };
    let mut controller = tsfo();
    let mut runs = 0;
    for scenario in &spec.simulation.scenarios {
        for realization in sim::realizations(scenario) {
            let run = sim::simulate(&spec, &realization, controller.as_mut(), None).unwrap();
            let m = RunMetrics::of(&spec, &run);
            for o in m.outputs.iter().filter(|o| o.name.starts_with("susp_defl")) {
                assert!(
                    o.peak < STROKE,
                    "{rel} {} seed {:?}: {} peaks at {}",
                    scenario.name,
                    realization.road,
                    o.name,
                    o.peak
                );
            }
            runs += 1;
        }
    }
    assert_eq!(runs, 11, "{rel}: the bump and 10 seeds");
}

#[test]
fn the_half_car_improves_heave_pitch_and_both_tire_loads() {
    check(
        "spec/half_car.toml",
        &[
            "heave_acc",
            "pitch_acc",
            "tire_load_front",
            "tire_load_rear",
        ],
    );
}

#[test]
fn the_full_car_improves_heave_pitch_roll_and_every_tire_load() {
    check(
        "spec/full_car.toml",
        &[
            "heave_acc",
            "pitch_acc",
            "roll_acc",
            "tire_load_front_left",
            "tire_load_front_right",
            "tire_load_rear_left",
            "tire_load_rear_right",
        ],
    );
}
