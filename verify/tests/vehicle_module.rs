//! A full car (`kind = "full_car"`, four actuators, anti-roll bars) from a spec this test
//! writes: synthesized, emitted, compiled in a crate outside the workspace and run in closed
//! loop on its exact discrete model (ZOH, written beside it by the test) from an initial
//! state that lifts one corner. Its MPC and LQR must keep every force within its bound,
//! never flag a valid input, keep the car bounded, and make the body's heave, pitch and roll
//! accelerations (the cost's outputs, evaluated from the model's own `C`, `D`) smaller than
//! the passive car's over the same run (measured: MPC −13 %, LQR −66 % of the passive sum of
//! squares); their first moves must equal the independent reference's (the QP rebuilt by
//! rollout and solved by clarabel, the LQR of its own Riccati iteration).

use std::path::{Path, PathBuf};
use std::process::Command;

const FULL_CAR: &str = r#"
name = "car"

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
prediction_horizon = 30
control_horizon = 4

[mpc.cost]
outputs = ["heave_acc", "pitch_acc", "roll_acc"]
q = [1.0, 1.0, 1.0]
qu = 1e-6
qdu = 1e-6

[mpc.constraints]
input_max = 1500.0

[[mpc.constraints.output]]
signal = "susp_defl_front_left"
max = 0.08
soft = { quadratic = 1e4 }

[controllers]
[controllers.lqr]
q = [1.0, 1.0, 1.0]
r = 1e-7
[controllers.mpc]

[simulation]
plant_step = 0.001

[[simulation.scenario]]
name = "settle"
disturbance = "none"
x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
duration = 1.0
"#;

const MAIN: &str = r#"
mod car;
mod plant;

use synth_runtime::Status;

