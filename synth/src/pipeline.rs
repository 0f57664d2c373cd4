//! The whole pipeline as library calls: spec file → validated model → IR →
//! formatted Rust source → files. The `synth` binary and `build.rs` scripts
//! are thin wrappers around these functions.
//!
//! # Generating at build time
//! A crate that wants its controller generated from its own spec at build
//! time, instead of checking the module in, adds `synth` as a
//! build-dependency without its command-line tool (the default feature `cli`,
//! which brings clap and miette):
//!
//! ```toml
//! [dependencies]
//! synth-runtime = { path = "…/runtime" }   # what the module calls (no_std, no dependencies)
//!
//! [build-dependencies]
//! synth = { path = "…/synth", default-features = false }
//! ```
//!
//! and writes:
//!
//! ```no_run
//! // build.rs
//! fn main() {
//!     // the design's warnings appear as cargo warnings; a spec error is printed located,
//!     // and fails the build (`.deny_warnings(true)` fails it on a warning too)
//!     synth::pipeline::BuildScript::new("controller.toml").run_or_exit();
//! }
//! ```
//! ```ignore
//! // src/lib.rs — defines `pub mod vehicle { … }`, named after the spec's `name`
//! #![no_std]
//! include!(concat!(env!("OUT_DIR"), "/vehicle.rs"));
//! ```

// The build.rs example needs its `fn main`.
#![allow(clippy::needless_doctest_main)]

use std::path::{Path, PathBuf};

use spec::text::{escape, escape_display, escape_path};

use crate::footprint::{self, Footprint};
use crate::ir::{Ir, Severity};

/// Everything known about one spec after synthesis.
#[derive(Debug, Clone)]
pub struct Design {
    /// The spec's text, its name and directory (to locate the diagnostics about a key).
    pub source: spec::SourceFile,
    /// The validated spec.
    pub spec: spec::Spec,
    /// The synthesized IR.
    pub ir: Ir,
    /// What each controller needs in memory ([`crate::footprint`]), LQR first.
    pub footprints: Vec<Footprint>,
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
    /// A temporary file that a killed build left in the output directory, removed
    /// ([`codegen::remove_stale_temporaries`]).
    Removed(PathBuf),
}

/// How [`build`] treats the files already in the output directory.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BuildOptions {
    /// Write nothing; report the modules that differ as [`BuildOutcome::Stale`].
    pub check_only: bool,
    /// Overwrite a module that another spec (or no spec) generated.
    pub force: bool,
}

/// Any failure of the pipeline, printable for a user: every name, path and message of the
/// spec or the file system in it is shown through [`spec::text::escape`], so no control or
/// bidirectional character reaches the terminal.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The spec did not parse or validate, or synthesis refused it (every error, located).
    #[error("{0}")]
    Spec(#[from] spec::Diagnostics),
    /// Synthesis refused the design.
    #[error("error: synthesis failed: {}", escape_display(.0))]
    Synth(#[from] crate::SynthError),
    /// Code generation failed (e.g. a non-finite matrix entry).
    #[error("error: code generation failed: {}", escape_display(.0))]
    Codegen(#[from] codegen::CodegenError),
    /// A file could not be read or written.
    #[error("error: {}: {}", escape_path(path), escape_display(source))]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The IR could not be serialized.
    #[error("error: IR serialization failed: {}", escape_display(.0))]
    Json(#[from] serde_json::Error),
    /// `build --check` found modules that differ from what their specs produce.
    #[error(
        "error: generated code is stale: {}\n  = hint: run `cargo run -p synth -- build <spec>` and commit the result",
        .0.iter().map(|p| escape(p)).collect::<Vec<_>>().join(", ")
    )]
    Stale(Vec<String>),
    /// The output directory is not a generated crate's `src`.
    #[error(
        "error: {}: no lib.rs here\n  = hint: run from the workspace root or pass --out-dir <crate>/src",
        escape_path(.0)
    )]
    NoLibRs(PathBuf),
    /// The output directory's `lib.rs` was not written by `synth build` and holds more than
    /// comments.
    #[error(
        "error: {}: this lib.rs was not written by synth build, which writes it whole (one `pub mod` per generated module)\n  = hint: move its code to another file, or pass --force to replace it",
        escape_path(.0)
    )]
    ForeignLibRs(PathBuf),
    /// A build script that denies warnings met some ([`BuildScript::deny_warnings`]).
    #[error(
        "error: {spec}: {count} design warning(s), and this build denies warnings (each is shown above as a cargo warning)\n  = hint: fix the design, or drop `.deny_warnings(true)` from build.rs"
    )]
    Warnings {
        /// The spec, as diagnostics name it.
        spec: String,
        /// How many warnings.
        count: usize,
    },
    /// `compile_to_out_dir` outside a build script.
    #[error("error: OUT_DIR is not set (compile_to_out_dir is meant for build.rs)")]
    NoOutDir,
    /// Two specs of one call have the same `name`.
    #[error(
        "error: specs `{}` and `{}` are both named `{name}`: both would write {name}.rs\n  = hint: give one of them another `name`",
        escape(first), escape(second), name = escape(name)
    )]
    DuplicateName {
        /// The module name.
        name: String,
        /// The first spec.
        first: String,
        /// The second spec.
        second: String,
    },
    /// The module file exists and was generated from another spec (or by hand).
    #[error(
        "error: {}: spec `{spec}` would overwrite the module of {owner}\n  = hint: give `{spec}` another `name`, or pass --force to replace the module",
        escape_path(.module), spec = escape(spec), owner = escape(owner)
    )]
    Collision {
        /// The module file.
        module: PathBuf,
        /// The spec being built.
        spec: String,
        /// Who made the existing file: `spec `…``, or a hand-written file.
        owner: String,
    },
    /// Several specs (or several problems) failed; nothing was written.
    #[error("{}", render_all(.0))]
    All(Vec<PipelineError>),
}

