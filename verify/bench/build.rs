//! 1. The scaling benchmark's modules: `spec/vehicle_zoh.toml` at the prediction horizons
//!    `SCALING_NP` (control horizon Np / 5; `CHECK_NP` alone in an unoptimized build),
//!    written as specs into OUT_DIR and compiled there with
//!    `synth::pipeline::compile_to_out_dir` (see [`scaling`]).
//! 2. With feature `daqp`, DAQP for the solver benchmarks from the C sources of the `daqp`
//!    Python package's source distribution, fetched with pip at build time (see [`daqp`]).

#[path = "src/scaled.rs"]
mod scaled;

fn main() {
    if let Err(e) = scaling::build() {
        panic!("verify-bench/build.rs: {e}");
    }
    #[cfg(feature = "daqp")]
    if let Err(e) = daqp::build() {
        panic!("feature `daqp`: {e}");
    }
}

/// Copies of `spec/vehicle_zoh.toml` with a longer horizon, for `benches/scaling.rs`.
mod scaling {
    use std::path::PathBuf;

    use super::scaled::scaled;

    /// The prediction horizons the scaling benchmark compiles in an optimized build
    /// (`cargo bench`; `benches/scaling.rs` lists the same modules).
    pub const SCALING_NP: [usize; 4] = [10, 20, 40, 80];
    /// In an unoptimized build (clippy, the tests' `--benches --no-run`) the smallest only:
    /// the benchmark's code is still compiled and checked, without synthesizing and compiling
    /// the long horizons' tables; the build sets `cfg(scaling_all)` otherwise.
    pub const CHECK_NP: [usize; 1] = [10];

    pub fn build() -> Result<(), String> {
        let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let spec_dir = manifest.join("../../spec");
        let base = spec_dir.join("vehicle_zoh.toml");
        println!("cargo:rerun-if-changed={}", base.display());
        let source =
            std::fs::read_to_string(&base).map_err(|e| format!("{}: {e}", base.display()))?;
        let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("OUT_DIR is not set")?);
        let dir = out.join("scaling");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let spec_dir = std::path::absolute(&spec_dir).map_err(|e| e.to_string())?;
        println!("cargo::rustc-check-cfg=cfg(scaling_all)");
        let optimized = std::env::var("OPT_LEVEL").is_ok_and(|l| l != "0" && l != "1");
        let horizons: &[usize] = if optimized {
            println!("cargo::rustc-cfg=scaling_all");
            &SCALING_NP
        } else {
            &CHECK_NP
        };
        for &np in horizons {
            let path = dir.join(format!("vehicle_zoh_np{np}.toml"));
            let text = scaled(&source, np, &spec_dir)?;
            if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
                std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
            }
            synth::pipeline::compile_to_out_dir(&path)
                .map_err(|e| format!("{}: {e}", path.display()))?;
        }
        Ok(())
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
