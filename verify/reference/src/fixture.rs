//! The paper's quarter-car setup (§1–§7) as a `Spec` value built in Rust, for
//! tests that must not depend on a spec file.

use spec::*;

/// Tables 2–5 (rows: suspension deflection VL…VH, columns: body acceleration VL…VH).
#[rustfmt::skip]
pub const PAPER_TABLES: [[[f64; 5]; 5]; 4] = [
    [[0.66, 0.55, 0.28, 0.55, 0.66], [0.85, 0.55, 0.28, 0.55, 0.85], [0.98, 0.66, 0.55, 0.66, 0.98],
     [0.85, 0.55, 0.28, 0.55, 0.85], [0.66, 0.55, 0.28, 0.55, 0.66]],
    [[0.75, 0.35, 0.23, 0.35, 0.75], [0.94, 0.75, 0.35, 0.75, 0.94], [0.94, 0.94, 0.35, 0.94, 0.94],
     [0.94, 0.75, 0.35, 0.75, 0.94], [0.75, 0.35, 0.23, 0.35, 0.75]],
    [[0.0, 0.25, 0.53, 0.25, 0.0], [0.0, 0.25, 0.53, 0.25, 0.0], [0.25, 0.53, 0.89, 0.53, 0.25],
     [0.0, 0.25, 0.53, 0.25, 0.0], [0.0, 0.25, 0.53, 0.25, 0.0]],
    [[0.58, 0.58, 0.4, 0.58, 0.58], [0.4, 0.4, 0.3, 0.4, 0.4], [0.4, 0.3, 0.3, 0.3, 0.4],
     [0.4, 0.4, 0.3, 0.4, 0.4], [0.58, 0.58, 0.4, 0.58, 0.58]],
];

/// Table 6 parameters.
pub const PAPER_CAR: QuarterCar = QuarterCar {
    mb: 390.0,
    mw: 40.0,
    ks: 19_500.0,
    cs: 1900.0,
    kt: 185_000.0,
};

/// The paper's design: Euler at T = 0.01 s, Np = 10, Nc = 2, paper output indexing,
/// soft deflection and tire-load bounds, fuzzy Tables 2–5, bump and random roads.
pub fn paper_vehicle() -> Spec {
    let input = |output, min: f64| FuzzyInput {
        output,
        min,
        max: -min,
        sets: 5,
        membership: Membership::Triangular,
    };
    let table = |weight, gain, k: usize| FuzzyTable {
        weight,
        gain,
        values: PAPER_TABLES[k].iter().map(|r| r.to_vec()).collect(),
    };
    let soft = Softness::Soft {
        linear: 1e3,
        quadratic: 1e2,
    };
    Spec {
        name: "fixture".into(),
        description: "Liu et al. 2024 quarter car (test fixture)".into(),
        plant: PAPER_CAR.plant(),
        sampling: Sampling {
            t: 0.01,
            discretization: Discretization::Euler,
        },
        mpc: MpcSetup {
            np: 10,
            nc: 2,
            output_indexing: OutputIndexing::Next,
            road_preview: false,
            preview: PreviewSource::None,
            cost: Cost {
                outputs: vec![0, 1, 2],
                q: vec![50.0, 50.0, 60.0],
                qu: vec![0.01],
                qdu: vec![1.5],
                output_scale: vec![1.0, 0.01, 0.001],
                input_scale: vec![3000.0],
                reference: Vec::new(),
                reference_preview: false,
                reference_range: Vec::new(),
            },
            constraints: Constraints {
                input_max: vec![3000.0],
                input_rate_max: None,
                outputs: vec![
                    OutputConstraint {
                        name: "susp_defl".into(),
                        output: 1,
                        gain: 1.0,
                        max: 0.06,
                        softness: soft,
                    },
                    OutputConstraint {
                        name: "tire_load".into(),
                        output: 2,
                        gain: PAPER_CAR.kt,
                        max: 4300.0,
                        softness: soft,
                    },
                ],
            },
            max_iterations: 100,
            max_iterations_stated: true,
        },
        controllers: Controllers {
            passive: true,
            passive_stated: false,
            lqr: Some(Lqr {
                q: vec![50.0, 5e5, 6e7],
                r: vec![1e-4],
            }),
            mpc: Some(MpcController {
                alpha1: 1.0,
                alpha2: 1.0,
                scheme: FractionalScheme::Window,
                fuzzy: false,
            }),
            tsfo_mpc: Some(MpcController {
                alpha1: 0.8,
                alpha2: 0.9,
                scheme: FractionalScheme::Window,
                fuzzy: true,
            }),
        },
        fuzzy: Some(Fuzzy {
            rows: input(1, -0.085),
            columns: input(0, -1.2),
            tables: vec![
                table(Weight::Q(0), 50.0, 0),
                table(Weight::Q(1), 50.0, 1),
                table(Weight::Q(2), 60.0, 2),
                table(Weight::Qdu(0), 1.5, 3),
            ],
        }),
        estimator: None,
        simulation: Simulation {
            plant_step: 0.001,
            scenarios: vec![
                Scenario {
                    name: "bump".into(),
                    duration: 3.0,
                    road: Road::Bump {
                        height: 0.07,
                        length: 0.8,
                        speed: 20.0 / 3.6,
                        start: 0.5,
                    },
                    options: Default::default(),
                },
                Scenario {
                    name: "random".into(),
                    duration: 10.0,
                    road: Road::Random {
                        gq: 6.4e-5,
                        n0: 0.1,
                        n00: 0.011,
                        speed: 20.0,
                        noise_step: 0.005,
                        noise_power: 1.0,
                        seed: 1,
                    },
                    options: spec::ScenarioOptions {
                        seeds: vec![1],
                        ..Default::default()
                    },
                },
            ],
            sweep: Some(Sweep {
                scenario: 1,
                controller: SweptController::Mpc,
                ranges: vec![
                    SweepRange {
                        weight: Weight::Q(0),
                        start: 10.0,
                        step: 20.0,
                        end: 190.0,
                    },
                    SweepRange {
                        weight: Weight::Q(1),
                        start: 50.0,
                        step: 150.0,
                        end: 1400.0,
                    },
                    SweepRange {
                        weight: Weight::Q(2),
                        start: 10.0,
                        step: 25.0,
                        end: 235.0,
                    },
                    SweepRange {
                        weight: Weight::Qdu(0),
                        start: 0.3,
                        step: 0.3,
                        end: 3.0,
                    },
                ],
            }),
            variations: Vec::new(),
        },
        codegen: Default::default(),
        target: None,
    }
}

