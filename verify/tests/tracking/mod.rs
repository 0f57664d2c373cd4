//! Generated modules that follow references, compiled in a crate outside the workspace and
//! served by a process (as `rate/mod.rs` serves the modules of rate bounds): the test sends
//! `(x, u_prev, reference, preview)` to a named controller (`module/kind`) and reads its
//! answer, `Output::reachable` included. The scratch crate depends on `synth-runtime` alone;
//! each controller is called through `synth_runtime::Controller::tracking_input`, every number
//! printed as the shortest `f64` that is the module's value exactly.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

/// The generated module of `text` (its IR too).
pub fn module(text: &str, name: &str) -> (String, synth::ir::Ir) {
    let spec = spec::parse_str(text, name, None).unwrap_or_else(|d| panic!("{name}: {d}"));
    let ir = synth::synthesize(&spec, name).unwrap_or_else(|e| panic!("{name}: {e}"));
    let code = codegen::generate(&ir).unwrap_or_else(|e| panic!("{name}: {e}"));
    (code, ir)
}

const MAIN: &str = r#"
use std::io::{BufRead, Write};
use synth_runtime::{Controller, Decision, Real};

trait Serve {
    fn step(&mut self, x: &[f64], u: &[f64], r: &[f64], w: &[f64]) -> String;
    fn reset(&mut self);
}

struct Srv<C: Controller>(C);

impl<C: Controller> Serve for Srv<C> {
    fn step(&mut self, x: &[f64], u: &[f64], r: &[f64], w: &[f64]) -> String {
        let conv = |v: &[f64]| v.iter().map(|a| C::Real::from_f64(*a)).collect::<Vec<_>>();
        let Some(input) = C::tracking_input(&conv(x), &conv(u), &conv(r), &conv(w)) else {
            return "none".to_string();
        };
        let out = self.0.step(&input);
        let list = |v: &[C::Real]| {
            v.iter().map(|a| format!("{:e}", a.to_f64())).collect::<Vec<_>>().join(" ")
        };
        format!(
            "{:?}|{}|{}|{}|{}|{}",
            out.status(),
            list(out.u()),
            list(out.moves()),
            list(out.weights()),
            list(out.slack()),
            out.reachable()
        )
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

fn main() {
    let mut table: Vec<(&str, Box<dyn Serve>)> = vec![
        // TABLE
    ];
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line.unwrap();
        let parts: Vec<&str> = line.split('|').collect();
        let Some((_, c)) = table.iter_mut().find(|(n, _)| *n == parts[0]) else {
            writeln!(stdout, "unknown {}", parts[0]).unwrap();
            continue;
        };
        let reply = if parts.len() == 1 {
            c.reset();
            "reset".to_string()
        } else {
            c.step(&numbers(parts[1]), &numbers(parts[2]), &numbers(parts[3]), &numbers(parts[4]))
        };
        writeln!(stdout, "{reply}").unwrap();
        stdout.flush().unwrap();
    }
}
"#;

/// Writes the scratch crate `dir_name` with `modules` (`(name, code, kinds)`, kinds among
/// `lqr`, `mpc`, `tsfo_mpc`), builds it and returns its binary.
pub fn build(dir_name: &str, modules: &[(String, String, Vec<&str>)]) -> PathBuf {
    let root = std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir_name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let mut mods = String::new();
    let mut table = String::new();
    for (name, code, kinds) in modules {
        std::fs::write(dir.join(format!("src/{name}.rs")), code).unwrap();
        mods.push_str(&format!("mod {name};\n"));
        for kind in kinds {
            table.push_str(&format!(
                "(\"{name}/{kind}\", Box::new(Srv({name}::{kind}::Controller::new()))),\n"
            ));
        }
    }
    let main = format!("{mods}{}", MAIN.replace("// TABLE", &table));
    std::fs::write(dir.join("src/main.rs"), main).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"{dir_name}\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\nsynth-runtime = {{ path = \"{}\" }}\n\n[workspace]\n",
            root.join("runtime").display()
        ),
    )
    .unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target: PathBuf = root.join("target").join(dir_name);
    let out = Command::new(cargo)
        .current_dir(&dir)
        .args(["build", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    target.join("debug").join(dir_name)
}

/// The running scratch binary.
pub struct Server {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

/// One answer of a served controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// `Optimal`, `Infeasible`, … (`synth_runtime::Status` by its name).
    pub status: String,
    pub u: Vec<f64>,
    pub moves: Vec<f64>,
    pub weights: Vec<f64>,
    pub slack: Vec<f64>,
    pub reachable: bool,
}

impl Server {
    pub fn start(binary: &Path) -> Self {
        let mut child = Command::new(binary)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Server {
            child,
            stdin,
            stdout,
        }
    }

    fn ask(&mut self, line: &str) -> String {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
        let mut reply = String::new();
        self.stdout.read_line(&mut reply).unwrap();
        reply.trim_end().to_string()
    }

    /// One step of controller `id` (`module/kind`); `None` when the module takes no input of
    /// these slices (`tracking_input` gave `None`).
    pub fn try_step(
        &mut self,
        id: &str,
        x: &[f64],
        u_prev: &[f64],
        reference: &[f64],
        preview: &[f64],
    ) -> Option<Reply> {
        let list = |v: &[f64]| {
            v.iter()
                .map(|a| format!("{a:e}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let reply = self.ask(&format!(
            "{id}|{}|{}|{}|{}",
            list(x),
            list(u_prev),
            list(reference),
            list(preview)
        ));
        if reply == "none" {
            return None;
        }
        let parts: Vec<&str> = reply.split('|').collect();
        assert_eq!(parts.len(), 6, "{id}: {reply}");
        let numbers =
            |s: &str| -> Vec<f64> { s.split_whitespace().map(|v| v.parse().unwrap()).collect() };
        Some(Reply {
            status: parts[0].to_string(),
            u: numbers(parts[1]),
            moves: numbers(parts[2]),
            weights: numbers(parts[3]),
            slack: numbers(parts[4]),
            reachable: parts[5] == "true",
        })
    }

    /// [`Server::try_step`] of an input the module takes.
    pub fn step(
        &mut self,
        id: &str,
        x: &[f64],
        u_prev: &[f64],
        reference: &[f64],
        preview: &[f64],
    ) -> Reply {
        self.try_step(id, x, u_prev, reference, preview)
            .unwrap_or_else(|| panic!("{id}: no input of x {x:?}, reference {reference:?}"))
    }

    /// Forget controller `id`'s warm start.
    pub fn reset(&mut self, id: &str) {
        assert_eq!(self.ask(id), "reset");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
