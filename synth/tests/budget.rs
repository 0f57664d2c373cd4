//! The time and memory budget of `[target]`: warnings at the exceeded budget's key, the
//! iteration bound chosen to fit, and the calibrated cost model against the instruction
//! counts measured on the emulated Cortex-M4F (`synth/data/m4f_steps.csv`,
//! `verify/TARGET.md`).

use std::path::Path;

use synth::budget::{self, CostModel, Work};
use synth::footprint::Dimensions;
use synth::ir::{Ir, Severity};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

/// The paper spec with `[target]` holding `body`; without its `max_iterations` line when
/// `drop_bound`.
fn vehicle_with_target(body: &str, drop_bound: bool) -> String {
    let mut src = read("spec/vehicle.toml");
    if drop_bound {
        let line = src
            .lines()
            .find(|l| l.starts_with("max_iterations"))
            .unwrap()
            .to_string();
        src = src.replace(&line, "");
    }
    format!("{src}\n[target]\n{body}\n")
}

fn synthesize(src: &str) -> (spec::Spec, Ir) {
    let spec = spec::parse_str(src, "test.toml", None).unwrap_or_else(|d| panic!("{d}"));
    let ir = synth::synthesize(&spec, "test.toml").unwrap();
    (spec, ir)
}

/// `test.toml:line:column` of `needle`'s value, counted by hand.
fn location(src: &str, needle: &str) -> String {
    let offset = src.find(needle).unwrap() + needle.len();
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.chars().rev().take_while(|&c| c != '\n').count() + 1;
    format!("test.toml:{line}:{column}")
}

fn warnings<'a>(ir: &'a Ir, code: &str) -> Vec<&'a str> {
    ir.diagnostics
        .iter()
        .filter(|d| d.code == code && d.severity == Severity::Warning)
        .map(|d| d.message.as_str())
        .collect()
}

#[test]
fn tiny_budgets_warn_at_their_keys() {
    let src = vehicle_with_target(
        "clock_mhz = 168\nstep_share = 0.01\nstack_bytes = 64\nram_bytes = 128\nflash_bytes = 256",
        false,
    );
    let (_, ir) = synthesize(&src);
    for (code, key) in [
        ("budget-time", "step_share = "),
        ("budget-stack", "stack_bytes = "),
        ("budget-ram", "ram_bytes = "),
        ("budget-flash", "flash_bytes = "),
    ] {
        let found = warnings(&ir, code);
        let at = location(&src, key);
        // both MPC controllers exceed every budget; the LQR only the time one does not
        assert!(found.len() >= 2, "{code}: {:#?}", ir.diagnostics);
        for message in found {
            assert!(
                message.contains(&at),
                "{code} should point at {at}: {message}"
            );
        }
    }
    let generous = vehicle_with_target(
        "clock_mhz = 168\nstack_bytes = 65536\nram_bytes = 65536\nflash_bytes = 1048576",
        false,
    );
    let (_, ir) = synthesize(&generous);
    assert!(
        ir.diagnostics
            .iter()
            .all(|d| !d.code.starts_with("budget-")),
        "{:#?}",
        ir.diagnostics
    );
}

