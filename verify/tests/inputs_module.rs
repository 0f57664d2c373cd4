//! A controller of several inputs, generated from a spec this test writes and compiled in a
//! crate outside the workspace, against two controllers of one input: the plant is two
//! mass–spring–dampers side by side, each with its own actuator, bounds, weights and soft
//! stroke bound, so the two-input QP is the two one-input QPs side by side and its optimum is
//! theirs. Every step of closed loops that saturate the actuators and soften the bounds must
//! give the same inputs and status (to the solvers' rounding), every returned input must
//! satisfy its own bound, and NaN must give the flagged passive answer; the LQR of the pair
//! must be the two LQRs. The one-input controllers are cross-checked against the independent
//! reference elsewhere (`closed_loop_crosscheck`), so this checks the several-input path
//! against an independent answer.
//!
//! The scratch crate depends on `synth-runtime` alone; it builds in `target/inputs-module`.

mod pair;

use std::path::{Path, PathBuf};
use std::process::Command;

use pair::{LEFT, RIGHT, pair, single};

/// The generated module of `text`.
fn module(text: &str, name: &str) -> String {
    let spec = spec::parse_str(text, name, None).unwrap_or_else(|d| panic!("{name}: {d}"));
    let ir = synth::synthesize(&spec, name).unwrap_or_else(|e| panic!("{name}: {e}"));
    codegen::generate(&ir).unwrap_or_else(|e| panic!("{name}: {e}"))
}

const MAIN: &str = r#"
mod left;
mod left32;
mod pair;
mod pair32;
mod right;
mod right32;

use synth_runtime::Status;

