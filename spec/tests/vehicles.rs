//! `kind = "half_car"` and `kind = "full_car"`: the vehicle built from its parameters
//! (`spec::vehicle`), every bad parameter located at its key, and what a car cannot be
//! driven by yet refused at its key.

mod common;

use common::{assert_error_at, edit, errors, parses};
use spec::vehicle::{Axle, HalfCar};

/// A half car written as a spec, initial-state scenario only.
pub const HALF_CAR: &str = r#"
name = "half_car"

[plant]
kind = "half_car"
sprung_mass = 1200.0
pitch_inertia = 2100.0
cg_to_front = 1.2
cg_to_rear = 1.5

[plant.front]
spring = 35000.0
damper = 2500.0
unsprung_mass = 40.0
tire_stiffness = 200000.0

[plant.rear]
spring = 38000.0
damper = 2700.0
unsprung_mass = 45.0
tire_stiffness = 200000.0

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 10
control_horizon = 2

[mpc.cost]
outputs = ["heave_acc", "pitch_acc"]
q = [1.0, 1.0]
qu = 1e-6
qdu = 1e-6

[mpc.constraints]
input_max = 2000.0

[[mpc.constraints.output]]
signal = "susp_defl_front"
max = 0.08
soft = { quadratic = 1e4 }

[controllers]
[controllers.lqr]
q = [1.0, 1.0]
r = [1e-6, 1e-6]
[controllers.mpc]

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "settle"
disturbance = "none"
x0 = [0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
duration = 1.0
"#;

#[test]
fn a_half_car_is_the_model_of_its_parameters() {
    let spec = parses(HALF_CAR);
    let p = &spec.plant;
    let axle = |spring, damper, unsprung_mass| Axle {
        spring,
        damper,
        unsprung_mass,
        tire_stiffness: 200000.0,
    };
    let model = HalfCar {
        sprung_mass: 1200.0,
        pitch_inertia: 2100.0,
        cg_to_front: 1.2,
        cg_to_rear: 1.5,
        front: axle(35000.0, 2500.0, 40.0),
        rear: axle(38000.0, 2700.0, 45.0),
    }
    .model()
    .unwrap();
    assert_eq!((p.n(), p.m(), p.n_disturbances()), (8, 2, 2));
    assert_eq!((&p.a, &p.b, &p.f), (&model.a, &model.b, &model.f));
    assert_eq!((&p.c, &p.d, &p.e), (&model.c, &model.d, &model.e));
    assert_eq!(p.input_names(), ["force_front", "force_rear"]);
    assert_eq!(p.inputs[0].described(), "force_front (N)");
    assert_eq!(p.disturbances[1].described(), "road_rear (m)");
    let heave = p.output_index("heave_acc").unwrap();
    assert_eq!(p.output_units[heave], "m/s²");
    assert_eq!(spec.mpc.constraints.input_max, [2000.0, 2000.0]);
    assert_eq!(spec.controllers.lqr.unwrap().r, [1e-6, 1e-6]);
}

#[test]
fn a_full_car_has_four_corners_and_its_anti_roll_bars() {
    let src = edit(
        HALF_CAR,
        &[
            (
                "kind = \"half_car\"",
                "kind = \"full_car\"\nroll_inertia = 500.0\nfront_track = 1.5\nrear_track = 1.52",
            ),
            (
                "unsprung_mass = 40.0",
                "unsprung_mass = 40.0\nanti_roll = 20000.0",
            ),
            ("r = [1e-6, 1e-6]", "r = 1e-6"),
            (
                "signal = \"susp_defl_front\"",
                "signal = \"susp_defl_front_left\"",
            ),
            (
                "x0 = [0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]",
                "x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            ),
        ],
    );
    let spec = parses(&src);
    let p = &spec.plant;
    assert_eq!((p.n(), p.m(), p.n_disturbances()), (14, 4, 4));
    assert_eq!(
        p.input_names(),
        [
            "force_front_left",
            "force_front_right",
            "force_rear_left",
            "force_rear_right"
        ]
    );
    assert!(p.outputs.contains(&"roll_acc".to_string()));
    // the front anti-roll bar couples the front corners: without it, they are not coupled
    // through the suspension deflections the same way
    let bare = parses(&src.replace("anti_roll = 20000.0", "anti_roll = 0.0"));
    assert_ne!(bare.plant.a, p.a);
}

#[test]
fn an_impossible_car_is_refused_at_its_key() {
    for (from, to, key, at) in [
        (
            "cg_to_front = 1.2",
            "cg_to_front = -0.2",
            "plant.cg_to_front",
            "cg_to_front = ⟪-0.2",
        ),
        (
            "pitch_inertia = 2100.0",
            "pitch_inertia = 0.0",
            "plant.pitch_inertia",
            "pitch_inertia = ⟪0.0",
        ),
        (
            "damper = 2500.0",
            "damper = -1.0",
            "plant.front.damper",
            "damper = ⟪-1.0",
        ),
        (
            "unsprung_mass = 45.0",
            "unsprung_mass = 0\n",
            "plant.rear.unsprung_mass",
            "unsprung_mass = ⟪0\n",
        ),
    ] {
        let src = edit(HALF_CAR, &[(from, to)]);
        assert_error_at(&errors(&src), key, &src, at);
    }
    let src = edit(
        HALF_CAR,
        &[(
            "unsprung_mass = 40.0",
            "unsprung_mass = 40.0\nanti_roll = 1.0",
        )],
    );
    assert_error_at(
        &errors(&src),
        "plant.front.anti_roll",
        &src,
        "anti_roll = 1.0",
    );
    let start = HALF_CAR.find("[plant.rear]").unwrap();
    let end = HALF_CAR.find("[sampling]").unwrap();
    let src = HALF_CAR[..start].to_string() + &HALF_CAR[end..];
    let d = assert_error_at(&errors(&src), "plant.rear", &src, "[plant]");
    assert!(d.message.contains("missing `rear`"), "{d}");
}

#[test]
fn a_road_scenario_of_a_car_is_refused_at_its_key() {
    let src = edit(
        HALF_CAR,
        &[(
            "disturbance = \"none\"\nx0 = [0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]",
            "road = \"bump\"\nheight = 0.05\nlength = 2.0\nspeed = 10.0\nstart = 0.1",
        )],
    );
    let d = assert_error_at(
        &errors(&src),
        "simulation.scenario[0].road",
        &src,
        "\"bump\"",
    );
    assert!(d.message.contains("roads per track"), "{d}");
}
