//! The benchmark suite: the shipped specs, their generated modules, their
//! roads, and the recorded closed-loop runs of every controller.

use std::path::{Path, PathBuf};

use spec::{Road, Scenario, Spec};

use super::record::{self, Trajectory};
use super::targets::{StepTarget, mpc_target, step_target};
use verify::controllers::{Controller, ControllerKind};
use verify::error::{Result, VerifyError};
use verify::registry;

/// A timing target of a generated module's controller, loaded with inputs.
pub type Targets = fn(ControllerKind, &[record::Recorded]) -> Option<Box<dyn StepTarget>>;

/// One spec with its generated module.
pub struct Suite {
    /// The spec, from `spec/<name>.toml`.
    pub spec: Spec,
    /// The roads the benchmark runs: the spec's own scenarios, plus the random
    /// road of `spec/vehicle.toml` when the spec has no random road.
    pub scenarios: Vec<Scenario>,
    /// Its generated controllers, as timing targets.
    pub targets: Targets,
}

/// One controller on one road: the recorded run and the controller loaded
/// with its inputs.
pub struct Case {
    /// The recorded closed-loop run.
    pub trajectory: Trajectory,
    /// A fresh controller instance loaded with the run's inputs.
    pub target: Box<dyn StepTarget>,
}

impl Case {
    /// `spec/scenario/controller`.
    pub fn label(&self) -> String {
        let t = &self.trajectory;
        format!("{}/{}/{}", t.spec, t.scenario, t.controller)
    }
}

/// `spec/<name>.toml` of the workspace.
pub fn spec_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join("spec")
        .join(format!("{name}.toml"))
}

/// Load and validate `spec/<name>.toml`.
pub fn load_spec(name: &str) -> Result<Spec> {
    let path = spec_path(name);
    spec::load(&path).map_err(|d| VerifyError::Spec(format!("{}: {d}", path.display())))
}

fn vehicle_targets(
    kind: ControllerKind,
    steps: &[record::Recorded],
) -> Option<Box<dyn StepTarget>> {
    use generated::vehicle;
    match kind {
        ControllerKind::Passive | ControllerKind::TsfoFixed => None,
        ControllerKind::Lqr => step_target(vehicle::lqr::Controller::new(), steps),
        ControllerKind::Mpc => mpc_target(vehicle::mpc::Controller::new(), steps),
        ControllerKind::TsfoMpc => mpc_target(vehicle::tsfo_mpc::Controller::new(), steps),
    }
}

fn zoh_targets(kind: ControllerKind, steps: &[record::Recorded]) -> Option<Box<dyn StepTarget>> {
    use generated::vehicle_zoh;
    match kind {
        ControllerKind::Passive | ControllerKind::TsfoFixed => None,
        ControllerKind::Lqr => step_target(vehicle_zoh::lqr::Controller::new(), steps),
        ControllerKind::Mpc => mpc_target(vehicle_zoh::mpc::Controller::new(), steps),
        ControllerKind::TsfoMpc => mpc_target(vehicle_zoh::tsfo_mpc::Controller::new(), steps),
    }
}

fn full_car_targets(
    kind: ControllerKind,
    steps: &[record::Recorded],
) -> Option<Box<dyn StepTarget>> {
    use generated::full_car;
    match kind {
        ControllerKind::Passive | ControllerKind::TsfoFixed => None,
        ControllerKind::Lqr => step_target(full_car::lqr::Controller::new(), steps),
        ControllerKind::Mpc => mpc_target(full_car::mpc::Controller::new(), steps),
        ControllerKind::TsfoMpc => mpc_target(full_car::tsfo_mpc::Controller::new(), steps),
    }
}

// What `mpc_target` reads of each MPC module it times: the module's own items.
mod vehicle_mpc {
    use generated::vehicle::{mpc as m, shared};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        const COST_BASES: usize = 0;
        const PREVIEW_BASES: usize = 0;
        fn weights(_: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::NOMINAL_WEIGHTS
        }
        fn qp_data(input: &m::Input, _: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input)
        }
    }
}

mod vehicle_tsfo_mpc {
    use generated::vehicle::{shared, tsfo_mpc as m};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        // four of five weights scheduled: the sums start from zero, every basis added
        const COST_BASES: usize = m::N_WEIGHTS;
        const PREVIEW_BASES: usize = 0;
        fn weights(input: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::schedule(input)
        }
        fn qp_data(input: &m::Input, weights: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input, weights)
        }
    }
}

mod zoh_mpc {
    use generated::vehicle_zoh::{mpc as m, shared};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        const COST_BASES: usize = 0;
        const PREVIEW_BASES: usize = 1;
        fn weights(_: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::NOMINAL_WEIGHTS
        }
        fn qp_data(input: &m::Input, _: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input)
        }
    }
}

