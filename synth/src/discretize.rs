//! Continuous plant and its discretization (§2, eq. 4–5).

use crate::error::SynthError;
use crate::ir;
use crate::linalg::{column, ensure_finite, from_rows, to_ir};
use nalgebra::{DMatrix, DVector};
use spec::{Discretization, Plant};

/// `ẋ = A x + B u + F w`, `y = C x + D u` (§1, eq. 1–3).
#[derive(Debug, Clone, PartialEq)]
pub struct Continuous {
    /// A (n × n).
    pub a: DMatrix<f64>,
    /// B (n).
    pub b: DVector<f64>,
    /// F (n).
    pub f: DVector<f64>,
    /// C (p × n).
    pub c: DMatrix<f64>,
    /// D (p).
    pub d: DVector<f64>,
}

/// `x⁺ = Ã x + B̃ u + F̃ w`, `y = C x + D u` at sample time `t` (eq. 4–5).
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// Sample time T, s.
    pub t: f64,
    /// How it was obtained.
    pub method: Discretization,
    /// Ã (n × n).
    pub a: DMatrix<f64>,
    /// B̃ (n).
    pub b: DVector<f64>,
    /// F̃ (n).
    pub f: DVector<f64>,
    /// C (p × n), unchanged by discretization.
    pub c: DMatrix<f64>,
    /// D (p), unchanged by discretization.
    pub d: DVector<f64>,
}

impl Continuous {
    /// The plant's matrices, every size checked.
    pub fn from_plant(plant: &Plant) -> Result<Self, SynthError> {
        let n = plant.n();
        let p = plant.outputs.len();
        if plant.a.len() != n {
            return Err(SynthError::Dimension {
                what: "plant A".into(),
                expected: format!("{n} rows"),
                found: format!("{}", plant.a.len()),
            });
        }
        if plant.c.len() != p {
            return Err(SynthError::Dimension {
                what: "plant C".into(),
                expected: format!("{p} rows"),
                found: format!("{}", plant.c.len()),
            });
        }
        Ok(Self {
            a: from_rows("plant A", &plant.a, n)?,
            b: column("plant B", &plant.b, n)?,
            f: column("plant F", &plant.f, n)?,
            c: from_rows("plant C", &plant.c, n)?,
            d: column("plant D", &plant.d, p)?,
        })
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }
}

/// Discretizes with the spec's method.
pub fn discretize(
    plant: &Continuous,
    t: f64,
    method: Discretization,
) -> Result<Discrete, SynthError> {
    if !(t.is_finite() && t > 0.0) {
        return Err(SynthError::NotFinite {
            what: format!("sample time {t}"),
        });
    }
    ensure_finite("A·T", &(&plant.a * t))?;
    ensure_finite("B·T", &(&plant.b * t))?;
    ensure_finite("F·T", &(&plant.f * t))?;
    let d = match method {
        Discretization::Euler => euler(plant, t),
        Discretization::Zoh => zoh(plant, t),
    };
    ensure_finite("discrete model Ã", &d.a)?;
    ensure_finite("discrete model B̃", &d.b)?;
    ensure_finite("discrete model F̃", &d.f)?;
    Ok(d)
}

/// Forward Euler (eq. 4–5): `Ã = I + T A`, `B̃ = T B`, `F̃ = T F`.
pub fn euler(plant: &Continuous, t: f64) -> Discrete {
    let n = plant.n();
    Discrete {
        t,
        method: Discretization::Euler,
        a: DMatrix::identity(n, n) + &plant.a * t,
        b: &plant.b * t,
        f: &plant.f * t,
        c: plant.c.clone(),
        d: plant.d.clone(),
    }
}

/// Exact zero-order hold: `exp([[A, B, F], [0, 0, 0]]·T) = [[Ã, B̃, F̃], [0, I, 0]]`.
pub fn zoh(plant: &Continuous, t: f64) -> Discrete {
    let n = plant.n();
    let mut m = DMatrix::zeros(n + 2, n + 2);
    m.view_mut((0, 0), (n, n)).copy_from(&plant.a);
    m.view_mut((0, n), (n, 1)).copy_from(&plant.b);
    m.view_mut((0, n + 1), (n, 1)).copy_from(&plant.f);
    let e = (m * t).exp(); // finite input (checked by the caller)
    Discrete {
        t,
        method: Discretization::Zoh,
        a: e.view((0, 0), (n, n)).into_owned(),
        b: e.view((0, n), (n, 1)).column(0).into_owned(),
        f: e.view((0, n + 1), (n, 1)).column(0).into_owned(),
        c: plant.c.clone(),
        d: plant.d.clone(),
    }
}

impl Discrete {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Number of outputs.
    pub fn p(&self) -> usize {
        self.c.nrows()
    }

    /// The IR form, with the plant's state and output names.
    pub fn to_ir(&self, plant: &Plant) -> ir::DiscreteModel {
        let how = match self.method {
            Discretization::Euler => "forward Euler (eq. 4–5)",
            Discretization::Zoh => "exact zero-order hold",
        };
        let signals = crate::signals::plant_signals(plant);
        ir::DiscreteModel {
            t: self.t,
            discretization: match self.method {
                Discretization::Euler => ir::Discretization::Euler,
                Discretization::Zoh => ir::Discretization::Zoh,
            },
            input: signals.input,
            disturbance: signals.disturbance,
            states: signals.states,
            outputs: signals.outputs,
            a: to_ir("A", &format!("Ã, state transition, {how} (§2)."), &self.a),
            b: to_ir("B", &format!("B̃, input column, {how} (§2)."), &self.b),
            f: to_ir(
                "F",
                &format!("F̃, road-velocity column, {how} (§2)."),
                &self.f,
            ),
            c: to_ir("C", "C̃ = C, output map (eq. 3).", &self.c),
            d: to_ir("D", "D̃ = D, input feedthrough (eq. 3).", &self.d),
        }
    }
}
