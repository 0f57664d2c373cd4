//! Issue #28, item 3: whatever `synth check` accepts builds and verifies; whatever cannot is
//! refused by `check`, located at its key, with the usable range. One table of extreme
//! values in the numeric fields that used to pass `check` and fail later (a fuzzy domain the
//! emitter refused, an output bound that made the two MPC modules' rows NaN, roads and
//! disturbances whose runs overflowed, hung or broke the bound): each spec, written by the
//! test, is either refused by `synth::pipeline::synthesize_file` (what `synth check` runs)
//! with a diagnostic at the expected key, pointing at the value, or it generates (what
//! `synth build` writes, into a scratch crate) and `verify report` (its reference
//! controllers, without the sweep) succeeds within a time cap.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use synth::pipeline::{self, BuildOptions, PipelineError};

const VEHICLE: &str = include_str!("../../spec/vehicle.toml");
const VEHICLE_F32: &str = include_str!("../../spec/vehicle_f32.toml");
const STATE_SPACE: &str = include_str!("../../spec/examples/state_space.toml");

/// What a case must give.
enum Expect {
    /// Refused at this key, the diagnostic pointing at this text (the value).
    Refused(&'static str, &'static str),
    /// Builds, and `verify report` runs.
    Verifies,
}
use Expect::{Refused, Verifies};

/// `(name, base spec, edits (old → new, each once), expectation)`.
type Case = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
    Expect,
);

/// The vehicle specs' scenarios, shortened for the test (the bump still passes, at 0.5 s).
const SHORT: [(&str, &str); 2] = [
    ("duration = 3.0 ", "duration = 1.0 "),
    ("duration = 10.0 ", "duration = 1.0 "),
];

const ROWS: &str = "min = -0.085, max = 0.085";

fn cases() -> Vec<Case> {
    vec![
        // fuzzy domains: narrow away from zero (builds in f64, refused in f32, where its
        // peaks coincide), overflowing, subnormal
        (
            "fuzzy_narrow",
            VEHICLE,
            &[(ROWS, "min = 10.0, max = 10.000000001")],
            Verifies,
        ),
        (
            "fuzzy_narrow_f32",
            VEHICLE_F32,
            &[(ROWS, "min = 10.0, max = 10.000000001")],
            Refused("fuzzy.rows.max", "10.000000001"),
        ),
        (
            "fuzzy_f32_ok",
            VEHICLE_F32,
            &[(ROWS, "min = 10.0, max = 10.001")],
            Verifies,
        ),
        (
            "fuzzy_huge",
            VEHICLE,
            &[(ROWS, "min = -1e308, max = 1e308")],
            Refused("fuzzy.rows.max", "1e308"),
        ),
        (
            "fuzzy_subnormal",
            VEHICLE,
            &[(ROWS, "min = -5e-324, max = 5e-324")],
            Refused("fuzzy.rows.max", "5e-324"),
        ),
        (
            "fuzzy_past_f32",
            VEHICLE_F32,
            &[(ROWS, "min = -1e39, max = 1e39")],
            Refused("fuzzy.rows.max", "1e39"),
        ),
        // output bounds: rows overflowing (both MPC modules' rows were NaN), row scales
        // overflowing (a hard bound far too large); extreme but usable ones work
        (
            "bound_subnormal",
            VEHICLE,
            &[("\nmax = 0.06\n", "\nmax = 5e-324\n")],
            Refused("mpc.constraints.output[0].max", "5e-324"),
        ),
        (
            "bound_subnormal_soft",
            STATE_SPACE,
            &[("max = 0.02 ", "max = 5e-324 ")],
            Refused("mpc.constraints.output[0].max", "5e-324"),
        ),
        (
            "bound_hard_huge",
            VEHICLE,
            &[("\nmax = 0.06\n", "\nmax = 1e307\n")],
            Refused("mpc.constraints.output[0].max", "1e307"),
        ),
        (
            "bound_tiny",
            VEHICLE,
            &[("\nmax = 0.06\n", "\nmax = 1e-300\n")],
            Verifies,
        ),
        (
            "bound_large",
            VEHICLE,
            &[("\nmax = 4300.0\n", "\nmax = 1e300\n")],
            Verifies,
        ),
        // random roads: noise samples without end (a hang), a noise variance and roads
        // that overflow; very smooth roads (the bound used to fail from gq = 1e-8 down)
        (
            "noise_step_subnormal",
            VEHICLE,
            &[("noise_step = 0.005 ", "noise_step = 5e-324 ")],
            Refused("simulation.scenario[1].noise_step", "5e-324"),
        ),
        (
            "noise_step_tiny",
            VEHICLE,
            &[("noise_step = 0.005 ", "noise_step = 1e-300 ")],
            Refused("simulation.scenario[1].noise_step", "1e-300"),
        ),
        (
            "noise_power_huge",
            VEHICLE,
            &[("noise_power = 1.0", "noise_power = 1e308")],
            Refused("simulation.scenario[1].noise_power", "1e308"),
        ),
        (
            "gq_huge",
            VEHICLE,
            &[("gq = 6.4e-5 ", "gq = 1e308 ")],
            Refused("simulation.scenario[1].gq", "1e308"),
        ),
        (
            "gq_large",
            VEHICLE,
            &[("gq = 6.4e-5 ", "gq = 1e280 ")],
            Verifies,
        ),
        (
            "gq_smooth",
            VEHICLE,
            &[("gq = 6.4e-5 ", "gq = 1e-8 ")],
            Verifies,
        ),
        (
            "gq_tiny",
            VEHICLE,
            &[("gq = 6.4e-5 ", "gq = 1e-300 ")],
            Verifies,
        ),
        (
            "bump_huge",
            VEHICLE,
            &[("height = 0.07 ", "height = 1e200 ")],
            Refused("simulation.scenario[0].height", "1e200"),
        ),
        // disturbance signals: a step whose run overflows (and whose figures hung
        // plotters), and the largest usable one
        (
            "step_huge",
            STATE_SPACE,
            &[(
                "road = \"bump\"\nheight = 0.03                  # m\nlength = 0.5                   # m\nspeed_kmh = 3.6                # 1 m/s\n",
                "disturbance = \"step\"\namplitude = 1e308\n",
            )],
            Refused("simulation.scenario[0].amplitude", "1e308"),
        ),
        (
            "step_large",
            STATE_SPACE,
            &[(
                "road = \"bump\"\nheight = 0.03                  # m\nlength = 0.5                   # m\nspeed_kmh = 3.6                # 1 m/s\n",
                "disturbance = \"step\"\namplitude = 1e140\n",
            )],
            Verifies,
        ),
    ]
}

