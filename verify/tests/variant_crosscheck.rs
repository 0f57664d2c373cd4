//! Issue #28 item 10, swept: the cross-check must pass on every spec that `synth check`
//! accepts without a conditioning warning. This test writes user-like variants of
//! `spec/vehicle_zoh.toml` — a heavier and a lighter car, a softer suspension, a stiffer tire,
//! longer and shorter horizons, other weights, a weaker actuator, and combinations — checks
//! each through the library as `synth check` does (`synth::pipeline::synthesize_file`), and
//! cross-checks every accepted one that has no conditioning warning on a short `bump` (both
//! MPC controllers, 1 s: the bump and its rebound). The controller under test runs the
//! run-time solver (`synth_runtime::qp::solve`, the dual active-set method the generated
//! modules call, warm-started) on the QP rebuilt from the spec, with the fuzzy weights of the
//! independent scheduler, as `heavy_car_crosscheck.rs` does for the heavier car; the
//! reference is clarabel on the same rebuild ([`crosscheck::run`]).
//!
//! The rebuilt QPs differ in size from variant to variant; they are padded to one size
//! (`NV`, `NC`): a padded variable has `H = 1`, `f = 0` and no row, a padded row is
//! `0·z ≤ 1` — the same optimum, the padded entries zero.

use std::path::{Path, PathBuf};

use synth_runtime::qp::{self, QpStatus, Workspace};
use toml_edit::{DocumentMut, value};
use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use verify::crosscheck;
use verify::fuzzy::Scheduler;
use verify::qp::Params;
use verify::reference::Reference;

/// The padded size: up to 8 variables (control horizon ≤ 5 with the two slacks) and 100 rows.
const NV: usize = 8;
const NC: usize = 100;

/// An MPC controller of the spec solved by the run-time solver on the rebuilt QP.
struct RuntimeMpc {
    kind: ControllerKind,
    reference: Reference,
    /// The fuzzy scheduler (`tsfo_mpc`), else the spec's fixed weights.
    scheduler: Option<Scheduler>,
    weights: Vec<f64>,
    ws: Workspace<f64, NV, NC>,
}

impl RuntimeMpc {
    fn new(spec: &spec::Spec, kind: ControllerKind) -> Self {
        let fuzzy = verify::reference::mpc_controller(spec, kind).unwrap().fuzzy;
        RuntimeMpc {
            kind,
            reference: Reference::new(spec, kind).unwrap(),
            scheduler: if fuzzy { Scheduler::new(spec) } else { None },
            weights: spec.mpc.cost.weight_vector(),
            ws: Workspace::new(),
        }
    }
}

impl Controller for RuntimeMpc {
    fn kind(&self) -> ControllerKind {
        self.kind
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {
        self.ws.clear();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let weights = match &self.scheduler {
            Some(s) => s.weights(m.x, m.u_prev),
            None => self.weights.clone(),
        };
        let p = Params {
            x: m.x,
            u_prev: m.u_prev,
            preview: m.preview,
            weights: &weights,
            reference: &[],
        };
        let q = self.reference.setup.build(&p);
        let (nv, nc) = (q.h.nrows(), q.a.nrows());
        assert!(nv <= NV && nc <= NC, "a QP of {nv} × {nc}: raise NV or NC");
        let h: [[f64; NV]; NV] = core::array::from_fn(|i| {
            core::array::from_fn(|j| match (i < nv, j < nv) {
                (true, true) => q.h[(i, j)],
                _ => f64::from(u8::from(i == j)),
            })
        });
        let f: [f64; NV] = core::array::from_fn(|i| if i < nv { q.f[i] } else { 0.0 });
        let a: [[f64; NV]; NC] = core::array::from_fn(|i| {
            core::array::from_fn(|j| if i < nc && j < nv { q.a[(i, j)] } else { 0.0 })
        });
        let b: [f64; NC] = core::array::from_fn(|i| if i < nc { q.b[i] } else { 1.0 });
        let r = qp::solve(&h, &f, &a, &b, 200, &mut self.ws);
        assert_eq!(
            r.status,
            QpStatus::Optimal,
            "soft output constraints keep every QP feasible"
        );
        let s = &self.reference.setup;
        let moves = s.moves(&r.z);
        let slack: Vec<f64> = r.z[s.n_move_vars()..nv]
            .iter()
            .map(|v| v.max(0.0))
            .collect();
        let soft = slack.iter().any(|v| *v > verify::reference::SLACK_ACTIVE);
        Decision {
            u: vec![moves[0].clamp(-s.input_max[0], s.input_max[0])],
            status: if soft {
                Status::SoftConstraintsActive
            } else {
                Status::Optimal
            },
            iterations: r.iterations,
            weights,
            moves,
            slack,
            estimate: Vec::new(),
            reachable: true,
        }
    }
}

/// One variant: its name and the keys it sets (dotted path, value).
type Variant = (&'static str, Vec<(&'static str, toml_edit::Item)>);

fn floats(v: &[f64]) -> toml_edit::Item {
    value(v.iter().copied().collect::<toml_edit::Array>())
}

