//! A crate outside the workspace embeds a controller generated from its own spec
//! in `build.rs` and verifies it from its own tests with `verify::embedded`:
//! `verify/examples/user-crate`, copied to a scratch directory with the spec
//! written by this test (the SUV of `verify::fixture`, which the example's own
//! `spec/suv.toml` must equal), built and tested with `cargo test`. Its tests
//! cross-check every step of its compiled module against the independent QP,
//! refuse an edited module, and snapshot the result tables.
//!
//! Builds the example's dependency graph once into `target/user-crate` (its
//! features differ from the workspace's, so little is shared: about 13 minutes
//! cold on 2 shared cores); later runs are incremental. Hence `#[ignore]`d in the
//! default run; run it with
//! `cargo test -p verify --test user_crate -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&src, &dst);
        } else if !src.to_string_lossy().ends_with(".snap.new") {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

/// The spec's keys and values, without comments and blank lines.
fn content(text: &str) -> Vec<&str> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
#[ignore = "builds a second dependency tree (~13 min cold): cargo test -p verify --test user_crate -- --ignored"]
fn an_embedding_crate_verifies_its_own_module() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let root = std::path::absolute(&root).unwrap();
    let example = root.join("verify/examples/user-crate");
    let shipped = std::fs::read_to_string(example.join("spec/suv.toml")).unwrap();
    assert_eq!(
        content(&shipped),
        content(verify::fixture::SUV),
        "the example's spec is the one this test writes"
    );

    let copy = Path::new(env!("CARGO_TARGET_TMPDIR")).join("user-crate");
    let _ = std::fs::remove_dir_all(&copy);
    copy_dir(&example, &copy);
    std::fs::write(copy.join("spec/suv.toml"), verify::fixture::SUV).unwrap();
    let manifest = std::fs::read_to_string(example.join("Cargo.toml"))
        .unwrap()
        .replace(
            "path = \"../../../",
            &format!("path = \"{}/", root.display()),
        );
    std::fs::write(copy.join("Cargo.toml"), manifest).unwrap();
    // the workspace's versions, so nothing is fetched
    std::fs::copy(root.join("Cargo.lock"), copy.join("Cargo.lock")).unwrap();

    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target: PathBuf = root.join("target/user-crate");
    let out = Command::new(cargo)
        .current_dir(&copy)
        .args(["test", "--offline", "--manifest-path"])
        .arg(copy.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .env("INSTA_UPDATE", "no")
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    for test in [
        "every_step_agrees_with_the_independent_qp ... ok",
        "closed_loop_tables ... ok",
        "the_module_is_checked_against_the_spec ... ok",
    ] {
        assert!(stdout.contains(test), "{test}\n{stdout}");
    }
}
