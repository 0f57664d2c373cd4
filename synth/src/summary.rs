//! The one-screen design summary shown by `synth check`.

use crate::footprint::{self, Footprint, bytes};
use crate::ir::{Ir, Signal};
use spec::text::escape;
use spec::{PlantKind, Spec};
use std::fmt::Write;

/// Plant, dimensions, horizons, sampling, the controllers to emit with their
/// QP sizes, what each needs in memory, and every diagnostic (one about a spec key names it).
pub fn summary(spec: &Spec, ir: &Ir) -> String {
    render(spec, ir, &|key| format!("`{}`", escape(key)))
}

/// [`summary`] of a design, a diagnostic about a spec key located in the spec's text
/// (`file:line:column`), as `synth check` prints it.
pub fn summary_of(design: &crate::pipeline::Design) -> String {
    render(&design.spec, &design.ir, &|key| {
        let at = design.source.locate(key, "");
        format!(
            "{}:{}:{} (`{}`)",
            escape(&at.file),
            at.line,
            at.column,
            escape(key)
        )
    })
}

/// `references: …`: the outputs that follow a reference, whether it is previewed, and the
/// steady state's inputs per unit reference (`None` without references).
fn references(spec: &Spec, ir: &Ir) -> Option<String> {
    let (signals, u, preview) = match (ir.mpc.first(), &ir.lqr) {
        (Some(m), _) => {
            let r = m.reference.as_ref()?;
            (&r.signals, &r.u, r.preview)
        }
        (None, Some(l)) => {
            let r = l.reference.as_ref()?;
            (&r.signals, &r.u, false)
        }
        (None, None) => return None,
    };
    let inputs = &ir.model.inputs;
    let per_unit: Vec<String> = signals
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let held: Vec<String> = inputs
                .iter()
                .enumerate()
                .map(|(r, i)| format!("{} = {:.4e}", i.name, u.get(r, k)))
                .collect();
            format!("{}: {}", o.name, held.join(", "))
        })
        .collect();
    let range = if spec.mpc.cost.reference_range.is_empty() {
        String::new()
    } else {
        let ranges: Vec<String> = spec
            .mpc
            .cost
            .reference_range
            .iter()
            .map(|[lo, hi]| format!("[{lo}, {hi}]"))
            .collect();
        format!(
            ", range {} (its steady state within the input bounds)",
            ranges.join(", ")
        )
    };
    Some(format!(
        "references: {} ({}); steady-state input per unit reference {}{range}",
        Signal::names(signals),
        if preview {
            "previewed over the horizon"
        } else {
            "held over the horizon"
        },
        per_unit.join("; ")
    ))
}

