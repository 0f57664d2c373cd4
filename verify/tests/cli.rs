//! The `verify` binary end to end on the small state-space example: tables on
//! stdout, JSON, CSV time series and SVG figures in the output directory; `verify bound` on
//! the tuned quarter car.

use std::path::Path;
use std::process::Command;

#[test]
fn report_writes_tables_json_csv_and_figures() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_report");
    let _ = std::fs::remove_dir_all(&out);
    let json = out.join("extra.json");
    let result = Command::new(env!("CARGO_BIN_EXE_verify"))
        .current_dir(&root)
        .args(["report", "spec/examples/state_space.toml", "--out"])
        .arg(&out)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert!(
        stdout.contains("| mpc |") && stdout.contains("## Road `bump`"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["spec"], "mass_spring");
    assert_eq!(report["scenarios"][0]["runs"].as_array().unwrap().len(), 3);
    for file in [
        "tables.md",
        "report.json",
        "bump_passive.csv",
        "bump_lqr.csv",
        "bump_mpc.csv",
        "road_bump.svg",
        "response_bump.svg",
    ] {
        let text =
            std::fs::read_to_string(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(!text.is_empty(), "{file}");
        if file.ends_with(".svg") {
            assert!(text.contains("<svg") && text.contains("polyline"), "{file}");
        }
    }
    // 2 s at 1 ms plant steps: one header and 2000 rows
    let csv = std::fs::read_to_string(out.join("bump_mpc.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2001);
}

/// `verify bound` on the tuned spec: the three frontiers, each labelled with its road,
/// sampling and information, then every controller beside the frontier of its information;
/// `--frontiers-only` runs no controller.
#[test]
fn bound_prints_labelled_frontiers_and_every_controller() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let run = |extra: &[&str]| {
        let result = Command::new(env!("CARGO_BIN_EXE_verify"))
            .current_dir(&root)
            .args(["bound", "spec/vehicle_tuned.toml"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        String::from_utf8_lossy(&result.stdout).into_owned()
    };
    let full = run(&[]);
    for label in [
        "| continuous white noise, no preview | -17.3% ",
        "| as simulated, no preview | -14.0% ",
        "| as simulated, preview 20 × T | ",
        "- as simulated, preview 20 × T: road: noise of variance P/Δ held over each noise step Δ = 0.005 s",
        "control: the force chosen every T = 0.01 s and held",
        "information: x(kT), zr(kT) and the road ahead zr((k+1)T) … zr((k+20)T), 0.2 s",
        "| lqr | as simulated, no preview | ",
        "| tsfo_mpc | as simulated, preview 20 × T | ",
    ] {
        assert!(full.contains(label), "no `{label}` in\n{full}");
    }
    let frontiers = run(&["--frontiers-only"]);
    assert!(
        frontiers.contains("| as simulated, preview 20 × T | "),
        "{frontiers}"
    );
    assert!(!frontiers.contains("Each controller"), "{frontiers}");
}

#[test]
fn bad_spec_is_reported_not_a_panic() {
    let result = Command::new(env!("CARGO_BIN_EXE_verify"))
        .args(["report", "/nonexistent/spec.toml"])
        .output()
        .unwrap();
    assert!(!result.status.success());
    assert!(String::from_utf8_lossy(&result.stderr).contains("cannot read"));
}

/// Writes `text` as `<dir>/<file>` under this test's scratch directory.
fn write_spec(dir: &str, file: &str, text: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

fn verify(args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Command::new(env!("CARGO_BIN_EXE_verify"))
        .current_dir(&root)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        squeeze(&String::from_utf8_lossy(&out.stderr)),
    )
}

/// `text` without whitespace and miette's frame (it wraps long messages anywhere).
fn squeeze(text: &str) -> String {
    text.chars()
        .filter(|c| !c.is_whitespace() && !matches!(c, '│' | '×'))
        .collect()
}

/// A spec file written by the test, outside `spec/`, whose module is in the
/// `generated` crate (same text as the example, under another path) runs with
/// no source edit; changed, it is refused with the command that fixes it.
#[test]
fn a_written_spec_runs_its_module_or_names_the_fix() {
    let example = include_str!("../../spec/examples/state_space.toml");
    let same = write_spec("written_same", "my_spring.toml", example);
    let (ok, stdout, stderr) =
        verify(&["report".as_ref(), same.as_os_str(), "--no-sweep".as_ref()]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("mass_spring — closed-loop results (generated controllers)"),
        "{stdout}"
    );
    let (ok, stdout, stderr) = verify(&["crosscheck".as_ref(), same.as_os_str()]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("mass_spring / bump / mpc: 400 steps agree"),
        "{stdout}"
    );

    // another spec with the same name: nothing runs against the wrong code
    let heavier = example.replace("b = [0.0, 0.1]", "b = [0.0, 0.05]");
    assert_ne!(heavier, example);
    let other = write_spec("written_other", "mass_spring.toml", &heavier);
    for command in ["report", "crosscheck"] {
        let (ok, stdout, stderr) = verify(&[command.as_ref(), other.as_os_str()]);
        assert!(!ok && stdout.is_empty(), "{command}: {stdout}");
        assert!(
            stderr.contains(&squeeze("generated from another spec named `mass_spring`")),
            "{stderr}"
        );
        let fix = format!("cargo run --release -p synth -- build {}", other.display());
        assert!(stderr.contains(&squeeze(&fix)), "{stderr}");
    }
}

/// A spec with no module in this build (a 600 kg SUV written by the test): one
/// error naming both commands to run.
#[test]
fn a_spec_without_a_module_names_the_commands() {
    let suv = write_spec("written_suv", "my_suv.toml", verify::fixture::SUV);
    let (ok, stdout, stderr) = verify(&[
        "report".as_ref(),
        suv.as_os_str(),
        "--out".as_ref(),
        "out/suv".as_ref(),
    ]);
    assert!(!ok && stdout.is_empty());
    assert!(
        stderr.contains(&squeeze(
            "spec `suv` has no module in the `generated` crate"
        )),
        "{stderr}"
    );
    let path = suv.display();
    // the raw message holds each command on one line, whole, as it is copied
    let raw = Command::new(env!("CARGO_BIN_EXE_verify"))
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .args(["report".as_ref(), suv.as_os_str()])
        .output()
        .unwrap();
    let raw = String::from_utf8_lossy(&raw.stderr);
    for fix in [
        format!("cargo run --release -p synth -- build {path}"),
        format!("cargo run --release -p verify -- report {path}"),
    ] {
        assert!(stderr.contains(&squeeze(&fix)), "{stderr}");
        assert!(
            raw.lines().any(|l| l.contains(&fix)),
            "not on one line: {raw}"
        );
    }
    assert!(
        !Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../out/suv")
            .exists()
    );
}

/// A plant that is not a car (a DC motor written by the test), with the
/// controllers rebuilt from the spec: tables, CSV and figures carry the spec's
/// names and units of the input and the disturbance.
#[test]
fn a_motor_report_is_labelled_with_its_signals() {
    let motor = write_spec("written_motor", "dc_motor.toml", verify::fixture::DC_MOTOR);
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("motor_report");
    let _ = std::fs::remove_dir_all(&out);
    let (ok, stdout, stderr) = verify(&[
        "report".as_ref(),
        motor.as_os_str(),
        "--reference".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(ok, "{stderr}");
    for needle in [
        "## Scenario `release` (1 s, initial state x0 = [0.5000, 0], no disturbance)",
        "## Scenario `load_step` (1 s, load torque (N·m) step to 0.01000 from t = 0.2 s)",
        "| RMS voltage (V) | peak voltage (V) |",
    ] {
        assert!(stdout.contains(needle), "{needle}\n{stdout}");
    }
    assert!(
        !stdout.contains("Road") && !stdout.contains("paper"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("load_step_lqr.csv")).unwrap();
    assert!(
        csv.starts_with("t,load_torque,angle,speed,angle,speed,u\n"),
        "{}",
        &csv[..80]
    );
    let svg = std::fs::read_to_string(out.join("disturbance_load_step.svg")).unwrap();
    assert!(svg.contains("load torque (N·m)"), "no label in the figure");
}

/// A name or a path that holds a terminal escape or a bidi override is shown escaped in
/// every error of `verify` (spec diagnostics, its own errors, the paths it echoes).
#[test]
fn hostile_text_is_shown_escaped_in_every_error() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/examples/state_space.toml");
    let text = std::fs::read_to_string(&example).unwrap();
    let states = "states = [\"stroke\", \"velocity\"]";
    assert!(text.contains(states));
    let hostile = text.replacen(
        states,
        "states = [\"a\\u001b]0;PWNED\\u0007\", \"velocity\"]",
        1,
    );
    let bad_name = write_spec("escaped", "state.toml", &hostile);
    let vehicle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/vehicle.toml");
    let missing = "missing\u{1b}]0;PWNED\u{7}\u{202e}.toml";
    let no_dir = "no\u{1b}[2Jdir/inputs.bin";
    let cases: [(&str, Vec<&std::ffi::OsStr>, &str); 4] = [
        (
            "missing spec",
            vec!["report".as_ref(), missing.as_ref()],
            "missing\\u{1b}]0;PWNED\\u{7}\\u{202e}.toml",
        ),
        (
            "state name",
            vec!["bound".as_ref(), bad_name.as_os_str()],
            "a\\u{1b}]0;PWNED\\u{7}",
        ),
        (
            "output path",
            vec![
                "record-inputs".as_ref(),
                example.as_os_str(),
                "--steps".as_ref(),
                "1".as_ref(),
                "--out".as_ref(),
                no_dir.as_ref(),
            ],
            "no\\u{1b}[2Jdir/inputs.bin",
        ),
        (
            "argument",
            vec![
                "tune".as_ref(),
                vehicle.as_os_str(),
                "--out".as_ref(),
                "tuned.toml".as_ref(),
                "--controller".as_ref(),
                "x\u{202e}y".as_ref(),
            ],
            "x\\u{202e}y",
        ),
    ];
    for (case, args, shown) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_verify"))
            .current_dir(env!("CARGO_TARGET_TMPDIR"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{case}: accepted");
        let raw = err.chars().find(|&c| c != '\n' && spec::text::is_unsafe(c));
        assert_eq!(raw, None, "{case}: raw in {err:?}");
        assert!(
            squeeze(&err).contains(shown),
            "{case}: `{shown}` not in\n{err}"
        );
    }
}

/// `verify tune` given absolute paths writes a tuned spec whose first line names them
/// relative to the workspace (the file name alone outside it): the bytes do not depend on
/// the machine.
#[test]
fn a_tuned_spec_names_no_absolute_path() {
    let vehicle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/vehicle.toml");
    let text = std::fs::read_to_string(vehicle)
        .unwrap()
        .replace("duration = 3.0", "duration = 0.5")
        .replace("duration = 10.0", "duration = 0.5")
        .replace("name = \"vehicle\"", "name = \"tune_paths_car\"");
    let spec = std::fs::canonicalize(write_spec("tune-paths", "car.toml", &text)).unwrap();
    let dir = spec.parent().unwrap().to_path_buf();
    let out = dir.join("tuned.toml");
    let svg = format!("--svg={}", dir.join("tradeoff.svg").display());
    let result = Command::new(env!("CARGO_BIN_EXE_verify"))
        .arg("tune")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .args([
            svg.as_str(),
            "--evaluations",
            "2",
            "--seeds",
            "1",
            "--vary",
            "weights",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{err}");
    let tuned = std::fs::read_to_string(&out).unwrap();
    let first = tuned.lines().next().unwrap();
    assert!(first.starts_with("# Written by `verify tune "), "{first}");
    assert!(!first.contains(dir.to_str().unwrap()), "{first}");
    assert!(!first.contains(" /") && !first.contains("=/"), "{first}");
    for name in [
        "car.toml --out ",
        "tuned.toml --svg=",
        "tradeoff.svg --evaluations 2",
    ] {
        assert!(first.contains(name), "`{name}` not in {first}");
    }
}

/// A plant variation that is unstable on its own stops `verify report` (and `verify tune
/// --robust`) before anything runs, with the file, line and column of the varied parameter;
/// `--no-variations` runs the report without it.
#[test]
fn an_unstable_variation_is_reported_at_its_line() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../spec/examples/state_space.toml"),
    )
    .unwrap();
    let text = format!(
        "{base}\n[[simulation.variation]]\nname = \"soft\"\nplant = {{ \"a[1][0]\" = {{ factor = -0.5 }} }}\n"
    );
    let line = text.lines().count();
    let path = write_spec("cli_variation", "unstable.toml", &text);
    let (ok, _, stderr) = verify(&["report".as_ref(), path.as_os_str(), "--reference".as_ref()]);
    assert!(!ok);
    assert!(stderr.contains("unstableonitsown"), "{stderr}");
    assert!(
        stderr.contains(&format!("unstable.toml:{line}:9")),
        "{stderr}"
    );
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_variation/tuned.toml");
    let (ok, _, stderr) = verify(&[
        "tune".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--controller".as_ref(),
        "mpc".as_ref(),
        "--minimize".as_ref(),
        "stroke".as_ref(),
        "--hold".as_ref(),
        "velocity".as_ref(),
        "--robust".as_ref(),
        "worst".as_ref(),
        "--evaluations".as_ref(),
        "1".as_ref(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains(&format!("unstable.toml:{line}:9")),
        "{stderr}"
    );
    let (ok, stdout, stderr) = verify(&[
        "report".as_ref(),
        path.as_os_str(),
        "--reference".as_ref(),
        "--no-variations".as_ref(),
        "--no-sweep".as_ref(),
    ]);
    assert!(ok, "{stderr}");
    assert!(!stdout.contains("not the model"), "{stdout}");
}
