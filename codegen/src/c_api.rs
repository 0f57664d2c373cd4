//! The C API of a module (`[codegen] c_api = true`): what it holds, as plain data read from the
//! IR ([`CApi::of`]), from which both its halves are printed — the Rust `c_api` module of
//! `extern "C"` functions over `#[repr(C)]` structs (`emit/c_api.rs`) and the C header
//! `<name>.h` ([`header`]) — so that the two list the same structs in the same order.
//!
//! Every controller's state lives in memory the caller owns: an opaque struct of 8-byte
//! words (`uint64_t storage[..]`), the first a tag that `init` writes, then the Rust value.
//! Its size is an upper bound of the Rust value's on any target ([`mpc_words`] and the
//! others: the layout of `synth_runtime::qp::Workspace` with 8-byte indices, plus a margin),
//! and the Rust side refuses, at compile time, a value that does not fit or needs a stronger
//! alignment than `uint64_t`'s: the header's size can be too large, never too small.

use crate::error::CodegenError;
use crate::ir::{ControllerKind, Ir, Precision, Signal};

/// Words of margin every storage gets beyond the bound of its value (room for a field the
/// run time may gain without a new header).
pub const MARGIN_WORDS: usize = 8;

/// One controller of the module, as the C API shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CController {
    /// `lqr`, `mpc` or `tsfo_mpc`: the Rust module and the C names' infix.
    pub name: &'static str,
    /// Whether it is the LQR.
    pub lqr: bool,
    /// Whether its weights are scheduled (`tsfo_mpc`: `schedule`, `step_with_weights`).
    pub scheduled: bool,
    /// Whether its input holds `u_prev` (every MPC; the LQR with rate bounds).
    pub u_prev: bool,
    /// Preview samples of its input (0: none).
    pub n_preview: usize,
    /// Numbers of reference of its input (0: it regulates; `NR`, or `NP·NR` with a
    /// reference preview), and the referenced outputs.
    pub n_reference: usize,
    /// The referenced outputs (empty: it regulates).
    pub references: Vec<Signal>,
    /// Whether the reference is previewed (`NP·NR` numbers, step by step).
    pub reference_preview: bool,
    /// Prediction horizon (MPC).
    pub np: usize,
    /// Moves of the output (MPC).
    pub n_moves: usize,
    /// Slacks of the output (MPC).
    pub n_slack: usize,
    /// Weights of the output (MPC), and their names.
    pub weight_names: Vec<String>,
    /// The solver's iteration bound per solve (MPC).
    pub max_iterations: usize,
    /// Words of its storage after the tag.
    pub words: usize,
    /// Words of its feedback storage (with the estimator) after the tag.
    pub feedback_words: Option<usize>,
}

/// The estimator, as the C API shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CEstimator {
    /// Measured outputs.
    pub measured: Vec<Signal>,
    /// Periods of delay.
    pub delay: usize,
    /// Words of its storage after the tag.
    pub words: usize,
}

/// A module's C API.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CApi {
    /// The module name: every C name's prefix.
    pub prefix: String,
    /// The spec path, as the `@generated` line spells it.
    pub spec_path: String,
    /// The spec's description.
    pub description: String,
    /// `double` or `float`.
    pub real: &'static str,
    /// Bytes of one float.
    pub float_bytes: usize,
    /// States and their names.
    pub states: Vec<Signal>,
    /// Inputs and their names.
    pub inputs: Vec<Signal>,
    /// The controllers, LQR first, then the MPC controllers in IR order.
    pub controllers: Vec<CController>,
    /// The estimator, if the spec has one.
    pub estimator: Option<CEstimator>,
}

/// Bytes of `qp::Workspace<T, NV, R>` on a target of 8-byte indices (its fields: two
/// `NV × NV` factors, `7·NV + 2·R` floats, `NV + 1` indices, `R + 1` flags), padded.
fn workspace_bytes(nv: usize, rows: usize, float: usize) -> usize {
    let raw = float * (2 * nv * nv + 7 * nv + 2 * rows) + 8 * (nv + 1) + rows + 1;
    raw.div_ceil(8) * 8
}