#[test]
fn max_iterations_is_chosen_to_fit_the_period() {
    // f64 on the M4F is software floating point: 20 % of 10 ms at 168 MHz fits only a few
    // iterations of the paper's QP.
    let src = vehicle_with_target("clock_mhz = 168\nstep_share = 0.2", true);
    let (spec, ir) = synthesize(&src);
    let chosen = ir.mpc[0].max_iterations;
    assert!(ir.mpc.iter().all(|m| m.max_iterations == chosen));
    let target = spec.target.as_ref().unwrap();
    let allowed = budget::step_budget(target);
    assert_eq!(allowed, 0.2 * 0.01 * 168e6);
    let model = CostModel::calibrated(ir.precision);
    for m in &ir.mpc {
        let work = Work::of(&Dimensions::of_ir(m));
        assert!(
            model.worst_case(&work, chosen) <= allowed,
            "{}: bound {chosen} does not fit",
            m.module_name()
        );
    }
    assert!(chosen < 50, "the default 50 should not fit: {chosen}");
    let next_fits_all = ir
        .mpc
        .iter()
        .all(|m| model.worst_case(&Work::of(&Dimensions::of_ir(m)), chosen + 1) <= allowed);
    assert!(
        !next_fits_all,
        "{} would fit too: the choice is not the largest",
        chosen + 1
    );
    let note = ir
        .diagnostics
        .iter()
        .find(|d| d.code == "max-iterations")
        .expect("a note");
    assert!(
        note.message
            .contains(&format!("max_iterations = {chosen} chosen")),
        "{}",
        note.message
    );
    let code = codegen::generate(&ir).unwrap();
    assert!(
        code.contains(&format!("MAX_ITERATIONS: u32 = {chosen};")),
        "the emitted bound"
    );
    let summary = synth::summary(&spec, &ir);
    assert!(
        summary.contains(&format!("max_iterations = {chosen} (chosen")),
        "{summary}"
    );
    assert!(
        warnings(&ir, "budget-time").is_empty(),
        "{:#?}",
        ir.diagnostics
    );

    // A written bound is kept (and checked); no target: the default.
    let stated = vehicle_with_target("clock_mhz = 168\nstep_share = 0.2", false);
    let (_, ir) = synthesize(&stated);
    assert_eq!(ir.mpc[0].max_iterations, 50);
    assert!(
        !warnings(&ir, "budget-time").is_empty(),
        "50 iterations of f64 do not fit"
    );
    let untargeted = read("spec/vehicle.toml").replace("max_iterations = 50 ", "# ");
    let (_, ir) = synthesize(&untargeted);
    assert_eq!(ir.mpc[0].max_iterations, 50);
}

#[test]
fn a_generous_target_keeps_the_default_and_a_slow_one_gets_one_iteration() {
    let (_, ir) = synthesize(&vehicle_with_target("clock_mhz = 100000", true));
    assert_eq!(ir.mpc[0].max_iterations, 50, "the default caps the choice");
    let (_, ir) = synthesize(&vehicle_with_target("clock_mhz = 1", true));
    assert_eq!(ir.mpc[0].max_iterations, 1);
    assert!(!warnings(&ir, "budget-time").is_empty());
}

#[test]
fn a_cost_override_replaces_the_calibrated_model() {
    let src = vehicle_with_target(
        "clock_mhz = 168\n[target.cost]\nsetup_per_op = 1\niteration_per_op = 1\nfixed = 0",
        false,
    );
    let (spec, ir) = synthesize(&src);
    let footprints = synth::pipeline::footprints(&ir);
    let report = budget::report(&spec, &footprints, 50).unwrap();
    assert!(report.overridden);
    let mpc = report
        .controllers
        .iter()
        .find(|c| c.footprint.controller == "mpc")
        .unwrap();
    let w = Work::of(mpc.footprint.dimensions.as_ref().unwrap());
    // one instruction per unit of work: the worst case is the work itself
    let work =
        w.setup + w.fallback_setup + 50.0 * (w.iteration + w.fallback_iteration + w.box_sweep);
    assert_eq!(mpc.worst_instructions, work);
    // the paper's QP: NV = 3, NC = 46, NF = 6, NX = 4, NP = 10, two output constraints
    // (their bounds along the free response from tables, no preview: 2·NP·NX), fixed
    // weights
    assert_eq!(w.setup, 3.0 * 5.0 + 2.0 * 10.0 * 4.0 + (9.0 + 2.0 * 46.0));
    // the slacks over 23 pairs of 3 moves, 46 rows without slack entries, and the scan
    assert_eq!(w.iteration, 23.0 * 3.0 + 46.0 * 2.0 + 27.0);
}

/// The shipped spec of each module measured on the target.
fn spec_of(module: &str) -> &'static str {
    match module {
        "vehicle" => "spec/vehicle.toml",
        "vehicle_zoh" => "spec/vehicle_zoh.toml",
        "vehicle_f32" => "spec/vehicle_f32.toml",
        "vehicle_zoh_f32" => "spec/vehicle_zoh_f32.toml",
        "vehicle_tuned" => "spec/vehicle_tuned.toml",
        "mass_spring" => "spec/examples/state_space.toml",
        "half_car" => "spec/half_car.toml",
        "full_car" => "spec/full_car.toml",
        "full_car_f32" => "spec/full_car_f32.toml",
        "dc_motor_servo" => "spec/examples/dc_motor_servo.toml",
        other => panic!("no shipped spec for module {other}"),
    }
}

/// The references the LQR of `ir` follows (those of its MPC cost).
fn references(ir: &Ir) -> u64 {
    ir.mpc
        .first()
        .and_then(|m| m.reference.as_ref())
        .map_or(0, |r| r.outputs.len() as u64)
}

