//! Issue #28 item 10: a heavier-car copy of `spec/vehicle_zoh.toml` (`mb = 600`, `mw = 60`,
//! `ks = 30000`, `cs = 2500`, `kt = 250000`, renamed), written by this test, is cross-checked
//! on its `bump` scenario through the library. The controller under test runs the run-time
//! solver (`synth_runtime::qp::solve`, the dual active-set method the generated modules call)
//! on the QP rebuilt from the spec, with the fuzzy weights of the independent scheduler: at
//! step 83 of `tsfo_mpc` its answer (KKT residual 1e-15) and the reference's once differed by
//! 3.6e-6 relative, the reference's polish having refused its first active-set guess and
//! kept clarabel's interior-point answer (stationarity residual 1.3e-8).

use std::path::Path;

use synth_runtime::qp::{self, QpStatus, Workspace};
use verify::controllers::{Controller, ControllerKind, Decision, Measurement, Status};
use verify::crosscheck;
use verify::fuzzy::Scheduler;
use verify::qp::Params;
use verify::reference::Reference;

const NV: usize = 5;
const NC: usize = 48;

/// `tsfo_mpc` solved by the run-time solver on the rebuilt QP.
struct RuntimeMpc {
    reference: Reference,
    scheduler: Scheduler,
    ws: Workspace<f64, NV, NC>,
}

impl Controller for RuntimeMpc {
    fn kind(&self) -> ControllerKind {
        ControllerKind::TsfoMpc
    }
    fn weight_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn reset(&mut self) {
        self.ws.clear();
    }
    fn step(&mut self, m: &Measurement<'_>) -> Decision {
        let weights = self.scheduler.weights(m.x, m.u_prev);
        let p = Params {
            x: m.x,
            u_prev: m.u_prev,
            preview: m.preview,
            weights: &weights,
            reference: &[],
        };
        let q = self.reference.setup.build(&p);
        assert_eq!((q.h.nrows(), q.a.nrows()), (NV, NC));
        let h: [[f64; NV]; NV] = core::array::from_fn(|i| core::array::from_fn(|j| q.h[(i, j)]));
        let f: [f64; NV] = core::array::from_fn(|i| q.f[i]);
        let a: [[f64; NV]; NC] = core::array::from_fn(|i| core::array::from_fn(|j| q.a[(i, j)]));
        let b: [f64; NC] = core::array::from_fn(|i| q.b[i]);
        let r = qp::solve(&h, &f, &a, &b, 200, &mut self.ws);
        assert_eq!(
            r.status,
            QpStatus::Optimal,
            "the bump keeps this QP feasible"
        );
        let s = &self.reference.setup;
        let moves = s.moves(&r.z);
        let slack: Vec<f64> = r.z[s.n_move_vars()..].iter().map(|v| v.max(0.0)).collect();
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

#[test]
fn heavier_car_bump_crosschecks() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("spec/vehicle_zoh.toml")).unwrap();
    let mut heavy = String::new();
    for line in text.lines() {
        let line = match line.split('=').next().map(str::trim) {
            Some("name") if line.contains("\"vehicle_zoh\"") => "name = \"vehicle_heavy\"".into(),
            Some("mb") => "mb = 600.0".to_string(),
            Some("mw") => "mw = 60.0".to_string(),
            Some("ks") => "ks = 30000.0".to_string(),
            Some("cs") => "cs = 2500.0".to_string(),
            Some("kt") => "kt = 250000.0".to_string(),
            _ => line.to_string(),
        };
        heavy.push_str(&line);
        heavy.push('\n');
    }
    let dir = std::env::temp_dir().join(format!("heavy-car-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("roads")).unwrap();
    std::fs::copy(
        root.join("spec/roads/two_bumps.csv"),
        dir.join("roads/two_bumps.csv"),
    )
    .unwrap();
    let path = dir.join("vehicle_heavy.toml");
    std::fs::write(&path, &heavy).unwrap();
    let spec = spec::load(&path).unwrap_or_else(|d| panic!("{d}"));
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(spec.name, "vehicle_heavy");
    let scenario = spec
        .simulation
        .scenarios
        .iter()
        .find(|s| s.name == "bump")
        .unwrap()
        .clone();
    let mut c = RuntimeMpc {
        reference: Reference::new(&spec, ControllerKind::TsfoMpc).unwrap(),
        scheduler: Scheduler::new(&spec).unwrap(),
        ws: Workspace::new(),
    };
    // the disagreement was at step 83 (t = 0.83 s): 1.2 s covers it
    match crosscheck::run(&spec, &scenario, &mut c, Some(1.2)) {
        Ok((run, summary)) => {
            assert!(run.decisions.len() > 83, "{} steps", run.decisions.len());
            eprintln!(
                "{} steps, worst |Δu| {:.1e}",
                summary.steps, summary.worst_u_error
            );
        }
        Err(e) => panic!("{e}"),
    }
}