/// Words that hold an MPC controller (its two solver workspaces) with the margin.
pub fn mpc_words(nv: usize, n_con: usize, n_fallback: usize, float: usize) -> usize {
    (workspace_bytes(nv, n_con, float) + workspace_bytes(nv, n_fallback, float)).div_ceil(8)
        + MARGIN_WORDS
}

/// Words that hold the estimator (a pointer to its tables, `2·NX + (DELAY + 1)·NU` floats, a
/// flag) with the margin.
pub fn estimator_words(nx: usize, nu: usize, delay: usize, float: usize) -> usize {
    (8 + float * (2 * nx + (delay + 1) * nu) + 1).div_ceil(8) + MARGIN_WORDS
}

/// Words that hold the estimator wired to a controller of `controller_words` (both without
/// their margins, plus the last inputs), with one margin.
pub fn feedback_words(estimator: usize, controller: usize, nu: usize, float: usize) -> usize {
    (estimator - MARGIN_WORDS)
        + (controller - MARGIN_WORDS)
        + (float * nu).div_ceil(8)
        + MARGIN_WORDS
}

/// Words of the LQR's storage: it holds nothing (a stateless gain), the margin only.
pub const LQR_WORDS: usize = MARGIN_WORDS;

impl CApi {
    /// The C API of `ir`'s module.
    pub fn of(ir: &Ir) -> Result<CApi, CodegenError> {
        let name = &ir.name;
        if name.starts_with('_')
            || !name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
        {
            return Err(CodegenError::Invalid(format!(
                "c_api: `{name}` cannot prefix C names (lowercase ASCII letters, digits and `_`, not first)"
            )));
        }
        let float = match ir.precision {
            Precision::F64 => 8,
            Precision::F32 => 4,
        };
        let (nx, nu) = (ir.model.a.rows, ir.model.m());
        let estimator = ir.estimator.as_ref().map(|e| CEstimator {
            measured: e.measured.clone(),
            delay: e.delay,
            words: estimator_words(nx, nu, e.delay, float),
        });
        let mut controllers = Vec::new();
        if let Some(lqr) = &ir.lqr {
            controllers.push(CController {
                name: "lqr",
                lqr: true,
                scheduled: false,
                u_prev: lqr.rate_max.is_some(),
                n_preview: 0,
                n_reference: lqr.reference.as_ref().map_or(0, |r| r.signals.len()),
                references: lqr
                    .reference
                    .as_ref()
                    .map_or_else(Vec::new, |r| r.signals.clone()),
                reference_preview: false,
                np: 0,
                n_moves: 0,
                n_slack: 0,
                weight_names: Vec::new(),
                max_iterations: 0,
                words: LQR_WORDS,
                feedback_words: None,
            });
        }
        for m in &ir.mpc {
            let layout = crate::emit::preview_layout(m, &ir.model);
            controllers.push(CController {
                name: m.module_name(),
                lqr: false,
                scheduled: m.kind == ControllerKind::TsfoMpc,
                u_prev: true,
                n_preview: if m.preview { m.np * layout } else { 0 },
                n_reference: m.reference.as_ref().map_or(0, |r| r.samples(m.np)),
                references: m
                    .reference
                    .as_ref()
                    .map_or_else(Vec::new, |r| r.signals.clone()),
                reference_preview: m.reference.as_ref().is_some_and(|r| r.preview),
                np: m.np,
                n_moves: m.n_moves,
                n_slack: m.n_slack,
                weight_names: m.weight_names.clone(),
                max_iterations: m.max_iterations,
                words: mpc_words(m.n_var, m.n_con, m.constraints.fallback_rows.len(), float),
                feedback_words: None,
            });
        }
        if let Some(e) = &estimator {
            for c in &mut controllers {
                c.feedback_words = Some(feedback_words(e.words, c.words, nu, float));
            }
        }
        Ok(CApi {
            prefix: name.clone(),
            spec_path: c_header_spelling(&ir.spec_path),
            description: ir.description.clone(),
            real: if float == 8 { "double" } else { "float" },
            float_bytes: float,
            states: ir.model.states.clone(),
            inputs: ir.model.inputs.clone(),
            controllers,
            estimator,
        })
    }

    /// The prefix in capitals, for macros.
    pub fn upper(&self) -> String {
        self.prefix.to_ascii_uppercase()
    }

