//! Will the controller act at all? The weight-unit trap: weights act on the
//! outputs and the input in their own units (`qu = 0.1` on a force in N makes a
//! 1 kN move cost 10⁵), so a design can be valid and still apply a negligible
//! force. For every MPC controller and every scenario, the unconstrained first
//! move at the nominal weights, `u = −input_scale · e₀ᵀ H⁻¹ (FX x + FW W + FR r)`
//! (MATH.md: the gradient bases at the nominal weights, moves block only), is
//! evaluated along the *passive* response of the exact plant (and the scenario's set-points,
//! with references); when its peak is a small fraction of `input_max` the controller will
//! barely act.

use nalgebra::{DMatrix, DVector};
use spec::{Discretization, Spec};

use super::{diagnostic, num};
use crate::discretize::{Continuous, discretize};
use crate::ir::{Diagnostic, LqrIr, MpcIr, Severity};
use crate::linalg::from_ir;
use crate::road;

/// Below this fraction of `input_max`, the peak first move is "barely acting".
pub const NEGLIGIBLE_FRACTION: f64 = 0.01;
/// At most this many controller samples are evaluated per scenario.
const MAX_SAMPLES: usize = 1_000_000;

/// The unconstrained first-move map of one MPC at its nominal weights, one per input `r`:
/// `u_r = kx[r] · x + kw[r] · W`.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstMove {
    /// State gain of each input (`nx` entries each).
    pub kx: Vec<DVector<f64>>,
    /// Preview gain of each input (`np` entries each; zero without preview).
    pub kw: Vec<DVector<f64>>,
    /// Reference gain of each input (its `nr`, or `np·nr` with a reference preview, entries
    /// each; empty without references).
    pub kr: Vec<DVector<f64>>,
}

/// `u₀,r = −input_scale_r · e_rᵀ H_mm⁻¹ (FX_m x + FW_m W)` at the nominal weights,
/// `H_mm`, `FX_m`, `FW_m` the moves block (the slacks do not couple to the moves
/// in the cost). `None` when the block is not positive definite or sizes disagree.
pub fn first_move(mpc: &MpcIr) -> Option<FirstMove> {
    let m = mpc.n_moves;
    let combine = |constant: DMatrix<f64>, bases: &[crate::ir::Matrix]| {
        let mut sum = constant;
        for (basis, w) in bases.iter().zip(&mpc.nominal_weights) {
            let b = from_ir(basis);
            if b.shape() != sum.shape() {
                return None;
            }
            sum += b * *w;
        }
        Some(sum)
    };
    let h = combine(from_ir(&mpc.h_const), &mpc.h_basis)?;
    let fx = combine(DMatrix::zeros(mpc.n_var, mpc.nx), &mpc.fx_basis)?;
    let preview = mpc.fw_basis.first().map_or(mpc.np, |b| b.cols);
    let fw = combine(DMatrix::zeros(mpc.n_var, preview), &mpc.fw_basis)?;
    if h.nrows() < m || h.ncols() < m || fx.nrows() < m || fw.nrows() < m || m == 0 {
        return None;
    }
    let n_ref = mpc
        .reference
        .as_ref()
        .map_or(0, |r| r.fr_basis.first().map_or(0, |b| b.cols));
    let fr = match &mpc.reference {
        Some(r) => combine(DMatrix::zeros(mpc.n_var, n_ref), &r.fr_basis)?,
        None => DMatrix::zeros(mpc.n_var, 0),
    };
    let chol = h.view((0, 0), (m, m)).into_owned().cholesky()?;
    let gx = chol.solve(&fx.rows(0, m).into_owned());
    let gw = chol.solve(&fw.rows(0, m).into_owned());
    let gr = chol.solve(&fr.rows(0, m).into_owned());
    if mpc.input_scale.len() > m {
        return None;
    }
    let scaled = |g: &DMatrix<f64>| {
        mpc.input_scale
            .iter()
            .enumerate()
            .map(|(r, &scale)| g.row(r).transpose() * -scale)
            .collect()
    };
    Some(FirstMove {
        kx: scaled(&gx),
        kw: scaled(&gw),
        kr: if mpc.reference.is_some() {
            scaled(&gr)
        } else {
            Vec::new()
        },
    })
}