/// A spec no shipped file has: a 600 kg SUV quarter car (other masses and
/// springs, road preview, soft constraints, fuzzy scheduling, a random road with
/// 3 seeds), as the text a user would write. Module name `suv`.
pub const SUV: &str = r#"
name = "suv"
description = "600 kg SUV quarter car"

[plant]
kind = "quarter_car"
mb = 600.0
mw = 55.0
ks = 32000.0
cs = 2600.0
kt = 230000.0

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 8
control_horizon = 2
output_indexing = "current"
road_preview = true

[mpc.cost]
outputs = ["body_acc", "susp_defl", "tire_defl"]
output_scale = [1.0, 0.08, 0.02]
q = [1.0, 0.5, 0.5]
qu = 1e-7
qdu = 1e-6

[mpc.constraints]
input_max = 4000.0

[[mpc.constraints.output]]
name = "deflection"
signal = "susp_defl"
max = 0.08
soft = { linear = 100.0, quadratic = 1000.0 }

[controllers]
passive = true

[controllers.lqr]
q = [1.0, 78.0, 1250.0]
r = 1e-7

[controllers.mpc]

[controllers.tsfo_mpc]
alpha1 = 0.8
alpha2 = 0.9

[fuzzy]
rows = { signal = "susp_defl", min = -0.08, max = 0.08, sets = 3 }
columns = { signal = "body_acc", min = -1.5, max = 1.5, sets = 3 }

[[fuzzy.table]]
weight = "q1"
gain = 1.0
values = [[0.5, 0.6, 0.5], [0.8, 1.0, 0.8], [0.5, 0.6, 0.5]]

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "speed_bump"
road = "bump"
height = 0.05
length = 0.6
speed_kmh = 30.0
start = 0.2
duration = 1.5

[[simulation.scenario]]
name = "gravel"
road = "random"
gq = 2.56e-4
n0 = 0.1
n00 = 0.011
speed_kmh = 50.0
noise_step = 0.005
noise_power = 1.0
duration = 1.0
seeds = 3
"#;

/// A DC-motor position loop through the state-space plant: states angle (rad)
/// and speed (rad/s), input voltage (V), disturbance load torque (N·m);
/// `J θ̈ = (K/R) u − (b + K²/R) θ̇ − τ` with J = 1e-3 kg·m², K = 0.05 N·m/A,
/// R = 1 Ω, b = 1e-4 N·m·s. Scenarios: an initial-state response, a load step
/// and a load pulse. Module name `dc_motor`.
pub const DC_MOTOR: &str = r#"
name = "dc_motor"
description = "DC motor position loop"

[plant]
kind = "state_space"
states = ["angle", "speed"]
input = "voltage"
disturbance = "load_torque"
input_label = "voltage"
input_unit = "V"
disturbance_label = "load torque"
disturbance_unit = "N·m"
outputs = ["angle", "speed"]
a = [[0.0, 1.0], [0.0, -2.6]]
b = [0.0, 50.0]
f = [0.0, -1000.0]
c = [[1.0, 0.0], [0.0, 1.0]]

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 15
control_horizon = 3

[mpc.cost]
outputs = ["angle", "speed"]
q = [100.0, 0.01]
qu = 1e-3
qdu = 1e-3

[mpc.constraints]
input_max = 12.0

[[mpc.constraints.output]]
signal = "speed"
max = 40.0
soft = { quadratic = 1e3 }

[controllers]
passive = true

[controllers.lqr]
q = [100.0, 0.01]
r = 1e-3

[controllers.mpc]

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "release"
disturbance = "none"
x0 = [0.5, 0.0]
duration = 1.0

[[simulation.scenario]]
name = "load_step"
disturbance = "step"
amplitude = 0.01
start = 0.2
duration = 1.0

[[simulation.scenario]]
name = "load_pulse"
disturbance = "pulse"
amplitude = 0.02
start = 0.1
width = 0.05
duration = 0.6
"#;

/// `text` parsed as a spec (relative paths under `verify/`).
pub fn parse(text: &str, label: &str) -> Spec {
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    spec::parse_str(text, label, Some(base)).unwrap_or_else(|d| panic!("{d}"))
}