    /// Every struct of the C API, `(C type name, Rust type name)`, in the order the layout
    /// check reads them (`<name>_layout(i)`: size at `2i`, alignment at `2i + 1`).
    pub fn structs(&self) -> Vec<(String, String)> {
        let p = &self.prefix;
        let mut out = Vec::new();
        for c in &self.controllers {
            let rust = camel(c.name);
            out.push((format!("{p}_{}_t", c.name), format!("{rust}State")));
            out.push((format!("{p}_{}_input_t", c.name), format!("{rust}Input")));
            out.push((format!("{p}_{}_output_t", c.name), format!("{rust}Output")));
        }
        if self.estimator.is_some() {
            out.push((format!("{p}_estimator_t"), "EstimatorState".to_string()));
            out.push((format!("{p}_estimate_t"), "Estimate".to_string()));
            for c in &self.controllers {
                let rust = camel(c.name);
                out.push((
                    format!("{p}_{}_feedback_t", c.name),
                    format!("{rust}FeedbackState"),
                ));
                out.push((
                    format!("{p}_{}_feedback_input_t", c.name),
                    format!("{rust}FeedbackInput"),
                ));
                out.push((
                    format!("{p}_{}_feedback_output_t", c.name),
                    format!("{rust}FeedbackOutput"),
                ));
            }
        }
        out
    }

    /// The tag `init` writes into the first word of a storage of `what` (`mpc`,
    /// `mpc_feedback`, `estimator`, …): FNV-1a of `<module>::<what>`, never 0 (a zeroed
    /// storage holds nothing).
    pub fn tag(&self, what: &str) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in format!("{}::{what}", self.prefix).bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h | 1
    }
}

/// The spec path as a C header's `@generated` line spells it: as a module's
/// ([`crate::header_spelling`]: control, separator and bidi characters escaped), with every
/// `*` and `?` escaped too (`\u{2a}`, `\u{3f}`), so that no `*/`, `/*` or trigraph can form.
pub fn c_header_spelling(path: &str) -> String {
    crate::emit::header_spelling(path)
        .replace('*', "\\u{2a}")
        .replace('?', "\\u{3f}")
}

