//! The pipeline: spec → discrete model → controllers → diagnostics → IR.

use crate::diagnostics::{
    controllability, diagnostic, feasibility, hessian, precision, stability, weights,
};
use crate::discretize::{Continuous, discretize};
use crate::error::SynthError;
use crate::ir::{self, ControllerKind, Diagnostic, Severity};
use crate::linalg::to_ir;
use crate::predict::{Horizon, constraint_steps, cost_steps, predict};
use crate::qp::{MpcDesign, build_mpc, constraints};
use crate::{fuzzy, lqr};
use spec::{MpcController, Road, Signal, Spec, SweptController, TrackRoad};

/// Computes everything the emitted controllers need (MATH.md, eq. 4–26).
///
/// Refuses (`Err`) a design whose QP Hessian can lose definiteness over the
/// weights the controller can use, an LQR that does not stabilize the model,
/// and malformed input; everything else is an [`ir::Diagnostic`].
pub fn synthesize(spec: &Spec, spec_path: &str) -> Result<ir::Ir, SynthError> {
    let (max_iterations, _) = crate::budget::iteration_bound(spec);
    let mut bounded = spec.clone();
    bounded.mpc.max_iterations = max_iterations;
    let mut ir = synthesize_bounded(&bounded, spec_path)?;
    let footprints = crate::pipeline::footprints(&ir);
    if let Some(report) = crate::budget::report(spec, &footprints, max_iterations) {
        ir.diagnostics.extend(crate::budget::choice_note(&report));
        ir.diagnostics
            .extend(crate::budget::warnings(&report, spec_path));
    }
    Ok(ir)
}

/// [`synthesize`] with the iteration bound already decided (`spec.mpc.max_iterations`).
fn synthesize_bounded(spec: &Spec, spec_path: &str) -> Result<ir::Ir, SynthError> {
    let cont = Continuous::from_plant(&spec.plant)?;
    let disc = discretize(&cont, spec.sampling.t, spec.sampling.discretization)?;
    scenario_ranges(spec, &cont)?;
    let mut diags = stability::stability(&cont, &disc);
    if spec.controllers.lqr.is_some()
        || spec.controllers.mpc.is_some()
        || spec.controllers.tsfo_mpc.is_some()
    {
        diags.extend(controllability::check(&disc)?);
    }
    let lqr = match &spec.controllers.lqr {
        Some(l) => Some(lqr_ir(spec, &disc, l, &mut diags)?),
        None => None,
    };
    if spec.controllers.mpc.is_some() || spec.controllers.tsfo_mpc.is_some() {
        output_bounds(spec, &disc)?;
    }
    let mut mpc = Vec::new();
    let controllers = [
        (ControllerKind::Mpc, spec.controllers.mpc),
        (ControllerKind::TsfoMpc, spec.controllers.tsfo_mpc),
    ];
    for (kind, ctrl) in controllers {
        let Some(ctrl) = ctrl else { continue };
        let design = mpc_design(spec, &disc, kind, &ctrl, &mut diags)?;
        mpc.push(design.ir);
    }
    if let (Some(delta), false) = (crate::qp::rate_per_step(&spec.mpc, disc.t), mpc.is_empty()) {
        let inputs: Vec<(String, String)> = spec
            .plant
            .inputs
            .iter()
            .map(|i| {
                let unit = if i.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", i.unit)
                };
                (i.name.clone(), unit)
            })
            .collect();
        diags.extend(crate::diagnostics::rate::check(
            &delta,
            &spec.mpc.constraints.input_max,
            spec.mpc.nc + 1,
            disc.t,
            &inputs,
        ));
    }
    let estimator = match &spec.estimator {
        Some(est) => Some(estimator_ir(spec, est, &disc, &mut diags)?),
        None => None,
    };
    if !spec.mpc.cost.reference.is_empty() && (lqr.is_some() || !mpc.is_empty()) {
        diags.extend(crate::target::ranges(spec, &disc)?);
    }
    sweep_check(spec, &disc, &mut diags)?;
    diags.extend(crate::diagnostics::action::controller_action(
        spec,
        &mpc,
        lqr.as_ref(),
    ));
    if !mpc.is_empty() && !spec.mpc.constraints.outputs.is_empty() {
        diags.extend(feasibility::feasibility(
            &cont,
            spec.simulation.plant_step,
            &spec.simulation.scenarios,
            &spec.mpc.constraints.outputs,
            match spec.plant.kind {
                spec::PlantKind::QuarterCar(_) => feasibility::Excitation::Road,
                spec::PlantKind::HalfCar(_) | spec::PlantKind::FullCar(_) => {
                    feasibility::Excitation::Road
                }
                spec::PlantKind::StateSpace => feasibility::Excitation::Disturbance,
            },
        ));
    }
    Ok(ir::Ir {
        name: spec.name.clone(),
        spec_path: spec_path.to_string(),
        description: spec.description.clone(),
        model: disc.to_ir(&spec.plant),
        lqr,
        mpc,
        estimator,
        diagnostics: diags,
        precision: match spec.codegen.precision {
            spec::Precision::F64 => ir::Precision::F64,
            spec::Precision::F32 => ir::Precision::F32,
        },
        runtime: match spec.codegen.runtime {
            spec::RuntimeForm::Crate => ir::RuntimeForm::Crate,
            spec::RuntimeForm::Inline => ir::RuntimeForm::Inline,
        },
        c_api: spec.codegen.c_api,
        wheelbase: wheelbase_ir(spec),
    })
}

