//! `verify tune` on a spec the test writes itself (the paper's car with short runs):
//! the search never returns worse than the spec's own design, is deterministic, writes a
//! spec that parses to the tuned values, and names the constraint an impossible goal
//! leaves unmet; robust tuning judges each scenario by the worst or the mean over the model
//! and the plant variations (each ratio against its own closed-loop run); a weight that is 0
//! in the spec is searched from its floor.

use std::path::Path;

use spec::Weight;
use verify::controllers::ControllerKind;
use verify::tune::{self, Knob, Settings};

/// The shipped paper spec with its runs shortened (bump 1.5 s, random road 2 s).
fn short_spec_text() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/vehicle.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text
        .replace("duration = 3.0", "duration = 1.5")
        .replace("duration = 10.0", "duration = 2.0")
        .replace("name = \"vehicle\"", "name = \"tune_test_car\"");
    assert!(text.contains("duration = 1.5") && text.contains("duration = 2.0"));
    text
}

fn settings(evaluations: usize, hold: &[&str]) -> Settings {
    Settings {
        controller: ControllerKind::TsfoMpc,
        minimize: "body_acc".into(),
        hold: hold.iter().map(|s| s.to_string()).collect(),
        hold_ratio: 1.0,
        seeds: 2,
        seed: 1,
        evaluations,
        knobs: vec![Knob::Weight(Weight::Qu(0)), Knob::Gain(3)],
        alpha_range: (0.5, 1.0),
        np_range: (5, 20),
        decades: 2.0,
        robust: None,
        variations: Vec::new(),
        zero_floor: None,
    }
}

#[test]
fn search_improves_is_deterministic_and_writes_the_tuned_spec() {
    let text = short_spec_text();
    let spec = spec::parse_str(&text, "tune_test_car.toml", None).unwrap();
    let s = settings(10, &["tire_load"]);
    let a = tune::tune(&spec, &s).unwrap();
    assert!(
        a.best.score <= a.start.score,
        "{} > {}",
        a.best.score,
        a.start.score
    );
    assert!(!a.history.is_empty() && a.history.len() <= s.evaluations);
    assert_eq!(a.refused, 0);
    // the fourth table's gain is named after the weight it schedules, in the summary too
    let scheduled = spec.fuzzy.as_ref().unwrap().tables[3].weight;
    let scheduled = spec.plant.weight_name(scheduled);
    assert_eq!(
        a.knob_names,
        ["qu".to_string(), format!("gain({scheduled})")]
    );
    assert!(
        tune::summary(&a).contains(&format!("| gain({scheduled}) |")),
        "{}",
        tune::summary(&a)
    );
    let b = tune::tune(&spec, &s).unwrap();
    assert_eq!(
        a.best, b.best,
        "the same settings must give the same design"
    );

    let tuned = tune::tuned_spec(
        &text,
        &spec.plant.input_names(),
        &spec.mpc.cost,
        s.controller,
        &s.knobs,
        &a.best.values,
        "tuned_car",
    )
    .unwrap();
    let parsed = spec::parse_str(&tuned, "tuned.toml", None).unwrap();
    assert_eq!(parsed.name, "tuned_car");
    assert_eq!(parsed.mpc.cost.qu, [a.best.values[0]]);
    assert_eq!(
        parsed.fuzzy.as_ref().unwrap().tables[3].gain,
        a.best.values[1]
    );
    // nothing else moved
    let mut expected = spec.clone();
    expected.name = "tuned_car".into();
    tune::set(
        &mut expected,
        s.controller,
        Knob::Weight(Weight::Qu(0)),
        a.best.values[0],
    );
    tune::set(&mut expected, s.controller, Knob::Gain(3), a.best.values[1]);
    assert_eq!(parsed.mpc, expected.mpc);
    assert_eq!(parsed.fuzzy, expected.fuzzy);
    assert_eq!(parsed.controllers, expected.controllers);
    // re-running the written design gives the recorded ratios
    let again = tune::tune(
        &parsed,
        &Settings {
            evaluations: 0,
            ..s.clone()
        },
    )
    .unwrap();
    assert_eq!(again.start.ratios, a.best.ratios);
}