fn variants() -> Vec<Variant> {
    let heavy = || {
        vec![
            ("plant.mb", value(600.0)),
            ("plant.mw", value(60.0)),
            ("plant.ks", value(30000.0)),
            ("plant.cs", value(2500.0)),
            ("plant.kt", value(250000.0)),
        ]
    };
    vec![
        ("heavy", heavy()),
        (
            "light",
            vec![
                ("plant.mb", value(250.0)),
                ("plant.mw", value(30.0)),
                ("plant.ks", value(15000.0)),
                ("plant.cs", value(1200.0)),
                ("plant.kt", value(150000.0)),
            ],
        ),
        (
            "soft_suspension",
            vec![("plant.ks", value(12000.0)), ("plant.cs", value(800.0))],
        ),
        (
            "stiff_tire",
            vec![
                ("plant.kt", value(300000.0)),
                ("mpc.constraints.output.1.gain", value(300000.0)),
            ],
        ),
        (
            "long_horizon",
            vec![
                ("mpc.prediction_horizon", value(20)),
                ("mpc.control_horizon", value(4)),
            ],
        ),
        (
            "short_horizon",
            vec![
                ("mpc.prediction_horizon", value(6)),
                ("mpc.control_horizon", value(1)),
            ],
        ),
        (
            "comfort_weights",
            vec![
                ("mpc.cost.q", floats(&[2.0, 0.2, 0.2])),
                ("mpc.cost.qu", value(1e-8)),
            ],
        ),
        (
            "handling_weights",
            vec![
                ("mpc.cost.q", floats(&[0.5, 2.0, 2.0])),
                ("mpc.cost.qu", value(1e-6)),
                ("mpc.cost.qdu", value(1e-5)),
            ],
        ),
        (
            "weak_actuator",
            vec![
                ("mpc.constraints.input_max", value(1500.0)),
                ("mpc.cost.input_scale", value(1500.0)),
            ],
        ),
        ("heavy_long", {
            let mut v = heavy();
            v.push(("mpc.prediction_horizon", value(15)));
            v.push(("mpc.control_horizon", value(3)));
            v
        }),
    ]
}

/// Sets the dotted `key` (a number after an array of tables picks its entry) of `doc`,
/// which must already hold it.
fn set(doc: &mut DocumentMut, key: &str, item: &toml_edit::Item) {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, path) = parts.split_last().unwrap();
    let mut table = doc.as_table_mut();
    let mut i = 0;
    while i < path.len() {
        let next = &mut table[path[i]];
        table = match path.get(i + 1).and_then(|p| p.parse::<usize>().ok()) {
            Some(n) => {
                i += 2;
                next.as_array_of_tables_mut().and_then(|a| a.get_mut(n))
            }
            None => {
                i += 1;
                next.as_table_mut()
            }
        }
        .unwrap_or_else(|| panic!("{key}: no table at {}", path[..i].join(".")));
    }
    assert!(table.contains_key(last), "{key} is not in the spec");
    table[*last] = item.clone();
}

/// `spec/vehicle_zoh.toml` with `keys` set, renamed `vehicle_<name>`.
fn write_variant(root: &Path, dir: &Path, name: &str, keys: &[(&str, toml_edit::Item)]) -> PathBuf {
    let text = std::fs::read_to_string(root.join("spec/vehicle_zoh.toml")).unwrap();
    let mut doc: DocumentMut = text.parse().unwrap();
    doc["name"] = value(format!("vehicle_{name}"));
    for (key, item) in keys {
        set(&mut doc, key, item);
    }
    let path = dir.join(format!("vehicle_{name}.toml"));
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

/// The codes of the diagnostics that say the design is badly conditioned.
const CONDITIONING: [&str; 3] = ["hessian-ill-conditioned", "f32-precision", "f32-marginal"];

#[test]
fn accepted_variants_crosscheck() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = std::env::temp_dir().join(format!("variant-crosscheck-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("roads")).unwrap();
    std::fs::copy(
        root.join("spec/roads/two_bumps.csv"),
        dir.join("roads/two_bumps.csv"),
    )
    .unwrap();
    let mut checked = Vec::new();
    let mut failures = Vec::new();
    for (name, keys) in variants() {
        let path = write_variant(&root, &dir, name, &keys);
        let design = match synth::pipeline::synthesize_file(&path) {
            Ok(design) => design,
            Err(e) => {
                eprintln!("{name}: refused by synth check: {e}");
                continue;
            }
        };
        if let Some(d) = design
            .ir
            .diagnostics
            .iter()
            .find(|d| CONDITIONING.contains(&d.code.as_str()))
        {
            eprintln!("{name}: conditioning warning {}: {}", d.code, d.message);
            continue;
        }
        let spec = &design.spec;
        let scenario = spec
            .simulation
            .scenarios
            .iter()
            .find(|s| s.name == "bump")
            .unwrap()
            .clone();
        for kind in [ControllerKind::Mpc, ControllerKind::TsfoMpc] {
            let mut c = RuntimeMpc::new(spec, kind);
            match crosscheck::run(spec, &scenario, &mut c, Some(1.0)) {
                Ok((_, summary)) => {
                    eprintln!(
                        "{name} / {kind:?}: {} steps, worst |Δu| {:.1e}",
                        summary.steps, summary.worst_u_error
                    );
                    assert_eq!(summary.steps, 100, "{name} / {kind:?}");
                }
                Err(e) => failures.push(format!("{name} / {kind:?}: {e}")),
            }
        }
        checked.push(name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // the sweep must exercise the cross-check, not skip every variant
    assert!(
        checked.len() >= 8,
        "only {} of {} variants checked: {checked:?}",
        checked.len(),
        variants().len()
    );
}
