//! Every shipped spec × scenario × MPC controller, in closed loop against the
//! plant simulator: at every step the generated controller's move and status
//! equal those of the independent reference (the QP rebuilt from the spec by
//! rollout and solved with clarabel, using the weights the controller reports),
//! and its weights equal an independent evaluation of the fuzzy tables.
//! Also: the generated LQR gain equals an independently solved Riccati equation.

use std::path::Path;

use spec::{Road, Scenario, Spec};
use verify::controllers::{ControllerKind, Measurement, Status};
use verify::{crosscheck, registry};

/// The shipped specs (relative to the workspace root).
const SHIPPED: [&str; 10] = [
    "spec/vehicle.toml",
    "spec/vehicle_zoh.toml",
    "spec/examples/state_space.toml",
    "spec/vehicle_f32.toml",
    "spec/vehicle_zoh_f32.toml",
    "spec/vehicle_tuned.toml",
    "spec/half_car.toml",
    "spec/full_car.toml",
    "spec/full_car_f32.toml",
    "spec/examples/dc_motor_servo.toml",
];

/// Runs are capped at this many seconds (the scenarios are 2–10 s; the full
/// durations are used — every run is short enough for the test profile).
const CAP: Option<f64> = None;

fn load(rel: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    spec::load(&path).unwrap_or_else(|d| panic!("{rel}: {d}"))
}

/// Harsher roads than the shipped ones, to drive the controllers into their
/// constraints (the generated code does not depend on the road, so any road is a
/// fair test): the shipped bumps at twice their height and a rougher random road.
fn stress_scenarios(spec: &Spec) -> Vec<Scenario> {
    let mut out = Vec::new();
    for sc in &spec.simulation.scenarios {
        let road = match &sc.road {
            Road::Bump {
                height,
                length,
                speed,
                start,
            } => Road::Bump {
                height: 2.0 * height,
                length: *length,
                speed: *speed,
                start: *start,
            },
            Road::Random {
                gq,
                n0,
                n00,
                speed,
                noise_step,
                noise_power,
                seed,
            } => Road::Random {
                gq: 16.0 * gq,
                n0: *n0,
                n00: *n00,
                speed: *speed,
                noise_step: *noise_step,
                noise_power: *noise_power,
                seed: seed + 1,
            },
            Road::Car(car) => Road::Car(spec::CarRoad {
                tracks: car.tracks.iter().map(stress_track).collect(),
                seed: car.seed + 1,
                ..car.clone()
            }),
            Road::Csv { .. } | Road::Signal(_) => continue,
        };
        out.push(Scenario {
            name: format!("{}_stress", sc.name),
            duration: sc.duration.min(3.0),
            road,
            options: sc.options.clone(),
        });
    }
    out
}

/// A car's track made harsher as [`stress_scenarios`] makes a quarter car's road.
fn stress_track(track: &spec::TrackRoad) -> spec::TrackRoad {
    match track {
        spec::TrackRoad::Bump {
            height,
            length,
            start,
        } => spec::TrackRoad::Bump {
            height: 2.0 * height,
            length: *length,
            start: *start,
        },
        spec::TrackRoad::Random {
            gq,
            n0,
            n00,
            noise_step,
            noise_power,
        } => spec::TrackRoad::Random {
            gq: 16.0 * gq,
            n0: *n0,
            n00: *n00,
            noise_step: *noise_step,
            noise_power: *noise_power,
        },
        other => other.clone(),
    }
}

/// Cross-checks every step of every run; returns the agreed steps per status.
fn crosscheck_spec(rel: &str) -> [usize; 5] {
    let spec = load(rel);
    let mut controllers =
        registry::generated_controllers(&spec).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let mpcs = controllers.iter().filter(|c| c.kind().is_mpc()).count();
    assert!(mpcs > 0, "{rel} has no MPC controller to check");
    let mut statuses = [0; 5];
    let scenarios: Vec<Scenario> = spec
        .simulation
        .scenarios
        .iter()
        .cloned()
        .chain(stress_scenarios(&spec))
        .collect();
    for scenario in &scenarios {
        for c in controllers.iter_mut().filter(|c| c.kind().is_mpc()) {
            let (run, summary) = match crosscheck::run(&spec, scenario, c.as_mut(), CAP) {
                Ok(r) => r,
                Err(e) => panic!("{e}"),
            };
            assert_eq!(summary.steps, run.decisions.len());
            assert!(summary.steps > 0);
            eprintln!(
                "{} / {} / {}: {} steps {:?}, worst |Δu| {:.1e} rel., worst weight {:.1e} rel., {} borderline",
                spec.name,
                scenario.name,
                c.kind(),
                summary.steps,
                summary.statuses,
                summary.worst_u_error,
                summary.worst_weight_error,
                summary.borderline
            );
            for (total, n) in statuses.iter_mut().zip(summary.statuses) {
                *total += n;
            }
        }
    }
    statuses
}

