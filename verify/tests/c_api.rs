//! The C API (`[codegen] c_api = true`), from C: the shipped headers compile warning-free
//! (C99, C11, C++11) and every `#define` in them equals the Rust constant it names; the
//! example closed loops of `examples/c/closed_loop.c`, compiled with the system C compiler
//! against the static library `c/` builds, print exactly what the same loops print in Rust
//! through the Rust API (every input, status, estimate and plant state, bit for bit), invalid
//! input included; a module of two inputs, generated here in the inline run-time form (one
//! file, no dependency), steps through its C API from C exactly as through its Rust API; and so
//! does a module that follows a reference (the mass–spring's stroke, with a sensor): its
//! `reference` input, `reachable` output and the estimator's `feedback_step` with a reference,
//! a set-point beyond what its bound holds and a NaN one included.
//!
//! `verify/scripts/c_example.sh` runs the same example on an emulated Cortex-M4F and hands
//! its output to `c_loop_equals_the_rust_loop` (`C_EXAMPLE_OUTPUT=<file>`), which then holds
//! it to the Rust loop too.
//!
//! Needs a C compiler (`cc`, or `$CC`). The static library builds in
//! `$CARGO_TARGET_TMPDIR/c-api` (release, outside the workspace, like `c/`'s users build it).

#[allow(dead_code)]
mod pair;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use generated::{mass_spring, vehicle_zoh, vehicle_zoh_f32};
use synth_runtime::estimator::Measurement;
use synth_runtime::{Decision as _, Status};

fn root() -> PathBuf {
    std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".to_string())
}

/// Run `command`; its standard output, or a panic with everything it printed.
fn run(command: &mut Command) -> String {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("{command:?}: {e}"));
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.success(),
        "{command:?} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    stdout.into_owned()
}

/// `libcontrollers.a` for the host, built once (release, as `c/Cargo.toml` documents).
fn library() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        let target = scratch("c-api");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        run(Command::new(cargo)
            .args([
                "build",
                "--release",
                "--offline",
                "--quiet",
                "--manifest-path",
            ])
            .arg(root().join("c/Cargo.toml"))
            .env("CARGO_TARGET_DIR", &target)
            .env_remove("RUSTFLAGS"));
        target.join("release/libcontrollers.a")
    })
}

/// The flags every C file of the C route is compiled with here: strict and warning-free.
const STRICT: [&str; 5] = [
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-ffp-contract=off",
];

fn headers() -> PathBuf {
    root().join("generated/src")
}

// ---- the headers ----

/// Every object-like `#define NAME VALUE` of a header (the include guard and the function-like
/// helper macro of `_layout_ok` have no value of their own).
fn defines(header: &str) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    for line in header.lines() {
        let Some(rest) = line.strip_prefix("#define ") else {
            continue;
        };
        let mut words = rest.split_whitespace();
        let name = words.next().unwrap_or_default();
        if name.contains('(') {
            continue;
        }
        match words.next() {
            Some(value) => {
                let value = value
                    .parse()
                    .unwrap_or_else(|_| panic!("{line}: not a size"));
                out.push((name.to_string(), value));
            }
            None => assert!(name.ends_with("_H"), "{line}: a macro without a value"),
        }
    }
    out
}

/// The number of 8-byte words of a storage type.
fn words<T>() -> u64 {
    assert_eq!(std::mem::size_of::<T>() % 8, 0);
    (std::mem::size_of::<T>() / 8) as u64
}

/// A storage must hold its value after the 8-byte tag, with at most `MARGIN_WORDS` + 1 words
/// to spare on this (64-bit) host.
fn fits<Storage, Value>(what: &str) {
    let (storage, value) = (std::mem::size_of::<Storage>(), std::mem::size_of::<Value>());
    assert!(
        value + 8 <= storage,
        "{what}: {value} bytes do not fit {storage}"
    );
    let spare = storage - 8 - value;
    assert!(
        spare <= 8 * (codegen::c_api::MARGIN_WORDS + 1),
        "{what}: {spare} bytes to spare, the bound is loose"
    );
}

/// The `#define`s of MPC controller `$c` of module `$m` (storage `$state`), from
/// the Rust module's constants.
macro_rules! mpc_defines {
    ($m:ident, $c:ident, $state:ident, $up:literal) => {{
        use generated::$m::{c_api, $c};
        fits::<c_api::$state, $c::Controller>(stringify!($m::$c));
        vec![
            (concat!($up, "_NP"), $c::NP as u64),
            (
                concat!($up, "_N_PREVIEW"),
                <$c::Controller as synth_runtime::Controller>::N_PREVIEW as u64,
            ),
            (concat!($up, "_N_MOVES"), $c::N_MOVES as u64),
            (concat!($up, "_N_SLACK"), $c::N_SLACK as u64),
            (concat!($up, "_N_WEIGHTS"), $c::WEIGHT_NAMES.len() as u64),
            (
                concat!($up, "_MAX_ITERATIONS"),
                u64::from($c::MAX_ITERATIONS),
            ),
            (concat!($up, "_STORAGE_WORDS"), words::<c_api::$state>()),
        ]
    }};
}