/// The wheelbase preview's geometry, for a car whose controllers get it: each front wheel
/// and the rear wheel on its track.
fn wheelbase_ir(spec: &Spec) -> Option<ir::WheelbaseIr> {
    if spec.mpc.preview != spec::PreviewSource::Wheelbase {
        return None;
    }
    let wheels = spec.plant.wheels()?;
    let (mut front, mut rear) = (Vec::new(), Vec::new());
    let mut wheelbase = 0.0;
    for (f, w) in wheels.iter().enumerate() {
        if w.behind_front != 0.0 {
            continue;
        }
        let behind = wheels
            .iter()
            .position(|r| r.track == w.track && r.behind_front > 0.0)?;
        wheelbase = wheels[behind].behind_front;
        front.push(f);
        rear.push(behind);
    }
    Some(ir::WheelbaseIr {
        wheelbase,
        front,
        rear,
    })
}

/// Refuse an output constraint whose bound puts its rows past the emitted precision
/// ([`constraints::bound_ranges`]): `5e-324` made `gain/max` infinite, the rows NaN, and
/// the two MPC modules' constraint maps unequal.
fn output_bounds(spec: &Spec, disc: &crate::discretize::Discrete) -> Result<(), SynthError> {
    let outputs = &spec.mpc.constraints.outputs;
    if outputs.is_empty() {
        return Ok(());
    }
    let h = Horizon {
        np: spec.mpc.np,
        nc: spec.mpc.nc,
        preview: spec.mpc.road_preview,
    };
    let pred = predict(disc, h, &constraint_steps(h.np));
    let (largest, smallest, precision) = match crate::budget::precision_of(spec) {
        ir::Precision::F64 => (f64::MAX, f64::MIN_POSITIVE, "f64"),
        ir::Precision::F32 => (f64::from(f32::MAX), f64::from(f32::MIN_POSITIVE), "f32"),
    };
    let ranges = constraints::bound_ranges(
        &pred,
        &disc.c,
        &spec.mpc.cost.input_scale,
        outputs,
        largest,
        smallest,
    );
    for (index, (c, (low, high))) in outputs.iter().zip(ranges).enumerate() {
        if !(c.max >= low && c.max <= high) {
            return Err(SynthError::OutputBound {
                index,
                name: c.name.clone(),
                max: c.max,
                low,
                high,
                precision: precision.to_string(),
            });
        }
    }
    Ok(())
}