#[test]
fn an_impossible_goal_ends_with_the_unmet_constraint() {
    let text = short_spec_text();
    let spec = spec::parse_str(&text, "tune_test_car.toml", None).unwrap();
    // body acceleration held to passive while minimizing it is fine; holding the
    // deflection to passive on the bump is what this paper design cannot do with qu alone
    let s = Settings {
        knobs: vec![Knob::Weight(Weight::Qu(0))],
        decades: 0.5,
        ..settings(6, &["susp_defl"])
    };
    let o = tune::tune(&spec, &s).unwrap();
    let unmet = o.unmet();
    assert!(!o.best.feasible);
    assert!(
        unmet
            .iter()
            .any(|u| u.contains("susp_defl") && u.contains("bump")),
        "{unmet:?}"
    );
    assert!(tune::summary(&o).contains("not met by the best design found"));
}

#[test]
fn pareto_front_keeps_only_non_dominated_designs() {
    let e = |r: [f64; 2]| tune::Evaluation {
        values: vec![],
        ratios: vec![r.to_vec()],
        plants: vec![],
        objective: r[0],
        score: r[0],
        feasible: true,
    };
    let all = [
        e([0.9, 1.1]),
        e([1.0, 0.9]),
        e([1.0, 1.2]),
        e([0.8, 1.3]),
        e([0.9, 1.1]),
    ];
    // [1.0, 1.2] is dominated by [0.9, 1.1]; equal designs don't dominate each other
    assert_eq!(tune::pareto(&all), vec![0, 1, 3, 4]);
}

#[test]
fn nominal_weights_at_rest_are_the_fuzzy_layer_at_rest() {
    // a 3 × 3 scheduler: at rest (zero deflection and acceleration) each input sits on its
    // middle set's peak, so the weight is gain × the centre value — a closed form
    let text = short_spec_text().replace("sets = 5", "sets = 3");
    let three = "values = [\n    [0.2, 0.4, 0.6],\n    [0.3, 0.7, 0.9],\n    [0.1, 0.5, 0.8],\n]";
    let mut text = text;
    while let Some(start) = text.find("values = [\n    [") {
        let end = start + text[start..].find("\n]").unwrap() + 2;
        text.replace_range(start..end, &three.replace("values", "VALUES"));
    }
    let text = text.replace("VALUES", "values");
    let spec = spec::parse_str(&text, "tune_test_car.toml", None).unwrap();
    let knobs = [Knob::Gain(0), Knob::Gain(1)];
    let values = [12.5, 333.0];
    let tied = tune::nominal_at_rest(&spec, ControllerKind::TsfoMpc, &knobs, &values);
    let tables = &spec.fuzzy.as_ref().unwrap().tables;
    assert_eq!(tied.len(), tables.len());
    for ((knob, v), table) in tied.iter().zip(tables) {
        let gain = match table.weight {
            spec::Weight::Q(0) => 12.5,
            spec::Weight::Q(1) => 333.0,
            _ => table.gain,
        };
        let expected = tune::round4(gain * 0.7);
        assert!(
            (v - expected).abs() <= 1e-12 * expected,
            "{knob:?}: {v} vs {expected}"
        );
    }
    // written into the spec, plain MPC's weights are then what the fuzzy layer gives at rest
    let mut all_knobs = knobs.to_vec();
    let mut all_values = values.to_vec();
    all_knobs.extend(tied.iter().map(|(k, _)| *k));
    all_values.extend(tied.iter().map(|(_, v)| *v));
    let written = tune::tuned_spec(
        &text,
        &spec.plant.input_names(),
        &spec.mpc.cost,
        ControllerKind::TsfoMpc,
        &all_knobs,
        &all_values,
        "tied",
    )
    .unwrap();
    let parsed = spec::parse_str(&written, "tied.toml", None).unwrap();
    let rest = verify::fuzzy::Scheduler::new(&parsed)
        .unwrap()
        .weights(&[0.0; 4], &[0.0]);
    let nominal = parsed.mpc.cost.weight_vector();
    for (a, b) in rest.iter().zip(&nominal) {
        assert!(
            (a / b - 1.0).abs() < 1e-3,
            "rest {rest:?} vs nominal {nominal:?}"
        );
    }
    // a controller without a fuzzy layer ties nothing
    assert!(tune::nominal_at_rest(&spec, ControllerKind::Mpc, &knobs, &values).is_empty());
}