/// Warns, per MPC controller and scenario, when the unconstrained first move
/// along the passive response peaks below [`NEGLIGIBLE_FRACTION`] of
/// `input_max`; the LQR's force on the same response is quoted for scale.
pub fn controller_action(spec: &Spec, mpc: &[MpcIr], lqr: Option<&LqrIr>) -> Vec<Diagnostic> {
    let Ok(cont) = Continuous::from_plant(&spec.plant) else {
        return Vec::new();
    };
    let Ok(exact) = discretize(&cont, spec.sampling.t, Discretization::Zoh) else {
        return Vec::new();
    };
    let lqr_gain = lqr.map(|l| LqrLaw {
        k: from_ir(&l.k),
        reference: l
            .reference
            .as_ref()
            .map(|r| from_ir(&r.u) + from_ir(&l.k) * from_ir(&r.x)),
    });
    let several = spec.plant.m() > 1;
    let mut out = Vec::new();
    for controller in mpc {
        let Some(first) = first_move(controller) else {
            continue;
        };
        for scenario in &spec.simulation.scenarios {
            for (r, channel) in spec.plant.inputs.iter().enumerate() {
                let unit = &channel.unit;
                let peaks = passive_peaks(spec, &exact, scenario, &first, r, lqr_gain.as_ref());
                let Some(&bound) = controller.input_max.get(r) else {
                    continue;
                };
                if !(peaks.mpc.is_finite() && peaks.mpc < NEGLIGIBLE_FRACTION * bound) {
                    continue;
                }
                let which = if several {
                    format!(" of input `{}`", channel.name)
                } else {
                    String::new()
                };
                let lqr_text = peaks.lqr.map_or(String::new(), |u| {
                    format!(" (the LQR's: {} {unit})", short(u))
                });
                let mut d = diagnostic(
                Severity::Warning,
                "barely-acting",
                format!(
                    "{}: on scenario {} its unconstrained first move{which} along the passive response peaks at {} {unit} = {} % of input_max {}{lqr_text}: the controller will barely act",
                    controller.kind.module_name(),
                    scenario.name,
                    short(peaks.mpc),
                    short(100.0 * peaks.mpc / bound),
                    num(bound),
                ),
                Some(
                    "weights act on the outputs and the input in their own units (qu on a force in N: a 1 kN move costs qu·10⁶); \
                     normalize with `output_scale` / `input_scale` or raise q relative to qu (spec/README.md, \"Weights and their units\")"
                        .into(),
                ),
            );
                d.key = Some("mpc.cost.qu".into());
                out.push(d);
            }
        }
    }
    out
}

/// Three significant digits, scientific below 0.01.
fn short(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:.2e}")
    } else {
        format!("{}", (v * 1000.0).round() / 1000.0)
    }
}

/// The LQR's law `u = −K x + G r`, `G = U + K X` with references (`None`: regulation).
struct LqrLaw {
    k: DMatrix<f64>,
    reference: Option<DMatrix<f64>>,
}

impl LqrLaw {
    /// `|u_r|` at the state `x` and the reference `r` (its first entries).
    fn input(&self, x: &DVector<f64>, r: &DVector<f64>, input: usize) -> f64 {
        let mut u = -(&self.k * x)[input];
        if let Some(g) = &self.reference
            && r.len() >= g.ncols()
        {
            u += (0..g.ncols()).map(|k| g[(input, k)] * r[k]).sum::<f64>();
        }
        u.abs()
    }
}

/// The reference of the scenario's set-points at controller step `k` as the map `kr` reads
/// it: `len` numbers, the `nr` references at `t_{k+j}` for each sample `j` (0 where the
/// scenario gives none).
fn reference_at(spec: &Spec, scenario: &spec::Scenario, k: usize, len: usize) -> DVector<f64> {
    let nr = spec.mpc.cost.reference.len().max(1);
    let t = spec.sampling.t;
    DVector::from_fn(len, |i, _| {
        let (j, output) = (i / nr, i % nr);
        scenario
            .options
            .setpoints
            .get(output)
            .map_or(0.0, |s| s.at((k + j) as f64 * t))
    })
}

