//! `[[simulation.variation]]`: what parses, and each mistake located at its key (line:column
//! counted independently by `common::position`).

mod common;

use common::{STATE_SPACE, VEHICLE, assert_error_at, edit, errors, parses};
use spec::{Amount, Quantity, VariationSampling};

/// The paper spec with `variations` appended (TOML text).
fn with(variations: &str) -> String {
    format!("{VEHICLE}\n{variations}")
}

#[test]
fn every_form_of_a_variation_parses() {
    let spec = parses(&with(
        r#"
[[simulation.variation]]
name = "loaded"
plant = { mb = { factor = 1.2 }, kt = 200000.0 }

[[simulation.variation]]
name = "mass_grid"
scenarios = ["bump"]
plant = { mb = { factor_min = 0.8, factor_max = 1.2 }, cs = { min = 1500.0, max = 2300.0 } }
grid = 3

[[simulation.variation]]
name = "actuator"
actuator_lag = 0.005
actuator_delay = { min = 0, max = 2 }
speed_kmh = { min = 20.0, max = 60.0 }
scenarios = ["random", "bump"]
samples = 12
seed = 7
"#,
    ));
    let v = &spec.simulation.variations;
    assert_eq!(v.len(), 3);
    assert_eq!(v[0].name, "loaded");
    assert_eq!(v[0].key, "simulation.variation[0]");
    assert_eq!(v[0].scenarios, [0, 1], "every scenario by default");
    assert_eq!(v[0].sampling, VariationSampling::Single);
    let mb = v[0]
        .quantities
        .iter()
        .find(|q| q.quantity == Quantity::Parameter("mb".into()))
        .unwrap();
    assert_eq!(mb.amount, Amount::Factor(1.2));
    assert_eq!(mb.key, "simulation.variation[0].plant.mb");
    assert!(
        v[0].quantities
            .iter()
            .any(|q| q.quantity == Quantity::Parameter("kt".into())
                && q.amount == Amount::Value(200000.0))
    );
    assert_eq!(v[1].scenarios, [0]);
    assert_eq!(v[1].sampling, VariationSampling::Grid { points: 3 });
    assert!(v[1].quantities.iter().all(|q| q.amount.is_range()));
    assert_eq!(v[2].scenarios, [1, 0], "in the order written");
    assert_eq!(
        v[2].sampling,
        VariationSampling::MonteCarlo {
            samples: 12,
            seed: 7
        }
    );
    let kinds: Vec<&Quantity> = v[2].quantities.iter().map(|q| &q.quantity).collect();
    assert_eq!(
        kinds,
        [
            &Quantity::Speed,
            &Quantity::ActuatorLag,
            &Quantity::ActuatorDelay
        ]
    );
    // the speed is kept in m/s, as the scenarios' are
    assert_eq!(
        v[2].quantities[0].amount,
        Amount::Range {
            min: 20.0 / 3.6,
            max: 60.0 / 3.6
        }
    );
    assert_eq!(
        v[2].quantities[2].amount,
        Amount::Range { min: 0.0, max: 2.0 }
    );
}

#[test]
fn a_parameter_the_plant_does_not_have_is_located() {
    let src = with("[[simulation.variation]]\nname = \"v\"\nplant = { sprung_mass = 400.0 }\n");
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].plant.sprung_mass",
        &src,
        "sprung_mass",
    );
    assert!(d.message.contains("no parameter `sprung_mass`"), "{d}");
    assert!(d.expected.as_deref().unwrap().contains("`mb`"), "{d}");
    let src = with("[[simulation.variation]]\nname = \"v\"\nplant = { mbb = 400.0 }\n");
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].plant.mbb",
        &src,
        "mbb",
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `mb`?"));
}

#[test]
fn a_range_with_min_above_max_is_located() {
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nplant = { ks = { min = 25000.0, max = 15000.0 } }\ngrid = 3\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].plant.ks.min",
        &src,
        "25000.0",
    );
    assert!(d.message.contains("greater than `max`"), "{d}");
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nplant = { ks = { factor_min = 1.2, factor_max = 0.8 } }\ngrid = 3\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].plant.ks.factor_min",
        &src,
        "factor_min = ⟪1.2",
    );
    assert!(d.message.contains("greater than `factor_max`"), "{d}");
}

#[test]
fn a_grid_larger_than_the_limit_is_located() {
    let src = with(
        r#"[[simulation.variation]]
name = "v"
plant = { mb = { factor_min = 0.8, factor_max = 1.2 }, ks = { factor_min = 0.8, factor_max = 1.2 }, kt = { factor_min = 0.9, factor_max = 1.1 } }
grid = 5
"#,
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].grid",
        &src,
        "grid = ⟪5",
    );
    assert!(d.message.contains("125 plants"), "{d}");
    assert!(d.message.contains("more than 100"), "{d}");
    // a delay range takes every whole number of periods: 4 × 30 = 120
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nactuator_delay = { min = 0, max = 3 }\nactuator_lag = { min = 0.0, max = 0.01 }\ngrid = 30\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].grid",
        &src,
        "grid = ⟪30",
    );
    assert!(d.message.contains("120 plants"), "{d}");
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nactuator_lag = { min = 0.0, max = 0.01 }\nsamples = 101\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].samples",
        &src,
        "101",
    );
    assert!(d.message.contains("between 1 and 100"), "{d}");
}