fn render_all(errors: &[PipelineError]) -> String {
    let mut text: Vec<String> = errors.iter().map(ToString::to_string).collect();
    text.push(match errors.len() {
        1 => "error: 1 problem; nothing was written".to_string(),
        n => format!("error: {n} problems; nothing was written"),
    });
    text.join("\n\n")
}

/// Load, validate and synthesize one spec file. Every problem is reported at once and
/// located in the spec: its parse errors, a controller whose memory would exceed the
/// [`crate::footprint`] limits (checked before synthesis, so a huge design is refused
/// quickly), and every synthesis refusal ([`crate::refusals`]).
pub fn synthesize_file(path: &Path) -> Result<Design, PipelineError> {
    let source = spec::SourceFile::read(path)?;
    let spec = source.parse()?;
    let planned = footprint::planned(&spec);
    let too_large: Vec<spec::Diagnostic> = planned
        .iter()
        .filter_map(|(name, dims)| {
            footprint::over_limit(&dims.footprint(name, crate::budget::precision_of(&spec)))
        })
        .map(|message| {
            source
                .locate("mpc.control_horizon", message)
                .expected(format!(
                    "a design within {} of stack per step and {} of constant tables per controller",
                    footprint::bytes(footprint::MAX_STACK_BYTES),
                    footprint::bytes(footprint::MAX_TABLE_BYTES)
                ))
                .hint("the stack grows with N_VAR² (N_VAR = control_horizon + 1 + soft constraints), the tables with N_CON · N_VAR (N_CON grows with prediction_horizon × output constraints): shorten the horizons")
        })
        .collect();
    if !too_large.is_empty() {
        return Err(spec::Diagnostics(too_large).into());
    }
    let ir = match crate::synthesize(&spec, &source.name) {
        Ok(ir) => ir,
        Err(first) => {
            let located = crate::refusals::refusals(&spec, first)
                .into_iter()
                .map(|r| {
                    source
                        .locate(&r.key, format!("synthesis refused: {}", r.error))
                        .hint(r.hint)
                })
                .collect();
            return Err(spec::Diagnostics(located).into());
        }
    };
    let footprints = footprints(&ir);
    Ok(Design {
        source: source.clone(),
        spec,
        ir,
        footprints,
    })
}

/// The footprint of every emitted controller, LQR first, then the estimator when the design
/// has one: state and stack from the controller's dimensions, the constant tables counted
/// from the lowered module ([`footprint::lowered_tables`]; from the dimensions, an estimate,
/// for an IR that does not lower, which code generation refuses).
pub fn footprints(ir: &Ir) -> Vec<Footprint> {
    let lowered = lower::lower(ir).ok();
    let lqr = ir
        .lqr
        .as_ref()
        .map(|_| footprint::lqr_footprint(ir.model.a.rows as u64, ir.precision));
    let mpc = ir.mpc.iter().enumerate().map(|(i, m)| {
        let mut f = footprint::Dimensions::of_ir(m).footprint(m.module_name(), ir.precision);
        if let Some(tables) = lowered
            .as_ref()
            .and_then(|l| footprint::lowered_tables(ir, l, i))
        {
            f.tables = tables;
        }
        f
    });
    let estimator = footprint::EstimatorDimensions::of_ir(ir).map(|e| e.footprint(ir.precision));
    lqr.into_iter().chain(mpc).chain(estimator).collect()
}