/// Peak |u| of the first-move map (and of the LQR) along the passive response.
struct Peaks {
    mpc: f64,
    lqr: Option<f64>,
}

/// The passive response of the exact plant sampled at T from the scenario's
/// `x0`, driven by its disturbance (the road velocity or `w`, held over each
/// sample, into the first disturbance), and the peak of input `r` each map would ask for
/// along it.
fn passive_peaks(
    spec: &Spec,
    exact: &crate::discretize::Discrete,
    scenario: &spec::Scenario,
    first: &FirstMove,
    r: usize,
    lqr: Option<&LqrLaw>,
) -> Peaks {
    let t = spec.sampling.t;
    let n = exact.a.nrows();
    let samples = (scenario.duration / t).ceil();
    let samples = if samples.is_finite() && samples > 0.0 {
        (samples as usize).min(MAX_SAMPLES)
    } else {
        0
    };
    let (Some(kx), Some(kw)) = (first.kx.get(r), first.kw.get(r)) else {
        return Peaks {
            mpc: f64::NAN,
            lqr: None,
        };
    };
    let np = kw.len();
    let drive = road::drive(&spec.plant, &scenario.road, t, samples + np);
    if let Ok(
        drive @ road::Drive {
            form: road::Form::Level,
            ..
        },
    ) = &drive
    {
        return level_peaks(spec, exact, scenario, samples, drive, first, r, lqr);
    }
    // the road's mean velocity over each sample, as verify's simulator drives the plant
    let w = match drive {
        Ok(drive) => road::mean_velocities(&drive.profiles[0], t),
        Err(_) => vec![0.0; samples + np],
    };
    let mut x = match scenario.options.x0.as_slice() {
        x0 if x0.len() == n => DVector::from_column_slice(x0),
        _ => DVector::zeros(n),
    };
    let lqr = lqr.filter(|law| law.k.ncols() == n && law.k.nrows() > r);
    let kr = first.kr.get(r);
    let f = exact.f.column(0);
    let (mut peak_mpc, mut peak_lqr) = (0.0f64, 0.0f64);
    for k in 0..samples {
        let preview = DVector::from_column_slice(&w[k..k + np]);
        let reference = reference_at(spec, scenario, k, kr.map_or(0, |kr| kr.len()));
        let u = kx.dot(&x) + kw.dot(&preview) + kr.map_or(0.0, |kr| kr.dot(&reference));
        peak_mpc = peak_mpc.max(u.abs());
        if let Some(law) = lqr {
            let now = reference_at(spec, scenario, k, spec.mpc.cost.reference.len());
            peak_lqr = peak_lqr.max(law.input(&x, &now, r));
        }
        x = &exact.a * &x + f * w[k];
    }
    Peaks {
        mpc: peak_mpc,
        lqr: lqr.map(|_| peak_lqr),
    }
}