fn expected_defines(module: &str) -> Vec<(&'static str, u64)> {
    match module {
        "mass_spring" => {
            use mass_spring::{c_api, lqr, mpc};
            fits::<c_api::LqrState, lqr::Controller>("mass_spring::lqr");
            let lqr_u = lqr::Controller::new().step(&lqr::Input { x: [0.0; 2] });
            let mut d = vec![
                ("MASS_SPRING_NX", mpc::NX as u64),
                ("MASS_SPRING_NU", lqr_u.u().len() as u64),
                ("MASS_SPRING_LQR_STORAGE_WORDS", words::<c_api::LqrState>()),
            ];
            assert_eq!(lqr::NX, mpc::NX);
            d.extend(mpc_defines!(mass_spring, mpc, MpcState, "MASS_SPRING_MPC"));
            d
        }
        "vehicle_zoh" => {
            use vehicle_zoh::{c_api, estimator, lqr, mpc, tsfo_mpc};
            fits::<c_api::LqrState, lqr::Controller>("vehicle_zoh::lqr");
            fits::<c_api::EstimatorState, estimator::Estimator>("vehicle_zoh::estimator");
            fits::<c_api::LqrFeedbackState, estimator::Feedback<lqr::Controller>>("lqr feedback");
            fits::<c_api::MpcFeedbackState, estimator::Feedback<mpc::Controller>>("mpc feedback");
            fits::<c_api::TsfoMpcFeedbackState, estimator::Feedback<tsfo_mpc::Controller>>(
                "tsfo_mpc feedback",
            );
            let mut d = vec![
                ("VEHICLE_ZOH_NX", estimator::NX as u64),
                ("VEHICLE_ZOH_NU", estimator::NU as u64),
                ("VEHICLE_ZOH_NY", estimator::NY as u64),
                ("VEHICLE_ZOH_ESTIMATOR_DELAY", estimator::DELAY as u64),
                ("VEHICLE_ZOH_LQR_STORAGE_WORDS", words::<c_api::LqrState>()),
                (
                    "VEHICLE_ZOH_ESTIMATOR_STORAGE_WORDS",
                    words::<c_api::EstimatorState>(),
                ),
                (
                    "VEHICLE_ZOH_LQR_FEEDBACK_STORAGE_WORDS",
                    words::<c_api::LqrFeedbackState>(),
                ),
                (
                    "VEHICLE_ZOH_MPC_FEEDBACK_STORAGE_WORDS",
                    words::<c_api::MpcFeedbackState>(),
                ),
                (
                    "VEHICLE_ZOH_TSFO_MPC_FEEDBACK_STORAGE_WORDS",
                    words::<c_api::TsfoMpcFeedbackState>(),
                ),
            ];
            assert_eq!((lqr::NX, mpc::NX, tsfo_mpc::NX), (4, 4, 4));
            d.extend(mpc_defines!(vehicle_zoh, mpc, MpcState, "VEHICLE_ZOH_MPC"));
            d.extend(mpc_defines!(
                vehicle_zoh,
                tsfo_mpc,
                TsfoMpcState,
                "VEHICLE_ZOH_TSFO_MPC"
            ));
            d
        }
        "vehicle_zoh_f32" => {
            use vehicle_zoh_f32::{c_api, lqr, mpc};
            fits::<c_api::LqrState, lqr::Controller>("vehicle_zoh_f32::lqr");
            let lqr_u = lqr::Controller::new().step(&lqr::Input { x: [0.0; 4] });
            let mut d = vec![
                ("VEHICLE_ZOH_F32_NX", mpc::NX as u64),
                ("VEHICLE_ZOH_F32_NU", lqr_u.u().len() as u64),
                (
                    "VEHICLE_ZOH_F32_LQR_STORAGE_WORDS",
                    words::<c_api::LqrState>(),
                ),
            ];
            d.extend(mpc_defines!(
                vehicle_zoh_f32,
                mpc,
                MpcState,
                "VEHICLE_ZOH_F32_MPC"
            ));
            d.extend(mpc_defines!(
                vehicle_zoh_f32,
                tsfo_mpc,
                TsfoMpcState,
                "VEHICLE_ZOH_F32_TSFO_MPC"
            ));
            d
        }
        other => panic!("no expectations for the header of {other}"),
    }
}

/// The shipped modules whose spec asks for the C API: exactly those with a header.
const WITH_C_API: [&str; 3] = ["mass_spring", "vehicle_zoh", "vehicle_zoh_f32"];

#[test]
fn every_define_of_the_shipped_headers_is_the_rust_constant() {
    let mut present: Vec<String> = std::fs::read_dir(headers())
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".h").map(str::to_string)
        })
        .collect();
    present.sort();
    assert_eq!(present, WITH_C_API, "a header per module with c_api = true");
    for module in WITH_C_API {
        let text = std::fs::read_to_string(headers().join(format!("{module}.h"))).unwrap();
        let mut found = defines(&text);
        let mut expected: Vec<(String, u64)> = expected_defines(module)
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect();
        found.sort();
        expected.sort();
        assert_eq!(found, expected, "{module}.h");
    }
}

#[test]
fn the_headers_compile_warning_free_and_agree_with_the_library_layout() {
    let dir = scratch("c-api-headers");
    let source = dir.join("all.c");
    std::fs::write(
        &source,
        "#include \"mass_spring.h\"\n#include \"vehicle_zoh.h\"\n#include \"vehicle_zoh_f32.h\"\n\
         #include \"mass_spring.h\" /* twice: the guard */\n\
         int main(void) {\n\
         \x20   return mass_spring_layout_ok() && vehicle_zoh_layout_ok() && vehicle_zoh_f32_layout_ok() ? 0 : 1;\n\
         }\n",
    )
    .unwrap();
    for std in ["-std=c99", "-std=c11"] {
        let exe = dir.join(format!("all{std}"));
        run(Command::new(cc())
            .arg(std)
            .args(STRICT)
            .arg("-I")
            .arg(headers())
            .arg(&source)
            .arg(library())
            .arg("-lm")
            .arg("-o")
            .arg(&exe));
        // exit 0: every struct's size (C11: and alignment) is the library's
        run(&mut Command::new(&exe));
    }
    // as C++ too, where a compiler is there (the headers' extern "C")
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".to_string());
    if Command::new(&cxx).arg("--version").output().is_ok() {
        run(Command::new(&cxx)
            .args(["-x", "c++", "-std=c++11", "-fsyntax-only"])
            .args(&STRICT[..4])
            .arg("-I")
            .arg(headers())
            .arg(&source));
    } else {
        eprintln!("note: no C++ compiler ({cxx}): the headers were not compiled as C++");
    }
}

// ---- the example's closed loops, in Rust ----

fn hex64(x: f64) -> String {
    format!(" {:016x}", x.to_bits())
}

fn hex32(x: f32) -> String {
    format!(" {:08x}", x.to_bits())
}

