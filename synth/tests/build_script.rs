//! The `build.rs` route (`synth::pipeline::BuildScript`) speaks: it tells cargo to rerun for the
//! spec and every CSV road it reads, forwards each design warning as `cargo:warning=` lines
//! (one directive per line), fails on warnings only when asked (writing nothing then), and
//! refuses a bad spec with the located message.

use std::path::{Path, PathBuf};

use synth::pipeline::{BuildScript, PipelineError};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("build-script")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The directives `build` wrote, and its result.
fn run(build: &BuildScript, out: &Path) -> (Vec<String>, Result<PathBuf, PipelineError>) {
    let mut directives = Vec::new();
    let result = build.run_into(out, &mut directives);
    let text = String::from_utf8(directives).unwrap();
    (text.lines().map(str::to_string).collect(), result)
}

#[test]
fn warnings_reach_cargo_and_fail_the_build_only_when_asked() {
    let spec = root().join("spec/vehicle.toml");
    let out = scratch("warnings");
    let (lines, result) = run(&BuildScript::new(&spec), &out);
    let path = result.unwrap();
    assert_eq!(
        lines[0],
        format!("cargo:rerun-if-changed={}", spec.display())
    );
    let warnings: Vec<&String> = lines
        .iter()
        .filter(|l| l.starts_with("cargo:warning="))
        .collect();
    assert!(
        warnings
            .iter()
            .any(|l| l.starts_with("cargo:warning=warning[euler-unstable]:")),
        "{lines:#?}"
    );
    assert!(
        warnings
            .iter()
            .any(|l| l.starts_with("cargo:warning=  = hint: ")),
        "{lines:#?}"
    );
    // what `synth build` prints, line for line, and no note
    let design = synth::pipeline::synthesize_file(&spec).unwrap();
    let expected: Vec<String> = synth::pipeline::design_messages(&design)
        .into_iter()
        .filter(|(s, _)| *s != synth::ir::Severity::Info)
        .flat_map(|(_, t)| {
            t.lines()
                .map(|l| format!("cargo:warning={l}"))
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(warnings.len(), expected.len());
    assert!(warnings.iter().zip(&expected).all(|(a, b)| *a == b));
    assert!(!lines.iter().any(|l| l.contains("note[")), "{lines:#?}");
    let written = std::fs::read_to_string(&path).unwrap();
    assert_eq!(written, codegen::generate_for_include(&design.ir).unwrap());

    // denied: the same warnings, an error that counts them, nothing written
    let out = scratch("denied");
    let (lines, result) = run(&BuildScript::new(&spec).deny_warnings(true), &out);
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.starts_with("cargo:warning="))
            .count(),
        expected.len()
    );
    match result {
        Err(e @ PipelineError::Warnings { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("denies warnings") && text.contains("vehicle.toml"),
                "{text}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        0,
        "nothing written"
    );

    // a design without warnings passes a build that denies them
    let quiet = root().join("spec/examples/state_space.toml");
    let (lines, result) = run(
        &BuildScript::new(&quiet).deny_warnings(true),
        &scratch("quiet"),
    );
    result.unwrap();
    assert!(
        !lines.iter().any(|l| l.starts_with("cargo:warning=")),
        "{lines:#?}"
    );
}

#[test]
fn every_csv_road_is_a_rerun_trigger() {
    let spec = root().join("spec/vehicle_zoh.toml");
    let (lines, result) = run(&BuildScript::new(&spec), &scratch("csv"));
    result.unwrap();
    let csv = root().join("spec/roads/two_bumps.csv");
    assert!(
        lines.contains(&format!("cargo:rerun-if-changed={}", csv.display())),
        "{lines:#?}"
    );
}

#[test]
fn a_bad_spec_is_refused_with_its_location() {
    let dir = scratch("bad");
    let text = std::fs::read_to_string(root().join("spec/examples/state_space.toml"))
        .unwrap()
        .replacen("[mpc]", "[mpc]\nprediction_horizn = 3", 1);
    let spec = dir.join("bad.toml");
    std::fs::write(&spec, text).unwrap();
    let (lines, result) = run(&BuildScript::new(&spec), &dir);
    assert_eq!(lines.len(), 1, "only the spec's rerun trigger: {lines:#?}");
    let e = result.unwrap_err();
    let message = e.to_string();
    assert!(matches!(e, PipelineError::Spec(_)), "{message}");
    assert!(
        message.contains("prediction_horizn") && message.contains("bad.toml:"),
        "{message}"
    );
}
