//! A rate-bounded quarter car in closed loop, every step cross-checked against the
//! independent reference: `spec/vehicle_zoh.toml` and its `f32` twin with
//! `input_rate_max = 1e5` N/s (1000 N per 10 ms step, a third of the 3000 N bound), written by
//! this test, emitted and served by a scratch crate (`rate/mod.rs`), run by verify's simulator
//! on the spec's roads and on harsher ones (the bump at twice its height). At every step of
//! both MPC controllers the generated move and status must equal the reference's (the QP
//! rebuilt from the spec with its own rate rows, solved by clarabel; `crosscheck::run`, which
//! also holds every answer to the input and rate bounds), and the rate bound must bind at
//! some steps of every run that moves the actuator at all. The LQR must keep the rate bound
//! too, and equal the reference LQR (its own gain, its own rate clamp) at every step.

mod rate;

use std::path::Path;

use spec::{Road, Scenario, Spec};
use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use verify::{crosscheck, sim};

const RATE: f64 = 1e5;
/// The `f32` modules' agreement with the reference, relative to `U_MAX` (crosscheck's own is
/// 1e-4). Measured: 3.4e-4 (`rate_car32 / two_bumps / mpc`, step 232), against at most 3.0e-5
/// on the same runs without the rate bound — the rate rows are not what differs there: the
/// loop visits a state where three nearly parallel soft-deflection rows (steps 3, 5, 6) are
/// active on a flat cost, and the `f32` solver's feasibility tolerance (1e-5 of a normalized
/// row) lets its answer slide 1 N along them (both objectives agree to 1.6e-6). Printed by
/// `cargo test -p verify --test rate_closed_loop -- --nocapture`.
const F32_U: f64 = 1e-3;

/// A served controller as the simulator drives one.
struct Served<'a> {
    server: &'a mut rate::Server,
    id: String,
    kind: ControllerKind,
}

fn status(name: &str) -> Status {
    Status::ALL
        .into_iter()
        .find(|s| format!("{s:?}") == name)
        .unwrap_or_else(|| panic!("status {name}"))
}

impl Controller for Served<'_> {
    fn kind(&self) -> ControllerKind {
        self.kind
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {
        self.server.reset(&self.id);
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let r = self.server.step(&self.id, m.x, m.u_prev, m.preview);
        Decision {
            u: r.u,
            status: status(&r.status),
            iterations: 0,
            weights: r.weights,
            moves: r.moves,
            slack: r.slack,
            estimate: Vec::new(),
            reachable: true,
        }
    }
}

fn spec_text(file: &str, name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../spec")
        .join(file);
    let text = std::fs::read_to_string(path).unwrap();
    let old_name = text
        .lines()
        .find(|l| l.starts_with("name = "))
        .unwrap()
        .to_string();
    let out = text
        .replacen(&old_name, &format!("name = \"{name}\""), 1)
        .replacen(
            "input_max = 3000.0",
            &format!("input_max = 3000.0\ninput_rate_max = {RATE:e}"),
            1,
        );
    assert!(out.contains("input_rate_max"));
    out
}

/// The spec's scenarios and its bumps at twice their height (3 s at most).
fn scenarios(spec: &Spec) -> Vec<Scenario> {
    let mut out: Vec<Scenario> = spec.simulation.scenarios.clone();
    for sc in &spec.simulation.scenarios {
        if let Road::Bump {
            height,
            length,
            speed,
            start,
        } = &sc.road
        {
            out.push(Scenario {
                name: format!("{}_stress", sc.name),
                duration: sc.duration.min(3.0),
                road: Road::Bump {
                    height: 2.0 * height,
                    length: *length,
                    speed: *speed,
                    start: *start,
                },
                options: sc.options.clone(),
            });
        }
    }
    out
}

/// Steps of `run` whose input moved by the rate bound `delta` (to 1e-6), checking every step
/// keeps it (to `tol` of the 3000 N bound).
fn binding_steps(run: &sim::Run, delta: f64, tol: f64) -> usize {
    let mut prev = 0.0;
    let mut binding = 0;
    for d in &run.decisions {
        let du = (d.u[0] - prev).abs();
        assert!(du <= delta + tol * 3000.0, "{}: |Δu| = {du}", run.scenario);
        binding += usize::from(du >= delta * (1.0 - 1e-6));
        prev = d.u[0];
    }
    binding
}

#[test]
fn a_rate_bounded_quarter_car_agrees_with_the_reference_at_every_step() {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec");
    let mut modules = Vec::new();
    let mut specs = Vec::new();
    for (file, name) in [
        ("vehicle_zoh.toml", "rate_car"),
        ("vehicle_zoh_f32.toml", "rate_car32"),
    ] {
        let text = spec_text(file, name);
        let (code, _) = rate::module_in(&text, &format!("{name}.toml"), Some(&base));
        modules.push((name.to_string(), code, vec!["lqr", "mpc", "tsfo_mpc"]));
        let spec = spec::parse_str(&text, &format!("{name}.toml"), Some(&base)).unwrap();
        specs.push(spec);
    }
    let binary = rate::build("rate-closed-loop", &modules);
    let mut server = rate::Server::start(&binary);
    for spec in &specs {
        let delta = RATE * spec.sampling.t;
        let tol = crosscheck::Tolerances::for_precision(spec.codegen.precision).rate;
        for scenario in scenarios(spec) {
            for (kind, module_kind) in [
                (ControllerKind::Mpc, "mpc"),
                (ControllerKind::TsfoMpc, "tsfo_mpc"),
            ] {
                let mut c = Served {
                    server: &mut server,
                    id: format!("{}/{module_kind}", spec.name),
                    kind,
                };
                let mut check = crosscheck::CrossCheck::new(spec, kind).unwrap();
                if spec.codegen.precision == spec::Precision::F32 {
                    check.tolerances.u = F32_U;
                }
                let run = sim::simulate_with(spec, &scenario, &mut c, None, |k, m, d| {
                    check.check(&scenario.name, k, m, d)
                })
                .unwrap_or_else(|e| panic!("{e}"));
                let summary = check.summary;
                assert_eq!(summary.steps, run.decisions.len());
                let binding = binding_steps(&run, delta, tol);
                eprintln!(
                    "{} / {} / {kind}: {} steps {:?}, worst |Δu| {:.1e} rel., {binding} at the rate bound",
                    spec.name,
                    scenario.name,
                    summary.steps,
                    summary.statuses,
                    summary.worst_u_error
                );
                assert!(
                    binding > 0,
                    "{} / {}: the rate bound never binds",
                    spec.name,
                    scenario.name
                );
            }
            let mut lqr = Served {
                server: &mut server,
                id: format!("{}/lqr", spec.name),
                kind: ControllerKind::Lqr,
            };
            // every step against the reference LQR (its own gain, its own rate clamp)
            let mut reference = verify::reference_controllers::ReferenceLqr::new(spec).unwrap();
            let u_tol = match spec.codegen.precision {
                spec::Precision::F64 => 1e-9,
                spec::Precision::F32 => crosscheck::U_REL_F32,
            };
            let run = sim::simulate_with(spec, &scenario, &mut lqr, None, |k, m, d| {
                let r = reference.step(m);
                let err = (d.u[0] - r.u[0]).abs() / 3000.0;
                assert!(
                    err <= u_tol && d.status == r.status,
                    "{} / {} / lqr, step {k}: {d:?} vs the reference's {r:?}",
                    spec.name,
                    scenario.name
                );
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let binding = binding_steps(&run, delta, tol);
            eprintln!(
                "{} / {} / lqr: {binding} at the rate bound",
                spec.name, scenario.name
            );
        }
    }
}
