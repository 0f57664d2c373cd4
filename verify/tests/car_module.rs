//! A half car and a full car (`kind = "half_car"`, `"full_car"`) from specs this test writes,
//! with the wheelbase preview of their road (`mpc.preview = "wheelbase"`): synthesized,
//! emitted, compiled in a crate outside the workspace and run in closed loop on verify's
//! plant simulator — the road under every wheel, the rear ones a wheelbase behind — with
//! every step cross-checked against the independent reference (the QP rebuilt from the spec
//! by rollout, the preview's several disturbances and the tire outputs' direct feedthrough
//! `E` included, solved by clarabel): the same moves (`|Δu| ≤ 1e-6` relative) and statuses.
//! Each controller runs with the preview of its own source and, the same module fed the
//! other `W`, with a look-ahead sensor's; its soft bounds on the suspension deflection and
//! the tire load are active on the bump, and the cost reads a tire deflection, so that the
//! feedthrough enters the gradient and the bounds. The half car's bounds are computed by the
//! free response's recursion, the full car's from tables (the emitted module says which).
//! The wheelbase delay line the car's module emits is compiled beside the controllers and
//! must give the preview verify builds from the simulated road wherever the delay is whole
//! periods.
//!
//! The emitted module runs in a child process that reads each measurement on its standard
//! input and answers the decision on its output (`serve` below); the scratch crate depends
//! on `synth-runtime` alone and builds in `target/inputs-module`.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use spec::{PreviewSource, Spec};
use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status, WithPreview};
use verify::crosscheck;

const HALF_CAR: &str = r#"
name = "half"

[plant]
kind = "half_car"
sprung_mass = 600.0
pitch_inertia = 1000.0
cg_to_front = 1.2
cg_to_rear = 1.5

[plant.front]
spring = 20000.0
damper = 1500.0
unsprung_mass = 40.0
tire_stiffness = 200000.0

[plant.rear]
spring = 22000.0
damper = 1600.0
unsprung_mass = 45.0
tire_stiffness = 200000.0

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 40
control_horizon = 2
preview = "wheelbase"

[mpc.cost]
outputs = ["heave_acc", "pitch_acc", "tire_defl_front"]
q = [1.0, 1.0, 1e4]
qu = 1e-7
qdu = 1e-7

[mpc.constraints]
input_max = 1500.0

[[mpc.constraints.output]]
signal = "susp_defl_rear"
max = 0.02
soft = { linear = 10.0, quadratic = 1e3 }

[[mpc.constraints.output]]
signal = "tire_load_rear"
max = 2500.0
soft = { quadratic = 1e3 }

[controllers]
[controllers.mpc]
[controllers.tsfo_mpc]
alpha1 = 0.9
alpha2 = 0.9
fuzzy = false

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "bump"
road = "bump"
height = 0.05
length = 0.6
speed_kmh = 48.6
start = 0.1
duration = 1.0

[[simulation.scenario]]
name = "random"
road = "random"
gq = 2.56e-4
n0 = 0.1
n00 = 0.011
speed_kmh = 36.0
noise_step = 0.005
noise_power = 1.0
seed = 3
duration = 1.0
"#;

const FULL_CAR: &str = r#"
name = "full"

[plant]
kind = "full_car"
sprung_mass = 1200.0
pitch_inertia = 2100.0
roll_inertia = 500.0
cg_to_front = 1.2
cg_to_rear = 1.5
front_track = 1.5
rear_track = 1.52

[plant.front]
spring = 35000.0
damper = 2500.0
unsprung_mass = 40.0
tire_stiffness = 200000.0
anti_roll = 20000.0

[plant.rear]
spring = 38000.0
damper = 2700.0
unsprung_mass = 45.0
tire_stiffness = 200000.0

[sampling]
period = 0.01
discretization = "zoh"

[mpc]
prediction_horizon = 15
control_horizon = 2
preview = "wheelbase"
max_iterations = 200

[mpc.cost]
outputs = ["heave_acc", "pitch_acc", "roll_acc", "tire_defl_rear_left"]
q = [1.0, 1.0, 1.0, 1e4]
qu = 1e-7
qdu = 1e-7

[mpc.constraints]
input_max = 1500.0

[[mpc.constraints.output]]
signal = "susp_defl_rear_left"
max = 0.02
soft = { linear = 10.0, quadratic = 1e3 }

[[mpc.constraints.output]]
signal = "tire_load_rear_left"
max = 3000.0
soft = { quadratic = 1e3 }

[controllers]
[controllers.mpc]

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "one_sided"
duration = 1.0
speed_kmh = 48.6
left = { road = "bump", height = 0.05, length = 0.6, start = 0.1 }
right = { road = "flat" }

[[simulation.scenario]]
name = "random"
road = "random"
gq = 2.56e-4
n0 = 0.1
n00 = 0.011
speed_kmh = 36.0
noise_step = 0.005
noise_power = 1.0
correlation = 0.5
seed = 5
duration = 1.0
"#;

const MAIN: &str = r#"
mod full;
mod half;

use std::io::{BufRead, Write};
use synth_runtime::{Controller, Decision};