/// A fresh scratch directory with a generated crate's `out/lib.rs`.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hostile_specs")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(dir.join("out/lib.rs"), "//! Scratch generated crate.\n").unwrap();
    dir
}

/// `base` renamed to `name`, with `edits` (each must occur) and, for a vehicle, [`SHORT`].
fn spec_text(name: &str, base: &str, edits: &[(&str, &str)]) -> String {
    let mut text = base.to_string();
    let old_name = text
        .lines()
        .find_map(|l| l.strip_prefix("name = \""))
        .and_then(|l| l.split('"').next())
        .unwrap()
        .to_string();
    text = text.replacen(
        &format!("name = \"{old_name}\""),
        &format!("name = \"{name}\""),
        1,
    );
    let short: &[(&str, &str)] = if base.contains("duration = 10.0 ") {
        &SHORT
    } else {
        &[]
    };
    for (old, new) in edits.iter().chain(short) {
        assert!(text.contains(old), "{name}: `{old}` not in the base spec");
        text = text.replacen(old, new, 1);
    }
    text
}

/// `verify report` on `spec`, killed (and `Err`) after `limit`.
fn verify_report(dir: &Path, spec: &Path, limit: Duration) -> Result<(), String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_verify"))
        .args([
            "report",
            "--reference",
            "--no-sweep",
            "--cap",
            "60",
            "--out",
        ])
        .arg(dir.join("report"))
        .arg(spec)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            let _ = child.wait();
            return Err(format!("verify report did not finish in {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

#[test]
fn check_refuses_at_the_key_or_the_spec_builds_and_verifies() {
    let mut failures = Vec::new();
    for (name, base, edits, expect) in cases() {
        let dir = scratch(name);
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, spec_text(name, base, edits)).unwrap();
        let checked = pipeline::synthesize_file(&path);
        match (expect, checked) {
            (Refused(key, value), Err(PipelineError::Spec(diags))) => {
                let at_key = diags.0.iter().find(|d| d.key == key);
                match at_key {
                    None => failures.push(format!("{name}: refused, but not at `{key}`: {diags}")),
                    Some(d) => {
                        let ranged = d.expected.is_some() || d.message.contains("usable");
                        if !d.snippet.contains(value) || d.line == 0 || !ranged {
                            failures.push(format!(
                                "{name}: `{key}` not located at `{value}` with a range: {d:?}"
                            ));
                        }
                    }
                }
            }
            (Refused(key, _), Err(e)) => failures.push(format!(
                "{name}: refused, not by a located diagnostic at `{key}`: {e}"
            )),
            (Refused(key, _), Ok(_)) => {
                failures.push(format!("{name}: accepted, expected a refusal at `{key}`"))
            }
            (Verifies, Err(e)) => failures.push(format!("{name}: refused: {e}")),
            (Verifies, Ok(design)) => {
                let built =
                    pipeline::emit_all(&[design], &dir.join("out"), BuildOptions::default());
                if let Err(e) = built {
                    failures.push(format!("{name}: check accepts it, build refuses it: {e}"));
                    continue;
                }
                if let Err(e) = verify_report(&dir, &path, Duration::from_secs(300)) {
                    failures.push(format!("{name}: builds, but verify report fails: {e}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