fn code(status: Status) -> i32 {
    match status {
        Status::Optimal => 0,
        Status::SoftConstraintsActive => 1,
        Status::Infeasible => 2,
        Status::IterationLimit => 3,
        Status::InvalidInput => 4,
    }
}

fn measurement(m: Measurement) -> i32 {
    match m {
        Measurement::Used => 0,
        Measurement::Rejected => 1,
        Measurement::Restarted => 2,
    }
}

/// A bump of height `h` and length `len` at speed `v`, starting at `t0`.
struct Bump {
    h: f64,
    len: f64,
    v: f64,
    t0: f64,
}

impl Bump {
    /// `closed_loop.c`'s `road_velocity`, operation for operation.
    fn velocity(&self, t: f64) -> f64 {
        let s = self.v * (t - self.t0) / self.len;
        if s <= 0.0 || s >= 1.0 {
            return 0.0;
        }
        let r = 1.0 - s;
        192.0 * self.h * (self.v / self.len) * s * s * r * r * (1.0 - 2.0 * s)
    }
}

const SPRING_BUMP: Bump = Bump {
    h: 0.03,
    len: 0.5,
    v: 1.0,
    t0: 0.1,
};
const CAR_BUMP: Bump = Bump {
    h: 0.07,
    len: 0.8,
    v: 20.0 / 3.6,
    t0: 0.5,
};
const SPRING_T: f64 = 0.005;
const CAR_T: f64 = 0.01;

fn mass_spring_plant(x: &[f64], u: f64, w: f64, dx: &mut [f64]) {
    dx[0] = x[1] - w;
    dx[1] = (-1000.0 * x[0] - 20.0 * (x[1] - w) + u) / 10.0;
}

fn quarter_car(x: &[f64], u: f64, w: f64, dx: &mut [f64]) {
    let spring = 19500.0 * x[2] + 1900.0 * (x[0] - x[1]);
    dx[0] = (u - spring) / 390.0;
    dx[1] = (spring - 185000.0 * x[3] - u) / 40.0;
    dx[2] = x[0] - x[1];
    dx[3] = x[1] - w;
}

fn body_acceleration(x: &[f64], u: f64) -> f64 {
    let spring = 19500.0 * x[2] + 1900.0 * (x[0] - x[1]);
    (u - spring) / 390.0
}

type Derivative = fn(&[f64], f64, f64, &mut [f64]);