fn join(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(" ")
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|w| w.parse().unwrap()).collect()
}

/// Each line `x | u_prev | preview` gets `status iterations | u | moves | slack | weights`;
/// `reset` resets the controller.
fn serve<C: Controller<Real = f64>>(mut c: C) {
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line.unwrap();
        let answer = if line == "reset" {
            c.reset();
            "ok".to_string()
        } else {
            let parts: Vec<Vec<f64>> = line.split('|').map(numbers).collect();
            match C::input(&parts[0], &parts[1], &parts[2]) {
                None => "none".to_string(),
                Some(input) => {
                    let d = c.step(&input);
                    format!(
                        "{:?} {}|{}|{}|{}|{}",
                        d.status(),
                        d.iterations(),
                        join(d.u()),
                        join(d.moves()),
                        join(d.slack()),
                        join(d.weights())
                    )
                }
            }
        };
        writeln!(out, "{answer}").unwrap();
        out.flush().unwrap();
    }
}

/// `delay <module> <speed>`: lines of the front road heights (one per track) get the
/// module's wheelbase preview after each push.
fn delay(module: &str, speed: f64) {
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    macro_rules! line_of {
        ($m:ident) => {{
            let mut line = $m::wheelbase::DelayLine::<256>::new();
            for text in stdin.lock().lines() {
                let front = numbers(&text.unwrap());
                line.push(front.try_into().unwrap());
                let mut w = [0.0; $m::wheelbase::NP * $m::wheelbase::ND];
                let complete = line.preview(speed, &mut w);
                writeln!(out, "{complete}|{}", join(&w)).unwrap();
                out.flush().unwrap();
            }
        }};
    }
    match module {
        "half" => line_of!(half),
        _ => line_of!(full),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args[1].as_str() {
        "half_mpc" => serve(half::mpc::Controller::new()),
        "half_tsfo_mpc" => serve(half::tsfo_mpc::Controller::new()),
        "full_mpc" => serve(full::mpc::Controller::new()),
        "delay" => delay(&args[2], args[3].parse().unwrap()),
        other => panic!("no controller {other}"),
    }
}
"#;

fn parse(text: &str, name: &str) -> Spec {
    spec::parse_str(text, name, None).unwrap_or_else(|d| panic!("{d}"))
}

/// The emitted module of `spec`, with its C API: a car's modules (several inputs, several
/// disturbances, the wheelbase preview) compile with it too, its preview as long as the
/// header says (the module's compile-time checks).
fn module(spec: &Spec, name: &str) -> String {
    let mut ir = synth::synthesize(spec, name).unwrap_or_else(|e| panic!("{name}: {e}"));
    ir.c_api = true;
    codegen::generate_c_header(&ir).unwrap_or_else(|e| panic!("{name}: {e}"));
    codegen::generate(&ir).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Builds the scratch crate once; the path of its binary.
fn build(half: &str, full: &str) -> PathBuf {
    let root = std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("car-module");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("src/half.rs"), half).unwrap();
    std::fs::write(dir.join("src/full.rs"), full).unwrap();
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"car-module\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\nsynth-runtime = {{ path = \"{}\" }}\n\n[workspace]\n",
            root.join("runtime").display()
        ),
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target: PathBuf = root.join("target/inputs-module");
    let out = Command::new(cargo)
        .current_dir(&dir)
        .args(["build", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    target.join("debug/car-module")
}

/// A child process serving one controller of the scratch crate.
struct Piped {
    kind: ControllerKind,
    names: Vec<String>,
    _child: Child,
    to: ChildStdin,
    from: BufReader<ChildStdout>,
}

impl Piped {
    fn new(bin: &Path, which: &str, kind: ControllerKind, spec: &Spec) -> Self {
        let mut child = Command::new(bin)
            .arg(which)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let to = child.stdin.take().unwrap();
        let from = BufReader::new(child.stdout.take().unwrap());
        Piped {
            kind,
            names: verify::reference_controllers::weight_names(spec),
            _child: child,
            to,
            from,
        }
    }

    fn ask(&mut self, line: &str) -> String {
        writeln!(self.to, "{line}").unwrap();
        self.to.flush().unwrap();
        let mut answer = String::new();
        self.from.read_line(&mut answer).unwrap();
        answer.trim_end().to_string()
    }
}

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|w| w.parse().unwrap()).collect()
}

fn status(name: &str) -> Status {
    *Status::ALL
        .iter()
        .find(|s| format!("{s:?}") == name)
        .unwrap_or_else(|| panic!("status {name}"))
}

impl Controller for Piped {
    fn kind(&self) -> ControllerKind {
        self.kind
    }
    fn weight_names(&self) -> Vec<String> {
        self.names.clone()
    }
    fn reset(&mut self) {
        assert_eq!(self.ask("reset"), "ok");
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let line = format!("{}|{}|{}", join(m.x), join(m.u_prev), join(m.preview));
        let answer = self.ask(&line);
        assert_ne!(answer, "none", "the module refused the measurement");
        let parts: Vec<&str> = answer.split('|').collect();
        let head: Vec<&str> = parts[0].split_whitespace().collect();
        Decision {
            status: status(head[0]),
            iterations: head[1].parse().unwrap(),
            u: numbers(parts[1]),
            moves: numbers(parts[2]),
            slack: numbers(parts[3]),
            weights: numbers(parts[4]),
            estimate: Vec::new(),
            reachable: true,
        }
    }
}

