//! One MPC controller's QP data (§5, eq. 18–26) assembled into [`ir::MpcIr`].

pub mod constraints;
pub mod cost;

use crate::discretize::Discrete;
use crate::error::SynthError;
use crate::fractional::{move_weights, output_weights};
use crate::ir;
use crate::linalg::to_ir;
use crate::predict::{Horizon, constraint_steps, cost_steps, predict_inputs};
use constraints::{ConstraintSet, fallback_rows, normalized_rows, slack_indices};
use cost::{CostBases, CostSetup, cost_bases};
use spec::{FractionalScheme, MpcController, MpcSetup, OutputIndexing, Softness};

/// A built controller: its IR plus the pieces the diagnostics inspect.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcDesign {
    /// The IR handed to the emitter.
    pub ir: ir::MpcIr,
    /// The cost bases (nalgebra form).
    pub cost: CostBases,
    /// Output step weights γ1, in cost-step order.
    pub gamma1: Vec<f64>,
    /// Move step weights γ2, i = 0…Nc.
    pub gamma2: Vec<f64>,
}

/// Builds controller `kind` on the discrete model with inputs named `inputs`; `fuzzy` is the
/// scheduler of a `tsfo_mpc` (ignored for the fixed-weight `mpc`).
pub fn build_mpc(
    kind: ir::ControllerKind,
    setup: &MpcSetup,
    model: &Discrete,
    inputs: &[String],
    ctrl: &MpcController,
    fuzzy: Option<ir::FuzzyIr>,
) -> Result<MpcDesign, SynthError> {
    build_mpc_tracking(kind, setup, model, inputs, &[], ctrl, fuzzy)
}