#[test]
fn a_negative_time_constant_is_located() {
    let src = with("[[simulation.variation]]\nname = \"v\"\nactuator_lag = -0.005\n");
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].actuator_lag",
        &src,
        "-0.005",
    );
    assert!(d.message.contains("not allowed"), "{d}");
    assert!(d.expected.as_deref().unwrap().contains("≥ 0"), "{d}");
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nactuator_lag = { min = -0.01, max = 0.01 }\ngrid = 3\n",
    );
    assert_error_at(
        &errors(&src),
        "simulation.variation[0].actuator_lag.min",
        &src,
        "-0.01",
    );
    // a delay is a whole number of periods
    let src = with("[[simulation.variation]]\nname = \"v\"\nactuator_delay = 1.5\n");
    assert_error_at(
        &errors(&src),
        "simulation.variation[0].actuator_delay",
        &src,
        "actuator_delay = ⟪1.5",
    );
}

#[test]
fn a_factor_that_makes_a_mass_non_positive_is_located() {
    let src = with("[[simulation.variation]]\nname = \"v\"\nplant = { mw = { factor = -1.0 } }\n");
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].plant.mw",
        &src,
        "{ factor = -1.0 }",
    );
    assert!(d.message.contains("factor -1"), "{d}");
}

#[test]
fn ranges_and_their_sampling_go_together() {
    // a range without a grid or a draw
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nplant = { mb = { factor_min = 0.8, factor_max = 1.2 } }\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0]",
        &src,
        "[[simulation.variation]]",
    );
    assert!(d.message.contains("does not say how to sample"), "{d}");
    // a grid without a range
    let src = with("[[simulation.variation]]\nname = \"v\"\nplant = { mb = 400.0 }\ngrid = 3\n");
    assert_error_at(
        &errors(&src),
        "simulation.variation[0].grid",
        &src,
        "grid = ⟪3",
    );
    // both
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nactuator_lag = { min = 0.0, max = 0.01 }\ngrid = 3\nsamples = 4\n",
    );
    assert_error_at(
        &errors(&src),
        "simulation.variation[0].samples",
        &src,
        "samples = ⟪4",
    );
    // nothing changed
    let src = with("[[simulation.variation]]\nname = \"v\"\n");
    assert_error_at(
        &errors(&src),
        "simulation.variation[0]",
        &src,
        "[[simulation.variation]]",
    );
}

#[test]
fn scenario_names_and_speeds_are_checked() {
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nscenarios = [\"bmp\"]\nactuator_lag = 0.01\n",
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].scenarios",
        &src,
        "\"bmp\"",
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `bump`?"));
    // a disturbance signal is a function of time: no speed
    let signal = edit(
        STATE_SPACE,
        &[(
            "road = \"bump\"\nheight = 0.03                  # m\nlength = 0.5                   # m\nspeed_kmh = 3.6                # 1 m/s\n",
            "disturbance = \"step\"\namplitude = 1.0\n",
        )],
    );
    let src = format!("{signal}\n[[simulation.variation]]\nname = \"v\"\nspeed_kmh = 40.0\n");
    let d = assert_error_at(
        &errors(&src),
        "simulation.variation[0].speed_kmh",
        &src,
        "speed_kmh = ⟪40.0",
    );
    assert!(d.message.contains("no speed"), "{d}");
    // two variations of one name
    let src = with(
        "[[simulation.variation]]\nname = \"v\"\nactuator_lag = 0.01\n\n[[simulation.variation]]\nname = \"v\" # again\nactuator_lag = 0.02\n",
    );
    assert_error_at(
        &errors(&src),
        "simulation.variation[1].name",
        &src,
        "\"v\" # again",
    );
}

#[test]
fn a_state_space_entry_is_a_quoted_key() {
    let src = format!(
        "{STATE_SPACE}\n[[simulation.variation]]\nname = \"v\"\nplant = {{ \"a[1][0]\" = {{ factor = 1.1 }} }}\n"
    );
    let spec = parses(&src);
    let q = &spec.simulation.variations[0].quantities[0];
    assert_eq!(q.quantity, Quantity::Parameter("a[1][0]".into()));
    assert_eq!(
        spec.plant.parameter("a[1][0]").unwrap().0,
        spec.plant.a[1][0]
    );
    let src = format!(
        "{STATE_SPACE}\n[[simulation.variation]]\nname = \"v\"\nplant = {{ \"a[5][0]\" = 1.0 }}\n"
    );
    let d = errors(&src);
    assert!(
        d.iter()
            .any(|d| d.message.contains("no parameter `a[5][0]`")),
        "{d:#?}"
    );
}

/// The example of spec/README.md, "Plant variations", parses as it reads.
#[test]
fn the_readme_example_parses() {
    let readme = include_str!("../README.md");
    let start = readme
        .find("```toml\n[[simulation.variation]]")
        .expect("the README's example")
        + "```toml\n".len();
    let end = start + readme[start..].find("```").unwrap();
    let spec = parses(&with(&readme[start..end]));
    let v = &spec.simulation.variations;
    assert_eq!(v.len(), 3);
    assert_eq!(v[0].sampling, VariationSampling::Grid { points: 5 });
    assert_eq!(v[1].scenarios, [0]);
    assert_eq!(
        v[2].sampling,
        VariationSampling::MonteCarlo {
            samples: 30,
            seed: 1
        }
    );
}
