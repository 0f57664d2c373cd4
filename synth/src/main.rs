//! `synth`: check a controller spec, write its IR, or emit its Rust controller module.
//!
//! ```text
//! synth check SPEC...                 validate, synthesize, print the design summary
//! synth build SPEC... [--check]       emit generated/src/<name>.rs (written only if changed)
//! synth ir SPEC [-o FILE]             the IR and its lowered tables as JSON
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use spec::text::{escape, escape_path};
use synth::pipeline::{self, BuildOptions, BuildOutcome, PipelineError};

#[derive(Parser)]
#[command(
    name = "synth",
    version,
    about = "Controller synthesis and code generation from a TOML spec"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and validate specs, synthesize, and print a one-screen design summary.
    Check {
        /// Spec files.
        #[arg(required = true)]
        specs: Vec<PathBuf>,
    },
    /// Emit the controller module of each spec into the `generated` crate.
    Build {
        /// Spec files.
        #[arg(required = true)]
        specs: Vec<PathBuf>,
        /// Directory of the generated crate's sources (holds lib.rs).
        #[arg(long, default_value = "generated/src")]
        out_dir: PathBuf,
        /// Write nothing; exit non-zero when a checked-in module is stale.
        #[arg(long)]
        check: bool,
        /// Replace a module that another spec generated (or that has no `@generated` line).
        #[arg(long)]
        force: bool,
    },
    /// Write the intermediate representation (every matrix, named) and its lowered tables
    /// (`lowered`: storage orders, spans, pairs, norms, the `INPUT_LIMIT` proof) as JSON.
    Ir {
        /// Spec file.
        spec: PathBuf,
        /// Output file (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::try_parse().unwrap_or_else(|e| exit_on_arguments(e));
    let result = match cli.command {
        Command::Check { specs } => check(&specs),
        Command::Build {
            specs,
            out_dir,
            check,
            force,
        } => build(
            &specs,
            &out_dir,
            BuildOptions {
                check_only: check,
                force,
            },
        ),
        Command::Ir { spec, output } => ir(&spec, output.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// Every spec is checked and every error of every spec reported.
fn check(specs: &[PathBuf]) -> Result<(), PipelineError> {
    let designs = pipeline::synthesize_all(specs)?;
    for design in &designs {
        // The summary lists the diagnostics and the memory of every controller too.
        println!("{}", synth::summary_of(design));
    }
    Ok(())
}

fn build(specs: &[PathBuf], out_dir: &Path, options: BuildOptions) -> Result<(), PipelineError> {
    let designs = pipeline::synthesize_all(specs)?;
    for design in &designs {
        print_diagnostics(design);
    }
    let mut stale = Vec::new();
    for outcome in pipeline::emit_all(&designs, out_dir, options)? {
        match outcome {
            BuildOutcome::Unchanged(path) => eprintln!("up to date: {}", escape_path(&path)),
            BuildOutcome::Written(path) => eprintln!("wrote: {}", escape_path(&path)),
            BuildOutcome::Stale(path) => stale.push(path),
            BuildOutcome::Removed(path) => eprintln!(
                "removed: {} (a temporary file of a build that was killed)",
                escape_path(&path)
            ),
        }
    }
    if stale.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = stale.iter().map(|p| escape_path(p)).collect();
    Err(PipelineError::Stale(list))
}

fn ir(spec_path: &Path, output: Option<&Path>) -> Result<(), PipelineError> {
    let design = pipeline::synthesize_file(spec_path)?;
    let json = pipeline::ir_json(&design.ir)?;
    match output {
        Some(path) => codegen::write_if_changed(path, &(json + "\n"))
            .map(|_| ())
            .map_err(|source| PipelineError::Io {
                path: path.to_path_buf(),
                source,
            }),
        None => {
            println!("{json}");
            Ok(())
        }
    }
}

fn print_diagnostics(design: &pipeline::Design) {
    for (_, text) in pipeline::design_messages(design) {
        eprintln!("{text}");
    }
}

/// Help and version as clap prints them; an error about the arguments with each of its lines
/// [`escape`]d (clap echoes an argument as typed, and a file name from a glob can hold a
/// terminal escape), then clap's exit status.
fn exit_on_arguments(e: clap::Error) -> ! {
    if !e.use_stderr() {
        let _ = e.print();
    } else {
        let text = e.to_string();
        let lines: Vec<_> = text.lines().map(escape).collect();
        eprintln!("{}", lines.join("\n"));
    }
    std::process::exit(e.exit_code())
}