/// [`synthesize_file`] for every spec: all of them are checked and every error of every
/// spec is reported ([`PipelineError::All`]), not only the first spec's.
pub fn synthesize_all(paths: &[PathBuf]) -> Result<Vec<Design>, PipelineError> {
    let mut designs = Vec::new();
    let mut errors = Vec::new();
    for path in paths {
        match synthesize_file(path) {
            Ok(design) => designs.push(design),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(designs)
    } else {
        Err(PipelineError::All(errors))
    }
}

/// The formatted source of the design's module.
pub fn generate_source(design: &Design) -> Result<String, PipelineError> {
    Ok(codegen::generate(&design.ir)?)
}

/// Synthesize every spec, then write (or with `check_only`, compare) each
/// `<out_dir>/<name>.rs` and `<out_dir>/lib.rs`, written whole: one `pub mod` per generated
/// module in the directory ([`modules_present`] and these). All or nothing:
/// every spec is checked first, and nothing is written unless every spec synthesizes,
/// every module generates, no two specs share a name and no module of another spec would
/// be overwritten (unless `force`). Files are written only when their bytes change,
/// atomically, never through a symbolic link, and under the lock of `out_dir` (two
/// concurrent builds into one directory never lose a module from `lib.rs`). A `lib.rs` that
/// `synth build` did not write and that holds more than comments is refused unless `force`.
///
/// # A build that was killed
/// The modules are written one by one, `lib.rs` last, each by a rename, so a build killed
/// partway (kill -9, a power cut) leaves every file with either its old or its new bytes —
/// never a torn one — but may leave modules written that `lib.rs` does not list yet, specs
/// of the call not written yet, and `.synth-XXXXXX.tmp` files (killed between writing a file
/// and renaming it). The next build into the directory, whatever its specs, repairs the
/// first and the last: under the lock it removes those temporary files (exactly that
/// naming, regular files only, [`codegen::remove_stale_temporaries`]; reported as
/// [`BuildOutcome::Removed`]) and writes `lib.rs` listing every generated module present.
/// Rerunning the same command also writes the modules the killed build had not reached;
/// until then `build --check` reports them stale.
pub fn build(
    specs: &[PathBuf],
    out_dir: &Path,
    options: BuildOptions,
) -> Result<Vec<BuildOutcome>, PipelineError> {
    emit_all(&synthesize_all(specs)?, out_dir, options)
}

/// The writing half of [`build`], for designs already synthesized.
pub fn emit_all(
    designs: &[Design],
    out_dir: &Path,
    options: BuildOptions,
) -> Result<Vec<BuildOutcome>, PipelineError> {
    let mut errors = duplicate_names(designs);
    let mut sources = Vec::new();
    let mut headers = Vec::new();
    for design in designs {
        match generate_source(design) {
            Ok(source) => sources.push(source),
            Err(e) => errors.push(e),
        }
        if design.ir.c_api {
            match codegen::generate_c_header(&design.ir) {
                Ok(header) => headers.push((design, header)),
                Err(e) => errors.push(e.into()),
            }
        }
    }
    if !errors.is_empty() {
        return Err(PipelineError::All(errors));
    }
    let lib_path = out_dir.join("lib.rs");
    if !std::fs::symlink_metadata(&lib_path).is_ok_and(|m| m.is_file()) {
        return Err(PipelineError::NoLibRs(out_dir.to_path_buf()));
    }
    let _lock = if options.check_only {
        None
    } else {
        Some(
            codegen::lock_dir(out_dir).map_err(|source| PipelineError::Io {
                path: out_dir.to_path_buf(),
                source,
            })?,
        )
    };
    let mut files = Vec::new();
    for (design, source) in designs.iter().zip(sources) {
        let path = out_dir.join(format!("{}.rs", design.ir.name));
        let owner: Owner = (codegen::generated_from, codegen::header_spelling);
        match claim(&path, &design.ir.spec_path, options.force, owner) {
            Ok(()) => files.push((path, source)),
            Err(e) => errors.push(e),
        }
    }
    // The C headers of the modules that ask for their C API, beside them.
    for (design, header) in headers {
        let path = out_dir.join(format!("{}.h", design.ir.name));
        let owner: Owner = (codegen::c_header_generated_from, codegen::c_header_spelling);
        match claim(&path, &design.ir.spec_path, options.force, owner) {
            Ok(()) => files.push((path, header)),
            Err(e) => errors.push(e),
        }
    }
    if !errors.is_empty() {
        return Err(PipelineError::All(errors));
    }
    let current = std::fs::read_to_string(&lib_path).map_err(|source| PipelineError::Io {
        path: lib_path.clone(),
        source,
    })?;
    if !options.force && !codegen::lib_rs_is_replaceable(&current) {
        return Err(PipelineError::ForeignLibRs(lib_path));
    }
    let mut modules = modules_present(out_dir)?;
    modules.extend(designs.iter().map(|d| d.ir.name.clone()));
    files.push((lib_path, codegen::lib_rs(&modules)));
    let mut outcomes = Vec::new();
    if !options.check_only {
        let removed =
            codegen::remove_stale_temporaries(out_dir).map_err(|source| PipelineError::Io {
                path: out_dir.to_path_buf(),
                source,
            })?;
        outcomes.extend(removed.into_iter().map(BuildOutcome::Removed));
    }
    for (path, contents) in files {
        outcomes.push(emit_file(path, &contents, options.check_only)?);
    }
    Ok(outcomes)
}

/// The generated modules in `dir`: the stem of every regular `<name>.rs` (not `lib.rs`) whose
/// first line is a module's `@generated` line and whose name is an identifier. Read under the
/// directory's lock, so a module another build has just written is listed.
pub fn modules_present(dir: &Path) -> Result<Vec<String>, PipelineError> {
    let io = |source| PipelineError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let path = entry.path();
        let Some(name) = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".rs"))
        else {
            continue;
        };
        let is_ident = codegen::is_module_name(name);
        if name == "lib" || !is_ident || !entry.file_type().map_err(io)?.is_file() {
            continue;
        }
        let Ok(file) = std::fs::File::open(&path) else {
            continue;
        };
        let mut first = String::new();
        let _ = std::io::BufRead::read_line(&mut std::io::BufReader::new(file), &mut first);
        if codegen::generated_from(first.trim_end_matches(['\n', '\r'])).is_some() {
            names.push(name.to_string());
        }
    }
    names.sort();
    Ok(names)
}