mod zoh_tsfo_mpc {
    use generated::vehicle_zoh::{shared, tsfo_mpc as m};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        // started from the nominal weights (a module without `H_NOMINAL` does not compile
        // here): the scheduled weights' bases and the nominal cost
        const COST_BASES: usize = {
            let _from_nominal: [[f64; m::N_VAR]; m::N_VAR] = m::H_NOMINAL;
            m::N_TABLES + 1
        };
        const PREVIEW_BASES: usize =
            crate::targets::nominal_preview_bases(&m::TABLE_WEIGHTS, &m::FW_OF_WEIGHT);
        fn weights(input: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::schedule(input)
        }
        fn qp_data(input: &m::Input, weights: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input, weights)
        }
    }
}

mod full_car_mpc {
    use generated::full_car::{mpc as m, shared};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        const COST_BASES: usize = 0;
        const PREVIEW_BASES: usize = 1;
        fn weights(_: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::NOMINAL_WEIGHTS
        }
        fn qp_data(input: &m::Input, _: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input)
        }
    }
}

mod full_car_tsfo_mpc {
    use generated::full_car::{shared, tsfo_mpc as m};

    use crate::targets::Mpc;

    impl
        Mpc<
            { m::N_VAR },
            { m::N_CON },
            { m::NX },
            { m::NP },
            { m::N_MOVES },
            { m::N_SLACK },
            { shared::N_PAIRS },
            { m::N_WEIGHTS },
        > for m::Controller
    {
        const A: &'static [[f64; m::N_VAR]; m::N_CON] = &m::A;
        const ROW_SCALE: &'static [f64; m::N_CON] = &shared::ROW_SCALE;
        const MAX_ITERATIONS: u32 = m::MAX_ITERATIONS;
        const N_BOUNDED: usize = shared::N_BOUNDED;
        const PAIR_BLOCK_NORMS: &'static [[f64; 2]] = &shared::PAIR_BLOCK_NORMS;
        // started from the nominal weights (a module without `H_NOMINAL` does not compile
        // here): the scheduled weights' bases and the nominal cost
        const COST_BASES: usize = {
            let _from_nominal: [[f64; m::N_VAR]; m::N_VAR] = m::H_NOMINAL;
            m::N_TABLES + 1
        };
        const PREVIEW_BASES: usize =
            crate::targets::nominal_preview_bases(&m::TABLE_WEIGHTS, &m::FW_OF_WEIGHT);
        fn weights(input: &m::Input) -> [f64; m::N_WEIGHTS] {
            m::schedule(input)
        }
        fn qp_data(input: &m::Input, weights: &[f64; m::N_WEIGHTS]) -> m::QpData {
            m::qp_data(input, weights)
        }
    }
}

/// The random road of `spec/vehicle.toml`, for a spec without one.
pub fn paper_random_road() -> Result<Vec<Scenario>> {
    Ok(load_spec("vehicle")?
        .simulation
        .scenarios
        .into_iter()
        .filter(is_random)
        .collect())
}

fn is_random(s: &Scenario) -> bool {
    matches!(s.road, Road::Random { .. })
}

/// `spec/vehicle.toml`, `spec/vehicle_zoh.toml` and `spec/full_car.toml` with their
/// modules; the ZOH spec also runs the paper spec's random road (the full car, its own: the
/// first seed of its two tracks).
pub fn suites() -> Result<Vec<Suite>> {
    let vehicle = load_spec("vehicle")?;
    let zoh = load_spec("vehicle_zoh")?;
    let full_car = load_spec("full_car")?;
    let random: Vec<Scenario> = vehicle
        .simulation
        .scenarios
        .iter()
        .filter(|s| is_random(s))
        .cloned()
        .collect();
    let with_random = |spec: &Spec| {
        let mut s = spec.simulation.scenarios.clone();
        if !s.iter().any(is_random) {
            s.extend(random.iter().cloned());
        }
        s
    };
    Ok(vec![
        Suite {
            scenarios: with_random(&vehicle),
            spec: vehicle,
            targets: vehicle_targets,
        },
        Suite {
            scenarios: with_random(&zoh),
            spec: zoh,
            targets: zoh_targets,
        },
        Suite {
            scenarios: full_car.simulation.scenarios.clone(),
            spec: full_car,
            targets: full_car_targets,
        },
    ])
}

impl Suite {
    /// The generated controllers (from verify's registry, checked against the
    /// spec), without passive.
    pub fn controllers(&self) -> Result<Vec<Box<dyn Controller>>> {
        let mut list = registry::generated_controllers(&self.spec)?;
        list.retain(|c| c.kind() != ControllerKind::Passive);
        Ok(list)
    }

    /// Record every controller on every road and load a timing target with
    /// each run's inputs.
    pub fn cases(&self) -> Result<Vec<Case>> {
        self.cases_with(self.controllers()?)
    }

    /// [`Suite::cases`] with the given controllers (adapted from a module that is not
    /// in the `generated` crate, e.g. one compiled into the benchmark).
    pub fn cases_with(&self, controllers: Vec<Box<dyn Controller>>) -> Result<Vec<Case>> {
        let mut cases = Vec::new();
        for mut controller in controllers {
            for scenario in &self.scenarios {
                let trajectory = record::record(&self.spec, scenario, controller.as_mut())?;
                let target =
                    (self.targets)(trajectory.controller, &trajectory.steps).ok_or_else(|| {
                        VerifyError::Mismatch {
                            controller: trajectory.controller.to_string(),
                            spec: self.spec.name.clone(),
                            reason: "the recorded inputs do not fit the generated module".into(),
                        }
                    })?;
                cases.push(Case { trajectory, target });
            }
        }
        Ok(cases)
    }
}