/// The same road (and initial state) with its size scaled by `s`: the passive response,
/// linear in both, scales by `s` (a random road's `gq` by `s²`, its response growing with
/// `√gq`).
fn scaled(road: &Road, x0: &[f64], s: f64) -> (Road, Vec<f64>) {
    let mut road = road.clone();
    match &mut road {
        Road::Bump { height, .. } => *height *= s,
        // (gq·s)·s: s² alone underflows for the tiny s of an overflowing run
        Road::Random { gq, .. } => *gq = *gq * s * s,
        Road::Csv { samples, .. } | Road::Signal(Signal::Csv { samples, .. }) => {
            for p in samples.iter_mut() {
                p.1 *= s;
            }
        }
        Road::Signal(Signal::Step { amplitude, .. } | Signal::Pulse { amplitude, .. }) => {
            *amplitude *= s;
        }
        Road::Signal(Signal::None) => {}
        Road::Car(car) => {
            for track in &mut car.tracks {
                match track {
                    TrackRoad::Flat => {}
                    TrackRoad::Bump { height, .. } => *height *= s,
                    TrackRoad::Random { gq, .. } => *gq = *gq * s * s,
                    TrackRoad::Csv { samples, .. } => {
                        for p in samples.iter_mut() {
                            p.1 *= s;
                        }
                    }
                }
            }
        }
    }
    (road, x0.iter().map(|v| v * s).collect())
}

/// Refuse a scenario whose passive response leaves `±SIGNAL_LIMIT`
/// ([`feasibility::passive_extreme`]): verify could not sum its squares (a step of
/// `1e308`, a road of `gq = 1e308`). Located at the key that sets the response's size,
/// with the largest usable value: the response is linear in it, so the factor that brings
/// the peak to the limit (found from a run at `2⁻⁶⁰⁰` times the size when the first
/// overflows) scales it.
fn scenario_ranges(spec: &Spec, cont: &Continuous) -> Result<(), SynthError> {
    const TINY: f64 = 2.409919865102884e-181; // 2⁻⁶⁰⁰
    let limit = feasibility::SIGNAL_LIMIT;
    let names: Vec<String> = spec
        .plant
        .states
        .iter()
        .chain(&spec.plant.outputs)
        .cloned()
        .collect();
    let h = spec.simulation.plant_step;
    for (index, sc) in spec.simulation.scenarios.iter().enumerate() {
        let x0 = &sc.options.x0;
        let run = |s: f64| {
            let (road, x0) = scaled(&sc.road, x0, s);
            feasibility::passive_extreme(cont, h, sc.duration, &road, &x0, &names)
        };
        let Some(e) = run(1.0) else { continue };
        if e.peak <= limit {
            continue;
        }
        let factor = if e.peak.is_finite() {
            limit / e.peak
        } else {
            match run(TINY) {
                Some(f) if f.peak.is_finite() && f.peak > 0.0 => limit / f.peak * TINY,
                _ => 0.0,
            }
        };
        // a hair below, so that the value shown (3 digits) is usable itself
        let factor = factor * 0.999;
        let with_x0 =
            if x0.iter().any(|v| *v != 0.0) && !matches!(sc.road, Road::Signal(Signal::None)) {
                " (x0 scaled alike)"
            } else {
                ""
            };
        let (key, usable) = match &sc.road {
            Road::Bump { height, .. } => (
                "height",
                format!("usable: height ≤ {:.3e} m{with_x0}", height * factor),
            ),
            Road::Random { gq, .. } => (
                "gq",
                format!(
                    "usable: gq ≤ {:.3e} m³ (the response grows with √gq){with_x0}",
                    *gq * factor * factor
                ),
            ),
            Road::Csv { .. } | Road::Signal(Signal::Csv { .. }) => (
                "file",
                format!("usable: the file's values scaled by at most {factor:.3e}{with_x0}"),
            ),
            Road::Signal(Signal::Step { amplitude, .. } | Signal::Pulse { amplitude, .. }) => (
                "amplitude",
                format!(
                    "usable: |amplitude| ≤ {:.3e}{with_x0}",
                    amplitude.abs() * factor
                ),
            ),
            Road::Signal(Signal::None) => {
                ("x0", format!("usable: x0 scaled by at most {factor:.3e}"))
            }
            Road::Car(car) => {
                // one road for every track is written with its own keys at the scenario;
                // roads per track from the `left` table on
                let key = match car.tracks.as_slice() {
                    [first, rest @ ..] if rest.iter().all(|t| t == first) => match first {
                        TrackRoad::Bump { .. } => "height",
                        TrackRoad::Random { .. } => "gq",
                        TrackRoad::Csv { .. } => "file",
                        TrackRoad::Flat => "x0",
                    },
                    _ => "left",
                };
                (
                    key,
                    format!(
                        "usable: the road's heights scaled by at most {factor:.3e} (a random track's gq by its square){with_x0}"
                    ),
                )
            }
        };
        let usable = if factor > 0.0 && factor.is_finite() {
            usable
        } else {
            "the response is not finite even at 2⁻⁶⁰⁰ times this size (an unstable passive \
             plant grows without bound: shorten `duration`)"
                .to_string()
        };
        return Err(SynthError::ScenarioRange {
            index,
            scenario: sc.name.clone(),
            key: key.to_string(),
            detail: format!(
                "the passive response reaches |{}| = {:.3e} at t = {:.3} s, past the ±{limit:.0e} \
                 within which verify's statistics (sums of squares over the run) stay finite; \
                 {usable}",
                e.signal, e.peak, e.time
            ),
        });
    }
    Ok(())
}

