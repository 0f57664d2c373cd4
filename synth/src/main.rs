//! `synth`: check a controller spec, write its IR, or emit its Rust controller module.
//!
//! ```text
//! synth check SPEC...                 validate, synthesize, print the design summary
//! synth build SPEC... [--check]       emit generated/src/<name>.rs (written only if changed)
//! synth ir SPEC [-o FILE]             the IR as JSON
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use synth::ir::Severity;
use synth::pipeline::{self, BuildOutcome, PipelineError};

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
    },
    /// Write the intermediate representation (every matrix, named) as JSON.
    Ir {
        /// Spec file.
        spec: PathBuf,
        /// Output file (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { specs } => specs.iter().try_for_each(|s| check(s)),
        Command::Build {
            specs,
            out_dir,
            check,
        } => build(&specs, &out_dir, check),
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

fn check(spec_path: &Path) -> Result<(), PipelineError> {
    let design = pipeline::synthesize_file(spec_path)?;
    // The summary lists the diagnostics too.
    println!("{}", synth::summary(&design.spec, &design.ir));
    Ok(())
}

fn build(specs: &[PathBuf], out_dir: &Path, check_only: bool) -> Result<(), PipelineError> {
    let mut stale = Vec::new();
    for spec_path in specs {
        let design = pipeline::synthesize_file(spec_path)?;
        print_diagnostics(&design.ir);
        for outcome in pipeline::emit(&design, out_dir, check_only)? {
            match outcome {
                BuildOutcome::Unchanged(path) => eprintln!("up to date: {}", path.display()),
                BuildOutcome::Written(path) => eprintln!("wrote: {}", path.display()),
                BuildOutcome::Stale(path) => stale.push(path),
            }
        }
    }
    if stale.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = stale.iter().map(|p| p.display().to_string()).collect();
    Err(PipelineError::Stale(list))
}

fn ir(spec_path: &Path, output: Option<&Path>) -> Result<(), PipelineError> {
    let design = pipeline::synthesize_file(spec_path)?;
    let json = pipeline::ir_json(&design.ir)?;
    match output {
        Some(path) => std::fs::write(path, json + "\n").map_err(|source| PipelineError::Io {
            path: path.to_path_buf(),
            source,
        }),
        None => {
            println!("{json}");
            Ok(())
        }
    }
}

fn print_diagnostics(ir: &synth::ir::Ir) {
    for d in &ir.diagnostics {
        let label = match d.severity {
            Severity::Info => "note",
            Severity::Warning => "warning",
            Severity::Error => "error",
        };
        eprintln!("{label}[{}]: {}", d.code, d.message);
        if let Some(hint) = &d.hint {
            eprintln!("  = hint: {hint}");
        }
    }
}