fn render(spec: &Spec, ir: &Ir, place: &dyn Fn(&str) -> String) -> String {
    let footprints: Vec<Footprint> = crate::pipeline::footprints(ir);
    let mut s = String::new();
    let plant = match &spec.plant.kind {
        PlantKind::QuarterCar(q) => format!(
            "quarter car (mb = {} kg, mw = {} kg, ks = {} N/m, cs = {} N·s/m, kt = {} N/m)",
            q.mb, q.mw, q.ks, q.cs, q.kt
        ),
        PlantKind::HalfCar(_) => "half car (heave, pitch; a wheel per axle)".to_string(),
        PlantKind::FullCar(_) => "full car (heave, pitch, roll; a wheel per corner)".to_string(),
        PlantKind::StateSpace => "state-space model".to_string(),
    };
    let _ = writeln!(s, "spec `{}` ({})", ir.name, escape(&ir.spec_path));
    if !ir.description.is_empty() {
        let _ = writeln!(s, "  {}", ir.description);
    }
    let _ = writeln!(s, "plant: {plant}");
    let _ = writeln!(
        s,
        "  {} states [{}], {} outputs [{}]",
        ir.model.states.len(),
        Signal::names(&ir.model.states),
        ir.model.outputs.len(),
        Signal::names(&ir.model.outputs)
    );
    let _ = writeln!(
        s,
        "sampling: T = {} s, {} discretization; Np = {}, Nc = {} ({} moves), road preview {}",
        ir.model.t,
        ir.model.discretization,
        spec.mpc.np,
        spec.mpc.nc,
        spec.mpc.nc + 1,
        match spec.mpc.preview {
            spec::PreviewSource::None => "off",
            spec::PreviewSource::LookAhead => "on",
            spec::PreviewSource::Wheelbase =>
                "on (wheelbase: the rear wheels' road from the front wheels' past)",
        }
    );
    let _ = writeln!(s, "controllers:");
    match crate::baseline::passive(spec) {
        crate::baseline::Baseline::Simulated => {
            let _ = writeln!(s, "  passive  u = 0 (baseline, simulated only)");
        }
        crate::baseline::Baseline::Unstable { growth } => {
            let _ = writeln!(
                s,
                "  passive  left out: the open loop is unstable (growth {growth:.4}/s; `passive = true` simulates it)"
            );
        }
        crate::baseline::Baseline::Off => {}
    }
    if let Some(l) = &ir.lqr {
        let k: Vec<String> = l.k.data.iter().map(|v| format!("{v:.4e}")).collect();
        let bounds: Vec<String> = l.u_max.iter().map(f64::to_string).collect();
        let _ = writeln!(
            s,
            "  lqr      K = [{}], |u| ≤ {}",
            k.join(", "),
            bounds.join(", ")
        );
    }
    for m in &ir.mpc {
        let _ = writeln!(
            s,
            "  {:<8} n_var = {}, n_con = {} ({} slack), {}",
            m.module_name(),
            m.n_var,
            m.n_con,
            m.n_slack,
            m.summary
        );
    }
    if let Some(line) = references(spec, ir) {
        let _ = writeln!(s, "{line}");
    }
    if let Some(e) = &ir.estimator {
        let _ = writeln!(
            s,
            "estimator: Kalman filter of {} ({} measured; delay {} periods); error decays by \
             {:.5} per period; filtered error std: {}",
            Signal::names(&e.measured),
            e.measured.len(),
            e.delay,
            e.spectral_radius,
            filtered_std(e, &ir.model.states)
        );
    }
    if !footprints.is_empty() {
        let _ = writeln!(
            s,
            "memory (bytes; stack is an estimate of one step, release build, the Controller value not included):"
        );
    }
    for f in &footprints {
        let value = if f.estimator.is_some() {
            "Estimator"
        } else {
            "Controller"
        };
        let _ = writeln!(
            s,
            "  {:<8} constant tables {}, {value} value {}, stack ≈ {}",
            f.controller,
            bytes(f.tables),
            bytes(f.state),
            bytes(f.stack)
        );
        if let Some(w) = footprint::warning(f) {
            let _ = writeln!(s, "    warning[memory]: {w}");
        }
    }
    let max_iterations = ir
        .mpc
        .first()
        .map_or(spec.mpc.max_iterations, |m| m.max_iterations);
    if let Some(report) = crate::budget::report(spec, &footprints, max_iterations) {
        s.push_str(&crate::budget::render(&report));
    }
    let _ = writeln!(s, "diagnostics:");
    if ir.diagnostics.is_empty() {
        let _ = writeln!(s, "  none");
    }
    for d in &ir.diagnostics {
        let level = d.severity.label();
        let _ = writeln!(s, "  {level}[{}]: {}", d.code, escape(&d.message));
        if let Some(key) = &d.key {
            let _ = writeln!(s, "    --> {}", place(key));
        }
        if let Some(h) = &d.hint {
            let _ = writeln!(s, "    hint: {}", escape(h));
        }
    }
    s
}

/// `state = std unit, …`: the standard deviation of each state's filtered estimation error,
/// `√P_f[i][i]`.
fn filtered_std(e: &crate::ir::EstimatorIr, states: &[Signal]) -> String {
    let parts: Vec<String> = states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let var = e.p_filtered.get(i, i).max(0.0);
            format!(
                "{} {:.3e}{}",
                s.name,
                var.sqrt(),
                s.unit_suffix().replacen(',', "", 1)
            )
        })
        .collect();
    parts.join(", ")
}