/// Every case of every suite.
pub fn all_cases() -> Result<Vec<Case>> {
    let mut cases = Vec::new();
    // `BENCH_SPECS=full_car,vehicle`: only those specs' suites (all by default)
    let only: Option<Vec<String>> = std::env::var("BENCH_SPECS")
        .ok()
        .map(|v| v.split(',').map(|s| s.trim().to_string()).collect());
    for suite in suites()? {
        if let Some(names) = &only
            && !names.contains(&suite.spec.name)
        {
            continue;
        }
        cases.extend(suite.cases()?);
    }
    Ok(cases)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clarabel::{self, OneShot};
    use crate::solvers::{self, Outcome, SequenceSolver};

    /// The timing targets replay exactly what the closed loop computed: the
    /// generated QP of each recorded step, solved again, gives the move the
    /// controller applied, and clarabel agrees with it on every QP.
    #[test]
    fn targets_replay_the_recorded_runs() {
        let suites = suites().unwrap();
        for suite in &suites {
            let mut scenario = suite.scenarios[0].clone();
            scenario.duration = scenario.duration.min(1.2);
            let scale = &suite.spec.mpc.cost.input_scale;
            let u_max = &suite.spec.mpc.constraints.input_max;
            for mut controller in suite.controllers().unwrap() {
                let t = record::record(&suite.spec, &scenario, controller.as_mut()).unwrap();
                let mut target = (suite.targets)(t.controller, &t.steps).unwrap();
                assert_eq!(target.len(), t.steps.len());
                let mut ns = Vec::new();
                target.latencies(&mut ns);
                assert_eq!(ns.len(), t.steps.len());
                assert!(target.run(10) > std::time::Duration::ZERO);
                let Some(qp) = target.qp() else {
                    assert_eq!(t.controller, ControllerKind::Lqr);
                    continue;
                };
                let problems = qp.problems();
                let answers = qp.solve_all();
                let mut solved = 0;
                for (k, (a, d)) in answers.iter().zip(&t.decisions).enumerate() {
                    // an infeasible QP is answered by the fallback: another QP
                    let Outcome::Solved(z) = &a.outcome else {
                        continue;
                    };
                    solved += 1;
                    // the first move of every input, z[r] (moves are input by input)
                    for (r, applied) in d.u.iter().enumerate() {
                        let u = (scale[r] * z[r]).clamp(-u_max[r], u_max[r]);
                        assert!(
                            (u - applied).abs() <= 1e-9 * (1.0 + applied.abs()),
                            "step {k}, input {r}: {u} vs {applied}"
                        );
                    }
                }
                assert!(
                    2 * solved > answers.len(),
                    "{solved} of {} solved",
                    answers.len()
                );
                let mut other = OneShot::new(&problems);
                let theirs: Vec<_> = (0..problems.len()).map(|i| other.solve(i)).collect();
                let agreement =
                    solvers::compare(&problems, &answers, &theirs, clarabel::TOLERANCE).unwrap();
                assert_eq!(agreement.solved, solved);
                let mut stages = Vec::new();
                qp.stage_latencies(&mut stages);
                let names: Vec<&str> = stages.iter().map(|(n, _)| *n).collect();
                // (the floor models the loops of one input)
                let expect: &[&str] = match (t.controller, suite.spec.plant.m()) {
                    (ControllerKind::TsfoMpc, 1) => &["fuzzy", "assembly", "qp", "floor"],
                    (ControllerKind::TsfoMpc, _) => &["fuzzy", "assembly", "qp"],
                    (_, 1) => &["assembly", "qp", "floor"],
                    _ => &["assembly", "qp"],
                };
                assert_eq!(names, expect);
                assert!(stages.iter().all(|(_, v)| v.len() == problems.len()));
            }
        }
    }

    /// Inputs that do not fit the module (state or preview length) give no target.
    #[test]
    fn misfit_inputs_give_no_target() {
        let fits = |x: usize, w: usize| record::Recorded {
            x: vec![0.0; x],
            u_prev: vec![0.0],
            preview: vec![0.0; w],
        };
        for kind in [
            ControllerKind::Lqr,
            ControllerKind::Mpc,
            ControllerKind::TsfoMpc,
        ] {
            assert!(vehicle_targets(kind, &[fits(4, 10)]).is_some());
            assert!(vehicle_targets(kind, &[fits(3, 10)]).is_none());
            assert!(vehicle_targets(kind, &[]).is_none());
            assert!(zoh_targets(kind, &[fits(4, 10)]).is_some());
            assert!(zoh_targets(kind, &[fits(5, 10)]).is_none());
        }
        assert!(zoh_targets(ControllerKind::Mpc, &[fits(4, 9)]).is_none());
        assert!(zoh_targets(ControllerKind::TsfoMpc, &[fits(4, 9)]).is_none());
        assert!(vehicle_targets(ControllerKind::Passive, &[fits(4, 10)]).is_none());
    }
}