/// The estimator's filter ([`crate::estimator::design`]) as the IR holds it.
fn estimator_ir(
    spec: &Spec,
    est: &spec::Estimator,
    disc: &crate::discretize::Discrete,
    diags: &mut Vec<Diagnostic>,
) -> Result<ir::EstimatorIr, SynthError> {
    let (design, warnings) = crate::estimator::design(est, disc)?;
    diags.extend(warnings);
    diags.extend(crate::estimator::road_note(spec));
    let outputs = disc.to_ir(&spec.plant).outputs;
    Ok(ir::EstimatorIr {
        measured: design
            .measured
            .iter()
            .map(|&i| outputs[i].clone())
            .collect(),
        outputs: design.measured.clone(),
        c: to_ir("ESTIMATOR_C", "measured rows of C", &design.c),
        d: to_ir("ESTIMATOR_D", "measured rows of D", &design.d),
        m: to_ir("ESTIMATOR_M", "filter gain M = P Cᵀ Σe⁻¹", &design.m),
        g: to_ir("ESTIMATOR_G", "G = L − Ã M", &design.g),
        p: to_ir("ESTIMATOR_P", "prediction error covariance", &design.p),
        p_filtered: to_ir(
            "ESTIMATOR_P_FILTERED",
            "filtered error covariance",
            &design.p_filtered,
        ),
        noise_std: est.noise_std.clone(),
        range: est.range.clone(),
        delay: design.delay,
        spectral_radius: design.spectral_radius,
    })
}

fn lqr_ir(
    spec: &Spec,
    disc: &crate::discretize::Discrete,
    l: &spec::Lqr,
    diags: &mut Vec<Diagnostic>,
) -> Result<ir::LqrIr, SynthError> {
    let d = lqr::lqr(disc, &spec.mpc.cost.outputs, &l.q, &l.r)?;
    diags.push(diagnostic(
        Severity::Info,
        "lqr",
        format!(
            "LQR: ρ(Ã − B̃K) = {:.6}, DARE relative residual {:.2e}, {} doubling steps",
            d.spectral_radius, d.residual, d.iterations
        ),
        None,
    ));
    Ok(ir::LqrIr {
        k: to_ir(
            "K",
            "LQR gain K = (R̄ + B̃ᵀPB̃)⁻¹(B̃ᵀPÃ + Nᵀ), u = −K x (MATH.md \"LQR\").",
            &d.k,
        ),
        p: to_ir(
            "P",
            "Stabilizing solution P of the discrete algebraic Riccati equation.",
            &d.p,
        ),
        u_max: spec.mpc.constraints.input_max.clone(),
        rate_max: crate::qp::rate_per_step(&spec.mpc, disc.t),
        reference: lqr_reference(spec, disc)?,
    })
}

