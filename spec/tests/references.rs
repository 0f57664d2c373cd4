//! `[mpc.cost] reference`: which cost outputs follow a reference — what parses, and each
//! mistake located at its key.

mod common;

use common::{STATE_SPACE, assert_error_at, edit, errors, parses};

fn with_reference(value: &str) -> String {
    edit(
        STATE_SPACE,
        &[(
            "qdu = 1e-3\n",
            &format!("qdu = 1e-3\nreference = {value}\n"),
        )],
    )
}

#[test]
fn referenced_outputs_are_positions_in_the_cost() {
    // cost outputs are ["velocity", "stroke"]: the stroke is the second
    assert_eq!(
        parses(&with_reference("[\"stroke\"]")).mpc.cost.reference,
        [1]
    );
    assert!(
        parses(STATE_SPACE).mpc.cost.reference.is_empty(),
        "regulation by default"
    );
}

#[test]
fn every_mistake_is_located() {
    let src = with_reference("[\"strok\"]");
    let d = assert_error_at(&errors(&src), "mpc.cost.reference[0]", &src, "\"strok\"");
    assert!(d.to_string().contains("stroke"), "{d}");
    // an output the cost does not weigh
    let src = edit(
        &with_reference("[\"stroke\"]"),
        &[(
            "outputs = [\"velocity\", \"stroke\"]\nq = [1.0, 10.0]",
            "outputs = [\"velocity\"]\nq = [1.0]",
        )],
    );
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference[0]",
        &src,
        "reference = [⟪\"stroke\"",
    );
    assert!(
        d.message.contains("not a cost output") && d.to_string().contains("add `stroke`"),
        "{d}"
    );
    // twice; more references than inputs
    let src = with_reference("[\"stroke\", \"stroke\"]");
    let diags = errors(&src);
    let d = assert_error_at(
        &diags,
        "mpc.cost.reference[1]",
        &src,
        "\"stroke\", ⟪\"stroke\"]",
    );
    assert!(d.message.contains("twice"), "{d}");
    let src = with_reference("[\"stroke\", \"velocity\"]");
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference",
        &src,
        "reference = ⟪[\"stroke\"",
    );
    assert!(d.message.contains("1 input"), "{d}");
}

#[test]
fn the_preview_and_the_range_parse_in_the_order_of_the_references() {
    let src = edit(
        &with_reference("[\"stroke\"]"),
        &[(
            "reference = [\"stroke\"]\n",
            "reference = [\"stroke\"]\nreference_preview = true\nreference_range = [[-0.01, 0.015]]\n",
        )],
    );
    let cost = parses(&src).mpc.cost;
    assert!(cost.reference_preview);
    assert_eq!(cost.reference_range, [[-0.01, 0.015]]);
    let plain = parses(&with_reference("[\"stroke\"]")).mpc.cost;
    assert!(!plain.reference_preview && plain.reference_range.is_empty());
}

#[test]
fn keys_about_references_need_references_and_fit_them() {
    // without `reference`
    let src = edit(
        STATE_SPACE,
        &[("qdu = 1e-3\n", "qdu = 1e-3\nreference_preview = true\n")],
    );
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference_preview",
        &src,
        "reference_preview = ⟪true",
    );
    assert!(
        d.message.contains("no output follows") && d.to_string().contains("add `reference`"),
        "{d}"
    );
    let src = edit(
        STATE_SPACE,
        &[(
            "qdu = 1e-3\n",
            "qdu = 1e-3\nreference_range = [[0.0, 1.0]]\n",
        )],
    );
    assert_error_at(
        &errors(&src),
        "mpc.cost.reference_range",
        &src,
        "reference_range = ⟪[[",
    );
    // `reference_preview = false` without references is harmless
    parses(&edit(
        STATE_SPACE,
        &[("qdu = 1e-3\n", "qdu = 1e-3\nreference_preview = false\n")],
    ));
    // one range per reference, min ≤ max
    let ranged = |range: &str| {
        edit(
            &with_reference("[\"stroke\"]"),
            &[(
                "reference = [\"stroke\"]\n",
                &format!("reference = [\"stroke\"]\nreference_range = {range}\n"),
            )],
        )
    };
    let src = ranged("[[0.0, 0.01], [0.0, 0.01]]");
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference_range",
        &src,
        "reference_range = ⟪[[",
    );
    assert!(d.message.contains("2 ranges, expected 1"), "{d}");
    let src = ranged("[[0.01, -0.01]]");
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference_range[0]",
        &src,
        "[⟪[0.01, -0.01]]",
    );
    assert!(d.message.contains("above its max"), "{d}");
    let src = ranged("[[0.0, nan]]");
    assert_error_at(
        &errors(&src),
        "mpc.cost.reference_range[0][1]",
        &src,
        "⟪nan",
    );
    // beyond the stroke's bound of 0.02 (`mpc.constraints.output[0]`)
    let src = ranged("[[-0.01, 0.03]]");
    let d = assert_error_at(
        &errors(&src),
        "mpc.cost.reference_range[0]",
        &src,
        "[⟪[-0.01, 0.03]]",
    );
    assert!(
        d.message.contains("0.03") && d.message.contains("mpc.constraints.output[0]"),
        "{d}"
    );
}