/// [`build_mpc`] with the names of the referenced outputs (`signals`, in the order of
/// `setup.cost.reference`; ignored without references).
pub fn build_mpc_tracking(
    kind: ir::ControllerKind,
    setup: &MpcSetup,
    model: &Discrete,
    inputs: &[String],
    signals: &[ir::Signal],
    ctrl: &MpcController,
    fuzzy: Option<ir::FuzzyIr>,
) -> Result<MpcDesign, SynthError> {
    check_setup(setup, ctrl, model.p(), model.m(), model.t)?;
    let h = Horizon {
        np: setup.np,
        nc: setup.nc,
        preview: setup.road_preview,
    };
    let t = model.t;
    let gamma1 = output_weights(t, ctrl.alpha1, h.np, setup.output_indexing, ctrl.scheme);
    let gamma2 = move_weights(t, ctrl.alpha2, h.nc, ctrl.scheme);
    let linear = model.model();
    let cost_pred = predict_inputs(&linear, h, &cost_steps(setup.output_indexing, h.np));
    let con_pred = predict_inputs(&linear, h, &constraint_steps(h.np));
    let outputs = &setup.constraints.outputs;
    let slack_penalties = outputs
        .iter()
        .filter_map(|c| match c.softness {
            Softness::Hard => None,
            Softness::Soft { linear, quadratic } => Some((linear, quadratic)),
        })
        .collect();
    let referenced: Vec<usize> = setup
        .cost
        .reference
        .iter()
        .map(|&k| setup.cost.outputs[k])
        .collect();
    let steady = if referenced.is_empty() {
        None
    } else {
        Some(crate::target::steady_state(
            model,
            &referenced,
            &setup.cost.input_scale,
        )?)
    };
    let n_cost = setup.cost.outputs.len();
    let (target_y, target_u) = match &steady {
        Some(ss) => (
            nalgebra::DMatrix::from_fn(n_cost, referenced.len(), |c, k| {
                ss.y[(setup.cost.outputs[c], k)]
            }),
            ss.u.clone(),
        ),
        None => (
            nalgebra::DMatrix::zeros(n_cost, 0),
            nalgebra::DMatrix::zeros(model.m(), 0),
        ),
    };
    let cost_setup = CostSetup {
        outputs: setup.cost.outputs.clone(),
        output_scale: setup.cost.output_scale.clone(),
        input_scale: setup.cost.input_scale.clone(),
        gamma1: gamma1.clone(),
        gamma2: gamma2.clone(),
        slack_penalties,
        target_y,
        target_u,
        reference_samples: if setup.cost.reference_preview && steady.is_some() {
            h.np
        } else {
            0
        },
    };
    let cost = cost_bases(&cost_pred, &cost_setup);
    let rate_max = rate_per_step(setup, t);
    let cons = constraints::constraints(
        &con_pred,
        &model.c,
        &model.e,
        &setup.constraints.input_max,
        &setup.cost.input_scale,
        rate_max.as_deref(),
        outputs,
    );
    let names = weight_names(setup.cost.q.len(), inputs);
    let n_slack = slack_indices(outputs).iter().flatten().count();
    let nominal_weights = setup.cost.weight_vector();
    let weighting = match kind {
        ir::ControllerKind::Mpc => ir::Weighting::Fixed(Box::new(fixed_cost(
            &cost,
            &nominal_weights,
            model.n(),
            model.m(),
            h.np * model.n_disturbances(),
            steady.is_some(),
        ))),
        ir::ControllerKind::TsfoMpc => ir::Weighting::Scheduled { fuzzy },
    };
    let fuzzy = match &weighting {
        ir::Weighting::Scheduled { fuzzy } => fuzzy.as_ref(),
        ir::Weighting::Fixed(_) => None,
    };
    let ir = ir::MpcIr {
        kind,
        summary: summary_line(setup, ctrl, fuzzy, &names),
        nx: model.n(),
        np: h.np,
        n_inputs: model.m(),
        n_moves: h.n_moves() * model.m(),
        n_slack,
        n_var: h.n_moves() * model.m() + n_slack,
        n_con: cons.rows.len(),
        preview: h.preview,
        input_scale: setup.cost.input_scale.clone(),
        input_max: setup.constraints.input_max.clone(),
        rate_max,
        max_iterations: setup.max_iterations,
        nominal_weights,
        h_const: to_ir(
            "H_CONST",
            "Weight-independent Hessian: 2ρ2 on the slack diagonal (§5).",
            &cost.h_const,
        ),
        h_basis: basis(&names, "H_BASIS", "Hessian basis H_k of", &cost.h),
        f_const: to_ir(
            "F_CONST",
            "Weight-independent gradient: ρ1 on the slacks (§5).",
            &cost.f_const,
        ),
        fx_basis: basis(
            &names,
            "FX_BASIS",
            "State-to-gradient map Fx_k of",
            &cost.fx,
        ),
        fu_basis: basis(
            &names,
            "FU_BASIS",
            "Previous-input-to-gradient map Fu_k of",
            &cost.fu,
        ),
        fw_basis: basis(
            &names,
            "FW_BASIS",
            "Preview-to-gradient map Fw_k of",
            &cost.fw,
        ),
        constraints: constraint_ir(&cons),
        reference: steady.map(|ss| ir::ReferenceIr {
            outputs: setup.cost.reference.clone(),
            signals: signals.to_vec(),
            preview: cost_setup.reference_samples > 0,
            x: to_ir(
                "TARGET_X",
                "x_ss = X r: the steady state of the reference",
                &ss.x,
            ),
            u: to_ir("TARGET_U", "u_ss = U r: the inputs that hold it", &ss.u),
            fr_basis: basis(
                &names,
                "FR_BASIS",
                "Reference-to-gradient map Fr_k of",
                &cost.fr,
            ),
        }),
        weighting,
        weight_names: names,
    };
    Ok(MpcDesign {
        ir,
        cost,
        gamma1,
        gamma2,
    })
}

