//! 1. The registry: every module of the `generated` crate (the `pub mod` lines
//!    of `generated/src/lib.rs`) becomes a match arm of `registry::controllers_for`
//!    (see `src/registry_gen.rs`), so `verify report SPEC` runs any spec's module
//!    after `synth build SPEC`, with no source edit: cargo reruns this script when
//!    `lib.rs` or a module changes.
//! 2. Exercises the build-script route of `synth::pipeline`: the state-space
//!    example is generated into OUT_DIR at build time, and `tests/build_rs.rs`
//!    checks it against the checked-in module.
//! 3. With feature `daqp`, builds DAQP for the solver benchmarks from the C
//!    sources of the `daqp` Python package's source distribution, fetched with
//!    pip at build time (see [`daqp`]).

use std::path::{Path, PathBuf};

#[path = "src/registry_gen.rs"]
#[allow(dead_code)]
mod registry_gen;

fn main() {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let generated = manifest.join("../generated/src");
    if let Err(e) = write_registry(&generated) {
        panic!("verify/build.rs: {e}");
    }
    let spec = manifest.join("../spec/examples/state_space.toml");
    if let Err(e) = synth::pipeline::compile_to_out_dir(spec) {
        panic!("{e}");
    }
    #[cfg(feature = "daqp")]
    if let Err(e) = daqp::build() {
        panic!("feature `daqp`: {e}");
    }
}

/// DAQP from its Python source distribution: `pip download` into
/// `$DAQP_SDIST_DIR` (a cache kept between builds) or OUT_DIR, unpacked with
/// `tar`, compiled with `cc` at `-O3` (and `-march=native` unless
/// `DAQP_NATIVE=0`) together with `daqp/shim.c`.
#[cfg(feature = "daqp")]
mod daqp {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    /// The DAQP release the benchmarks are written against.
    const VERSION: &str = "0.11.0";

    fn run(cmd: &mut Command) -> Result<(), String> {
        let status = cmd
            .status()
            .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("{cmd:?} failed: {status}"))
        }
    }

    /// The sdist in `dir`, downloaded there first when missing.
    fn sdist(dir: &Path) -> Result<PathBuf, String> {
        let file = dir.join(format!("daqp-{VERSION}.tar.gz"));
        if !file.exists() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
            // `--no-binary daqp`: the source distribution of daqp alone (its
            // build dependencies, which pip installs to read its metadata, as wheels)
            run(Command::new(python)
                .args(["-m", "pip", "download", "--no-deps", "--no-binary", "daqp"])
                .arg("-d")
                .arg(dir)
                .arg(format!("daqp=={VERSION}")))?;
        }
        if file.exists() {
            Ok(file)
        } else {
            Err(format!("pip did not leave {}", file.display()))
        }
    }

    pub fn build() -> Result<(), String> {
        println!("cargo:rerun-if-env-changed=DAQP_SDIST_DIR");
        println!("cargo:rerun-if-env-changed=DAQP_NATIVE");
        println!("cargo:rerun-if-changed=daqp/shim.c");
        let out = PathBuf::from(std::env::var("OUT_DIR").map_err(|e| e.to_string())?);
        let cache = std::env::var_os("DAQP_SDIST_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| out.join("daqp-sdist"));
        let archive = sdist(&cache)?;
        run(Command::new("tar")
            .arg("xzf")
            .arg(&archive)
            .arg("-C")
            .arg(&out))?;
        let csrc = out.join(format!("daqp-{VERSION}")).join("csrc");
        let mut files: Vec<PathBuf> = std::fs::read_dir(csrc.join("src"))
            .map_err(|e| format!("{}: {e}", csrc.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "c"))
            .collect();
        files.sort();
        let mut build = cc::Build::new();
        build
            .files(&files)
            .file("daqp/shim.c")
            .include(csrc.join("include"))
            .opt_level(3)
            .warnings(false);
        if std::env::var("DAQP_NATIVE").map_or(true, |v| v != "0") {
            build.flag_if_supported("-march=native");
        }
        build.try_compile("daqp").map_err(|e| e.to_string())
    }
}

fn write_registry(generated: &Path) -> Result<(), String> {
    let read = |path: &Path| {
        println!("cargo:rerun-if-changed={}", path.display());
        std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
    };
    let lib = read(&generated.join("lib.rs"))?;
    let mut modules = Vec::new();
    for name in registry_gen::module_names(&lib)? {
        let path = generated.join(format!("{name}.rs"));
        let info = registry_gen::describe(&name, &read(&path)?)?;
        let absolute = std::path::absolute(&path).map_err(|e| e.to_string())?;
        modules.push((info, absolute.display().to_string()));
    }
    let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("OUT_DIR is not set")?);
    let source = registry_gen::registry_source(&modules);
    let target = out.join("registry.rs");
    if std::fs::read_to_string(&target).ok().as_deref() != Some(source.as_str()) {
        std::fs::write(&target, source).map_err(|e| format!("{}: {e}", target.display()))?;
    }
    Ok(())
}