#[test]
fn set_points_are_one_signal_per_reference() {
    let scenario = "duration = 2.0                 # s\n";
    let with_setpoint = |reference: &str, setpoint: &str| {
        edit(
            &with_reference(reference),
            &[(
                scenario,
                &format!("duration = 2.0\nsetpoint = {setpoint}\n"),
            )],
        )
    };
    let spec = parses(&with_setpoint(
        "[\"stroke\"]",
        "[{ kind = \"step\", time = 0.5, value = 0.01 }]",
    ));
    let s = &spec.simulation.scenarios[0].options.setpoints;
    assert_eq!(
        s,
        &[spec::Setpoint::Step {
            time: 0.5,
            value: 0.01,
            initial: 0.0
        }]
    );
    assert_eq!((s[0].at(0.49), s[0].at(0.5)), (0.0, 0.01));
    let spec = parses(&with_setpoint(
        "[\"stroke\"]",
        "[{ kind = \"ramp\", start = 0.5, end = 1.5, value = 0.02, initial = -0.01 }]",
    ));
    let ramp = &spec.simulation.scenarios[0].options.setpoints[0];
    assert_eq!((ramp.at(0.0), ramp.at(9.0)), (-0.01, 0.02));
    assert!(
        (ramp.at(1.0) - 0.005).abs() < 1e-15,
        "halfway: {}",
        ramp.at(1.0)
    );
    assert_eq!(ramp.extremes(), (-0.01, 0.02));
    let spec = parses(&with_setpoint("[\"stroke\"]", "[0.004]"));
    assert_eq!(
        spec.simulation.scenarios[0].options.setpoints,
        [spec::Setpoint::Constant(0.004)]
    );
    // a set-point where no output follows a reference
    let src = edit(
        STATE_SPACE,
        &[(scenario, "duration = 2.0\nsetpoint = [0.01]\n")],
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint",
        &src,
        "setpoint = ⟪[0.01]",
    );
    assert!(d.message.contains("no output follows a reference"), "{d}");
    // two for one reference
    let src = with_setpoint("[\"stroke\"]", "[0.01, 0.02]");
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint",
        &src,
        "setpoint = ⟪[0.01, 0.02]",
    );
    assert!(
        d.message
            .contains("2 set-points for 1 referenced output (stroke)"),
        "{d}"
    );
    // a bad kind, a missing key, a ramp that ends before it starts, an unknown key
    let src = with_setpoint("[\"stroke\"]", "[{ kind = \"sine\" }]");
    assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint[0].kind",
        &src,
        "\"sine\"",
    );
    let src = with_setpoint("[\"stroke\"]", "[{ kind = \"step\", value = 0.01 }]");
    assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint[0].time",
        &src,
        "{ kind = \"step\", value = 0.01 }",
    );
    let src = with_setpoint(
        "[\"stroke\"]",
        "[{ kind = \"ramp\", start = 1.0, end = 0.5, value = 0.01 }]",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint[0].end",
        &src,
        "end = ⟪0.5",
    );
    assert!(d.message.contains("not after its start"), "{d}");
    let src = with_setpoint(
        "[\"stroke\"]",
        "[{ kind = \"step\", time = 0.5, value = 0.01, peak = 1 }]",
    );
    assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint[0].peak",
        &src,
        "peak",
    );
    let src = with_setpoint(
        "[\"stroke\"]",
        "[{ kind = \"csv\", file = \"missing.csv\" }]",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].setpoint[0].file",
        &src,
        "\"missing.csv\"",
    );
    assert!(d.message.contains("set-point CSV"), "{d}");
    // a CSV beside the spec: time, r
    let dir = std::env::temp_dir().join(format!("setpoint-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("r.csv"), "time, r\n0.0, 0.0\n1.0, 0.02\n").unwrap();
    let src = with_setpoint("[\"stroke\"]", "[{ kind = \"csv\", file = \"r.csv\" }]");
    let spec = spec::parse_str(&src, "test.toml", Some(&dir)).unwrap_or_else(|d| panic!("{d}"));
    let csv = &spec.simulation.scenarios[0].options.setpoints[0];
    assert_eq!((csv.at(-1.0), csv.at(0.5), csv.at(3.0)), (0.0, 0.01, 0.02));
    let _ = std::fs::remove_dir_all(&dir);
}