/// Two specs of one call with the same module name.
fn duplicate_names(designs: &[Design]) -> Vec<PipelineError> {
    let mut errors = Vec::new();
    for (i, design) in designs.iter().enumerate() {
        if let Some(first) = designs[..i].iter().find(|d| d.ir.name == design.ir.name) {
            errors.push(PipelineError::DuplicateName {
                name: design.ir.name.clone(),
                first: first.ir.spec_path.clone(),
                second: design.ir.spec_path.clone(),
            });
        }
    }
    errors
}

/// Whether the spec `spec_path` may write the module file (or C header) `path`: it may when
/// the file is absent or its `@generated` line (read by `generated_from`) names the same spec (in the line's own spelling,
/// [`codegen::header_spelling`], which is injective on [`spec::source_name`]s: a path with a
/// newline, a bidi control or bytes that are not UTF-8 is its own owner, and only its own),
/// or with `force`. A symbolic link or
/// a non-regular file there is always refused.
/// How a generated file names its spec: the spec path its `@generated` line records, and how
/// that line spells a spec path.
type Owner = (fn(&str) -> Option<&str>, fn(&str) -> String);

fn claim(
    path: &Path,
    spec_path: &str,
    force: bool,
    (generated_from, spelling): Owner,
) -> Result<(), PipelineError> {
    let io = |source| PipelineError::Io {
        path: path.to_path_buf(),
        source,
    };
    let metadata = match std::fs::symlink_metadata(path) {
        Ok(metadata) => metadata,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(e)),
    };
    if !metadata.is_file() {
        let what = if metadata.file_type().is_symlink() {
            "a symbolic link"
        } else {
            "not a regular file"
        };
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "it is {what}; refusing to write an output through it (remove it, then build again)"
            ),
        )));
    }
    if force {
        return Ok(());
    }
    let existing = std::fs::read_to_string(path).map_err(io)?;
    // The header's spelling on both sides: the path as the `@generated` line writes it.
    let spelled = spelling(spec_path);
    let owner = match generated_from(&existing) {
        Some(owner) if owner == spelled => return Ok(()),
        Some(owner) => format!("spec `{owner}`"),
        None => "no spec (it has no `@generated` line: written by hand?)".to_string(),
    };
    Err(PipelineError::Collision {
        module: path.to_path_buf(),
        spec: spec_path.to_string(),
        owner,
    })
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