/// The referenced outputs' signals, in the order of `[mpc.cost] reference`.
fn reference_signals(spec: &Spec) -> Vec<ir::Signal> {
    let outputs = crate::signals::plant_signals(&spec.plant).outputs;
    let cost = &spec.mpc.cost;
    cost.reference
        .iter()
        .filter_map(|&k| outputs.get(*cost.outputs.get(k)?).cloned())
        .collect()
}

/// The steady state the LQR of a spec with references regulates to (the MPC's: synth/MATH.md,
/// "References"); `None` without references.
fn lqr_reference(
    spec: &Spec,
    disc: &crate::discretize::Discrete,
) -> Result<Option<ir::LqrReference>, SynthError> {
    let cost = &spec.mpc.cost;
    if cost.reference.is_empty() {
        return Ok(None);
    }
    let referenced: Vec<usize> = cost.reference.iter().map(|&k| cost.outputs[k]).collect();
    let ss = crate::target::steady_state(disc, &referenced, &cost.input_scale)?;
    Ok(Some(ir::LqrReference {
        signals: reference_signals(spec),
        x: to_ir(
            "TARGET_X",
            "x̄ = X r: the steady state of the reference",
            &ss.x,
        ),
        u: to_ir("TARGET_U", "ū = U r: the inputs that hold it", &ss.u),
    }))
}

fn mpc_design(
    spec: &Spec,
    disc: &crate::discretize::Discrete,
    kind: ControllerKind,
    ctrl: &MpcController,
    diags: &mut Vec<Diagnostic>,
) -> Result<MpcDesign, SynthError> {
    let name = kind.module_name();
    let scheduled = match kind {
        ControllerKind::Mpc => false,
        ControllerKind::TsfoMpc => ctrl.fuzzy,
    };
    if ctrl.fuzzy && !scheduled {
        diags.push(crate::diagnostics::at(
            format!("controllers.{name}.fuzzy"),
            diagnostic(
                Severity::Warning,
                "fuzzy-ignored",
                format!(
                    "controller `{name}` uses its fixed nominal weights; `fuzzy = true` is ignored"
                ),
                Some("fuzzy scheduling belongs to [controllers.tsfo_mpc]".into()),
            ),
        ));
    }
    let fuzzy_ir = if scheduled {
        let f = spec
            .fuzzy
            .as_ref()
            .ok_or_else(|| SynthError::MissingFuzzy {
                controller: name.into(),
            })?;
        Some(fuzzy::compile(
            f,
            disc,
            &spec.plant.outputs,
            &spec.plant.input_names(),
            spec.mpc.cost.q.len(),
        )?)
    } else {
        None
    };
    let inputs = spec.plant.input_names();
    let signals = reference_signals(spec);
    let design =
        crate::qp::build_mpc_tracking(kind, &spec.mpc, disc, &inputs, &signals, ctrl, fuzzy_ir)?;
    let steps = cost_steps(spec.mpc.output_indexing, spec.mpc.np);
    diags.extend(weights::step_weights(
        name,
        &steps,
        &design.gamma1,
        &design.gamma2,
    ));
    let nominal = &design.ir.nominal_weights;
    let bounds = match design.ir.fuzzy() {
        Some(f) => fuzzy::weight_box(f, nominal),
        None => nominal.iter().map(|&w| (w, w)).collect(),
    };
    diags.extend(hessian::check(
        name,
        &design.ir.weight_names,
        &design.cost,
        &bounds,
    )?);
    if spec.codegen.precision == spec::Precision::F32 {
        let condition = hessian::scan(&design.cost, &bounds).map_or(f64::INFINITY, |r| r.condition);
        diags.extend(precision::check_f32(name, condition, &design.ir)?);
    }
    for d in idle_inputs(spec, &design) {
        if !diags.iter().any(|o| o.code == d.code && o.key == d.key) {
            diags.push(d);
        }
    }
    Ok(design)
}