/// The rate bound per controller step of each input, `Δ_r = input_rate_max_r · T` (`None`
/// without `input_rate_max`).
pub fn rate_per_step(setup: &MpcSetup, t: f64) -> Option<Vec<f64>> {
    let rates = setup.constraints.input_rate_max.as_ref()?;
    Some(rates.iter().map(|r| r * t).collect())
}

/// Weight names in basis order: `q1 … qN`, then `qu`, `qdu` of each of `inputs`
/// ([`spec::Weight::name`]).
pub fn weight_names(n_outputs: usize, inputs: &[String]) -> Vec<String> {
    spec::Weight::all(n_outputs, inputs.len())
        .into_iter()
        .map(|w| w.name(inputs))
        .collect()
}

fn basis(
    names: &[String],
    prefix: &str,
    what: &str,
    ms: &[nalgebra::DMatrix<f64>],
) -> Vec<ir::Matrix> {
    names
        .iter()
        .zip(ms)
        .map(|(w, m)| {
            let doc = format!("{what} weight `{w}` (eq. 16–18, MATH.md \"The QP\").");
            to_ir(&format!("{prefix}_{}", w.to_uppercase()), &doc, m)
        })
        .collect()
}

/// The cost at the nominal weights `q`: `H = H_const + Σ q_k H_k`, `Fx = Σ q_k Fx_k`, … in
/// weight order (eq. 18–26), with the `L D Lᵀ` factor of the constant `H` (none when `H` is
/// not positive definite: `synthesize` then refuses the design).
fn fixed_cost(
    cost: &CostBases,
    q: &[f64],
    nx: usize,
    m: usize,
    nw: usize,
    reference: bool,
) -> ir::FixedCost {
    let combine = |start: nalgebra::DMatrix<f64>, bases: &[nalgebra::DMatrix<f64>]| {
        let mut sum = start;
        for (basis, &qk) in bases.iter().zip(q) {
            for i in 0..sum.nrows() {
                for j in 0..sum.ncols() {
                    sum[(i, j)] += qk * basis[(i, j)];
                }
            }
        }
        sum
    };
    let nv = cost.h_const.nrows();
    let zeros = |cols: usize| nalgebra::DMatrix::zeros(nv, cols);
    let h = combine(cost.h_const.clone(), &cost.h);
    let h_factor = crate::linalg::ldl(&h).map(|(l, d_inv)| ir::Ldl {
        l: to_ir(
            "H_L",
            "Unit lower triangle L of H = L D Lᵀ, factored at generation time.",
            &l,
        ),
        d_inv: to_ir("H_D_INV", "D⁻¹ of H = L D Lᵀ, entry by entry.", &d_inv),
    });
    ir::FixedCost {
        h: to_ir(
            "H",
            "Hessian H = H_CONST + Σ q_k H_k at the nominal weights (eq. 18–26).",
            &h,
        ),
        h_factor,
        fx: to_ir(
            "FX",
            "State-to-gradient map Σ q_k Fx_k at the nominal weights.",
            &combine(zeros(nx), &cost.fx),
        ),
        fu: to_ir(
            "FU",
            "Previous-input-to-gradient map Σ q_k Fu_k at the nominal weights.",
            &combine(zeros(m), &cost.fu),
        ),
        fw: to_ir(
            "FW",
            "Preview-to-gradient map Σ q_k Fw_k at the nominal weights.",
            &combine(zeros(nw), &cost.fw),
        ),
        fr: reference.then(|| {
            let n_ref = cost.fr.first().map_or(0, |f| f.ncols());
            to_ir(
                "FR",
                "Reference-to-gradient map Σ q_k Fr_k at the nominal weights.",
                &combine(zeros(n_ref), &cost.fr),
            )
        }),
    }
}

