//! The `verify` binary end to end on the small state-space example: tables on
//! stdout, JSON, CSV time series and SVG figures in the output directory.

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

#[test]
fn bad_spec_is_reported_not_a_panic() {
    let result = Command::new(env!("CARGO_BIN_EXE_verify"))
        .args(["report", "/nonexistent/spec.toml"])
        .output()
        .unwrap();
    assert!(!result.status.success());
    assert!(String::from_utf8_lossy(&result.stderr).contains("cannot read"));
}
