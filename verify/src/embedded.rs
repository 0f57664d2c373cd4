//! Verification of a controller module compiled into *your* crate — one that
//! depends on `generated`, copies the emitted file, or generates it in `build.rs`
//! with `synth::pipeline::compile_to_out_dir` — from your crate's own tests:
//! the spec's closed-loop scenarios and the per-step independent cross-check,
//! run against your compiled module, with result tables to snapshot.
//!
//! ```ignore
//! // tests/verify.rs of a crate whose build.rs compiles spec/suv.toml
//! include!(concat!(env!("OUT_DIR"), "/suv.rs"));
//! const SOURCE: &str = include_str!(concat!(env!("OUT_DIR"), "/suv.rs"));
//! use verify::controllers::generated;
//!
//! #[test]
//! fn closed_loop() {
//!     let controllers = vec![
//!         generated(suv::lqr::Controller::new()),
//!         generated(suv::mpc::Controller::new()),
//!         generated(suv::tsfo_mpc::Controller::new()),
//!     ];
//!     let mut suite = verify::embedded::Suite::new("spec/suv.toml", SOURCE, controllers).unwrap();
//!     let checks = suite.crosscheck(None).unwrap(); // Err at the first disagreeing step
//!     insta::assert_snapshot!(verify::embedded::crosscheck_table(&checks));
//!     insta::assert_snapshot!(suite.tables(None).unwrap());
//! }
//! ```
//!
//! [`Suite::new`] refuses a module that is not exactly what the spec generates
//! (stale, or generated from another spec with the same name) and a controller
//! list that differs from the spec's.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use spec::Spec;

use crate::controllers::{Controller, ControllerKind, Passive, Status};
use crate::crosscheck::{self, Summary};
use crate::error::{Result, VerifyError};
use crate::registry;
use crate::report::{self, Report};

/// The spec's scenarios and cross-checks, against the caller's compiled module.
pub struct Suite {
    spec: Spec,
    controllers: Vec<Box<dyn Controller>>,
}

/// The cross-check of one MPC controller on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct CrossCheckRow {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub controller: ControllerKind,
    /// What the run found (every step agreed, or [`Suite::crosscheck`] failed).
    pub summary: Summary,
}

impl Suite {
    /// Load the spec at `spec_file`; `module_source` is the text of the module as
    /// compiled (`include_str!` of the same file the code `include!`s or declares
    /// as a module) and `controllers` its controllers, in the spec's order (`lqr`, `mpc`,
    /// `tsfo_mpc`), each through [`generated`](crate::controllers::generated):
    /// `vec![generated(suv::lqr::Controller::new()), generated(suv::mpc::Controller::new()), …]`.
    /// Refused when the source is not what the spec generates or the controllers
    /// are not the spec's.
    pub fn new(
        spec_file: impl AsRef<Path>,
        module_source: &str,
        controllers: Vec<Box<dyn Controller>>,
    ) -> Result<Self> {
        let path = spec_file.as_ref();
        let spec = spec::load(path).map_err(|d| VerifyError::Spec(d.to_string()))?;
        Self::from_spec(spec, module_source, controllers).map_err(|e| e.with_spec_file(path))
    }

    /// [`Suite::new`] with an already loaded spec.
    pub fn from_spec(
        spec: Spec,
        module_source: &str,
        controllers: Vec<Box<dyn Controller>>,
    ) -> Result<Self> {
        registry::check_source_matches(&spec, module_source).map_err(|problem| {
            VerifyError::Module {
                spec: spec.name.clone(),
                problem,
                spec_file: None,
            }
        })?;
        let wanted = registry::defined_kinds(&spec);
        let have: Vec<ControllerKind> = controllers.iter().map(|c| c.kind()).collect();
        if have != wanted {
            return Err(VerifyError::Mismatch {
                controller: format!("{have:?}"),
                spec: spec.name.clone(),
                reason: format!("the spec defines {wanted:?}"),
            });
        }
        let mut list: Vec<Box<dyn Controller>> = Vec::new();
        if synth::baseline::passive(&spec).simulated() {
            list.push(Box::new(Passive { m: spec.plant.m() }));
        }
        list.extend(controllers);
        Ok(Suite {
            spec,
            controllers: list,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// Every scenario × MPC controller, every step against the independent QP
    /// rebuild (clarabel) and fuzzy evaluation; the first disagreement is an error
    /// ([`VerifyError::Disagreement`], with the step's whole data). Runs are
    /// capped at `cap` seconds when given; a random road runs its first seed.
    pub fn crosscheck(&mut self, cap: Option<f64>) -> Result<Vec<CrossCheckRow>> {
        let mut rows = Vec::new();
        for scenario in &self.spec.simulation.scenarios {
            for c in self.controllers.iter_mut().filter(|c| c.kind().is_mpc()) {
                let (_, summary) = crosscheck::run(&self.spec, scenario, c.as_mut(), cap)?;
                rows.push(CrossCheckRow {
                    scenario: scenario.name.clone(),
                    controller: c.kind(),
                    summary,
                });
            }
        }
        Ok(rows)
    }

    /// Every scenario × controller in closed loop (every seed of a random road;
    /// no weight sweep).
    pub fn report(&mut self, cap: Option<f64>) -> Result<Report> {
        let (scenarios, _) = report::run_scenarios(&self.spec, &mut self.controllers, cap)?;
        Ok(Report {
            spec: self.spec.name.clone(),
            source: "embedded".into(),
            columns: report::columns(&self.spec),
            scenarios,
            sweep: None,
            variations: Vec::new(),
            notes: synth::baseline::passive(&self.spec)
                .note()
                .into_iter()
                .collect(),
        })
    }

    /// [`Suite::report`] as the Markdown tables of `verify report` (4 significant
    /// digits: stable enough to snapshot).
    pub fn tables(&mut self, cap: Option<f64>) -> Result<String> {
        let report = self.report(cap)?;
        Ok(report.tables(&self.spec))
    }
}

/// The cross-check rows as a Markdown table to snapshot: steps and statuses
/// (exact), the worst errors against the tolerances (pass/fail, not the tiny
/// machine-dependent values).
pub fn crosscheck_table(rows: &[CrossCheckRow]) -> String {
    let mut s = String::from(
        "| scenario | controller | steps | optimal/soft/infeasible/limit/invalid | |Δu| ≤ 1e-6 rel. | weights ≤ 1e-9 rel. |\n|---|---|---:|---:|---|---|\n",
    );
    for r in rows {
        let statuses: Vec<String> = Status::ALL
            .iter()
            .zip(r.summary.statuses)
            .map(|(_, n)| n.to_string())
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            r.scenario,
            r.controller,
            r.summary.steps,
            statuses.join("/"),
            yes(r.summary.worst_u_error <= crosscheck::U_REL),
            yes(r.summary.worst_weight_error <= crosscheck::WEIGHT_REL),
        );
    }
    s
}

fn yes(ok: bool) -> &'static str {
    if ok { "yes" } else { "NO" }
}