#[allow(dead_code)] // the search runs on the pair alone
mod pair;

/// A plant of two inputs (two masses side by side, `qu` given as a table by input name):
/// each input's `qu` is its own knob, named after the input; the search never ends worse
/// than the spec's design, and the tuned spec holds each input's tuned value under its name
/// (the untuned input's as the spec wrote it).
#[test]
fn each_input_s_weight_is_its_own_knob() {
    let text = pair::pair("tune_pair", "f64");
    let spec = spec::parse_str(&text, "tune_pair.toml", None).unwrap();
    let knobs = Settings::default_knobs(&spec, ControllerKind::Mpc);
    let names: Vec<String> = knobs.iter().map(|k| k.name(&spec)).collect();
    assert_eq!(
        names,
        [
            "q1",
            "q2",
            "q3",
            "q4",
            "qu_left",
            "qu_right",
            "qdu_left",
            "qdu_right"
        ]
    );
    let s = Settings {
        controller: ControllerKind::Mpc,
        minimize: "s2".into(),
        hold: vec!["s1".into()],
        knobs: vec![Knob::Weight(Weight::Qu(1))],
        evaluations: 8,
        ..settings(8, &[])
    };
    let a = tune::tune(&spec, &s).unwrap();
    assert_eq!(a.knob_names, ["qu_right"]);
    assert!(a.best.score <= a.start.score, "{a:?}");
    assert!(a.history.iter().any(|e| e.values != a.start.values));
    let tuned = tune::tuned_spec(
        &text,
        &spec.plant.input_names(),
        &spec.mpc.cost,
        s.controller,
        &s.knobs,
        &a.best.values,
        "tuned_pair",
    )
    .unwrap();
    let parsed = spec::parse_str(&tuned, "tuned_pair.toml", None).unwrap();
    assert_eq!(parsed.mpc.cost.qu, [spec.mpc.cost.qu[0], a.best.values[0]]);
    assert_eq!(parsed.mpc.cost.qdu, spec.mpc.cost.qdu);
    let mut expected = spec.clone();
    expected.name = "tuned_pair".into();
    tune::set(&mut expected, s.controller, s.knobs[0], a.best.values[0]);
    assert_eq!(parsed.mpc, expected.mpc);
}

/// The short paper car with two plant variations: 30 % heavier (every scenario), a 10 ms
/// actuator lag (the bump only).
fn robust_spec_text() -> String {
    format!(
        "{}\n[[simulation.variation]]\nname = \"heavy\"\nplant = {{ mb = {{ factor = 1.3 }} }}\n\n[[simulation.variation]]\nname = \"slow\"\nscenarios = [\"bump\"]\nactuator_lag = 0.01\n",
        short_spec_text()
    )
}