/// The IR as pretty-printed JSON, with its lowered tables under `lowered`
/// ([`lower::Lowered`]: storage orders, spans, pairings, norms, the free-response tables,
/// the `INPUT_LIMIT` proof): everything the emitted module holds.
pub fn ir_json(ir: &Ir) -> Result<String, PipelineError> {
    #[derive(serde::Serialize)]
    struct WithTables<'a> {
        #[serde(flatten)]
        ir: &'a Ir,
        lowered: &'a lower::Lowered,
    }
    let lowered = lower::lower(ir).map_err(codegen::CodegenError::from)?;
    Ok(serde_json::to_string_pretty(&WithTables {
        ir,
        lowered: &lowered,
    })?)
}

/// For `build.rs`: synthesize `spec` and write `$OUT_DIR/<name>.rs`, the
/// module wrapped in `pub mod <name> { … }` for `include!`; tells cargo to
/// rerun when the spec or a CSV road it reads changes, and forwards the design's warnings as
/// `cargo:warning=` lines ([`BuildScript`] with its defaults).
pub fn compile_to_out_dir(spec: impl AsRef<Path>) -> Result<PathBuf, PipelineError> {
    BuildScript::new(spec).run()
}

/// What `synth build` says about a design besides writing it: the memory warnings of its
/// footprints and its diagnostics, each `(severity, text)` with the text as `synth build`
/// prints it (`warning[code]: message`, `  = hint: …` on the next line; the spec's own text
/// escaped, so a text line is never more than one line, nor a terminal control).
pub fn design_messages(design: &Design) -> Vec<(Severity, String)> {
    let ir = &design.ir;
    let mut out = Vec::new();
    for f in &design.footprints {
        if let Some(message) = footprint::warning(f) {
            out.push((
                Severity::Warning,
                format!("warning[memory]: {}: {}", ir.name, escape(&message)),
            ));
        }
    }
    for d in &ir.diagnostics {
        let (code, message) = (escape(&d.code), escape(&d.message));
        let mut text = format!("{}[{code}]: {message}", d.severity.label());
        if let Some(key) = &d.key {
            let at = design.source.locate(key, "");
            text.push_str(&format!(
                "\n  --> {}:{}:{} (`{}`)",
                escape(&at.file),
                at.line,
                at.column,
                escape(key)
            ));
        }
        if let Some(hint) = &d.hint {
            text.push_str(&format!("\n  = hint: {}", escape(hint)));
        }
        out.push((d.severity, text));
    }
    out
}

/// The `build.rs` route, configured: synthesize a spec, write its module into `OUT_DIR` for
/// `include!` (and, when the spec asks for the C API, its C header `OUT_DIR/<name>.h`), and
/// tell cargo what it needs to know — `cargo:rerun-if-changed=` for the spec
/// and every CSV road it reads, and each design warning as `cargo:warning=` lines (cargo shows
/// them in the build's output) — optionally failing the build on a warning.
///
/// ```no_run
/// // build.rs
/// fn main() {
///     synth::pipeline::BuildScript::new("controller.toml")
///         .deny_warnings(true)
///         .run_or_exit();
/// }
/// ```
#[derive(Debug, Clone)]
pub struct BuildScript {
    spec: PathBuf,
    deny_warnings: bool,
    c_api: Option<bool>,
}

impl BuildScript {
    /// The build of `spec`, warnings shown but not fatal.
    pub fn new(spec: impl AsRef<Path>) -> Self {
        BuildScript {
            spec: spec.as_ref().to_path_buf(),
            deny_warnings: false,
            c_api: None,
        }
    }

    /// Emit the C API (and its header) or not, whatever the spec's `[codegen] c_api` says:
    /// `false` for a crate that also links the same module with its C API from elsewhere
    /// (two copies of one `#[no_mangle]` function do not link).
    pub fn c_api(mut self, on: bool) -> Self {
        self.c_api = Some(on);
        self
    }

    /// Fail the build when the design has a warning (after showing every one).
    pub fn deny_warnings(mut self, deny: bool) -> Self {
        self.deny_warnings = deny;
        self
    }