/// A deterministic pseudo-random number in [−1, 1).
fn next(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Closed loops of the pair's controller `$c` against the left and right ones, in float `$t`
/// to tolerance `$tol`: (steps, saturated inputs, softened steps).
macro_rules! compare {
    ($pair:ident, $left:ident, $right:ident, $c:ident, $t:ty, $tol:expr) => {{
        let mut state = 7u64;
        let (mut steps, mut saturated, mut softened) = (0usize, 0usize, 0usize);
        for _run in 0..6 {
            let (mut both, mut l, mut r) = (
                $pair::$c::Controller::new(),
                $left::$c::Controller::new(),
                $right::$c::Controller::new(),
            );
            // strokes up to 3× their bounds, velocities up to 1 m/s
            let mut x: [$t; 4] = [
                (0.06 * next(&mut state)) as $t,
                next(&mut state) as $t,
                (0.09 * next(&mut state)) as $t,
                next(&mut state) as $t,
            ];
            let mut u_prev: [$t; 2] = [0.0, 0.0];
            for _k in 0..200 {
                let out = both.step(&$pair::$c::Input { x, u_prev });
                let a = l.step(&$left::$c::Input { x: [x[0], x[1]], u_prev: u_prev[0] });
                let b = r.step(&$right::$c::Input { x: [x[2], x[3]], u_prev: u_prev[1] });
                let ok = close(out.u[0] as f64, a.u as f64, $tol)
                    && close(out.u[1] as f64, b.u as f64, $tol);
                assert!(ok, "{}: u {:?} vs {} {} at {x:?}", stringify!($pair::$c), out.u, a.u, b.u);
                for i in 0..$pair::$c::N_MOVES {
                    let single = if i % 2 == 0 { a.moves[i / 2] } else { b.moves[i / 2] };
                    assert!(close(out.moves[i] as f64, single as f64, $tol), "move {i}");
                }
                // the pair's q1, q2, qu_left, qdu_left are the left's q1, q2, qu, qdu
                for (i, j) in [(0, 0), (1, 1), (4, 2), (6, 3)] {
                    let (p, s) = (out.weights[i] as f64, a.weights[j] as f64);
                    assert!(close(p, s, $tol), "weight {i}: {p} vs {s}");
                }
                let expected = match (a.status, b.status) {
                    (Status::SoftConstraintsActive, _) | (_, Status::SoftConstraintsActive) => {
                        Status::SoftConstraintsActive
                    }
                    _ => Status::Optimal,
                };
                assert_eq!(out.status, expected, "status at {x:?}");
                for r in 0..2 {
                    assert!(out.u[r].abs() <= $pair::$c::U_MAX[r], "bound {r}");
                    saturated += (out.u[r].abs() >= $pair::$c::U_MAX[r] * (1.0 - 1e-6)) as usize;
                }
                softened += (out.status == Status::SoftConstraintsActive) as usize;
                steps += 1;
                // the plant: the prediction model itself, kicked now and then
                let mut next_x: [$t; 4] = [0.0; 4];
                for i in 0..4 {
                    next_x[i] = (0..4).map(|j| $pair::shared::PRED_A[i][j] * x[j]).sum::<$t>();
                }
                next_x[1] += out.u[0] * (0.005 / 10.0) + (0.05 * next(&mut state)) as $t;
                next_x[3] += out.u[1] * (0.005 / 25.0) + (0.05 * next(&mut state)) as $t;
                x = next_x;
                u_prev = out.u;
            }
        }
        (steps, saturated, softened)
    }};
}

fn main() {
    // The LQR of the pair is the two LQRs.
    for i in 0..2 {
        assert!(close(pair::lqr::K[0][i], left::lqr::K[i], 1e-7), "K left {i}");
        assert!(close(pair::lqr::K[1][i + 2], right::lqr::K[i], 1e-7), "K right {i}");
        assert_eq!(pair::lqr::K[0][i + 2], 0.0);
    }
    assert_eq!(pair::mpc::U_MAX, [left::mpc::U_MAX, right::mpc::U_MAX]);
    let runs = [
        compare!(pair, left, right, mpc, f64, 1e-7),
        compare!(pair, left, right, tsfo_mpc, f64, 1e-7),
        compare!(pair32, left32, right32, mpc, f32, 2e-3),
        compare!(pair32, left32, right32, tsfo_mpc, f32, 2e-3),
    ];
    // NaN: flagged, passive, every input zero
    let mut c = pair::mpc::Controller::new();
    let out = c.step(&pair::mpc::Input { x: [f64::NAN, 0.0, 0.0, 0.0], u_prev: [0.0, 0.0] });
    assert_eq!((out.status, out.u), (Status::InvalidInput, [0.0, 0.0]));
    let mut c = pair32::tsfo_mpc::Controller::new();
    let out = c.step(&pair32::tsfo_mpc::Input { x: [0.0; 4], u_prev: [f32::NAN, 0.0] });
    assert_eq!((out.status, out.u), (Status::InvalidInput, [0.0, 0.0]));
    let out = pair::lqr::Controller::new().step(&pair::lqr::Input { x: [0.0, f64::INFINITY, 0.0, 0.0] });
    assert_eq!((out.status, out.u), (Status::InvalidInput, [0.0, 0.0]));
    // a huge state: inside the bounds, never a panic
    let mut c = pair::tsfo_mpc::Controller::new();
    let out = c.step(&pair::tsfo_mpc::Input { x: [1e300, -1e300, 1e200, 0.0], u_prev: [1e300, 0.0] });
    assert!(out.u[0].abs() <= 50.0 && out.u[1].abs() <= 80.0);
    for (steps, saturated, softened) in runs {
        println!("{steps} {saturated} {softened}");
    }
}
"#;

#[test]
fn a_two_input_module_is_the_two_one_input_modules() {
    let root = std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("inputs-module");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    for (suffix, precision) in [("", "f64"), ("32", "f32")] {
        let modules = [
            ("pair", pair(&format!("pair{suffix}"), precision)),
            (
                "left",
                single(&format!("left{suffix}"), &LEFT, true, precision),
            ),
            (
                "right",
                single(&format!("right{suffix}"), &RIGHT, false, precision),
            ),
        ];
        for (name, text) in modules {
            let code = module(&text, &format!("{name}{suffix}.toml"));
            if name == "pair" {
                let float = format!("f{}", &precision[1..]);
                assert!(code.contains("pub const NU: usize = 2;"), "NU");
                assert!(
                    code.contains(&format!("pub u: [{float}; NU],")),
                    "u of NU inputs"
                );
                assert!(
                    code.contains("\"qu_left\""),
                    "weights named after the inputs"
                );
            }
            std::fs::write(dir.join(format!("src/{name}{suffix}.rs")), code).unwrap();
        }
    }
    std::fs::write(dir.join("src/main.rs"), MAIN).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"inputs-module\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\nsynth-runtime = {{ path = \"{}\" }}\n\n[workspace]\n",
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
    // every loop must have exercised the bounds: saturated inputs and softened strokes
    let lines: Vec<Vec<usize>> = stdout
        .lines()
        .map(|l| {
            l.split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect()
        })
        .collect();
    assert_eq!(lines.len(), 4, "{stdout}");
    for counts in lines {
        assert!(
            counts.len() == 3 && counts[0] == 1200 && counts[1] > 0 && counts[2] > 0,
            "{stdout}"
        );
    }
}