/// [`passive_peaks`] of a car driven by its road heights: the preview `W` the road at the
/// next `Np` sampling instants under every wheel (column `j·d + r`), the plant held at the
/// mean height of each sample.
#[allow(clippy::too_many_arguments)]
fn level_peaks(
    spec: &Spec,
    exact: &crate::discretize::Discrete,
    scenario: &spec::Scenario,
    samples: usize,
    drive: &road::Drive,
    first: &FirstMove,
    r: usize,
    lqr: Option<&LqrLaw>,
) -> Peaks {
    let (Some(kx), Some(kw)) = (first.kx.get(r), first.kw.get(r)) else {
        return Peaks {
            mpc: f64::NAN,
            lqr: None,
        };
    };
    let kr = first.kr.get(r);
    let n = exact.a.nrows();
    let d = drive.profiles.len();
    let mut x = match scenario.options.x0.as_slice() {
        x0 if x0.len() == n => DVector::from_column_slice(x0),
        _ => DVector::zeros(n),
    };
    let lqr = lqr.filter(|law| law.k.ncols() == n && law.k.nrows() > r);
    let (mut peak_mpc, mut peak_lqr) = (0.0f64, 0.0f64);
    for k in 0..samples {
        let preview = DVector::from_fn(kw.len(), |i, _| drive.at(i % d, k + i / d));
        let reference = reference_at(spec, scenario, k, kr.map_or(0, |kr| kr.len()));
        let u = kx.dot(&x) + kw.dot(&preview) + kr.map_or(0.0, |kr| kr.dot(&reference));
        peak_mpc = peak_mpc.max(u.abs());
        if let Some(law) = lqr {
            let now = reference_at(spec, scenario, k, spec.mpc.cost.reference.len());
            peak_lqr = peak_lqr.max(law.input(&x, &now, r));
        }
        let w = DVector::from_fn(d, |q, _| 0.5 * (drive.at(q, k) + drive.at(q, k + 1)));
        x = &exact.a * &x + &exact.f * w;
    }
    Peaks {
        mpc: peak_mpc,
        lqr: lqr.map(|_| peak_lqr),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One state `ẋ = −x + u + w`, Np = 1, Nc = 0, cost on y(k+1) = x(k+1):
    /// `u* = −q b a x / (q b² + qu + qdu)` with `a = e^{−T}`, `b = 1 − e^{−T}`.
    fn plant(qu: f64) -> Spec {
        let text = format!(
            r#"
name = "first_order"
[plant]
kind = "state_space"
states = ["x"]
outputs = ["x"]
a = [[-1.0]]
b = [1.0]
f = [1.0]
c = [[1.0]]
[sampling]
period = 0.1
discretization = "zoh"
[mpc]
prediction_horizon = 1
control_horizon = 0
[mpc.cost]
outputs = ["x"]
q = [2.0]
qu = {qu}
qdu = 0.5
[mpc.constraints]
input_max = 10.0
[controllers]
[controllers.mpc]
[simulation]
plant_step = 0.01
[[simulation.scenario]]
name = "push"
disturbance = "step"
amplitude = 1.0
duration = 2.0
"#
        );
        spec::parse_str(&text, "first_order.toml", None).unwrap_or_else(|d| panic!("{d}"))
    }

    #[test]
    fn first_move_matches_the_closed_form() {
        let spec = plant(0.25);
        let ir = crate::synthesize(&spec, "first_order.toml").unwrap();
        let first = first_move(&ir.mpc[0]).unwrap();
        let (a, b) = ((-0.1f64).exp(), 1.0 - (-0.1f64).exp());
        let expected = -2.0 * b * a / (2.0 * b * b + 0.25 + 0.5);
        assert!(
            (first.kx[0][0] - expected).abs() < 1e-12 * expected.abs(),
            "{} vs {expected}",
            first.kx[0][0]
        );
        assert_eq!(first.kw[0].len(), 1);
        assert_eq!(first.kw[0][0], 0.0, "no preview");
    }

    /// The passive response of the load step drives x to 1: the first move peaks
    /// near |kx|, a few % of input_max here (no warning); a 10⁶ times heavier qu
    /// makes it negligible (a warning naming the controller and the scenario).
    #[test]
    fn a_heavy_input_weight_is_reported() {
        let spec = plant(0.25);
        let ir = crate::synthesize(&spec, "first_order.toml").unwrap();
        assert!(
            !ir.diagnostics.iter().any(|d| d.code == "barely-acting"),
            "{:?}",
            ir.diagnostics
        );
        let spec = plant(2.5e5);
        let ir = crate::synthesize(&spec, "first_order.toml").unwrap();
        let warned: Vec<_> = ir
            .diagnostics
            .iter()
            .filter(|d| d.code == "barely-acting")
            .collect();
        assert_eq!(warned.len(), 1, "{:?}", ir.diagnostics);
        assert!(
            warned[0].message.starts_with("mpc: on scenario push"),
            "{}",
            warned[0].message
        );
        assert_eq!(warned[0].severity, Severity::Warning);
    }
}
