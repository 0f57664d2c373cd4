//! TOML text → validated [`Spec`]: a hand-written walk over the spanned tree
//! of `toml::de::DeTable::parse_recoverable` that collects every error.

mod car_road;
mod codegen;
mod controllers;
mod cx;
mod estimator;
mod fuzzy;
mod locate;
mod mpc;
mod names;
mod plant;
mod road_csv;
mod sampling;
mod simulation;
mod suggest;
mod sweep;
mod target;
mod value;
mod variation;

use std::path::Path;

use toml::de::DeTable;

use crate::diag::{Diagnostic, Diagnostics};
use crate::model::Spec;
use cx::Cx;
pub(crate) use locate::locate;
use names::{check_module_name, check_text};
use value::Table;

pub use names::{MAX_DESCRIPTION, MAX_MODULE_NAME};
pub use plant::{MAX_OUTPUTS, MAX_STATES};
pub use road_csv::MAX_CSV_BYTES;

/// Largest spec accepted, in bytes (1 MiB).
pub const MAX_SPEC_BYTES: usize = 1024 * 1024;

/// The top-level keys of a spec.
const TOP_LEVEL_KEYS: &[&str] = &[
    "name",
    "description",
    "plant",
    "sampling",
    "mpc",
    "controllers",
    "fuzzy",
    "estimator",
    "simulation",
    "codegen",
    "target",
];

/// Parses and validates a whole spec (see `parse_str` in the crate root).
pub(crate) fn parse_document(
    src: &str,
    file: &str,
    base_dir: Option<&Path>,
) -> Result<Spec, Diagnostics> {
    if src.len() > MAX_SPEC_BYTES {
        return Err(too_large(file, src.len()).into());
    }
    let mut cx = Cx::new(src, file);
    let (doc, errors) = DeTable::parse_recoverable(src);
    for e in &errors {
        let d = cx.at(
            e.span().unwrap_or(0..0),
            "",
            format!("TOML syntax: {}", e.message()),
        );
        cx.syntax(d);
    }
    let spec = validate(&mut cx, &Table::root(&doc), base_dir);
    finish(cx, spec)
}

/// Walks every section, each reading what it can and reporting the rest.
fn validate(cx: &mut Cx, root: &Table, base_dir: Option<&Path>) -> Option<Spec> {
    root.check_keys(cx, TOP_LEVEL_KEYS);
    let name = root
        .require(
            cx,
            "name",
            "the module name of the emitted code, e.g. \"vehicle\"",
        )
        .and_then(|item| {
            let s = item.str(cx)?;
            check_module_name(cx, s, item.span(), &item.key).then(|| s.to_string())
        });
    let description = match root.get("description") {
        None => Some(String::new()),
        Some(item) => item.str(cx).and_then(|s| {
            check_text(cx, s, item.span(), &item.key, MAX_DESCRIPTION).then(|| s.to_string())
        }),
    };
    let (plant, outputs, inputs) = plant::parse(cx, root);
    let (outputs, inputs) = (outputs.as_deref(), inputs.as_deref());
    let sampling = sampling::parse(cx, root);
    let (mpc, n_cost) = mpc::parse(cx, root, outputs, inputs);
    let weights = n_cost
        .zip(inputs)
        .map(|(n, inputs)| names::WeightSet { n, inputs });
    let codegen = codegen::parse(cx, root);
    let precision = codegen.as_ref().map(|c| c.precision);
    let fuzzy = fuzzy::parse(cx, root, outputs, weights, precision);
    let controllers_ctx = controllers::Context {
        n_cost,
        has_fuzzy: root.get("fuzzy").is_some(),
        inputs,
    };
    let controllers = controllers::parse(cx, root, &controllers_ctx);
    let declared = |key: &str| {
        root.map
            .get("controllers")
            .and_then(|c| c.get_ref().get(key))
            .is_some()
    };
    let simulation_ctx = simulation::Context {
        period: sampling.map(|s| s.t),
        weights,
        declared: simulation::Declared {
            mpc: declared("mpc"),
            tsfo_mpc: declared("tsfo_mpc"),
        },
        base_dir,
        n_states: plant.as_ref().map(crate::model::Plant::n),
        quarter_car: plant
            .as_ref()
            .map(|p| matches!(p.kind, crate::model::PlantKind::QuarterCar(_))),
        vehicle: plant.as_ref().map(|p| match p.kind {
            crate::model::PlantKind::HalfCar(_) => simulation::Vehicle::HalfCar,
            crate::model::PlantKind::FullCar(_) => simulation::Vehicle::FullCar,
            _ => simulation::Vehicle::None,
        }),
        plant: plant.as_ref(),
        references: mpc.as_ref().zip(outputs).map(|(m, names)| {
            m.cost
                .reference
                .iter()
                .map(|&k| names[m.cost.outputs[k]].clone())
                .collect()
        }),
    };
    let simulation = simulation::parse(cx, root, &simulation_ctx);
    let estimator = estimator::parse(cx, root, outputs, plant.as_ref());
    let target = target::parse(cx, root, sampling.map(|s| s.t));
    if let (Some(plant), Some(mpc)) = (&plant, &mpc) {
        preview_fits_the_plant(cx, root, plant, mpc);
    }
    Some(Spec {
        name: name?,
        description: description?,
        plant: plant?,
        sampling: sampling?,
        mpc: mpc?,
        controllers: controllers?,
        fuzzy: fuzzy?,
        estimator: estimator?,
        simulation: simulation?,
        codegen: codegen?,
        target: target?,
    })
}

/// The wheelbase preview (`mpc.preview = "wheelbase"`) is what a half or full car knows of
/// its rear wheels' road from its front wheels' past: refused at the key for any other plant.
fn preview_fits_the_plant(
    cx: &mut Cx,
    root: &Table,
    plant: &crate::model::Plant,
    mpc: &crate::model::MpcSetup,
) {
    if mpc.preview != crate::model::PreviewSource::Wheelbase || plant.is_car() {
        return;
    }
    let Some(item) = root.sub(cx, "mpc").and_then(|t| t.get("preview")) else {
        return;
    };
    let d = cx
        .at(
            item.span(),
            &item.key,
            "the wheelbase preview is the rear wheels' road told from the front wheels' past: only a half or full car has it",
        )
        .expected("`preview = \"none\"` or `\"look_ahead\"`, or a `kind = \"half_car\"` or `\"full_car\"` plant")
        .hint("a look-ahead sensor's preview of the disturbance is `preview = \"look_ahead\"`");
    cx.emit(d);
}

/// The spec when nothing was reported, else every diagnostic sorted by position.
fn finish(mut cx: Cx, spec: Option<Spec>) -> Result<Spec, Diagnostics> {
    if cx.diags.is_empty() {
        return spec.ok_or_else(|| {
            Diagnostic::at_file_start(
                cx.file,
                "",
                "internal error: the spec was rejected without a reason",
            )
            .into()
        });
    }
    cx.diags.sort_by_key(|d| (d.span.start, d.line, d.column));
    if cx.dropped > 0 {
        let d =
            Diagnostic::at_file_start(cx.file, "", format!("{} more errors not shown", cx.dropped));
        cx.diags.push(d);
    }
    Err(Diagnostics(cx.diags))
}

/// The error for a spec over [`MAX_SPEC_BYTES`].
pub(crate) fn too_large(file: &str, bytes: usize) -> Diagnostic {
    Diagnostic::at_file_start(
        file,
        "",
        format!("the spec is {bytes} bytes, larger than the 1 MiB limit"),
    )
    .hint("a spec is a short hand-written file; large data (road profiles) goes in a CSV")
}