/// `closed_loop.c`'s `advance`: RK4 over `substeps` steps of one period.
fn advance(f: Derivative, x: &mut [f64], u: f64, b: &Bump, t: f64, period: f64, substeps: u32) {
    let n = x.len();
    let h = period / f64::from(substeps);
    let (mut k1, mut k2, mut k3, mut k4, mut y) =
        ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    for s in 0..substeps {
        let ts = t + f64::from(s) * h;
        let (w0, wm, w1) = (b.velocity(ts), b.velocity(ts + 0.5 * h), b.velocity(ts + h));
        f(x, u, w0, &mut k1);
        for i in 0..n {
            y[i] = x[i] + 0.5 * h * k1[i];
        }
        f(&y[..n], u, wm, &mut k2);
        for i in 0..n {
            y[i] = x[i] + 0.5 * h * k2[i];
        }
        f(&y[..n], u, wm, &mut k3);
        for i in 0..n {
            y[i] = x[i] + h * k3[i];
        }
        f(&y[..n], u, w1, &mut k4);
        for i in 0..n {
            x[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

fn state(x: &[f64]) -> String {
    let mut s = " x".to_string();
    for v in x {
        s += &hex64(*v);
    }
    s
}

fn car_preview<const N: usize>(t: f64) -> [f64; N] {
    std::array::from_fn(|i| CAR_BUMP.velocity(t + i as f64 * CAR_T))
}

/// Every line `closed_loop.c` prints, from the Rust API.
fn rust_loop() -> Vec<String> {
    let mut lines = vec!["layout ok".to_string()];
    // mass_spring: LQR
    let mut lqr = mass_spring::lqr::Controller::new();
    let mut x = [0.0; 2];
    for k in 0..400 {
        let out = lqr.step(&mass_spring::lqr::Input { x });
        advance(
            mass_spring_plant,
            &mut x,
            out.u,
            &SPRING_BUMP,
            k as f64 * SPRING_T,
            SPRING_T,
            5,
        );
        lines.push(format!(
            "mass_spring_lqr {k} u{} status {}{}",
            hex64(out.u),
            code(out.status),
            state(&x)
        ));
    }
    // mass_spring: MPC
    let mut mpc = mass_spring::mpc::Controller::new();
    let (mut x, mut u) = ([0.0; 2], 0.0);
    for k in 0..400 {
        let out = mpc.step(&mass_spring::mpc::Input { x, u_prev: u });
        u = out.u;
        advance(
            mass_spring_plant,
            &mut x,
            u,
            &SPRING_BUMP,
            k as f64 * SPRING_T,
            SPRING_T,
            5,
        );
        lines.push(format!(
            "mass_spring_mpc {k} u{} status {} it {} slack{}{}",
            hex64(u),
            code(out.status),
            out.iterations,
            hex64(out.slack[0] + 0.0),
            state(&x)
        ));
    }
    // vehicle_zoh: T–S fuzzy MPC, full state, road preview
    let mut tsfo = vehicle_zoh::tsfo_mpc::Controller::new();
    let (mut x, mut u) = ([0.0; 4], 0.0);
    for k in 0..200 {
        let t = k as f64 * CAR_T;
        let input = vehicle_zoh::tsfo_mpc::Input {
            x,
            u_prev: u,
            preview: car_preview(t),
        };
        let out = tsfo.step(&input);
        u = out.u;
        advance(quarter_car, &mut x, u, &CAR_BUMP, t, CAR_T, 20);
        let weights: String = out.weights.iter().map(|w| hex64(*w)).collect();
        lines.push(format!(
            "vehicle_zoh_tsfo_mpc {k} u{} status {} it {} weights{weights}{}",
            hex64(u),
            code(out.status),
            out.iterations,
            state(&x)
        ));
    }
    // vehicle_zoh: MPC fed by its estimator
    let mut feedback = vehicle_zoh::estimator::feedback(vehicle_zoh::mpc::Controller::new());
    let (mut x, mut u) = ([0.0; 4], 0.0);
    for k in 0..200 {
        let t = k as f64 * CAR_T;
        let y = [body_acceleration(&x, u), x[2]];
        let preview: [f64; 10] = car_preview(t);
        let out = feedback.step(&y, &preview);
        u = out.u[0];
        advance(quarter_car, &mut x, u, &CAR_BUMP, t, CAR_T, 20);
        let it = out.controller.map_or(0, |c| c.iterations);
        let estimate: String = out.x.iter().map(|v| hex64(*v)).collect();
        lines.push(format!(
            "vehicle_zoh_mpc_feedback {k} u{} status {} measurement {} it {it} estimate{estimate}{}",
            hex64(u),
            code(out.status),
            measurement(out.measurement),
            state(&x)
        ));
    }
    // vehicle_zoh_f32: T–S fuzzy MPC in f32
    let mut tsfo32 = vehicle_zoh_f32::tsfo_mpc::Controller::new();
    let (mut x, mut u) = ([0.0f64; 4], 0.0f32);
    for k in 0..200 {
        let t = k as f64 * CAR_T;
        let input = vehicle_zoh_f32::tsfo_mpc::Input {
            x: x.map(|v| v as f32),
            u_prev: u,
            preview: std::array::from_fn(|i| CAR_BUMP.velocity(t + i as f64 * CAR_T) as f32),
        };
        let out = tsfo32.step(&input);
        u = out.u;
        advance(quarter_car, &mut x, f64::from(u), &CAR_BUMP, t, CAR_T, 20);
        lines.push(format!(
            "vehicle_zoh_f32_tsfo_mpc {k} u{} status {} it {}{}",
            hex32(u),
            code(out.status),
            out.iterations,
            state(&x)
        ));
    }
    lines.extend(rust_invalid());
    lines.extend(rust_resets());
    lines.push("done".to_string());
    lines
}

/// The example's invalid calls: what the Rust API answers, and for what only the C API can be
/// given (a storage `init` did not write, a NULL), the flagged result the C API promises.
fn rust_invalid() -> Vec<String> {
    use mass_spring::mpc;
    let line =
        |what: &str, status: i32, u: f64| format!("invalid {what} status {status} u{}", hex64(u));
    let mut lines = Vec::new();
    let mut c = mpc::Controller::new();
    let mut step = |x: [f64; 2], u_prev: f64| c.step(&mpc::Input { x, u_prev });
    let out = step([f64::NAN, 0.0], 0.0);
    lines.push(line("mpc_nan_x", code(out.status), out.u));
    let out = step([0.01, 0.0], f64::INFINITY);
    lines.push(line("mpc_inf_u_prev", code(out.status), out.u));
    let out = step([1e300, 0.0], 0.0);
    lines.push(line("mpc_huge_x", code(out.status), out.u));
    let out = step([0.01, 0.0], 0.0);
    lines.push(line("mpc_after", code(out.status), out.u));
    // no storage, no input, no controller: flagged, u = 0, nothing stepped
    lines.push(line("mpc_unwritten", 4, 0.0));
    lines.push(line("mpc_null_input", 4, 0.0));
    lines.push(line("mpc_null_controller", 4, 0.0));
    // no output: stepped all the same
    let out = step([0.01, 0.0], 0.0);
    lines.push(line("mpc_null_output", code(out.status), 0.0));
    let out = mass_spring::lqr::Controller::new().step(&mass_spring::lqr::Input {
        x: [0.01, f64::NEG_INFINITY],
    });
    lines.push(line("lqr_inf_x", code(out.status), out.u));
    lines.push(line("mpc_foreign_storage", 4, 0.0));
    let mut c32 = vehicle_zoh_f32::mpc::Controller::new();
    let mut input = vehicle_zoh_f32::mpc::Input {
        x: [0.0, f32::NAN, 0.0, 0.0],
        u_prev: 0.0,
        preview: [0.0; 10],
    };
    let out = c32.step(&input);
    lines.push(line("f32_mpc_nan_x", code(out.status), f64::from(out.u)));
    input.x[1] = 0.0;
    input.preview[3] = f32::INFINITY;
    let out = c32.step(&input);
    lines.push(line(
        "f32_mpc_inf_preview",
        code(out.status),
        f64::from(out.u),
    ));
    let mut e = vehicle_zoh::estimator::new();
    for (what, y) in [
        ("estimator_used", [0.1, 0.001]),
        ("estimator_nan_y", [f64::NAN, 0.001]),
        ("estimator_out_of_range", [0.1, 0.5]),
    ] {
        let out = e.update(&y, &[0.0]);
        lines.push(line(what, measurement(out.measurement), out.x[2]));
    }
    lines.push(line("estimator_null", -1, 0.0));
    lines
}

/// The example's `run_resets`: `start_at` and `reset` of the estimator, `reset` of a
/// controller fed by it.
fn rust_resets() -> Vec<String> {
    let mut lines = Vec::new();
    let (y, u_prev) = ([0.2, 0.004], [100.0]);
    let mut e = vehicle_zoh::estimator::new();
    e.start_at(&[0.01, -0.02, 0.003, -0.0004]);
    for what in ["estimator_started_at", "estimator_reset"] {
        let out = e.update(&y, &u_prev);
        let x: String = out.x.iter().map(|v| hex64(*v)).collect();
        lines.push(format!("reset {what} {}{x}", measurement(out.measurement)));
        e.reset();
    }
    let mut f = vehicle_zoh::estimator::feedback(vehicle_zoh::tsfo_mpc::Controller::new());
    let preview: [f64; 10] = std::array::from_fn(|i| 0.01 * i as f64);
    for k in 0..3 {
        let out = f.step(&y, &preview);
        lines.push(format!(
            "reset tsfo_mpc_feedback {k} status {} u{} it {}",
            code(out.status),
            hex64(out.u[0]),
            out.controller.map_or(0, |c| c.iterations)
        ));
        if k == 1 {
            f.reset();
        }
    }
    lines
}

/// The example, built for the host against the host library.
fn host_example() -> String {
    let dir = scratch("c-api-example");
    let exe = dir.join("closed_loop");
    run(Command::new(cc())
        .args(["-std=c99", "-O2"])
        .args(STRICT)
        .arg("-I")
        .arg(headers())
        .arg(root().join("examples/c/closed_loop.c"))
        .arg(library())
        .arg("-lm")
        .arg("-o")
        .arg(&exe));
    run(&mut Command::new(&exe))
}

/// The first line where `found` differs from `expected`, if any.
fn first_difference(expected: &[String], found: &str) -> Option<String> {
    let found: Vec<&str> = found.lines().collect();
    for (i, e) in expected.iter().enumerate() {
        match found.get(i) {
            Some(f) if f == e => {}
            Some(f) => return Some(format!("line {}:\n  rust: {e}\n  c:    {f}", i + 1)),
            None => return Some(format!("line {}: missing (rust: {e})", i + 1)),
        }
    }
    (found.len() > expected.len()).then(|| format!("{} extra lines", found.len() - expected.len()))
}

#[test]
fn c_loop_equals_the_rust_loop() {
    let expected = rust_loop();
    // the loops exercise what they should: soft bounds, the estimator, the flagged answers
    let count = |prefix: &str, needle: &str| {
        expected
            .iter()
            .filter(|l| l.starts_with(prefix) && l.contains(needle))
            .count()
    };
    assert!(
        count("mass_spring_mpc", "status 1 ") > 0,
        "a softened bound"
    );
    assert!(count("vehicle_zoh_tsfo_mpc", "status 1 ") > 0);
    assert_eq!(count("vehicle_zoh_mpc_feedback", "measurement 0 "), 200);
    for flagged in [
        "mpc_nan_x",
        "mpc_inf_u_prev",
        "lqr_inf_x",
        "f32_mpc_nan_x",
        "f32_mpc_inf_preview",
    ] {
        let line = expected.iter().find(|l| l.contains(flagged)).unwrap();
        assert!(line.ends_with("status 4 u 0000000000000000"), "{line}");
    }
    for rejected in ["estimator_nan_y", "estimator_out_of_range"] {
        let line = expected.iter().find(|l| l.contains(rejected)).unwrap();
        assert!(line.contains("status 1 "), "{line}");
    }
    // a reset forgets everything: the third step after it is the first again
    let first = expected
        .iter()
        .find(|l| l.starts_with("reset tsfo_mpc_feedback 0 "))
        .unwrap();
    let third = expected
        .iter()
        .find(|l| l.starts_with("reset tsfo_mpc_feedback 2 "))
        .unwrap();
    assert_eq!(
        first["reset tsfo_mpc_feedback 0".len()..],
        third["reset tsfo_mpc_feedback 2".len()..]
    );
    let host = host_example();
    if let Some(d) = first_difference(&expected, &host) {
        panic!("the host C loop differs from the Rust loop at {d}");
    }
    // the emulated Cortex-M4F's output, when verify/scripts/c_example.sh hands it over
    if let Some(path) = std::env::var_os("C_EXAMPLE_OUTPUT") {
        let target = std::fs::read_to_string(&path).unwrap();
        if let Some(d) = first_difference(&expected, &target) {
            panic!(
                "{}: the C loop differs from the Rust loop at {d}",
                Path::new(&path).display()
            );
        }
        eprintln!(
            "{}: equal to the Rust loop, {} lines",
            Path::new(&path).display(),
            expected.len()
        );
    }
}

// ---- a module of two inputs ----

const DRIVER: &str = r#"/* Steps the pair's controllers through their C API for the Rust side of the test. */
#include <string.h>
#include "pair.h"

static pair_lqr_t lqr;
static pair_mpc_t mpc;
static pair_tsfo_mpc_t tsfo;

void c_init(void) {
    pair_lqr_init(&lqr);
    pair_mpc_init(&mpc);
    pair_tsfo_mpc_init(&tsfo);
}

/* which: 0 lqr, 1 mpc, 2 tsfo_mpc. moves: N_MOVES entries (not written by the LQR). */
int32_t c_step(int which, const double x[PAIR_NX], const double u_prev[PAIR_NU],
               double u[PAIR_NU], double *moves, uint32_t *iterations) {
    int32_t status;
    if (which == 0) {
        pair_lqr_input_t in;
        pair_lqr_output_t out;
        memcpy(in.x, x, sizeof in.x);
        memcpy(in.u_prev, u_prev, sizeof in.u_prev);
        status = pair_lqr_step(&lqr, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        *iterations = 0;
    } else if (which == 1) {
        pair_mpc_input_t in;
        pair_mpc_output_t out;
        memcpy(in.x, x, sizeof in.x);
        memcpy(in.u_prev, u_prev, sizeof in.u_prev);
        status = pair_mpc_step(&mpc, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        memcpy(moves, out.moves, sizeof out.moves);
        *iterations = out.iterations;
    } else {
        pair_tsfo_mpc_input_t in;
        pair_tsfo_mpc_output_t out;
        memcpy(in.x, x, sizeof in.x);
        memcpy(in.u_prev, u_prev, sizeof in.u_prev);
        status = pair_tsfo_mpc_step(&tsfo, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        memcpy(moves, out.moves, sizeof out.moves);
        *iterations = out.iterations;
        if (out.status != status) return -100;
    }
    return status;
}

int c_layout_ok(void) { return pair_layout_ok(); }

void c_reset(void) {
    pair_lqr_reset(&lqr);
    pair_mpc_reset(&mpc);
    pair_tsfo_mpc_reset(&tsfo);
}

/* The fuzzy layer's weights for (x, u_prev), then one step of a second controller at them
 * (weights[0] replaced by `q1` when it is not 0); returns the step's status. */
int32_t c_scheduled(const double x[PAIR_NX], const double u_prev[PAIR_NU], double q1,
                    double weights[PAIR_TSFO_MPC_N_WEIGHTS], double u[PAIR_NU]) {
    static pair_tsfo_mpc_t at_weights;
    static int started = 0;
    pair_tsfo_mpc_input_t in;
    pair_tsfo_mpc_output_t out;
    int32_t status;
    if (!started) {
        pair_tsfo_mpc_init(&at_weights);
        started = 1;
    }
    memcpy(in.x, x, sizeof in.x);
    memcpy(in.u_prev, u_prev, sizeof in.u_prev);
    if (pair_tsfo_mpc_schedule(&in, weights) != 0) return -100;
    if (q1 != 0.0) weights[0] = q1;
    status = pair_tsfo_mpc_step_with_weights(&at_weights, &in, weights, &out);
    memcpy(u, out.u, sizeof out.u);
    return status;
}
"#;

const PAIR_MAIN: &str = r#"
mod pair;

use pair::runtime::{Controller, Decision, Status};

unsafe extern "C" {
    fn c_init();
    fn c_step(which: i32, x: *const f64, u_prev: *const f64, u: *mut f64, moves: *mut f64, iterations: *mut u32) -> i32;
    fn c_layout_ok() -> i32;
    fn c_reset();
    fn c_scheduled(x: *const f64, u_prev: *const f64, q1: f64, weights: *mut f64, u: *mut f64) -> i32;
}

fn code(s: Status) -> i32 {
    match s {
        Status::Optimal => 0,
        Status::SoftConstraintsActive => 1,
        Status::Infeasible => 2,
        Status::IterationLimit => 3,
        Status::InvalidInput => 4,
    }
}

/// A deterministic pseudo-random number in [−1, 1).
fn next(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Steps `which` through C and `rust` through Rust with the same inputs: every bit equal.
/// Returns how many steps were flagged, softened, and moved an input by its whole rate bound.
fn compare<C: Controller<Real = f64>>(which: i32, rust: &mut C) -> [usize; 3] {
    let mut state = 11u64 + which as u64;
    let (mut flagged, mut softened, mut rate_bound) = (0, 0, 0);
    let mut u_prev = [0.0; 2];
    for k in 0..300 {
        let mut x = [0.06 * next(&mut state), next(&mut state), 0.09 * next(&mut state), next(&mut state)];
        if k % 50 == 49 {
            x[k % 4] = f64::NAN;
        }
        let input = C::input(&x, &u_prev, &[]).unwrap();
        let r = rust.step(&input);
        let (mut u, mut moves, mut iterations) = ([0.0; 2], [0.0; pair::mpc::N_MOVES], 0u32);
        let status = unsafe { c_step(which, x.as_ptr(), u_prev.as_ptr(), u.as_mut_ptr(), moves.as_mut_ptr(), &mut iterations) };
        assert_eq!(status, code(r.status()), "controller {which} step {k}");
        assert_eq!(u.map(f64::to_bits).to_vec(), r.u().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "u, controller {which} step {k}");
        if which > 0 {
            assert_eq!(moves.map(f64::to_bits).to_vec(), r.moves().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "moves {which} {k}");
            assert_eq!(iterations, r.iterations());
        }
        flagged += usize::from(r.status() == Status::InvalidInput);
        softened += usize::from(r.status() == Status::SoftConstraintsActive);
        rate_bound += usize::from((u[0] - u_prev[0]).abs() >= 10.0 - 1e-9);
        u_prev = [u[0], u[1]];
    }
    [flagged, softened, rate_bound]
}

fn main() {
    assert_eq!(unsafe { c_layout_ok() }, 1, "the header's layout is the library's");
    unsafe { c_init() };
    let lqr_counts = compare(0, &mut pair::lqr::Controller::new());
    let mpc_counts = compare(1, &mut pair::mpc::Controller::new());
    let mut tsfo = pair::tsfo_mpc::Controller::new();
    let t = compare(2, &mut tsfo);
    // reset: both sides forget their warm start, and go on equal
    let (mut l, mut m) = (pair::lqr::Controller::new(), pair::mpc::Controller::new());
    unsafe { c_reset() };
    tsfo.reset();
    let again = [compare(0, &mut l), compare(1, &mut m), compare(2, &mut tsfo)];
    assert_eq!(again, [lqr_counts, mpc_counts, t], "the same runs again");
    // schedule and step_with_weights, at the fuzzy layer's weights and at a NaN weight
    let mut at = pair::tsfo_mpc::Controller::new();
    let mut state = 5u64;
    for k in 0..100 {
        let x = [0.06 * next(&mut state), next(&mut state), 0.09 * next(&mut state), next(&mut state)];
        let u_prev = [10.0 * next(&mut state), 10.0 * next(&mut state)];
        let q1 = if k % 10 == 9 { f64::NAN } else { 0.0 };
        let input = pair::tsfo_mpc::Input { x, u_prev };
        let mut weights = pair::tsfo_mpc::schedule(&input);
        let (mut c_weights, mut u) = ([0.0; pair::tsfo_mpc::N_WEIGHTS], [0.0; 2]);
        let status = unsafe { c_scheduled(x.as_ptr(), u_prev.as_ptr(), q1, c_weights.as_mut_ptr(), u.as_mut_ptr()) };
        assert_eq!(c_weights[1..].iter().map(|w| w.to_bits()).collect::<Vec<_>>(), weights[1..].iter().map(|w| w.to_bits()).collect::<Vec<_>>(), "schedule {k}");
        if q1 != 0.0 {
            weights[0] = q1;
        } else {
            assert_eq!(c_weights[0].to_bits(), weights[0].to_bits());
        }
        let r = at.step_with_weights(&input, &weights);
        assert_eq!(status, code(r.status), "step_with_weights {k}");
        assert_eq!(u.map(f64::to_bits), r.u.map(f64::to_bits), "step_with_weights {k}");
        assert!(q1 == 0.0 || r.status == Status::InvalidInput, "a NaN weight is flagged");
    }
    for counts in [lqr_counts, mpc_counts, t] {
        println!("{} {} {}", counts[0], counts[1], counts[2]);
    }
}
"#;

#[test]
fn a_two_input_module_steps_through_its_c_api_as_through_its_rust_api() {
    let dir = scratch("c-api-pair");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    // rate bounds too (10 N and 16 N a period): the LQR then reads `u_prev` as well
    let text = pair::pair("pair", "f64")
        .replace(
            "precision = \"f64\"",
            "precision = \"f64\"\nruntime = \"inline\"\nc_api = true",
        )
        .replace(
            "[mpc.constraints]\n",
            "[mpc.constraints]\ninput_rate_max = [2000.0, 3200.0]\n",
        );
    let spec = spec::parse_str(&text, "pair.toml", None).unwrap_or_else(|d| panic!("{d}"));
    assert!(spec.codegen.c_api);
    let ir = synth::synthesize(&spec, "pair.toml").unwrap();
    let module = codegen::generate(&ir).unwrap();
    let header = codegen::generate_c_header(&ir).unwrap();
    assert!(header.contains("#define PAIR_NU 2 "), "{header}");
    assert!(header.contains("double u[PAIR_NU];"));
    let lqr_input = &header[header.find("typedef struct pair_lqr_input").unwrap()..];
    assert!(lqr_input[..300].contains("u_prev[PAIR_NU]"), "{lqr_input}");
    std::fs::write(dir.join("src/pair.rs"), module).unwrap();
    std::fs::write(dir.join("pair.h"), header).unwrap();
    std::fs::write(dir.join("driver.c"), DRIVER).unwrap();
    std::fs::write(dir.join("src/main.rs"), PAIR_MAIN).unwrap();
    let build = format!(
        r#"use std::process::Command;
fn main() {{
    let out = std::env::var("OUT_DIR").unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let ok = Command::new(&cc)
        .args(["-std=c99", "-O2", {flags}, "-c", "driver.c", "-I", "."])
        .arg("-o").arg(format!("{{out}}/driver.o"))
        .status().unwrap().success();
    assert!(ok, "driver.c does not compile");
    let ok = Command::new("ar").arg("crs").arg(format!("{{out}}/libdriver.a")).arg(format!("{{out}}/driver.o"))
        .status().unwrap().success();
    assert!(ok, "ar");
    println!("cargo:rustc-link-search=native={{out}}");
    println!("cargo:rustc-link-lib=static=driver");
    println!("cargo:rerun-if-changed=driver.c");
    println!("cargo:rerun-if-changed=pair.h");
}}
"#,
        flags = STRICT.map(|f| format!("{f:?}")).join(", ")
    );
    std::fs::write(dir.join("build.rs"), build).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        "[package]\nname = \"c-api-pair\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[workspace]\n",
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let stdout = run(Command::new(cargo)
        .current_dir(&dir)
        .args(["run", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS"));
    // every controller met NaN (flagged) and its rate bound, the MPCs their soft bounds
    let counts: Vec<Vec<usize>> = stdout
        .lines()
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect();
    assert_eq!(counts.len(), 3, "{stdout}");
    for (i, c) in counts.iter().enumerate() {
        assert!(c[0] == 6 && c[2] > 0, "{stdout}");
        assert!(i == 0 || c[1] > 0, "{stdout}");
    }
}

// ---- a module that follows references ----

/// The C side of `a_tracking_module_steps_through_its_c_api_as_through_its_rust_api`: one
/// step of controller `which` (0 lqr, 1 mpc, 2 the mpc fed by the estimator, measuring `y`)
/// at the reference `r`; the inputs, the reachability flag and the status out.
const SPRING_DRIVER: &str = r#"
#include <string.h>
#include "spring.h"

static spring_lqr_t lqr;
static spring_mpc_t mpc;
static spring_mpc_feedback_t feedback;

void c_init(void) {
    spring_lqr_init(&lqr);
    spring_mpc_init(&mpc);
    spring_mpc_feedback_init(&feedback);
}

int c_layout_ok(void) { return spring_layout_ok(); }

int32_t c_step(int32_t which, const double x[SPRING_NX], const double u_prev[SPRING_NU],
               const double r[SPRING_MPC_N_REFERENCE], double y, double u[SPRING_NU],
               int32_t *reachable) {
    int32_t status;
    if (which == 0) {
        spring_lqr_input_t in;
        spring_lqr_output_t out;
        memcpy(in.x, x, sizeof in.x);
        memcpy(in.reference, r, sizeof in.reference);
        status = spring_lqr_step(&lqr, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        *reachable = out.reachable;
        if (out.status != status) return -100;
    } else if (which == 1) {
        spring_mpc_input_t in;
        spring_mpc_output_t out;
        memcpy(in.x, x, sizeof in.x);
        memcpy(in.u_prev, u_prev, sizeof in.u_prev);
        memcpy(in.reference, r, sizeof in.reference);
        status = spring_mpc_step(&mpc, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        *reachable = out.reachable;
        if (out.status != status) return -100;
    } else {
        spring_mpc_feedback_input_t in;
        spring_mpc_feedback_output_t out;
        in.y[0] = y;
        memcpy(in.reference, r, sizeof in.reference);
        status = spring_mpc_feedback_step(&feedback, &in, &out);
        memcpy(u, out.u, sizeof out.u);
        *reachable = out.controller.reachable;
        if (out.status != status) return -100;
    }
    return status;
}
"#;

const SPRING_MAIN: &str = r#"
mod spring;

use spring::runtime::{Controller, Decision};

unsafe extern "C" {
    fn c_init();
    fn c_layout_ok() -> i32;
    fn c_step(which: i32, x: *const f64, u_prev: *const f64, r: *const f64, y: f64, u: *mut f64, reachable: *mut i32) -> i32;
}

fn code(s: spring::Status) -> i32 {
    match s {
        spring::Status::Optimal => 0,
        spring::Status::SoftConstraintsActive => 1,
        spring::Status::Infeasible => 2,
        spring::Status::IterationLimit => 3,
        spring::Status::InvalidInput => 4,
    }
}

fn main() {
    use spring::shared::NX;
    assert_eq!(unsafe { c_layout_ok() }, 1, "the header's layout is the library's");
    unsafe { c_init() };
    let mut lqr = spring::lqr::Controller::new();
    let mut mpc = spring::mpc::Controller::new();
    let mut feedback = spring::estimator::feedback(spring::mpc::Controller::new());
    // a closed loop of the MPC on the model, its set-point stepping (once beyond what 50 N
    // holds, once NaN); the LQR and the estimator-fed MPC asked at the same states
    let a = spring::shared::PRED_A;
    let b = spring::estimator::TABLES.b;
    let mut x = [0.0; NX];
    let mut u_prev = [0.0];
    let (mut unreachable, mut flagged) = (0, 0);
    for k in 0..1000 {
        let set = if k < 100 { 0.0 } else if k < 250 { 0.01 } else if k < 300 { 0.07 } else { -0.005 };
        let r = [if k == 333 { f64::NAN } else { set }];
        for which in 0..3 {
            let (mut u, mut reachable) = ([0.0], 0i32);
            let status = unsafe { c_step(which, x.as_ptr(), u_prev.as_ptr(), r.as_ptr(), x[0], u.as_mut_ptr(), &mut reachable) };
            let (rust_u, rust_status, rust_reachable) = match which {
                0 => {
                    let o = lqr.step(&spring::lqr::Controller::tracking_input(&x, &u_prev, &r, &[]).unwrap());
                    (o.u, o.status, o.reachable)
                }
                1 => {
                    let o = mpc.step(&spring::mpc::Controller::tracking_input(&x, &u_prev, &r, &[]).unwrap());
                    (o.u, o.status, o.reachable)
                }
                _ => {
                    let o = feedback.step_tracking(&[x[0]], &r, &[]);
                    let c = o.controller.unwrap();
                    (o.u[0], o.status, c.reachable())
                }
            };
            assert_eq!(status, code(rust_status), "controller {which} step {k}");
            assert_eq!(u[0].to_bits(), rust_u.to_bits(), "controller {which} step {k}");
            assert_eq!(reachable, i32::from(rust_reachable), "controller {which} step {k}");
            if which == 1 {
                unreachable += usize::from(reachable == 0);
                flagged += usize::from(status == 4);
                u_prev = u;
            }
        }
        // the model, x⁺ = Ã x + B̃ u
        let mut next = [0.0; NX];
        for i in 0..NX {
            for j in 0..NX {
                next[i] += a[i][j] * x[j];
            }
            next[i] += b[i][0] * u_prev[0];
        }
        x = next;
    }
    println!("{unreachable} {flagged} {}", x[0]);
}
"#;

#[test]
fn a_tracking_module_steps_through_its_c_api_as_through_its_rust_api() {
    let dir = scratch("c-api-spring");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    // the mass–spring following its stroke (50 N holds at most 0.05 m), in the inline form
    // with its C API, the stroke measured by a sensor
    let text = include_str!("../../spec/examples/state_space.toml")
        .replace("name = \"mass_spring\"", "name = \"spring\"")
        .replace("qdu = 1e-3\n", "qdu = 1e-3\nreference = [\"stroke\"]\n")
        .replace("c_api = true", "c_api = true\nruntime = \"inline\"")
        .replace(
            "[simulation]",
            "[estimator]\nmeasured = [\"stroke\"]\nnoise_std = 1e-4\nstate_noise_std = [1e-4, 1e-3]\n\n[simulation]",
        );
    let spec = spec::parse_str(&text, "spring.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let ir = synth::synthesize(&spec, "spring.toml").unwrap();
    let module = codegen::generate(&ir).unwrap();
    let header = codegen::generate_c_header(&ir).unwrap();
    assert!(
        header.contains("#define SPRING_MPC_N_REFERENCE 1 ")
            && header.contains("double reference[SPRING_MPC_N_REFERENCE];")
            && header.contains("int32_t reachable;"),
        "{header}"
    );
    std::fs::write(dir.join("src/spring.rs"), module).unwrap();
    std::fs::write(dir.join("spring.h"), header).unwrap();
    std::fs::write(dir.join("driver.c"), SPRING_DRIVER).unwrap();
    std::fs::write(dir.join("src/main.rs"), SPRING_MAIN).unwrap();
    let build = format!(
        r#"use std::process::Command;
fn main() {{
    let out = std::env::var("OUT_DIR").unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let ok = Command::new(&cc)
        .args(["-std=c99", "-O2", {flags}, "-c", "driver.c", "-I", "."])
        .arg("-o").arg(format!("{{out}}/driver.o"))
        .status().unwrap().success();
    assert!(ok, "driver.c does not compile");
    let ok = Command::new("ar").arg("crs").arg(format!("{{out}}/libdriver.a")).arg(format!("{{out}}/driver.o"))
        .status().unwrap().success();
    assert!(ok, "ar");
    println!("cargo:rustc-link-search=native={{out}}");
    println!("cargo:rustc-link-lib=static=driver");
    println!("cargo:rerun-if-changed=driver.c");
    println!("cargo:rerun-if-changed=spring.h");
}}
"#,
        flags = STRICT.map(|f| format!("{f:?}")).join(", ")
    );
    std::fs::write(dir.join("build.rs"), build).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        "[package]\nname = \"c-api-spring\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[workspace]\n",
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let stdout = run(Command::new(cargo)
        .current_dir(&dir)
        .args(["run", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS"));
    // the far set-point unreachable for its 50 steps, and the NaN; the NaN flagged; the
    // stroke near the last set-point at the end
    let words: Vec<&str> = stdout.split_whitespace().collect();
    assert_eq!(words.len(), 3, "{stdout}");
    let (unreachable, flagged, stroke): (usize, usize, f64) = (
        words[0].parse().unwrap(),
        words[1].parse().unwrap(),
        words[2].parse().unwrap(),
    );
    assert_eq!((unreachable, flagged), (51, 1), "{stdout}");
    assert!((stroke + 0.005).abs() < 1e-6, "{stdout}");
}