/// The status index of `s` in [`Status::ALL`].
fn at(s: Status) -> usize {
    Status::ALL.iter().position(|x| *x == s).unwrap()
}

/// A NaN in the measurement: both sides answer `InvalidInput`, u = 0, and the
/// controller recovers at the next (finite) step.
#[test]
fn invalid_input_agrees() {
    for rel in SHIPPED {
        let spec = load(rel);
        let mut controllers = registry::generated_controllers(&spec).unwrap();
        for c in controllers.iter_mut().filter(|c| c.kind().is_mpc()) {
            let mut check = crosscheck::CrossCheck::new(&spec, c.kind()).unwrap();
            let n = spec.plant.n();
            let nu = spec.plant.m();
            let preview = vec![0.0; spec.mpc.np * spec.plant.n_disturbances()];
            let u_prev = vec![0.0; nu];
            let reference = vec![0.0; verify::sim::reference_len(&spec)];
            let mut x = vec![0.01; n];
            x[0] = f64::NAN;
            let m = Measurement {
                x: &x,
                u_prev: &u_prev,
                preview: &preview,
                outputs: &[],
                reference: &reference,
            };
            let d = c.step(&m);
            assert_eq!(
                (d.u.clone(), d.status),
                (vec![0.0; nu], Status::InvalidInput),
                "{rel} {}",
                c.kind()
            );
            check
                .check("nan", 0, &m, &d)
                .unwrap_or_else(|e| panic!("{e}"));
            x[0] = 0.01;
            let m = Measurement {
                x: &x,
                u_prev: &u_prev,
                preview: &preview,
                outputs: &[],
                reference: &reference,
            };
            let d = c.step(&m);
            check
                .check("nan", 1, &m, &d)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_ne!(d.status, Status::InvalidInput);
        }
    }
}

/// The paper's hard constraints: the stress bump makes the QP infeasible, so
/// the fallback path is cross-checked too.
#[test]
fn vehicle() {
    let statuses = crosscheck_spec(SHIPPED[0]);
    assert!(statuses[at(Status::Infeasible)] > 0, "{statuses:?}");
}

/// Soft constraints: the stress roads activate them.
#[test]
fn vehicle_zoh() {
    let statuses = crosscheck_spec(SHIPPED[1]);
    assert!(
        statuses[at(Status::SoftConstraintsActive)] > 0,
        "{statuses:?}"
    );
}

/// The paper spec in `f32`: every step within `1e-4·U_MAX` of the `f64` reference, same
/// status, the infeasible fallback included.
#[test]
fn vehicle_f32() {
    let statuses = crosscheck_spec(SHIPPED[3]);
    assert!(statuses[at(Status::Infeasible)] > 0, "{statuses:?}");
}

/// The ZOH spec in `f32`: soft constraints and road preview.
#[test]
fn vehicle_zoh_f32() {
    let statuses = crosscheck_spec(SHIPPED[4]);
    assert!(
        statuses[at(Status::SoftConstraintsActive)] > 0,
        "{statuses:?}"
    );
}