/// `tsfo_mpc` → `TsfoMpc`.
pub fn camel(name: &str) -> String {
    name.split('_')
        .map(|part| {
            let mut chars = part.chars();
            match chars.next() {
                Some(first) => first.to_ascii_uppercase().to_string() + chars.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// `text` safe inside a C block comment on one line: control, line-separator and
/// bidirectional characters become spaces (`neutralize`), and `*/` (which would end the
/// comment), `/*` (warned by `-Wcomment`) and `??` (a trigraph's start) are broken by a space.
pub fn comment_text(text: &str) -> String {
    let text = crate::emit::neutralize(text);
    let mut out = String::with_capacity(text.len());
    let mut previous = None;
    for c in text.chars() {
        let breaks = matches!(
            (previous, c),
            (Some('*'), '/') | (Some('/'), '*') | (Some('?'), '?')
        );
        if breaks {
            out.push(' ');
        }
        out.push(c);
        previous = Some(c);
    }
    out
}

/// `` `name` (unit), … `` for a header comment.
fn signals(signals: &[Signal]) -> String {
    comment_text(&crate::emit::signal_list(signals))
}

/// The C header `<name>.h` of the module's C API: deterministic (the same IR gives the same
/// bytes), every text of the spec in it passed through [`comment_text`].
pub fn header(api: &CApi) -> String {
    let p = &api.prefix;
    let up = api.upper();
    let real = api.real;
    let nu = api.inputs.len();
    let mut h = String::new();
    let mut line = |s: &str| {
        h.push_str(s);
        h.push('\n');
    };
    line(&format!(
        "/* @generated by synth from {}. Do not edit by hand. */",
        api.spec_path
    ));
    line(&format!(
        "/* The C API of the controllers of spec `{p}` (its Rust module `{p}`, `c_api`)."
    ));
    for l in api.description.lines() {
        line(format!(" * {}", comment_text(l)).trim_end());
    }
    for l in [
        " *",
        " * Link the static library that holds the module (codegen/API.md, \"The C API\"). Every",
        " * controller's state lives in memory the caller owns: declare a `<controller>_t` (a",
        " * global, a static or on the stack), call `<controller>_init` once, then `_step` once per",
        " * period. Nothing allocates; every function accepts NULL pointers (a NULL or a storage",
        " * that `_init` did not write gives the flagged result, or does nothing). A step behaves",
        " * exactly as the Rust `step`: NaN or an infinity in the input gives u = 0 with",
        " * INVALID_INPUT. Status fields and return values are int32_t holding the enum's values",
        " * (an enum's size is the compiler's choice, an int32_t's is not). */",
    ] {
        line(l);
    }
    line(&format!("#ifndef {up}_H"));
    line(&format!("#define {up}_H"));
    line("");
    line("#include <stddef.h>");
    line("#include <stdint.h>");
    line("");
    line("#ifdef __cplusplus");
    line("extern \"C\" {");
    line("#endif");
    line("");
    line("/* Why a step returned what it returned (synth_runtime::Status, synth/MATH.md). */");
    line(&format!("typedef enum {p}_status {{"));
    line(&format!(
        "    {up}_OPTIMAL = 0, /* solved; every slack at most SLACK_TOL (LQR: the gain applied) */"
    ));
    line(&format!(
        "    {up}_SOFT_CONSTRAINTS_ACTIVE = 1, /* solved with a soft output bound exceeded */"
    ));
    line(&format!(
        "    {up}_INFEASIBLE = 2, /* the hard bounds cannot hold: the optimum under the input bounds alone */"
    ));
    line(&format!(
        "    {up}_ITERATION_LIMIT = 3, /* the iteration bound: the optimum under the input bounds alone */"
    ));
    line(&format!(
        "    {up}_INVALID_INPUT = 4 /* NaN or an infinity in the input (or a NULL, or no init): u = 0 */"
    ));
    line(&format!("}} {p}_status_t;"));
    line("");
    line("/* The float type of every controller of this module. */");
    line(&format!("typedef {real} {p}_real_t;"));
    line("");
    line(&format!(
        "#define {up}_NX {} /* states: {} */",
        api.states.len(),
        signals(&api.states)
    ));
    line(&format!(
        "#define {up}_NU {nu} /* inputs: {} */",
        signals(&api.inputs)
    ));
    if let Some(e) = &api.estimator {
        line(&format!(
            "#define {up}_NY {} /* measured outputs: {} */",
            e.measured.len(),
            signals(&e.measured)
        ));
        line(&format!(
            "#define {up}_ESTIMATOR_DELAY {} /* the measurements arrive this many periods late */",
            e.delay
        ));
    }
    line("");
    for c in &api.controllers {
        controller_items(&mut line, api, c);
    }
    if let Some(e) = &api.estimator {
        estimator_items(&mut line, api, e);
        for c in &api.controllers {
            feedback_items(&mut line, api, c);
        }
    }
    layout_items(&mut line, api);
    line("#ifdef __cplusplus");
    line("}");
    line("#endif");
    line("");
    line(&format!("#endif /* {up}_H */"));
    h
}

/// What a controller's `reference` holds, for the header.
fn reference_text(c: &CController) -> String {
    let names = signals(&c.references);
    if c.reference_preview {
        format!(
            "the reference r(k ... k+Np-1) of {names}: output i at step k + j at j*NR + i (0: regulation)"
        )
    } else {
        format!("the reference of {names}, held over the horizon (0: regulation)")
    }
}

/// A controller's macros, structs and functions.
fn controller_items(line: &mut impl FnMut(&str), api: &CApi, c: &CController) {
    let (p, up, real) = (&api.prefix, api.upper(), api.real);
    let (n, cu) = (c.name, c.name.to_ascii_uppercase());
    let pre = format!("{up}_{cu}");
    line(&format!("/* ---- `{n}` ---- */"));
    line("");
    if !c.lqr {
        line(&format!(
            "#define {pre}_NP {} /* prediction horizon */",
            c.np
        ));
        line(&format!(
            "#define {pre}_N_PREVIEW {} /* disturbance preview samples of the input */",
            c.n_preview
        ));
        line(&format!(
            "#define {pre}_N_MOVES {} /* the move sequence: (Nc + 1) moves of NU inputs */",
            c.n_moves
        ));
        line(&format!(
            "#define {pre}_N_SLACK {} /* soft output bounds */",
            c.n_slack
        ));
        let names: Vec<String> = c.weight_names.iter().map(|w| comment_text(w)).collect();
        line(&format!(
            "#define {pre}_N_WEIGHTS {} /* the cost weights: {} */",
            c.weight_names.len(),
            names.join(", ")
        ));
        line(&format!(
            "#define {pre}_MAX_ITERATIONS {} /* the solver's iteration bound per solve */",
            c.max_iterations
        ));
    }
    if c.n_reference > 0 {
        line(&format!(
            "#define {pre}_N_REFERENCE {} /* the reference of the input: {}{} */",
            c.n_reference,
            signals(&c.references),
            if c.reference_preview {
                ", at every prediction step, step by step"
            } else {
                ""
            }
        ));
    }
    line(&format!(
        "#define {pre}_STORAGE_WORDS {} /* 8-byte words of {p}_{n}_t */",
        c.words + 1
    ));
    line("");
    line(&format!(
        "/* The state of one `{n}` controller (opaque: written by {p}_{n}_init). */"
    ));
    line(&format!(
        "typedef struct {p}_{n} {{ uint64_t storage[{pre}_STORAGE_WORDS]; }} {p}_{n}_t;"
    ));
    line("");
    line(&format!("/* What `{n}` reads at a sampling instant. */"));
    line(&format!("typedef struct {p}_{n}_input {{"));
    line(&format!(
        "    {real} x[{up}_NX]; /* the state: {} */",
        signals(&api.states)
    ));
    if c.u_prev {
        line(&format!(
            "    {real} u_prev[{up}_NU]; /* the inputs applied over the last period, u(k-1) */"
        ));
    }
    if c.n_reference > 0 {
        line(&format!(
            "    {real} reference[{pre}_N_REFERENCE]; /* {} */",
            reference_text(c)
        ));
    }
    if c.n_preview > 0 {
        line(&format!(
            "    {real} preview[{pre}_N_PREVIEW]; /* the disturbance w(k ... k+Np-1), sample i of disturbance q at i*ND + q */"
        ));
    }
    line(&format!("}} {p}_{n}_input_t;"));
    line("");
    line(&format!("/* What one step of `{n}` returns. */"));
    line(&format!("typedef struct {p}_{n}_output {{"));
    line(&format!(
        "    {real} u[{up}_NU]; /* the inputs to apply now, within their bounds */"
    ));
    if !c.lqr {
        line(&format!(
            "    {real} moves[{pre}_N_MOVES]; /* the whole move sequence, move by move */"
        ));
        if c.n_slack > 0 {
            line(&format!(
                "    {real} slack[{pre}_N_SLACK]; /* soft-bound violations, relative to their bounds */"
            ));
        }
        line(&format!(
            "    {real} weights[{pre}_N_WEIGHTS]; /* the weights the step used */"
        ));
        line("    uint32_t iterations; /* solver iterations of the step, fallbacks included */");
    }
    line(&format!("    int32_t status; /* a {p}_status_t */"));
    if c.n_reference > 0 {
        line(
            "    int32_t reachable; /* 1: the steady state of the reference is within the input bounds; 0: no bounded input holds it (u is still bounded) */",
        );
    }
    line(&format!("}} {p}_{n}_output_t;"));
    line("");
    line("/* Write a new controller (a cold solver; the LQR holds nothing) into *controller. */");
    line(&format!("void {p}_{n}_init({p}_{n}_t *controller);"));
    line("/* Forget the history (the solver's warm start); nothing without init. */");
    line(&format!("void {p}_{n}_reset({p}_{n}_t *controller);"));
    line("/* One sampling instant: *output from *input; returns output->status. */");
    line(&format!(
        "int32_t {p}_{n}_step({p}_{n}_t *controller, const {p}_{n}_input_t *input, {p}_{n}_output_t *output);"
    ));
    if c.scheduled {
        line(
            "/* The weights the fuzzy layer gives for *input (its own, without a step); returns 0, or -1 for a NULL. */",
        );
        line(&format!(
            "int32_t {p}_{n}_schedule(const {p}_{n}_input_t *input, {real} weights[{pre}_N_WEIGHTS]);"
        ));
        line(
            "/* One sampling instant at the caller's weights (NaN among them, or weights that make the Hessian indefinite: INVALID_INPUT). */",
        );
        line(&format!(
            "int32_t {p}_{n}_step_with_weights({p}_{n}_t *controller, const {p}_{n}_input_t *input, const {real} weights[{pre}_N_WEIGHTS], {p}_{n}_output_t *output);"
        ));
    }
    line("");
}

/// The estimator's macros, structs and functions.
fn estimator_items(line: &mut impl FnMut(&str), api: &CApi, e: &CEstimator) {
    let (p, up, real) = (&api.prefix, api.upper(), api.real);
    line("/* ---- `estimator`: the steady-state Kalman filter of the measured outputs ---- */");
    line("");
    line(&format!(
        "#define {up}_ESTIMATOR_STORAGE_WORDS {} /* 8-byte words of {p}_estimator_t */",
        e.words + 1
    ));
    line("");
    line("/* What the filter did with a measurement (synth_runtime::estimator::Measurement). */");
    line(&format!("typedef enum {p}_measurement {{"));
    line(&format!(
        "    {up}_MEASUREMENT_INVALID_CALL = -1, /* a NULL, or a storage init did not write: nothing done */"
    ));
    line(&format!(
        "    {up}_MEASUREMENT_USED = 0, /* the estimate is corrected by it */"
    ));
    line(&format!(
        "    {up}_MEASUREMENT_REJECTED = 1, /* NaN, an infinity or beyond its sensor's range: the model alone */"
    ));
    line(&format!(
        "    {up}_MEASUREMENT_RESTARTED = 2 /* the estimate overflowed: the filter restarted from zero */"
    ));
    line(&format!("}} {p}_measurement_t;"));
    line("");
    line(&format!(
        "/* The state of one estimator (opaque: written by {p}_estimator_init). */"
    ));
    line(&format!(
        "typedef struct {p}_estimator {{ uint64_t storage[{up}_ESTIMATOR_STORAGE_WORDS]; }} {p}_estimator_t;"
    ));
    line("");
    line("/* One period's estimate. */");
    line(&format!("typedef struct {p}_estimate {{"));
    line(&format!(
        "    {real} x[{up}_NX]; /* the estimate of the state now */"
    ));
    line(&format!(
        "    int32_t measurement; /* a {p}_measurement_t */"
    ));
    line(&format!("}} {p}_estimate_t;"));
    line("");
    line("/* Write a new estimator (x = 0) into *estimator. */");
    line(&format!(
        "void {p}_estimator_init({p}_estimator_t *estimator);"
    ));
    line("/* Start again from x = 0. */");
    line(&format!(
        "void {p}_estimator_reset({p}_estimator_t *estimator);"
    ));
    line("/* Start from the estimate x of the state at the next measurement's time. */");
    line(&format!(
        "void {p}_estimator_start_at({p}_estimator_t *estimator, const {real} x[{up}_NX]);"
    ));
    line(&format!(
        "/* One period: y (measured {} periods ago: {}) and the inputs of the last period in, *estimate out; returns estimate->measurement. */",
        e.delay,
        signals(&e.measured)
    ));
    line(&format!(
        "int32_t {p}_estimator_update({p}_estimator_t *estimator, const {real} y[{up}_NY], const {real} u_prev[{up}_NU], {p}_estimate_t *estimate);"
    ));
    line("");
}

/// An estimator wired to a controller: macros, structs and functions.
fn feedback_items(line: &mut impl FnMut(&str), api: &CApi, c: &CController) {
    let (p, up, real) = (&api.prefix, api.upper(), api.real);
    let (n, cu) = (c.name, c.name.to_ascii_uppercase());
    let pre = format!("{up}_{cu}");
    let Some(words) = c.feedback_words else {
        return;
    };
    line(&format!(
        "/* ---- `{n}` fed by the estimator: measurements in, inputs out ---- */"
    ));
    line("");
    line(&format!(
        "#define {pre}_FEEDBACK_STORAGE_WORDS {} /* 8-byte words of {p}_{n}_feedback_t */",
        words + 1
    ));
    line(&format!(
        "typedef struct {p}_{n}_feedback {{ uint64_t storage[{pre}_FEEDBACK_STORAGE_WORDS]; }} {p}_{n}_feedback_t;"
    ));
    line(&format!("typedef struct {p}_{n}_feedback_input {{"));
    line(&format!(
        "    {real} y[{up}_NY]; /* the measurements that arrive now */"
    ));
    if c.n_reference > 0 {
        line(&format!(
            "    {real} reference[{pre}_N_REFERENCE]; /* as in {p}_{n}_input_t */"
        ));
    }
    if c.n_preview > 0 {
        line(&format!(
            "    {real} preview[{pre}_N_PREVIEW]; /* as in {p}_{n}_input_t */"
        ));
    }
    line(&format!("}} {p}_{n}_feedback_input_t;"));
    line(&format!("typedef struct {p}_{n}_feedback_output {{"));
    line(&format!(
        "    {real} u[{up}_NU]; /* the inputs to apply now */"
    ));
    line(&format!(
        "    {real} x[{up}_NX]; /* the state estimate the controller saw */"
    ));
    line(&format!(
        "    {p}_{n}_output_t controller; /* the controller's answer */"
    ));
    line(&format!("    int32_t status; /* a {p}_status_t */"));
    line(&format!(
        "    int32_t measurement; /* a {p}_measurement_t */"
    ));
    line(&format!("}} {p}_{n}_feedback_output_t;"));
    line(&format!(
        "/* Write a new estimator and `{n}` controller, wired, into *feedback. */"
    ));
    line(&format!(
        "void {p}_{n}_feedback_init({p}_{n}_feedback_t *feedback);"
    ));
    line("/* Forget everything: the estimate, the warm start, the last inputs. */");
    line(&format!(
        "void {p}_{n}_feedback_reset({p}_{n}_feedback_t *feedback);"
    ));
    line("/* One period: the measurements in, the inputs to apply out; returns output->status. */");
    line(&format!(
        "int32_t {p}_{n}_feedback_step({p}_{n}_feedback_t *feedback, const {p}_{n}_feedback_input_t *input, {p}_{n}_feedback_output_t *output);"
    ));
    line("");
}

/// The layout check: the library's sizes and alignments of every struct, and the inline
/// function that compares them with this compiler's.
fn layout_items(line: &mut impl FnMut(&str), api: &CApi) {
    let p = &api.prefix;
    let structs = api.structs();
    line("/* ---- layout check ---- */");
    line("");
    line(&format!(
        "/* The library's size (2i) and alignment (2i + 1) of struct i of {p}_layout_ok, 0 past the last. */"
    ));
    line(&format!("uint32_t {p}_layout(uint32_t i);"));
    line("");
    line(
        "/* 1 when every struct of this header has the library's size (and, in C11 or C++11, alignment): call it once at start-up. */",
    );
    line(&format!("static inline int {p}_layout_ok(void) {{"));
    line("    int ok = 1;");
    line("#if (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L)");
    line(&format!("#define {}_ALIGN_OF(t) _Alignof(t)", api.upper()));
    line("#elif defined(__cplusplus) && __cplusplus >= 201103L");
    line(&format!("#define {}_ALIGN_OF(t) alignof(t)", api.upper()));
    line("#endif");
    for (i, (c_name, _)) in structs.iter().enumerate() {
        line(&format!(
            "    ok &= {p}_layout({}u) == (uint32_t)sizeof({c_name});",
            2 * i
        ));
    }
    line(&format!("#ifdef {}_ALIGN_OF", api.upper()));
    for (i, (c_name, _)) in structs.iter().enumerate() {
        line(&format!(
            "    ok &= {p}_layout({}u) == (uint32_t){}_ALIGN_OF({c_name});",
            2 * i + 1,
            api.upper()
        ));
    }
    line(&format!("#undef {}_ALIGN_OF", api.upper()));
    line("#endif");
    line(&format!(
        "    ok &= {p}_layout({}u) == 0;",
        2 * structs.len()
    ));
    line("    return ok;");
    line("}");
    line("");
}