fn constraint_ir(c: &ConstraintSet) -> ir::ConstraintMap {
    let all: Vec<usize> = (0..c.rows.len()).collect();
    let (a_hat, row_scale) = normalized_rows(&c.a, &all);
    let fallback = fallback_rows(&c.rows);
    let (fallback_a_hat, fallback_row_scale) = normalized_rows(&c.a, &fallback);
    ir::ConstraintMap {
        a: to_ir(
            "CON_A",
            "Constraint matrix A, rows normalized by their bounds (eq. 19–21).",
            &c.a,
        ),
        a_hat: to_ir(
            "A_HAT",
            "A with every row divided by its largest absolute entry (what the solver works on).",
            &a_hat,
        ),
        row_scale: to_ir(
            "ROW_SCALE",
            "Reciprocal of the largest absolute entry of every row of A: A_HAT = diag(ROW_SCALE) A.",
            &row_scale,
        ),
        fallback_rows: fallback,
        fallback_a_hat: to_ir(
            "FALLBACK_A_HAT",
            "A_HAT at the rows FALLBACK_ROWS.",
            &fallback_a_hat,
        ),
        fallback_row_scale: to_ir(
            "FALLBACK_ROW_SCALE",
            "ROW_SCALE at the rows FALLBACK_ROWS.",
            &fallback_row_scale,
        ),
        b_const: to_ir(
            "CON_B_CONST",
            "Constant part of the right-hand side b (eq. 19–21).",
            &c.b_const,
        ),
        bx: to_ir(
            "CON_BX",
            "State-to-right-hand-side map bx: free response moved to b (eq. 19–21).",
            &c.bx,
        ),
        bw: to_ir(
            "CON_BW",
            "Preview-to-right-hand-side map bw (the F̂·W term, eq. 10, 19–21).",
            &c.bw,
        ),
        bu: to_ir(
            "CON_BU",
            "Previous-input-to-right-hand-side map bu: ±1/Δ at the first move's rate rows (MATH.md \"Rate bounds\").",
            &c.bu,
        ),
        bounded_outputs: to_ir(
            "BOUND_C",
            "Bounded outputs (g/M)·C_l, one row per output constraint: the free response ξ_j = Ã ξ_{j−1} + F̃ w_{j−1}, ξ_0 = x, enters b as ∓BOUND_C·ξ_j (eq. 6–10, 19–21).",
            &c.free.bounded,
        ),
        bounded_feedthrough: to_ir(
            "BOUND_E",
            "The bounded outputs' disturbance feedthrough (g/M)·E_l, one row per output constraint: with preview, the bound at step j < Np also moves by ∓BOUND_E·w_j.",
            &c.free.feedthrough,
        ),
        bound_first_rows: c.free.first_rows.clone(),
        rows: c.rows.clone(),
    }
}

fn summary_line(
    setup: &MpcSetup,
    ctrl: &MpcController,
    fuzzy: Option<&ir::FuzzyIr>,
    names: &[String],
) -> String {
    let scheme = match ctrl.scheme {
        FractionalScheme::Window => "window (X_i = ω_i)",
        FractionalScheme::Paper => "paper eq. 14 (X_i = ω_i − ω_{i−S+1})",
    };
    let indexing = match setup.output_indexing {
        OutputIndexing::Next => "y(k+1…k+Np)",
        OutputIndexing::Current => "y(k…k+Np−1)",
    };
    let scheduling = match fuzzy {
        Some(f) => {
            let w: Vec<&str> = f.tables.iter().map(|t| names[t.weight].as_str()).collect();
            format!("T–S fuzzy scheduling of {}", w.join(", "))
        }
        None => "fixed weights".to_string(),
    };
    format!(
        "α1 = {}, α2 = {}, scheme {scheme}, cost on {indexing}, Np = {}, Nc = {}, {}, {scheduling}",
        ctrl.alpha1,
        ctrl.alpha2,
        setup.np,
        setup.nc,
        match setup.preview {
            spec::PreviewSource::None => "no road preview",
            spec::PreviewSource::LookAhead => "road preview",
            spec::PreviewSource::Wheelbase => "wheelbase preview",
        },
    )
}

