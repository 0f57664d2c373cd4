//! The whole pipeline as library calls: spec file → validated model → IR →
//! formatted Rust source → files. The `synth` binary and `build.rs` scripts
//! are thin wrappers around these functions.
//!
//! # Generating at build time
//! A crate that wants its controller generated from its own spec at build
//! time, instead of checking the module in, adds `synth` as a
//! build-dependency and writes:
//!
//! ```no_run
//! // build.rs
//! fn main() {
//!     if let Err(e) = synth::pipeline::compile_to_out_dir("controller.toml") {
//!         panic!("{e}");
//!     }
//! }
//! ```
//! ```ignore
//! // src/lib.rs — defines `pub mod vehicle { … }`, named after the spec's `name`
//! #![no_std]
//! include!(concat!(env!("OUT_DIR"), "/vehicle.rs"));
//! ```

use std::path::{Path, PathBuf};

use crate::ir::Ir;

/// Everything known about one spec after synthesis.
#[derive(Debug, Clone)]
pub struct Design {
    /// The validated spec.
    pub spec: spec::Spec,
    /// The synthesized IR.
    pub ir: Ir,
}

/// What `emit` did with one file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BuildOutcome {
    /// The file already had exactly these bytes.
    Unchanged(PathBuf),
    /// The file was (re)written.
    Written(PathBuf),
    /// `--check`: the file on disk differs from what the spec produces.
    Stale(PathBuf),
}

/// Any failure of the pipeline, printable for a user.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The spec did not parse or validate (every error, located).
    #[error("{0}")]
    Spec(#[from] spec::Diagnostics),
    /// Synthesis refused the design.
    #[error("error: synthesis failed: {0}")]
    Synth(#[from] crate::SynthError),
    /// Code generation failed (e.g. a non-finite matrix entry).
    #[error("error: code generation failed: {0}")]
    Codegen(#[from] codegen::CodegenError),
    /// A file could not be read or written.
    #[error("error: {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The IR could not be serialized.
    #[error("error: IR serialization failed: {0}")]
    Json(#[from] serde_json::Error),
    /// `build --check` found modules that differ from what their specs produce.
    #[error(
        "error: generated code is stale: {}\n  = hint: run `cargo run -p synth -- build <spec>` and commit the result",
        .0.join(", ")
    )]
    Stale(Vec<String>),
    /// The output directory is not a generated crate's `src`.
    #[error(
        "error: {}: no lib.rs here\n  = hint: run from the workspace root or pass --out-dir <crate>/src",
        .0.display()
    )]
    NoLibRs(PathBuf),
    /// `compile_to_out_dir` outside a build script.
    #[error("error: OUT_DIR is not set (compile_to_out_dir is meant for build.rs)")]
    NoOutDir,
}

/// Load, validate and synthesize one spec file.
pub fn synthesize_file(path: &Path) -> Result<Design, PipelineError> {
    let spec = spec::load(path)?;
    let ir = crate::synthesize(&spec, &display_path(path))?;
    Ok(Design { spec, ir })
}

/// The formatted source of the design's module.
pub fn generate_source(design: &Design) -> Result<String, PipelineError> {
    Ok(codegen::generate(&design.ir)?)
}

/// Write (or with `check_only`, compare) `<out_dir>/<name>.rs` and register
/// the module in `<out_dir>/lib.rs`. Files are written only when their bytes
/// change.
pub fn emit(
    design: &Design,
    out_dir: &Path,
    check_only: bool,
) -> Result<Vec<BuildOutcome>, PipelineError> {
    let lib_path = out_dir.join("lib.rs");
    let lib_rs = std::fs::read_to_string(&lib_path)
        .map_err(|_| PipelineError::NoLibRs(out_dir.to_path_buf()))?;
    let module_path = out_dir.join(format!("{}.rs", design.ir.name));
    let files = [
        (module_path, generate_source(design)?),
        (lib_path, codegen::register_module(&lib_rs, &design.ir.name)),
    ];
    files
        .into_iter()
        .map(|(path, contents)| emit_file(path, &contents, check_only))
        .collect()
}

fn emit_file(
    path: PathBuf,
    contents: &str,
    check_only: bool,
) -> Result<BuildOutcome, PipelineError> {
    if check_only {
        let current = std::fs::read_to_string(&path).unwrap_or_default();
        return Ok(if current == contents {
            BuildOutcome::Unchanged(path)
        } else {
            BuildOutcome::Stale(path)
        });
    }
    match codegen::write_if_changed(&path, contents) {
        Ok(true) => Ok(BuildOutcome::Written(path)),
        Ok(false) => Ok(BuildOutcome::Unchanged(path)),
        Err(source) => Err(PipelineError::Io { path, source }),
    }
}

/// The IR as pretty-printed JSON.
pub fn ir_json(ir: &Ir) -> Result<String, PipelineError> {
    Ok(serde_json::to_string_pretty(ir)?)
}

/// For `build.rs`: synthesize `spec` and write `$OUT_DIR/<name>.rs`, the
/// module wrapped in `pub mod <name> { … }` for `include!`; tells cargo to
/// rerun when the spec or a CSV road it reads changes.
pub fn compile_to_out_dir(spec: impl AsRef<Path>) -> Result<PathBuf, PipelineError> {
    let spec = spec.as_ref();
    println!("cargo:rerun-if-changed={}", spec.display());
    let out_dir = std::env::var_os("OUT_DIR").ok_or(PipelineError::NoOutDir)?;
    let design = synthesize_file(spec)?;
    let base = spec.parent().unwrap_or(Path::new("."));
    for scenario in &design.spec.simulation.scenarios {
        if let spec::Road::Csv { path, .. } = &scenario.road {
            println!("cargo:rerun-if-changed={}", base.join(path).display());
        }
    }
    let path = Path::new(&out_dir).join(format!("{}.rs", design.ir.name));
    let source = codegen::generate_for_include(&design.ir)?;
    codegen::write_if_changed(&path, &source).map_err(|source| PipelineError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// The spec path as named in the `@generated` header: relative to the current
/// directory when it lies below it, with `/` separators, so the same spec
/// gives the same bytes whichever way it was named.
pub fn display_path(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let relative = std::env::current_dir()
        .ok()
        .and_then(|cwd| absolute.strip_prefix(cwd).ok().map(Path::to_path_buf))
        .unwrap_or(absolute);
    let parts: Vec<String> = relative
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    parts.join("/")
}