/// The tuned spec: Np = 20 with road preview, the one shipped module whose bounds' free
/// response is computed by the recursion (`FREE_RESPONSE_BY_TABLE = false`; the others use the
/// tables, cheaper at their sizes).
#[test]
fn vehicle_tuned() {
    const { assert!(!generated::vehicle_tuned::shared::FREE_RESPONSE_BY_TABLE) };
    const { assert!(generated::vehicle_zoh::shared::FREE_RESPONSE_BY_TABLE) };
    let statuses = crosscheck_spec(SHIPPED[5]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
}

/// The half car: two actuators, the wheelbase preview of both wheels' roads, soft stroke
/// bounds that the stress bump reaches.
#[test]
fn half_car() {
    let statuses = crosscheck_spec(SHIPPED[6]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
    assert!(
        statuses[at(Status::SoftConstraintsActive)] > 0,
        "{statuses:?}"
    );
}

/// The full car: four actuators, four roads previewed from the front wheels' past.
#[test]
fn full_car() {
    let statuses = crosscheck_spec(SHIPPED[7]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
}

/// The full car in `f32`: every step within `1e-4·U_MAX` of the `f64` reference.
#[test]
fn full_car_f32() {
    let statuses = crosscheck_spec(SHIPPED[8]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
}

#[test]
fn state_space_example() {
    let statuses = crosscheck_spec(SHIPPED[2]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
}

/// The servo: its MPC follows the set-points of its scenarios (the reference in both sides'
/// QP, and the reachability flag compared).
#[test]
fn dc_motor_servo() {
    let statuses = crosscheck_spec(SHIPPED[9]);
    assert!(statuses[at(Status::Optimal)] > 0, "{statuses:?}");
}

/// `u = −K x` of the generated LQR, probed at unit states (the reference 0 where it follows
/// one), against a Riccati solution computed here by fixed-point iteration.
#[test]
fn generated_lqr_matches_independent_riccati() {
    for rel in SHIPPED {
        let spec = load(rel);
        if spec.controllers.lqr.is_none() {
            continue;
        }
        let k = verify::lqr::gain(&spec).unwrap();
        let mut controllers = registry::generated_controllers(&spec).unwrap();
        let lqr = controllers
            .iter_mut()
            .find(|c| c.kind() == ControllerKind::Lqr)
            .expect("lqr adapter");
        let n = spec.plant.n();
        let u_prev = vec![0.0; spec.plant.m()];
        let reference = vec![0.0; verify::sim::reference_len(&spec)];
        let smallest_bound = spec
            .mpc
            .constraints
            .input_max
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        for i in 0..n {
            // small enough that every force stays inside its bound
            let scale = 0.1 * smallest_bound / k.amax();
            let mut x = vec![0.0; n];
            x[i] = scale;
            let d = lqr.step(&Measurement {
                x: &x,
                u_prev: &u_prev,
                preview: &[],
                outputs: &[],
                reference: &reference,
            });
            assert_eq!(d.u.len(), k.nrows(), "{rel}: one force per input");
            for (r, &u) in d.u.iter().enumerate() {
                let expected = -k[(r, i)] * scale;
                assert!(
                    (u - expected).abs() <= 1e-6 * expected.abs() + 1e-9 * k.amax() * scale,
                    "{rel}: input {r}, state {i}: generated {u} vs reference {expected}"
                );
            }
        }
    }
}

/// Every shipped spec has a registered generated module with the controllers it defines.
#[test]
fn every_shipped_spec_is_registered() {
    for rel in SHIPPED {
        let spec = load(rel);
        let list = registry::generated_controllers(&spec).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let kinds: Vec<ControllerKind> = list
            .iter()
            .map(|c| c.kind())
            .filter(|k| *k != ControllerKind::Passive)
            .collect();
        assert_eq!(kinds, registry::defined_kinds(&spec), "{rel}");
    }
}

/// The adapters never panic on a measurement of the wrong size: `InvalidInput`, u = 0.
#[test]
fn adapters_reject_wrong_sizes() {
    for rel in SHIPPED {
        let spec = load(rel);
        for c in registry::generated_controllers(&spec).unwrap().iter_mut() {
            if c.kind() == ControllerKind::Passive {
                continue;
            }
            let short = vec![0.0; spec.plant.n() - 1];
            let u_prev = vec![0.0; spec.plant.m()];
            let d = c.step(&Measurement {
                x: &short,
                u_prev: &u_prev,
                preview: &[],
                outputs: &[],
                reference: &[],
            });
            assert_eq!(
                (d.u.clone(), d.status),
                (vec![0.0; spec.plant.m()], Status::InvalidInput),
                "{rel} {}",
                c.kind()
            );
        }
    }
}