/// Sizes and values the QP construction relies on (the spec validator
/// checks these too; here they turn into errors instead of panics).
fn check_setup(
    setup: &MpcSetup,
    ctrl: &MpcController,
    p: usize,
    m: usize,
    t: f64,
) -> Result<(), SynthError> {
    let dim = |what: &str, expected: String, found: String| {
        Err(SynthError::Dimension {
            what: what.into(),
            expected,
            found,
        })
    };
    if setup.np == 0 || setup.nc >= setup.np {
        return dim(
            "horizons",
            "Np ≥ 1 and Nc < Np".into(),
            format!("Np = {}, Nc = {}", setup.np, setup.nc),
        );
    }
    let cost = &setup.cost;
    let k = cost.outputs.len();
    if cost.q.len() != k || cost.output_scale.len() != k {
        return dim(
            "cost weights/scales",
            format!("{k} entries"),
            format!("{} / {}", cost.q.len(), cost.output_scale.len()),
        );
    }
    let per_input = [
        ("qu", cost.qu.len()),
        ("qdu", cost.qdu.len()),
        ("input_scale", cost.input_scale.len()),
        ("input_max", setup.constraints.input_max.len()),
    ];
    if let Some((what, len)) = per_input.into_iter().find(|&(_, len)| len != m) {
        return dim(
            what,
            format!("{m} entries (one per input)"),
            len.to_string(),
        );
    }
    if let Some(&o) = cost.outputs.iter().find(|&&o| o >= p) {
        return dim("cost output index", format!("< {p}"), o.to_string());
    }
    if let Some(c) = setup.constraints.outputs.iter().find(|c| c.output >= p) {
        return dim(
            "constraint output index",
            format!("< {p}"),
            c.output.to_string(),
        );
    }
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SynthError::NotFinite {
                what: format!("{what} = {v} (must be > 0)"),
            })
        }
    };
    for (&scale, &max) in cost.input_scale.iter().zip(&setup.constraints.input_max) {
        positive("input_scale", scale)?;
        positive("input_max", max)?;
    }
    if let Some(rates) = &setup.constraints.input_rate_max {
        if rates.len() != m {
            return dim(
                "input_rate_max",
                format!("{m} entries (one per input)"),
                rates.len().to_string(),
            );
        }
        for (r, (&rate, &scale)) in rates.iter().zip(&cost.input_scale).enumerate() {
            positive("input_rate_max", rate)?;
            // the rows hold σ/Δ and 1/Δ, Δ = rate·T: both must be finite and Δ positive
            let delta = rate * t;
            let row = scale / delta;
            if !(delta > 0.0 && row.is_finite() && (1.0 / delta).is_finite()) {
                return Err(SynthError::NotFinite {
                    what: format!(
                        "input_rate_max[{r}] = {rate} gives the bound per step Δ = {delta:e} \
                         (input_rate_max · T), whose rate row σ/Δ = {row:e} is not a finite \
                         number"
                    ),
                });
            }
        }
    }
    for &s in &cost.output_scale {
        positive("output_scale", s)?;
    }
    for c in &setup.constraints.outputs {
        positive(&format!("constraint {} max", c.name), c.max)?;
        if !c.gain.is_finite() {
            return Err(SynthError::NotFinite {
                what: format!("constraint {} gain", c.name),
            });
        }
        if let Softness::Soft { linear, quadratic } = c.softness
            && !(linear.is_finite() && quadratic.is_finite())
        {
            return Err(SynthError::NotFinite {
                what: format!("constraint {} soft penalties", c.name),
            });
        }
    }
    for (what, v) in [("alpha1", ctrl.alpha1), ("alpha2", ctrl.alpha2)] {
        positive(what, v)?;
    }
    let finite = cost.weight_vector().into_iter().all(f64::is_finite);
    if !finite {
        return Err(SynthError::NotFinite {
            what: "cost weights".into(),
        });
    }
    Ok(())
}