fn norm(x: &[f64; 14]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn step(x: &[f64; 14], u: &[f64; 4]) -> [f64; 14] {
    let mut next = [0.0; 14];
    for i in 0..14 {
        next[i] = (0..14).map(|j| plant::A[i][j] * x[j]).sum::<f64>()
            + (0..4).map(|r| plant::B[i][r] * u[r]).sum::<f64>();
    }
    next
}

/// Σ of the squared body accelerations `C x + D u` (heave, pitch, roll).
fn accelerations(x: &[f64; 14], u: &[f64; 4]) -> f64 {
    (0..3)
        .map(|l| {
            let y = (0..14).map(|j| plant::C[l][j] * x[j]).sum::<f64>()
                + (0..4).map(|r| plant::D[l][r] * u[r]).sum::<f64>();
            y * y
        })
        .sum()
}

fn main() {
    // one corner lifted 5 cm, moving: the wheel coordinates follow the heave, pitch, roll
    let mut x0 = [0.0; 14];
    x0[0] = 0.02;
    x0[2] = 0.01;
    x0[3] = 0.05;
    x0[7] = 0.3;
    let (mut mpc, mut lqr) = (car::mpc::Controller::new(), car::lqr::Controller::new());
    let first = car::mpc::Controller::new().step(&car::mpc::Input { x: x0, u_prev: [0.0; 4] });
    let first_lqr = car::lqr::Controller::new().step(&car::lqr::Input { x: x0 });
    println!("{:?} {:?}", first.u, first_lqr.u);
    let (mut x, mut y, mut z) = (x0, x0, x0);
    let mut u_prev = [0.0; 4];
    let (mut saturated, mut peak) = (0, 0.0f64);
    let (mut j_mpc, mut j_lqr, mut j_passive) = (0.0, 0.0, 0.0);
    for _k in 0..300 {
        let out = mpc.step(&car::mpc::Input { x, u_prev });
        assert_ne!(out.status, Status::InvalidInput);
        for r in 0..4 {
            assert!(out.u[r].abs() <= car::mpc::U_MAX[r], "bound {r}");
            saturated += (out.u[r].abs() >= car::mpc::U_MAX[r] * (1.0 - 1e-9)) as usize;
            peak = peak.max(out.u[r].abs());
        }
        j_mpc += accelerations(&x, &out.u);
        x = step(&x, &out.u);
        u_prev = out.u;
        let l = lqr.step(&car::lqr::Input { x: y });
        assert_eq!(l.status, Status::Optimal);
        assert!(l.u.iter().zip(&car::lqr::U_MAX).all(|(u, m)| u.abs() <= *m));
        j_lqr += accelerations(&y, &l.u);
        y = step(&y, &l.u);
        j_passive += accelerations(&z, &[0.0; 4]);
        z = step(&z, &[0.0; 4]);
        for s in [&x, &y] {
            assert!(norm(s) < 10.0 * norm(&x0), "bounded: {s:?}");
        }
    }
    assert!(j_mpc < j_passive, "mpc {j_mpc} vs passive {j_passive}");
    assert!(j_lqr < 0.5 * j_passive, "lqr {j_lqr} vs passive {j_passive}");

    println!("{saturated} {peak}");
}
"#;

/// `pub const NAME: [[f64; C]; R] = …;` of a matrix.
fn constant(name: &str, m: &nalgebra::DMatrix<f64>) -> String {
    let rows: Vec<String> = m
        .row_iter()
        .map(|r| {
            let v: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    format!(
        "pub const {name}: [[f64; {}]; {}] = [{}];\n",
        m.ncols(),
        m.nrows(),
        rows.join(", ")
    )
}

#[test]
fn a_full_car_module_keeps_its_bounds_and_brings_the_car_to_rest() {
    let root = std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vehicle-module");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let spec = spec::parse_str(FULL_CAR, "car.toml", None).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!((spec.plant.n(), spec.plant.m()), (14, 4));
    let ir = synth::synthesize(&spec, "car.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ir.mpc[0].n_inputs, 4);
    let code = codegen::generate(&ir).unwrap_or_else(|e| panic!("{e}"));
    assert!(code.contains("pub const NU: usize = 4;"));
    std::fs::write(dir.join("src/car.rs"), code).unwrap();
    // the plant: the exact zero-order hold of the continuous model at the sampling period
    let cont = synth::discretize::Continuous::from_plant(&spec.plant).unwrap();
    let exact = synth::discretize::zoh(&cont, spec.sampling.t);
    let rows = |m: &nalgebra::DMatrix<f64>| {
        let index = |name: &str| spec.plant.output_index(name).unwrap();
        let picked: Vec<usize> = ["heave_acc", "pitch_acc", "roll_acc"].map(index).to_vec();
        m.select_rows(&picked)
    };
    let plant = constant("A", &exact.a)
        + &constant("B", &exact.b)
        + &constant("C", &rows(&exact.c))
        + &constant("D", &rows(&exact.d));
    std::fs::write(dir.join("src/plant.rs"), plant).unwrap();
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"vehicle-module\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\nsynth-runtime = {{ path = \"{}\" }}\n\n[workspace]\n",
            root.join("runtime").display()
        ),
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target: PathBuf = root.join("target/inputs-module");
    let out = Command::new(cargo)
        .current_dir(&dir)
        .args(["run", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    let numbers = |line: &str| -> Vec<f64> {
        line.split(|c: char| !(c.is_ascii_digit() || "-.e".contains(c)))
            .filter_map(|w| w.parse().ok())
            .collect()
    };
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    let first = numbers(lines[0]);
    let counts = numbers(lines[1]);
    assert_eq!((first.len(), counts.len()), (8, 2), "{stdout}");
    assert!(
        counts[1] > 100.0,
        "the MPC acts: peak force {} N",
        counts[1]
    );
    // the first moves against the independent reference (QP rebuilt by rollout, clarabel; its
    // own Riccati iteration), which takes the car with all four roads and their feedthrough
    let x0 = [
        0.02, 0.0, 0.01, 0.05, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let reference =
        verify::reference::Reference::new(&spec, verify::controllers::ControllerKind::Mpc).unwrap();
    let weights = spec.mpc.cost.weight_vector();
    let r = reference
        .step(&verify::qp::Params {
            x: &x0,
            u_prev: &[0.0; 4],
            preview: &[],
            weights: &weights,
            reference: &[],
        })
        .unwrap();
    let k = verify::lqr::gain(&spec).unwrap();
    let lqr = -(&k * nalgebra::DVector::from_column_slice(&x0));
    for i in 0..4 {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + b.abs());
        assert!(
            close(first[i], r.u[i]),
            "mpc input {i}: {} vs reference {}",
            first[i],
            r.u[i]
        );
        let expected = lqr[i].clamp(-1500.0, 1500.0);
        assert!(
            close(first[4 + i], expected),
            "lqr input {i}: {} vs {expected}",
            first[4 + i]
        );
    }
}
