//! The verification keys of a spec: disturbance signals, initial states, seeds,
//! the paper comparison, and the labels and units of the input and disturbance.

mod common;

use common::*;
use spec::{PaperTable, Road, Signal};

/// The state-space example turned into a plant that is not a car: a load torque
/// on a motor (the matrices do not matter here, the keys do).
fn motor(scenarios: &str) -> String {
    let base = edit(
        STATE_SPACE,
        &[(
            "disturbance = \"road_vel\"       # default \"w\"\n\
             input_unit = \"N\"               # labels of tables and plots (default: the names, no unit)\n\
             disturbance_label = \"road velocity\"\n\
             disturbance_unit = \"m/s\"\n",
            "disturbance = \"load_torque\"\ninput_label = \"voltage\"\ninput_unit = \"V\"\n\
             disturbance_label = \"load torque\"\ndisturbance_unit = \"N·m\"\n",
        )],
    );
    let start = base.find("[[simulation.scenario]]").unwrap();
    format!("{}{scenarios}", &base[..start])
}

const SIGNALS: &str = r#"
[[simulation.scenario]]
name = "release"
disturbance = "none"
x0 = [0.01, -0.5]
duration = 1.0

[[simulation.scenario]]
name = "load_step"
disturbance = "step"
amplitude = 0.2
start = 0.3
duration = 1.0

[[simulation.scenario]]
name = "load_pulse"
disturbance = "pulse"
amplitude = -1.5
width = 0.05
duration = 1.0
"#;

#[test]
fn disturbance_signals_initial_states_and_labels_parse() {
    let spec = parses(&motor(SIGNALS));
    let p = &spec.plant;
    assert_eq!(
        (p.inputs[0].described(), p.disturbances[0].described()),
        ("voltage (V)".to_string(), "load torque (N·m)".to_string())
    );
    let sc = &spec.simulation.scenarios;
    assert_eq!(sc[0].road, Road::Signal(Signal::None));
    assert_eq!(sc[0].options.x0, [0.01, -0.5]);
    assert_eq!(
        sc[1].road,
        Road::Signal(Signal::Step {
            amplitude: 0.2,
            start: 0.3
        })
    );
    assert!(sc[1].options.x0.is_empty());
    assert_eq!(
        sc[2].road,
        Road::Signal(Signal::Pulse {
            amplitude: -1.5,
            start: 0.0,
            width: 0.05
        })
    );
}

#[test]
fn quarter_car_labels_default_to_force_and_road_velocity() {
    let spec = parses(VEHICLE);
    assert_eq!(spec.plant.inputs[0].described(), "force (N)");
    assert_eq!(
        spec.plant.disturbances[0].described(),
        "road velocity (m/s)"
    );
    // the state-space default: the names, no unit
    let spec = parses(STATE_SPACE);
    assert_eq!(spec.plant.inputs[0].label, "force");
}

#[test]
fn seeds_as_a_count_or_a_list() {
    let spec = parses(VEHICLE);
    let random = &spec.simulation.scenarios[1];
    assert_eq!(random.options.seeds, (1..=10).collect::<Vec<u64>>());
    assert_eq!(random.options.compare, Some(PaperTable::Liu2024Table8));
    assert_eq!(
        spec.simulation.scenarios[0].options.compare,
        Some(PaperTable::Liu2024Table9)
    );
    assert!(spec.simulation.scenarios[0].options.seeds.is_empty());
    let src = edit(
        VEHICLE,
        &[
            ("seed = 1                       # our choice\n", ""),
            ("seeds = 10 ", "seeds = [7, 3, 11] "),
        ],
    );
    let spec = parses(&src);
    let random = &spec.simulation.scenarios[1];
    assert_eq!(random.options.seeds, [7, 3, 11]);
    assert!(matches!(random.road, Road::Random { seed: 7, .. }));
}

#[test]
fn bad_seeds_are_located() {
    let src = edit(VEHICLE, &[("seeds = 10 ", "seeds = [1, 2] ")]);
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[1].seed",
        &src,
        "seed = ⟪1 ",
    );
    assert!(d.message.contains("both given"), "{d}");
    let src = edit(
        VEHICLE,
        &[
            ("seed = 1                       # our choice\n", ""),
            ("seeds = 10 ", "seeds = [4, 5, 4] "),
        ],
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[1].seeds[2]",
        &src,
        "seeds = [4, 5, ⟪4",
    );
    assert!(d.message.contains("twice"), "{d}");
    let src = edit(VEHICLE, &[("seeds = 10 ", "seeds = 0 ")]);
    assert_error_at(
        &errors(&src),
        "simulation.scenario[1].seeds",
        &src,
        "seeds = ⟪0",
    );
}