/// Every scenario, with the spec's preview and with a look-ahead sensor's: every step
/// cross-checked; the statuses over all runs.
fn crosscheck_all(spec: &Spec, bin: &Path, which: &str, kind: ControllerKind) -> [usize; 5] {
    let mut statuses = [0; 5];
    for scenario in &spec.simulation.scenarios {
        for source in [PreviewSource::Wheelbase, PreviewSource::LookAhead] {
            let piped = Piped::new(bin, which, kind, spec);
            let mut c = WithPreview::new(Box::new(piped), source, false);
            let (run, summary) = crosscheck::run(spec, scenario, &mut c, None)
                .unwrap_or_else(|e| panic!("{which} {} {source:?}: {e}", scenario.name));
            assert_eq!(summary.steps, run.decisions.len());
            assert!(summary.steps >= 100);
            eprintln!(
                "{which} / {} / {source:?}: {} steps {:?}, worst |Δu| {:.1e} rel.",
                scenario.name, summary.steps, summary.statuses, summary.worst_u_error
            );
            for (total, n) in statuses.iter_mut().zip(summary.statuses) {
                *total += n;
            }
        }
    }
    statuses
}

#[test]
fn a_half_and_a_full_car_with_their_wheelbase_preview_agree_with_the_reference_every_step() {
    let (half, full) = (parse(HALF_CAR, "half.toml"), parse(FULL_CAR, "full.toml"));
    assert_eq!(half.mpc.preview, PreviewSource::Wheelbase);
    let (half_code, full_code) = (module(&half, "half.toml"), module(&full, "full.toml"));
    // the preview of every wheel, the bounds' free response by recursion (half) and tables
    for (code, nd, by_table) in [(&half_code, 2, false), (&full_code, 4, true)] {
        assert!(code.contains(&format!("pub const ND: usize = {nd};")));
        assert!(code.contains("pub preview: [f64; NP * ND],"));
        assert!(code.contains("pub const BOUND_E: [[f64; ND]; N_BOUNDED]"));
        assert!(code.contains(&format!(
            "pub const FREE_RESPONSE_BY_TABLE: bool = {by_table};"
        )));
        assert!(code.contains("pub mod wheelbase {"));
    }
    let bin = build(&half_code, &full_code);
    let mut soft = 0;
    for (spec, which, kind) in [
        (&half, "half_mpc", ControllerKind::Mpc),
        (&half, "half_tsfo_mpc", ControllerKind::TsfoMpc),
        (&full, "full_mpc", ControllerKind::Mpc),
    ] {
        let statuses = crosscheck_all(spec, &bin, which, kind);
        assert_eq!(statuses[4], 0, "{which}: no valid input refused");
        soft += statuses[1];
    }
    assert!(soft > 20, "the soft bounds are active on the bump: {soft}");
    delay_line_is_the_simulated_preview(&bin, &full);
}

/// The module's delay line, fed the road under the front wheels at the sampling instants of
/// the full car's one-sided bump at a speed whose delay is whole periods (2.7 m at 13.5 m/s:
/// 20 periods), gives the preview verify builds from the simulated road.
fn delay_line_is_the_simulated_preview(bin: &Path, spec: &Spec) {
    let mut spec = spec.clone();
    let scenario = &mut spec.simulation.scenarios[0];
    let spec::Road::Car(car) = &mut scenario.road else {
        unreachable!()
    };
    car.speed = 13.5;
    let scenario = scenario.clone();
    let mut child = Command::new(bin)
        .args(["delay", "full", "13.5"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut to = child.stdin.take().unwrap();
    let mut from = BufReader::new(child.stdout.take().unwrap());
    let (h, np, d) = (spec.simulation.plant_step, spec.mpc.np, 4);
    let m = (spec.sampling.t / h).round() as usize;
    let drive = verify::road::drive(&spec.plant, &scenario.road, h, (100 + np + 1) * m).unwrap();
    let window = verify::preview::Preview::new(&spec, &scenario, PreviewSource::Wheelbase, m);
    let mut compared = 0;
    for k in 0..100 {
        writeln!(to, "{} {}", drive.at(0, k * m), drive.at(1, k * m)).unwrap();
        to.flush().unwrap();
        let mut line = String::new();
        from.read_line(&mut line).unwrap();
        let (complete, w) = line.trim_end().split_once('|').unwrap();
        let w = numbers(w);
        let mut want = vec![0.0; np * d];
        window.fill(&drive, k, &mut want);
        if complete == "true" {
            for (j, (a, b)) in w.iter().zip(&want).enumerate() {
                assert!((a - b).abs() <= 1e-12, "k = {k}, entry {j}: {a} vs {b}");
            }
            compared += 1;
        }
    }
    assert!(compared >= 75, "{compared}");
    drop(to);
    let _ = child.wait();
}