/// A located warning for every input that moves none of the cost's outputs over the horizon
/// (its columns of the prediction `B̂` at the cost steps are zero, so every output basis `H_l`
/// is zero on its moves): the controller can only keep it at zero or move it for its own
/// weights — a wrong `b` column, or an output the cost leaves out.
fn idle_inputs(spec: &Spec, design: &MpcDesign) -> Vec<Diagnostic> {
    let m = spec.plant.m();
    let n_outputs = spec.mpc.cost.q.len();
    let n_moves = design.ir.n_moves;
    let reach = |r: usize| -> f64 {
        design.cost.h[..n_outputs.min(design.cost.h.len())]
            .iter()
            .flat_map(|h| (r..n_moves).step_by(m.max(1)).map(move |v| h[(v, v)].abs()))
            .fold(0.0, f64::max)
    };
    let all: Vec<f64> = (0..m).map(reach).collect();
    let largest = all.iter().copied().fold(0.0, f64::max);
    let names = |l: &usize| spec.plant.outputs[*l].as_str();
    let costed: Vec<&str> = spec.mpc.cost.outputs.iter().map(names).collect();
    all.iter()
        .enumerate()
        .filter(|&(_, &v)| v <= 1e-12 * largest || v.is_nan())
        .map(|(r, _)| {
            let input = &spec.plant.inputs[r].name;
            let mut d = diagnostic(
                Severity::Warning,
                "idle-input",
                format!(
                    "input `{input}` moves none of the cost's outputs ({}) over the horizon: the controllers will not use it to improve them",
                    costed.join(", ")
                ),
                Some("check its column of `b` (and `d`), or cost an output it moves".into()),
            );
            d.key = Some(if m == 1 {
                "plant.input".to_string()
            } else {
                format!("plant.input[{r}]")
            });
            d
        })
        .collect()
}

/// The Table 1 sweep runs the chosen controller with one weight at a time
/// over its range (the others nominal): H is affine in the weight, so the two
/// range ends decide definiteness. A failure is a warning (the sweep is a
/// verification experiment, not an emitted controller).
fn sweep_check(
    spec: &Spec,
    disc: &crate::discretize::Discrete,
    diags: &mut Vec<Diagnostic>,
) -> Result<(), SynthError> {
    let Some(sweep) = &spec.simulation.sweep else {
        return Ok(());
    };
    let (kind, ctrl) = match sweep.controller {
        SweptController::Mpc => (ControllerKind::Mpc, spec.controllers.mpc),
        SweptController::TsfoMpc => (ControllerKind::TsfoMpc, spec.controllers.tsfo_mpc),
    };
    let Some(ctrl) = ctrl else { return Ok(()) };
    let name = kind.module_name();
    let inputs = spec.plant.input_names();
    let design = build_mpc(kind, &spec.mpc, disc, &inputs, &ctrl, None)?;
    let nominal = &design.ir.nominal_weights;
    for range in &sweep.ranges {
        let k = fuzzy::weight_index(range.weight, spec.mpc.cost.q.len(), spec.plant.m())?;
        // The range ends of MATLAB `start:step:end` (no need to list the points).
        let count = ((range.end - range.start) / range.step + 1e-9).floor();
        let (lo, hi) = (range.start, range.start + count.max(0.0) * range.step);
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let mut bounds: Vec<(f64, f64)> = nominal.iter().map(|&w| (w, w)).collect();
        bounds[k] = (lo.min(hi), lo.max(hi));
        if let Err(e) = hessian::check(name, &design.ir.weight_names, &design.cost, &bounds) {
            diags.push(crate::diagnostics::at(
                format!("simulation.sweep.{}", spec.plant.weight_name(range.weight)),
                diagnostic(
                    Severity::Warning,
                    "sweep-hessian-indefinite",
                    format!(
                        "sweep of {} over [{lo}, {hi}]: {e}",
                        spec.plant.weight_name(range.weight)
                    ),
                    Some("narrow the sweep range".into()),
                ),
            ));
        }
    }
    Ok(())
}