    /// Run it: the path of the written module, or why not. Cargo's directives go to standard
    /// output, as a build script's must.
    pub fn run(&self) -> Result<PathBuf, PipelineError> {
        let out_dir = std::env::var_os("OUT_DIR").map(PathBuf::from);
        self.write(out_dir.as_deref(), &mut std::io::stdout().lock())
    }

    /// [`BuildScript::run`], and on failure the located error on standard error and exit
    /// status 1 (cargo shows it as the build script's output, without a panic's backtrace
    /// note).
    pub fn run_or_exit(&self) -> PathBuf {
        match self.run() {
            Ok(path) => path,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1)
            }
        }
    }

    /// [`BuildScript::run`] into `out_dir`, the directives written to `directives`.
    pub fn run_into(
        &self,
        out_dir: &Path,
        directives: &mut impl std::io::Write,
    ) -> Result<PathBuf, PipelineError> {
        self.write(Some(out_dir), directives)
    }

    /// Everything but the module when `out_dir` is `None` (no `OUT_DIR`: not a build script),
    /// then [`PipelineError::NoOutDir`].
    fn write(
        &self,
        out_dir: Option<&Path>,
        directives: &mut impl std::io::Write,
    ) -> Result<PathBuf, PipelineError> {
        let spec = &self.spec;
        let mut say = |line: String| -> Result<(), PipelineError> {
            writeln!(directives, "{line}").map_err(|source| PipelineError::Io {
                path: PathBuf::from("<build script output>"),
                source,
            })
        };
        say(rerun_if_changed(spec)?)?;
        let mut design = synthesize_file(spec)?;
        if let Some(on) = self.c_api {
            design.ir.c_api = on;
        }
        let base = spec.parent().unwrap_or(Path::new("."));
        for scenario in &design.spec.simulation.scenarios {
            if let spec::Road::Csv { path, .. } = &scenario.road {
                say(rerun_if_changed(&base.join(path))?)?;
            }
        }
        let warnings: Vec<String> = design_messages(&design)
            .into_iter()
            .filter(|(severity, _)| *severity != Severity::Info)
            .map(|(_, text)| text)
            .collect();
        for text in &warnings {
            // one directive per line: cargo reads a directive up to the end of its line
            for line in text.lines() {
                say(format!("cargo:warning={line}"))?;
            }
        }
        if self.deny_warnings && !warnings.is_empty() {
            return Err(PipelineError::Warnings {
                spec: display_path(spec),
                count: warnings.len(),
            });
        }
        let out_dir = out_dir.ok_or(PipelineError::NoOutDir)?;
        let path = out_dir.join(format!("{}.rs", design.ir.name));
        let source = codegen::generate_for_include(&design.ir)?;
        codegen::write_if_changed(&path, &source).map_err(|source| PipelineError::Io {
            path: path.clone(),
            source,
        })?;
        if design.ir.c_api {
            // the C header beside it (`OUT_DIR/<name>.h`), for a build that also compiles C
            let header_path = out_dir.join(format!("{}.h", design.ir.name));
            let header = codegen::generate_c_header(&design.ir)?;
            codegen::write_if_changed(&header_path, &header).map_err(|source| {
                PipelineError::Io {
                    path: header_path.clone(),
                    source,
                }
            })?;
        }
        Ok(path)
    }
}

/// `cargo:rerun-if-changed=<path>`, or an error for a path cargo would read as two lines.
/// The `cargo:rerun-if-changed=` directive for `path`; a path with a line break (the spec's, or
/// a CSV road's, which the spec names) is refused: cargo reads one directive per line, so the
/// rest of the line would be a directive of the spec's choosing.
fn rerun_if_changed(path: &Path) -> Result<String, PipelineError> {
    let shown = path.display().to_string();
    if shown.contains(['\n', '\r']) {
        return Err(PipelineError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "a path with a line break cannot be named to cargo (cargo:rerun-if-changed); rename it",
            ),
        });
    }
    Ok(format!("cargo:rerun-if-changed={shown}"))
}

/// The spec path as named in the `@generated` header and in diagnostics:
/// [`spec::source_name`] (relative to the enclosing Cargo workspace's root, the file name
/// alone outside one, symbolic links resolved), so the same spec gives the same bytes
/// whichever way it was named and from whichever directory.
pub fn display_path(path: &Path) -> String {
    spec::source_name(path)
}
