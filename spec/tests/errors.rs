//! Bad specs, one per error class: each error is located at the exact
//! line:column (counted independently by `common::position`) and key.

mod common;

use common::{STATE_SPACE, VEHICLE, assert_error_at, edit, errors, parses, position};

#[test]
fn syntax_error_is_located() {
    let src = edit(VEHICLE, &[("mb = 390.0 ", "mb = 390.0 kg ")]);
    let diags = errors(&src);
    assert_eq!(
        diags.len(),
        1,
        "no follow-up error for the same value: {diags:#?}"
    );
    assert!(diags[0].message.starts_with("TOML syntax"), "{diags:#?}");
    assert_eq!(
        (diags[0].line, diags[0].column),
        position(&src, "mb = ⟪390.0 kg")
    );
}

#[test]
fn unknown_key_suggests_the_near_one() {
    let src = edit(VEHICLE, &[("mw = 40.0", "mw = 40.0\nmbb = 1.0")]);
    let d = assert_error_at(&errors(&src), "plant.mbb", &src, "mbb");
    assert_eq!(d.hint.as_deref(), Some("did you mean `mb`?"));
    assert!(d.expected.as_deref().unwrap().contains("`kt`"));
}

#[test]
fn unknown_top_level_key_and_section() {
    let src = edit(
        VEHICLE,
        &[
            ("[sampling]", "[sampling]\n"),
            ("[simulation]  ", "[simulaton]   "),
        ],
    );
    let diags = errors(&src);
    let d = assert_error_at(&diags, "simulaton", &src, "simulaton");
    assert_eq!(d.hint.as_deref(), Some("did you mean `simulation`?"));
}

#[test]
fn wrong_type() {
    let src = edit(VEHICLE, &[("mb = 390.0", "mb = \"390\"")]);
    let d = assert_error_at(&errors(&src), "plant.mb", &src, "\"390\"");
    assert!(d.message.contains("a number"), "{d}");
    assert_eq!(
        d.hint.as_deref(),
        Some("numbers are written without quotes")
    );
}

#[test]
fn missing_value_is_reported_at_its_table() {
    let src = edit(
        VEHICLE,
        &[("kt = 185000.0                  # tire stiffness, N/m\n", "")],
    );
    let d = assert_error_at(&errors(&src), "plant.kt", &src, "[plant]");
    assert!(d.message.contains("missing `kt`"), "{d}");
}

#[test]
fn missing_section_is_reported_at_the_start() {
    let start = VEHICLE.find("[sampling]").unwrap();
    let end = VEHICLE.find("[mpc]").unwrap();
    let src = VEHICLE[..start].to_string() + &VEHICLE[end..];
    let diags = errors(&src);
    let d = diags
        .iter()
        .find(|d| d.key == "sampling")
        .expect("missing [sampling]");
    assert_eq!((d.line, d.column), (1, 1));
}