#[test]
fn compare_needs_a_quarter_car_and_the_matching_road() {
    let src = edit(
        VEHICLE,
        &[(
            "compare = \"liu2024.table9\"     # print",
            "compare = \"liu2024.table8\"     # print",
        )],
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].compare",
        &src,
        "compare = ⟪\"liu2024.table8\"     # print the paper's Table 9",
    );
    assert!(d.message.contains("random road"), "{d}");
    let src = motor(
        "[[simulation.scenario]]\nname = \"b\"\nroad = \"bump\"\nheight = 0.01\nlength = 1.0\n\
         speed_kmh = 3.6\nduration = 1.0\ncompare = \"liu2024.table9\"\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].compare",
        &src,
        "compare = ⟪\"liu2024.table9\"",
    );
    assert!(d.message.contains("quarter car"), "{d}");
}

#[test]
fn bad_scenarios_are_located() {
    // both drivers
    let src = motor(
        "[[simulation.scenario]]\nname = \"a\"\nroad = \"bump\"\ndisturbance = \"none\"\nduration = 1.0\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].disturbance",
        &src,
        "disturbance = ⟪\"none\"",
    );
    assert!(d.message.contains("not both"), "{d}");
    // an initial-state response without x0
    let src =
        motor("[[simulation.scenario]]\nname = \"a\"\ndisturbance = \"none\"\nduration = 1.0\n");
    let d = errors(&src);
    assert!(
        d.iter().any(|d| d.key == "simulation.scenario[0].x0"),
        "{d:#?}"
    );
    // x0 of the wrong length
    let src = motor(
        "[[simulation.scenario]]\nname = \"a\"\ndisturbance = \"none\"\nx0 = [1.0]\nduration = 1.0\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].x0",
        &src,
        "x0 = ⟪[1.0]",
    );
    assert!(d.message.contains("expected 2"), "{d}");
    // a pulse without width, a step key on a pulse
    let src = motor(
        "[[simulation.scenario]]\nname = \"a\"\ndisturbance = \"pulse\"\namplitude = 1.0\nheight = 2.0\nduration = 1.0\n",
    );
    let d = errors(&src);
    assert!(
        d.iter().any(|d| d.key == "simulation.scenario[0].width"),
        "{d:#?}"
    );
    assert!(
        d.iter().any(|d| d.key == "simulation.scenario[0].height"),
        "{d:#?}"
    );
    // an unknown signal kind
    let src =
        motor("[[simulation.scenario]]\nname = \"a\"\ndisturbance = \"ramp\"\nduration = 1.0\n");
    assert_error_at(
        &errors(&src),
        "simulation.scenario[0].disturbance",
        &src,
        "\"ramp\"",
    );
}

#[test]
fn labels_that_would_break_a_table_are_refused() {
    let src = edit(
        VEHICLE,
        &[(
            "kind = \"quarter_car\"",
            "kind = \"quarter_car\"\ninput_unit = \"N | kN\"",
        )],
    );
    let d = assert_error_at(&errors(&src), "plant.input_unit", &src, "\"N | kN\"");
    assert!(d.message.contains("'|'"), "{d}");
    let long = "x".repeat(41);
    let src = edit(
        VEHICLE,
        &[(
            "kind = \"quarter_car\"",
            &format!("kind = \"quarter_car\"\ninput_label = \"{long}\""),
        )],
    );
    assert_error_at(
        &errors(&src),
        "plant.input_label",
        &src,
        &format!("\"{long}\""),
    );
}

/// ∫w of each signal against closed forms.
#[test]
fn signal_integrals() {
    let step = Signal::Step {
        amplitude: 2.0,
        start: 0.5,
    };
    assert_eq!(step.integral(0.4), 0.0);
    assert!((step.integral(1.5) - 2.0).abs() < 1e-15);
    let pulse = Signal::Pulse {
        amplitude: -3.0,
        start: 0.1,
        width: 0.2,
    };
    assert!((pulse.integral(0.2) + 0.3).abs() < 1e-15);
    assert!((pulse.integral(5.0) + 0.6).abs() < 1e-15);
    // held 1 until t = 1, ramp to 3 at t = 2, held 3: ∫₀³ = 1 + 2 + 3
    let csv = Signal::Csv {
        path: "w.csv".into(),
        samples: vec![(1.0, 1.0), (2.0, 3.0)],
    };
    assert!((csv.integral(3.0) - 6.0).abs() < 1e-12);
    assert!((csv.integral(1.5) - (1.0 + 0.5 * (1.0 + 2.0) * 0.5)).abs() < 1e-12);
    assert_eq!(Signal::None.integral(9.0), 0.0);
    // the knots carry the integral exactly for the piecewise-constant kinds
    let knots = pulse.integral_knots(1.0);
    assert_eq!(knots.len(), 4);
    for (t, v) in knots {
        assert_eq!(v, pulse.integral(t));
    }
}