fn shipped(module: &str) -> Ir {
    let rel = spec_of(module);
    let spec = spec::load(&root().join(rel)).unwrap_or_else(|d| panic!("{d}"));
    synth::synthesize(&spec, rel).unwrap()
}

/// The model at the measured iteration count is at or above every measured step.
#[test]
fn the_calibrated_model_covers_every_measured_step() {
    let csv = read("synth/data/m4f_steps.csv");
    let mut rows = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (module, controller, iterations, max): (&str, &str, f64, f64) =
            (f[0], f[1], f[3].parse().unwrap(), f[5].parse().unwrap());
        let ir = shipped(module);
        let model = CostModel::calibrated(ir.precision);
        let predicted = match ir.mpc.iter().find(|m| m.module_name() == controller) {
            Some(m) => model.step(&Work::of(&Dimensions::of_ir(m)), iterations),
            None if controller == "estimator" => model.estimator(
                &synth::footprint::EstimatorDimensions::of_ir(&ir).expect("an estimator"),
            ),
            None => model.lqr(
                ir.model.a.rows as u64,
                ir.model.b.cols as u64,
                references(&ir),
            ),
        };
        assert!(
            predicted >= max,
            "{module}::{controller} at {iterations} iterations: model {predicted} < measured {max}"
        );
        // (the model counts every slack product; the screen of a module's checks skips a
        // data-dependent share of them, so the measured steps can sit well below it)
        assert!(
            predicted <= 2.5 * max,
            "{module}::{controller}: model {predicted} is loose vs {max}"
        );
        rows += 1;
    }
    assert!(rows >= 50, "{rows} rows");
}

/// Every controller's worst case (its iteration bound included) is at or above the largest
/// step `verify/TARGET.md` publishes for it.
#[test]
fn the_worst_case_bounds_the_published_maxima() {
    let table = read("verify/TARGET.md");
    let mut checked = 0;
    for line in table.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let [_, name, _, _, _, max, _] = cells.as_slice() else {
            continue;
        };
        let Some((module, controller)) = name.split_once("::") else {
            continue;
        };
        let Ok(max) = max.replace(',', "").parse::<f64>() else {
            continue;
        };
        let ir = shipped(module);
        let model = CostModel::calibrated(ir.precision);
        let worst = match ir.mpc.iter().find(|m| m.module_name() == controller) {
            Some(m) => model.worst_case(&Work::of(&Dimensions::of_ir(m)), m.max_iterations),
            None if controller == "estimator" => model.estimator(
                &synth::footprint::EstimatorDimensions::of_ir(&ir).expect("an estimator"),
            ),
            None => model.lqr(
                ir.model.a.rows as u64,
                ir.model.b.cols as u64,
                references(&ir),
            ),
        };
        assert!(worst >= max, "{name}: worst case {worst} < measured {max}");
        checked += 1;
    }
    assert!(checked >= 26, "{checked} rows of verify/TARGET.md checked");
}

/// The target: every shipped f32 controller's worst case (and the full car's
/// estimator's) within 20 % of the 10 ms period at 168 MHz, one instruction per cycle, as the
/// f32 specs state.
#[test]
fn shipped_f32_controllers_fit_a_fifth_of_the_period() {
    for module in ["vehicle_f32", "vehicle_zoh_f32", "full_car_f32"] {
        let rel = spec_of(module);
        let spec = spec::load(&root().join(rel)).unwrap();
        let ir = synth::synthesize(&spec, rel).unwrap();
        let t = spec
            .target
            .as_ref()
            .expect("the f32 specs state their target");
        assert_eq!(
            (
                t.clock_hz.value,
                t.cycles_per_instruction.value,
                t.period.value
            ),
            (168e6, 1.0, 0.01)
        );
        assert_eq!(t.step_share.value, 0.2);
        let report = budget::report(
            &spec,
            &synth::pipeline::footprints(&ir),
            ir.mpc[0].max_iterations,
        )
        .unwrap();
        for c in &report.controllers {
            assert!(
                c.period_share <= 0.2,
                "{module}::{}: {}",
                c.footprint.controller,
                c.period_share
            );
        }
        assert!(
            ir.diagnostics
                .iter()
                .all(|d| !d.code.starts_with("budget-"))
        );
    }
}