/// Each robust ratio is the worst or the mean over the model and the varied plants of that
/// scenario, each plant's ratio what a closed-loop run of the candidate and of passive on that
/// plant gives (recomputed here with the simulator and the reference controller); the model's
/// own ratios are the non-robust search's.
#[test]
fn robust_ratios_are_the_worst_and_the_mean_over_the_plants() {
    use verify::controllers::Passive;
    use verify::metrics::RunMetrics;
    use verify::reference_controllers::ReferenceMpc;
    use verify::sim;
    let spec = spec::parse_str(&robust_spec_text(), "robust.toml", None).unwrap();
    let s = Settings {
        knobs: vec![Knob::Weight(Weight::Qu(0))],
        ..settings(0, &["tire_load"])
    };
    let nominal = tune::tune(&spec, &s).unwrap();
    let worst = tune::tune(
        &spec,
        &Settings {
            robust: Some(tune::Robust::Worst),
            ..s.clone()
        },
    )
    .unwrap();
    let mean = tune::tune(
        &spec,
        &Settings {
            robust: Some(tune::Robust::Mean),
            ..s.clone()
        },
    )
    .unwrap();
    assert!(nominal.start.plants.is_empty() && nominal.plants.is_empty());
    assert_eq!(
        worst.plants,
        [
            vec![
                "model".to_string(),
                "heavy: mb = 507.0 (×1.3)".into(),
                "slow: lag 10.00 ms".into()
            ],
            vec!["model".to_string(), "heavy: mb = 507.0 (×1.3)".into()],
        ]
    );
    let plants = &worst.start.plants;
    assert_eq!(plants, &mean.start.plants);
    for (g, group) in plants.iter().enumerate() {
        assert_eq!(group[0], nominal.start.ratios[g], "the model's ratios");
        for m in 0..2 {
            let max = group.iter().map(|p| p[m]).fold(f64::NEG_INFINITY, f64::max);
            let avg = group.iter().map(|p| p[m]).sum::<f64>() / group.len() as f64;
            assert_eq!(worst.start.ratios[g][m], max);
            assert_eq!(mean.start.ratios[g][m], avg);
        }
    }
    // the heavy car's ratios, recomputed: the candidate (the spec's design) and passive on the
    // plant of mb = 1.3 × 390, the random road on seeds 1 and 2
    let heavy = spec
        .plant
        .with_parameters(&[("mb".into(), 390.0 * 1.3)])
        .unwrap();
    let none = verify::sim::Actuator::default();
    let rms = |c: &mut dyn verify::controllers::Controller, sc: &spec::Scenario| {
        let run = sim::simulate_on(&spec, &heavy, none, sc, c, None).unwrap();
        let m = RunMetrics::of(&spec, &run);
        ["body_acc", "tire_load"].map(|o| m.output(o).unwrap().rms)
    };
    for (g, seeds) in [(0usize, vec![None]), (1, vec![Some(1u64), Some(2)])] {
        let mut sum = [0.0; 2];
        for seed in &seeds {
            let mut sc = spec.simulation.scenarios[g].clone();
            if let Some(seed) = seed {
                sc.road = sc.road.with_seed(*seed);
            }
            let mut c = ReferenceMpc::new(&spec, ControllerKind::TsfoMpc).unwrap();
            let ours = rms(&mut c, &sc);
            let passive = rms(&mut Passive { m: 1 }, &sc);
            for m in 0..2 {
                sum[m] += ours[m] / passive[m];
            }
        }
        for m in 0..2 {
            let expected = sum[m] / seeds.len() as f64;
            let got = plants[g][1][m];
            assert!(
                (got - expected).abs() <= 1e-12 * expected,
                "group {g}, metric {m}: {got} vs {expected}"
            );
        }
    }
    // the heavy car and the lag do change the ratios, and the worst is at least the mean
    assert!(plants[0].windows(2).all(|w| w[0] != w[1]));
    for (w, m) in worst
        .start
        .ratios
        .iter()
        .flatten()
        .zip(mean.start.ratios.iter().flatten())
    {
        assert!(w >= m);
    }
    assert!(tune::summary(&worst).contains("| bump | slow: lag 10.00 ms |"));
    // a variation the spec does not have is refused by name
    let e = tune::tune(
        &spec,
        &Settings {
            robust: Some(tune::Robust::Worst),
            variations: vec!["haevy".into()],
            ..s.clone()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no plant variation `haevy`"), "{e}");
}

/// A robust search never ends worse (by its robust score) than the spec's design, and only
/// over the variations it names.
#[test]
fn a_robust_search_improves_its_robust_score() {
    let spec = spec::parse_str(&robust_spec_text(), "robust.toml", None).unwrap();
    let s = Settings {
        knobs: vec![Knob::Weight(Weight::Qu(0))],
        robust: Some(tune::Robust::Worst),
        variations: vec!["heavy".into()],
        ..settings(6, &["tire_load"])
    };
    let o = tune::tune(&spec, &s).unwrap();
    assert!(
        o.best.score <= o.start.score,
        "{} > {}",
        o.best.score,
        o.start.score
    );
    assert!(o.history.iter().any(|e| e.values != o.start.values));
    assert_eq!(o.plants[0].len(), 2, "the model and the heavy car only");
    assert!(o.history.iter().all(|e| e.plants.len() == 2));
}

/// The search maps a zero weight's coordinate to `floor · 10^θ`, 0 at the bottom of the range.
#[test]
fn a_zero_weight_maps_to_its_floor_and_to_zero() {
    assert_eq!(tune::weight_at(0.0, 0.0, 1e-3, 2.0), 1e-3);
    assert_eq!(tune::weight_at(1.0, 0.0, 1e-3, 2.0), 1e-2);
    assert_eq!(tune::weight_at(-2.0, 0.0, 1e-3, 2.0), 0.0);
    assert_eq!(tune::weight_at(-5.0, 0.0, 1e-3, 2.0), 0.0);
    assert_eq!(
        tune::weight_at(-1.9, 0.0, 1e-3, 2.0),
        tune::round4(1e-3 * 10f64.powf(-1.9))
    );
    assert_eq!(
        tune::weight_at(3.0, 0.0, 1e-3, 2.0),
        1e-1,
        "held within the decades"
    );
    // a positive weight as before, and never 0
    assert_eq!(tune::weight_at(-5.0, 2.0, 1e-3, 2.0), 0.02);
    assert_eq!(
        tune::weight_at(0.5, 2.0, 1e-3, 2.0),
        tune::round4(2.0 * 10f64.powf(0.5))
    );
}

/// A search starting from `qu = 0` runs (it used to be refused): the spec's design first,
/// then the simplex from the floor — `--zero-floor` or, by default, the smallest positive
/// weight of the cost (here `qdu = 1.5`).
#[test]
fn a_search_can_start_from_a_zero_weight() {
    let text = short_spec_text().replace("qu = 0.01\n", "qu = 0.0\n");
    let spec = spec::parse_str(&text, "zero.toml", None).unwrap();
    assert_eq!(spec.mpc.cost.qu, [0.0]);
    assert_eq!(tune::default_zero_floor(&spec), Some(1.5));
    for (floor, first) in [(Some(1e-3), 1e-3), (None, 1.5)] {
        let s = Settings {
            knobs: vec![Knob::Weight(Weight::Qu(0))],
            zero_floor: floor,
            ..settings(4, &["tire_load"])
        };
        let o = tune::tune(&spec, &s).unwrap();
        assert_eq!(o.start.values, [0.0], "the spec's own design");
        assert_eq!(
            o.history[0].values,
            [first],
            "the simplex starts at the floor"
        );
        for e in &o.history {
            let v = e.values[0];
            assert!(
                v == 0.0 || (first * 1e-2 * 0.999..=first * 1e2 * 1.001).contains(&v),
                "{v}"
            );
        }
        assert!(o.best.score <= o.start.score);
    }
    let none = text
        .replace(
            "q = [50.0, 50.0, 60.0]         # q1, q2, q3",
            "q = [0.0, 0.0, 0.0]",
        )
        .replace("qdu = 1.5\n", "qdu = 0.0\n");
    let spec = spec::parse_str(&none, "none.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let e = tune::tune(
        &spec,
        &Settings {
            knobs: vec![Knob::Weight(Weight::Qu(0))],
            ..settings(2, &["tire_load"])
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("--zero-floor"), "{e}");
}