#[test]
fn non_finite_and_non_positive_parameters() {
    let src = edit(
        VEHICLE,
        &[
            ("mb = 390.0", "mb = -390.0"),
            ("ks = 19500.0", "ks = inf"),
            ("cs = 1900.0", "cs = 0"),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 3, "{diags:#?}");
    assert!(
        assert_error_at(&diags, "plant.mb", &src, "mb = ⟪-390.0")
            .message
            .contains("positive")
    );
    assert!(
        assert_error_at(&diags, "plant.ks", &src, "ks = ⟪inf")
            .message
            .contains("finite")
    );
    assert!(
        assert_error_at(&diags, "plant.cs", &src, "cs = ⟪0")
            .message
            .contains("positive")
    );
}

#[test]
fn nan_is_rejected() {
    let src = edit(VEHICLE, &[("period = 0.01", "period = nan")]);
    assert_error_at(&errors(&src), "sampling.period", &src, "nan");
}

#[test]
fn integers_are_accepted_where_floats_are_expected() {
    let src = edit(
        VEHICLE,
        &[
            ("mb = 390.0", "mb = 390"),
            ("input_max = 3000.0", "input_max = 3_000"),
        ],
    );
    let spec = parses(&src);
    assert_eq!(spec.plant.b[0], [1.0 / 390.0]);
    assert_eq!(spec.mpc.constraints.input_max, [3000.0]);
}

#[test]
fn floats_are_rejected_where_integers_are_expected() {
    let src = edit(
        VEHICLE,
        &[("prediction_horizon = 10", "prediction_horizon = 10.0")],
    );
    let d = assert_error_at(
        &errors(&src),
        "mpc.prediction_horizon",
        &src,
        "prediction_horizon = ⟪10.0",
    );
    assert!(d.message.contains("integer"), "{d}");
}

#[test]
fn control_horizon_must_be_below_prediction_horizon() {
    for nc in ["10", "12"] {
        let src = edit(
            VEHICLE,
            &[("control_horizon = 2 ", &format!("control_horizon = {nc} "))],
        );
        let needle = format!("control_horizon = {nc}");
        let diags = errors(&src);
        let d = diags
            .iter()
            .find(|d| d.key == "mpc.control_horizon")
            .unwrap();
        assert_eq!(
            (d.line, d.column),
            (position(&src, &needle).0, position(&src, &needle).1 + 18)
        );
        assert!(
            d.message.contains("smaller than the prediction horizon"),
            "{d}"
        );
    }
}

#[test]
fn fractional_orders_must_be_in_unit_interval() {
    let src = edit(
        VEHICLE,
        &[
            ("alpha1 = 0.9 ", "alpha1 = 1.2 "),
            ("alpha2 = 0.9 ", "alpha2 = 0.0 "),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 2, "{diags:#?}");
    assert!(
        assert_error_at(&diags, "controllers.tsfo_mpc.alpha1", &src, "alpha1 = ⟪1.2")
            .message
            .contains("(0, 1]")
    );
    assert_error_at(&diags, "controllers.tsfo_mpc.alpha2", &src, "alpha2 = ⟪0.0");
}

#[test]
fn fuzzy_table_shape_and_range() {
    let src = edit(
        VEHICLE,
        &[
            // Table 2 loses its last row.
            (
                "    [0.85, 0.55, 0.28, 0.55, 0.85],\n    [0.66, 0.55, 0.28, 0.55, 0.66],\n]\n\n[[fuzzy.table]]                # Table 3",
                "    [0.85, 0.55, 0.28, 0.55, 0.85],\n]\n\n[[fuzzy.table]]                # Table 3",
            ),
            // Table 3's first row has 4 entries.
            (
                "[0.75, 0.35, 0.23, 0.35, 0.75],\n    [0.94, 0.75",
                "[0.75, 0.35, 0.23, 0.35],\n    [0.94, 0.75",
            ),
            // Table 4 has a value above 1.
            (
                "[0.25, 0.53, 0.89, 0.53, 0.25]",
                "[0.25, 0.53, 1.89, 0.53, 0.25]",
            ),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 3, "{diags:#?}");
    let d = assert_error_at(&diags, "fuzzy.table[0].values", &src, "[\n    [0.66");
    assert!(d.message.contains("4 rows, expected 5"), "{d}");
    let d = assert_error_at(
        &diags,
        "fuzzy.table[1].values[0]",
        &src,
        "[0.75, 0.35, 0.23, 0.35]",
    );
    assert!(d.message.contains("4 entries, expected 5"), "{d}");
    let d = assert_error_at(&diags, "fuzzy.table[2].values[2][2]", &src, "1.89");
    assert!(d.message.contains("[0, 1]"), "{d}");
}

#[test]
fn fuzzy_domain_must_not_be_empty() {
    let src = edit(
        VEHICLE,
        &[("min = -1.2, max = 1.2", "min = 1.2, max = -1.2")],
    );
    let d = assert_error_at(&errors(&src), "fuzzy.columns.max", &src, "max = ⟪-1.2");
    assert!(d.message.contains("greater than min"), "{d}");
}

#[test]
fn fuzzy_weights_exist_and_are_unique() {
    let src = edit(
        VEHICLE,
        &[
            ("weight = \"q3\"", "weight = \"q4\""),
            ("weight = \"qdu\"", "weight = \"q1\""),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 2, "{diags:#?}");
    let d = assert_error_at(&diags, "fuzzy.table[2].weight", &src, "\"q4\"");
    assert!(d.expected.as_deref().unwrap().contains("`qdu`"), "{d}");
    let q1 = src.rfind("\"q1\"").unwrap();
    let d = diags
        .iter()
        .find(|d| d.key == "fuzzy.table[3].weight")
        .unwrap();
    assert_eq!(d.span.start, q1);
    assert!(d.message.contains("already has a table"), "{d}");
}

#[test]
fn tsfo_with_fuzzy_needs_a_fuzzy_section() {
    let start = VEHICLE.find("[fuzzy]").unwrap();
    let end = VEHICLE.find("[simulation]").unwrap();
    let src = VEHICLE[..start].to_string() + &VEHICLE[end..];
    let d = assert_error_at(
        &errors(&src),
        "controllers.tsfo_mpc.fuzzy",
        &src,
        "fuzzy = ⟪true",
    );
    assert!(d.hint.as_deref().unwrap().contains("fuzzy = false"), "{d}");
    // With the scheduling switched off, the same spec is fine.
    let fixed = src.replace("fuzzy = true", "fuzzy = false");
    assert!(parses(&fixed).fuzzy.is_none());
}

#[test]
fn state_space_dimensions_must_agree() {
    let src = edit(
        STATE_SPACE,
        &[
            (
                "[-100.0, -2.0],            # −k/m",
                "[-100.0, -2.0, 0.5],       # −k/m",
            ),
            ("b = [0.0, 0.1] ", "b = [0.0, 0.1, 0.0] "),
            (
                "    [0.0, 1.0],\n]\n# d",
                "    [0.0, 1.0],\n    [1.0, 1.0],\n]\n# d",
            ),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 3, "{diags:#?}");
    assert!(
        assert_error_at(&diags, "plant.a[1]", &src, "[-100.0, -2.0, 0.5]")
            .message
            .contains("3 entries, expected 2")
    );
    assert!(
        assert_error_at(&diags, "plant.b", &src, "[0.0, 0.1, 0.0]")
            .message
            .contains("3 entries, expected 2")
    );
    let c = src.find("c = [").unwrap() + 4;
    let d = diags.iter().find(|d| d.key == "plant.c").unwrap();
    assert_eq!(d.span.start, c);
    assert!(d.message.contains("3 rows, expected 2"), "{d}");
}

#[test]
fn state_and_output_names_are_unique_identifiers() {
    let src = edit(
        STATE_SPACE,
        &[
            (
                "states = [\"stroke\", \"velocity\"]",
                "states = [\"stroke\", \"stroke\"]",
            ),
            (
                "outputs = [\"stroke\", \"velocity\"]",
                "outputs = [\"stroke\", \"Velocity\"]",
            ),
        ],
    );
    let diags = errors(&src);
    let states = src.find("states = [").unwrap();
    let dup = diags.iter().find(|d| d.key == "plant.states[1]").unwrap();
    assert_eq!(dup.span.start, states + "states = [\"stroke\", ".len());
    assert!(dup.message.contains("twice"), "{dup}");
    assert_error_at(&diags, "plant.outputs[1]", &src, "\"Velocity\"");
}

#[test]
fn bounds_must_be_positive() {
    let src = edit(
        VEHICLE,
        &[
            ("input_max = 3000.0", "input_max = 0.0"),
            ("max = 0.06", "max = -0.06"),
        ],
    );
    let diags = errors(&src);
    assert_error_at(
        &diags,
        "mpc.constraints.input_max",
        &src,
        "input_max = ⟪0.0",
    );
    assert_error_at(
        &diags,
        "mpc.constraints.output[0].max",
        &src,
        "max = ⟪-0.06",
    );
}

#[test]
fn unknown_signal_lists_the_available_ones() {
    let src = edit(
        VEHICLE,
        &[(
            "signal = \"susp_defl\"           #",
            "signal = \"susp_deflection\" #",
        )],
    );
    let d = assert_error_at(
        &errors(&src),
        "mpc.constraints.output[0].signal",
        &src,
        "\"susp_deflection\"",
    );
    let hint = d.hint.as_deref().unwrap();
    assert!(
        hint.contains("body_acc, susp_defl, tire_defl, tire_load"),
        "{d}"
    );
}

#[test]
fn unknown_cost_output() {
    let src = edit(
        VEHICLE,
        &[(
            "\"body_acc\", \"susp_defl\", \"tire_defl\"]",
            "\"body_ac\", \"susp_defl\", \"tire_defl\"]",
        )],
    );
    let d = assert_error_at(&errors(&src), "mpc.cost.outputs[0]", &src, "\"body_ac\"");
    assert!(
        d.hint
            .as_deref()
            .unwrap()
            .starts_with("did you mean `body_acc`?"),
        "{d}"
    );
}

#[test]
fn unknown_enum_lists_the_allowed_strings() {
    let src = edit(
        VEHICLE,
        &[("discretization = \"euler\"", "discretization = \"rk4\"")],
    );
    let d = assert_error_at(&errors(&src), "sampling.discretization", &src, "\"rk4\"");
    assert_eq!(d.expected.as_deref(), Some("one of `euler` or `zoh`"));
    let src = edit(VEHICLE, &[("scheme = \"window\"", "scheme = \"windw\"")]);
    let d = assert_error_at(
        &errors(&src),
        "controllers.tsfo_mpc.scheme",
        &src,
        "\"windw\"",
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `window`?"));
}

#[test]
fn lqr_weights_match_the_cost() {
    let src = edit(
        VEHICLE,
        &[
            (
                "q = [50.0, 50.0, 60.0]         # our",
                "q = [50.0, 50.0]               # our",
            ),
            ("r = 0.01", "r = 0.0 "),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 2, "{diags:#?}");
    assert!(
        assert_error_at(&diags, "controllers.lqr.q", &src, "[50.0, 50.0] ")
            .message
            .contains("2 entries, expected 3")
    );
    assert_error_at(&diags, "controllers.lqr.r", &src, "r = ⟪0.0 ");
}

#[test]
fn soft_constraint_weights() {
    let src = edit(
        VEHICLE,
        &[(
            "max = 4300.0",
            "max = 4300.0\nsoft = { linear = -1.0, quadratic = 0.0 }",
        )],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 2, "{diags:#?}");
    assert_error_at(
        &diags,
        "mpc.constraints.output[1].soft.linear",
        &src,
        "-1.0",
    );
    assert_error_at(
        &diags,
        "mpc.constraints.output[1].soft.quadratic",
        &src,
        "quadratic = ⟪0.0",
    );
}

#[test]
fn sweep_references() {
    let src = edit(
        VEHICLE,
        &[
            ("scenario = \"random\"", "scenario = \"randm\""),
            ("q3 = [10.0, 25.0, 235.0]", "q5 = [10.0, 25.0, 235.0]"),
            ("qdu = [0.3, 0.3, 3.0]", "qdu = [0.3, -0.3, 3.0]"),
        ],
    );
    let diags = errors(&src);
    assert_eq!(diags.len(), 3, "{diags:#?}");
    let d = assert_error_at(&diags, "simulation.sweep.scenario", &src, "\"randm\"");
    assert_eq!(d.hint.as_deref(), Some("did you mean `random`?"));
    assert_error_at(&diags, "simulation.sweep.q5", &src, "q5");
    assert_error_at(&diags, "simulation.sweep.qdu[1]", &src, "-0.3");
}

#[test]
fn sweep_controller_must_be_emitted() {
    let src = edit(
        VEHICLE,
        &[
            ("controller = \"tsfo_mpc\"", "controller = \"mpc\""),
            ("[controllers.mpc]  ", "# [controllers.mpc]"),
        ],
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.sweep.controller",
        &src,
        "controller = ⟪\"mpc\"",
    );
    assert!(d.message.contains("does not emit"), "{d}");
}

#[test]
fn plant_step_must_divide_the_period() {
    let src = edit(VEHICLE, &[("plant_step = 0.001", "plant_step = 0.003")]);
    let d = assert_error_at(
        &errors(&src),
        "simulation.plant_step",
        &src,
        "plant_step = ⟪0.003",
    );
    assert!(d.message.contains("does not divide"), "{d}");
    // 0.01 / 0.0025 = 4 (up to rounding) is fine.
    parses(&edit(
        VEHICLE,
        &[("plant_step = 0.001", "plant_step = 0.0025")],
    ));
}

#[test]
fn module_name_must_be_a_rust_identifier() {
    for (name, why) in [
        ("fn", "keyword"),
        ("Vehicle-1", "must start"),
        ("vehicle-1", "contains `-`"),
    ] {
        let src = edit(
            VEHICLE,
            &[("name = \"vehicle\"", &format!("name = \"{name}\""))],
        );
        let d = assert_error_at(&errors(&src), "name", &src, &format!("\"{name}\""));
        assert!(d.message.contains(why), "{d}");
    }
}

#[test]
fn durations_must_be_positive() {
    let src = edit(
        VEHICLE,
        &[
            ("duration = 3.0 ", "duration = -3.0 "),
            ("duration = 10.0", "duration = 0"),
        ],
    );
    let diags = errors(&src);
    assert_error_at(
        &diags,
        "simulation.scenario[0].duration",
        &src,
        "duration = ⟪-3.0",
    );
    assert_error_at(
        &diags,
        "simulation.scenario[1].duration",
        &src,
        "duration = ⟪0 ",
    );
}

#[test]
fn duplicate_scenario_names() {
    let src = edit(VEHICLE, &[("name = \"random\"", "name = \"bump\" ")]);
    let second = src.rfind("\"bump\" ").unwrap();
    let diags = errors(&src);
    let d = diags
        .iter()
        .find(|d| d.key == "simulation.scenario[1].name")
        .expect("duplicate");
    assert_eq!(d.span.start, second);
}

#[test]
fn road_keys_depend_on_the_road_kind() {
    let src = edit(VEHICLE, &[("seed = 1 ", "seed = 1\nheight = 0.07")]);
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[1].height",
        &src,
        "seed = 1\n⟪height",
    );
    assert!(d.message.contains("unknown key"), "{d}");
}

#[test]
fn no_controller_at_all() {
    let start = VEHICLE.find("[controllers.lqr]").unwrap();
    let end = VEHICLE.find("[fuzzy]").unwrap();
    let src = VEHICLE[..start].to_string() + &VEHICLE[end..];
    let diags = errors(&src);
    let d = assert_error_at(&diags, "controllers", &src, "[controllers]");
    assert!(d.message.contains("no controller"), "{d}");
}

#[test]
fn many_errors_are_all_reported_in_order() {
    let src = edit(
        VEHICLE,
        &[
            ("name = \"vehicle\"", "name = \"struct\""),
            ("mw = 40.0", "mw = -40.0"),
            ("control_horizon = 2 ", "control_horizon = 20 "),
            ("alpha1 = 0.9 ", "alpha1 = 2.0 "),
            (
                "sets = 5, membership = \"triangular\" }\ncolumns",
                "sets = 5, membership = \"gauss\" }\ncolumns",
            ),
            ("speed_kmh = 72.0", "speed_kmh = \"fast\""),
            // References are still checked although what they refer to is broken.
            ("signal = \"tire_load\"", "signal = \"tire_lod\""),
            ("scenario = \"random\"", "scenario = \"randon\""),
            ("weight = \"qdu\"", "weight = \"qdd\""),
        ],
    );
    let diags = errors(&src);
    let keys: Vec<&str> = diags.iter().map(|d| d.key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "name",
            "plant.mw",
            "mpc.control_horizon",
            "mpc.constraints.output[1].signal",
            "controllers.tsfo_mpc.alpha1",
            "fuzzy.rows.membership",
            "fuzzy.table[3].weight",
            "simulation.scenario[1].speed_kmh",
            "simulation.sweep.scenario",
        ]
    );
    let lines: Vec<usize> = diags.iter().map(|d| d.line).collect();
    assert!(lines.windows(2).all(|w| w[0] < w[1]), "{lines:?}");
}

#[test]
fn rendering_looks_like_rustc() {
    let src = edit(VEHICLE, &[("mw = 40.0", "mw = 40.0\nmbb = 1.0")]);
    let diags = spec::parse_str(&src, "spec/vehicle.toml", None).unwrap_err();
    let (line, _) = position(&src, "mbb = 1.0");
    let text = diags.to_string();
    let expected = format!(
        "error[plant.mbb]: unknown key `mbb` in [plant]\n  --> spec/vehicle.toml:{line}:1\n   |\n{line} | mbb = 1.0                      # unsprung mass, kg\n   | ^^^\n   = expected: one of `kind`, `mb`, `mw`, `ks`, `cs`, `kt`, `input_label`, `input_unit`, `disturbance_label` or `disturbance_unit`\n   = hint: did you mean `mb`?\n\nerror: the spec has 1 error"
    );
    assert_eq!(text, expected);
}

/// A state-space plant of more than `MAX_STATES` states or `MAX_OUTPUTS` outputs is refused
/// at its list, with the limit; one at the limit is not refused for its size.
#[test]
fn plant_sizes_are_limited_at_their_key() {
    let names = |prefix: &str, n: usize| {
        let list: Vec<String> = (0..n).map(|i| format!("\"{prefix}{i}\"")).collect();
        format!("[{}]", list.join(", "))
    };
    let too_many = edit(
        STATE_SPACE,
        &[(
            "states = [\"stroke\", \"velocity\"]",
            &format!("states = {}", names("s", spec::MAX_STATES + 1)),
        )],
    );
    let diags = errors(&too_many);
    let d = assert_error_at(&diags, "plant.states", &too_many, "states = ⟪[\"s0\"");
    assert!(
        d.message
            .contains(&format!("has {} names", spec::MAX_STATES + 1)),
        "{d}"
    );
    assert_eq!(
        d.expected.as_deref(),
        Some(format!("at most {} states", spec::MAX_STATES).as_str())
    );
    let outputs = edit(
        STATE_SPACE,
        &[(
            "outputs = [\"stroke\", \"velocity\"]",
            &format!("outputs = {}", names("y", spec::MAX_OUTPUTS + 1)),
        )],
    );
    let diags = errors(&outputs);
    let d = assert_error_at(&diags, "plant.outputs", &outputs, "outputs = ⟪[\"y0\"");
    assert!(d.expected.as_deref().unwrap().contains("outputs"), "{d}");
    // at the limit the list itself is fine (the matrices are what is then wrong)
    let at_limit = edit(
        STATE_SPACE,
        &[(
            "states = [\"stroke\", \"velocity\"]",
            &format!("states = {}", names("s", spec::MAX_STATES)),
        )],
    );
    assert!(errors(&at_limit).iter().all(|d| d.key != "plant.states"));
}
