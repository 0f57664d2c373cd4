//! A plant's parameters by their spec keys, and the plant rebuilt with some of them changed:
//! what `[[simulation.variation]]` overrides (spec/README.md, "Plant variations").
//!
//! The keys are those `[plant]` writes: `mb`, `mw`, `ks`, `cs`, `kt` for the quarter car;
//! `sprung_mass`, `pitch_inertia`, `cg_to_front`, `cg_to_rear`, `front.spring`, … for a half
//! or full car (`roll_inertia`, the tracks and `front.anti_roll`, `rear.anti_roll` for the full
//! car only); an entry `a[i][j]` of a state-space plant's matrices `a`, `b`, `f`, `c`, `d`,
//! `e` (row `i`, column `j`, from 0). A rebuilt plant comes from the builder the parser uses
//! ([`QuarterCar::plant`], [`HalfCar::model`], [`FullCar::model`]), so that a plant rebuilt
//! with a value equals the plant of a spec written with it, bit for bit.

use crate::model::{Channel, Plant, PlantKind, QuarterCar};
use crate::vehicle::{Axle, FullCar, HalfCar, Linear, ParameterError};

/// The values a parameter may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParameterRule {
    /// Finite and `> 0` (masses, stiffnesses, lengths).
    Positive,
    /// Finite and `≥ 0` (a car's dampers and anti-roll bars).
    NonNegative,
    /// Any finite number (a matrix entry).
    Any,
}

impl ParameterRule {
    /// Whether `value` is allowed.
    pub fn holds(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                ParameterRule::Positive => value > 0.0,
                ParameterRule::NonNegative => value >= 0.0,
                ParameterRule::Any => true,
            }
    }

    /// What the value must be, in words.
    pub fn text(self) -> &'static str {
        match self {
            ParameterRule::Positive => "a finite number > 0",
            ParameterRule::NonNegative => "a finite number ≥ 0",
            ParameterRule::Any => "a finite number",
        }
    }
}

/// The quarter car's keys.
const QUARTER_CAR: [&str; 5] = ["mb", "mw", "ks", "cs", "kt"];
/// The keys of one axle (`anti_roll`: the full car only).
const AXLE: [&str; 5] = [
    "spring",
    "damper",
    "unsprung_mass",
    "tire_stiffness",
    "anti_roll",
];
/// A state-space plant's matrices, in the order the spec writes them.
const MATRICES: [&str; 6] = ["a", "b", "f", "c", "d", "e"];

impl Plant {
    /// The keys of every parameter a variation may override. For a state-space plant the
    /// pattern of its entries (`a[i][j]` with the matrix's size) instead of every entry.
    pub fn parameter_keys(&self) -> Vec<String> {
        match &self.kind {
            PlantKind::QuarterCar(_) => QUARTER_CAR.map(String::from).to_vec(),
            PlantKind::HalfCar(_) | PlantKind::FullCar(_) => {
                let full = matches!(self.kind, PlantKind::FullCar(_));
                let mut keys: Vec<String> = if full {
                    [
                        "sprung_mass",
                        "pitch_inertia",
                        "roll_inertia",
                        "cg_to_front",
                        "cg_to_rear",
                        "front_track",
                        "rear_track",
                    ]
                    .map(String::from)
                    .to_vec()
                } else {
                    ["sprung_mass", "pitch_inertia", "cg_to_front", "cg_to_rear"]
                        .map(String::from)
                        .to_vec()
                };
                for axle in ["front", "rear"] {
                    let count = if full { 5 } else { 4 };
                    keys.extend(AXLE[..count].iter().map(|k| format!("{axle}.{k}")));
                }
                keys
            }
            PlantKind::StateSpace => MATRICES
                .iter()
                .zip(self.matrices())
                .filter(|(_, m)| m.first().is_some_and(|r| !r.is_empty()))
                .map(|(name, m)| {
                    let cols = m.first().map_or(0, Vec::len);
                    format!("{name}[i][j] (i < {}, j < {cols})", m.len())
                })
                .collect(),
        }
    }

    /// The six matrices, in the order of [`MATRICES`].
    fn matrices(&self) -> [&Vec<Vec<f64>>; 6] {
        [&self.a, &self.b, &self.f, &self.c, &self.d, &self.e]
    }

    /// The value of the parameter `key` and what it may be (`None`: this plant has no such
    /// parameter).
    pub fn parameter(&self, key: &str) -> Option<(f64, ParameterRule)> {
        use ParameterRule::Positive;
        match &self.kind {
            PlantKind::QuarterCar(q) => {
                let v = match key {
                    "mb" => q.mb,
                    "mw" => q.mw,
                    "ks" => q.ks,
                    "cs" => q.cs,
                    "kt" => q.kt,
                    _ => return None,
                };
                Some((v, Positive))
            }
            PlantKind::HalfCar(car) => {
                let v = match key {
                    "sprung_mass" => car.sprung_mass,
                    "pitch_inertia" => car.pitch_inertia,
                    "cg_to_front" => car.cg_to_front,
                    "cg_to_rear" => car.cg_to_rear,
                    _ => return axle_parameter(&car.front, &car.rear, None, key),
                };
                Some((v, Positive))
            }
            PlantKind::FullCar(car) => {
                let v = match key {
                    "sprung_mass" => car.sprung_mass,
                    "pitch_inertia" => car.pitch_inertia,
                    "roll_inertia" => car.roll_inertia,
                    "cg_to_front" => car.cg_to_front,
                    "cg_to_rear" => car.cg_to_rear,
                    "front_track" => car.front_track,
                    "rear_track" => car.rear_track,
                    _ => {
                        let bars = (car.front_anti_roll, car.rear_anti_roll);
                        return axle_parameter(&car.front, &car.rear, Some(bars), key);
                    }
                };
                Some((v, Positive))
            }
            PlantKind::StateSpace => {
                let (m, i, j) = self.entry(key)?;
                Some((self.matrices()[m][i][j], ParameterRule::Any))
            }
        }
    }

    /// The matrix (index into [`MATRICES`]), row and column of a state-space entry key
    /// `a[i][j]`, when this plant has it.
    fn entry(&self, key: &str) -> Option<(usize, usize, usize)> {
        let open = key.find('[')?;
        let m = MATRICES.iter().position(|name| *name == &key[..open])?;
        let rest = key[open..].strip_prefix('[')?.strip_suffix(']')?;
        let (i, j) = rest.split_once("][")?;
        let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        if !digits(i) || !digits(j) {
            return None;
        }
        let (i, j) = (i.parse::<usize>().ok()?, j.parse::<usize>().ok()?);
        let matrix = self.matrices()[m];
        (i < matrix.len() && j < matrix[i].len()).then_some((m, i, j))
    }

    /// This plant with the parameters `values` (`(key, value)`, each key one of
    /// [`Plant::parameter`]'s) set, rebuilt by the builder of its kind; its channels' labels and
    /// units are kept. Refused at the first key this plant does not have or value its rule does
    /// not allow.
    pub fn with_parameters(&self, values: &[(String, f64)]) -> Result<Plant, ParameterError> {
        for (key, value) in values {
            let Some((_, rule)) = self.parameter(key) else {
                return Err(ParameterError {
                    key: key.clone(),
                    value: *value,
                    expected: "a parameter of this plant",
                });
            };
            if !rule.holds(*value) {
                return Err(ParameterError {
                    key: key.clone(),
                    value: *value,
                    expected: rule.text(),
                });
            }
        }
        let get = |key: &str, nominal: f64| {
            values
                .iter()
                .rev()
                .find(|(k, _)| k == key)
                .map_or(nominal, |(_, v)| *v)
        };
        let axle = |prefix: &str, a: &Axle| Axle {
            spring: get(&format!("{prefix}.spring"), a.spring),
            damper: get(&format!("{prefix}.damper"), a.damper),
            unsprung_mass: get(&format!("{prefix}.unsprung_mass"), a.unsprung_mass),
            tire_stiffness: get(&format!("{prefix}.tire_stiffness"), a.tire_stiffness),
        };
        match &self.kind {
            PlantKind::QuarterCar(q) => {
                let q = QuarterCar {
                    mb: get("mb", q.mb),
                    mw: get("mw", q.mw),
                    ks: get("ks", q.ks),
                    cs: get("cs", q.cs),
                    kt: get("kt", q.kt),
                };
                Ok(Plant {
                    inputs: self.inputs.clone(),
                    disturbances: self.disturbances.clone(),
                    ..q.plant()
                })
            }
            PlantKind::HalfCar(car) => {
                let car = HalfCar {
                    sprung_mass: get("sprung_mass", car.sprung_mass),
                    pitch_inertia: get("pitch_inertia", car.pitch_inertia),
                    cg_to_front: get("cg_to_front", car.cg_to_front),
                    cg_to_rear: get("cg_to_rear", car.cg_to_rear),
                    front: axle("front", &car.front),
                    rear: axle("rear", &car.rear),
                };
                Ok(car_plant(PlantKind::HalfCar(car), car.model()?))
            }
            PlantKind::FullCar(car) => {
                let car = FullCar {
                    sprung_mass: get("sprung_mass", car.sprung_mass),
                    pitch_inertia: get("pitch_inertia", car.pitch_inertia),
                    roll_inertia: get("roll_inertia", car.roll_inertia),
                    cg_to_front: get("cg_to_front", car.cg_to_front),
                    cg_to_rear: get("cg_to_rear", car.cg_to_rear),
                    front_track: get("front_track", car.front_track),
                    rear_track: get("rear_track", car.rear_track),
                    front: axle("front", &car.front),
                    rear: axle("rear", &car.rear),
                    front_anti_roll: get("front.anti_roll", car.front_anti_roll),
                    rear_anti_roll: get("rear.anti_roll", car.rear_anti_roll),
                };
                Ok(car_plant(PlantKind::FullCar(car), car.model()?))
            }
            PlantKind::StateSpace => {
                let mut plant = self.clone();
                for (key, value) in values {
                    if let Some((m, i, j)) = self.entry(key) {
                        let matrix = match m {
                            0 => &mut plant.a,
                            1 => &mut plant.b,
                            2 => &mut plant.f,
                            3 => &mut plant.c,
                            4 => &mut plant.d,
                            _ => &mut plant.e,
                        };
                        matrix[i][j] = *value;
                    }
                }
                Ok(plant)
            }
        }
    }
}

/// A key `front.<k>` or `rear.<k>` of a car's axles (`bars`: the full car's anti-roll bars).
fn axle_parameter(
    front: &Axle,
    rear: &Axle,
    bars: Option<(f64, f64)>,
    key: &str,
) -> Option<(f64, ParameterRule)> {
    use ParameterRule::{NonNegative, Positive};
    let (prefix, name) = key.split_once('.')?;
    let (axle, bar) = match prefix {
        "front" => (front, bars.map(|b| b.0)),
        "rear" => (rear, bars.map(|b| b.1)),
        _ => return None,
    };
    match name {
        "spring" => Some((axle.spring, Positive)),
        "damper" => Some((axle.damper, NonNegative)),
        "unsprung_mass" => Some((axle.unsprung_mass, Positive)),
        "tire_stiffness" => Some((axle.tire_stiffness, Positive)),
        "anti_roll" => bar.map(|b| (b, NonNegative)),
        _ => None,
    }
}

/// A half or full car's plant from its parameters (`kind`) and the linear model they build:
/// every signal named as the model names it.
pub(crate) fn car_plant(kind: PlantKind, linear: Linear) -> Plant {
    let names = |list: &[crate::vehicle::Named]| list.iter().map(|n| n.name.clone()).collect();
    let channels = |list: &[crate::vehicle::Named]| {
        list.iter()
            .map(|n| Channel::new(&n.name, &n.name, &n.unit))
            .collect()
    };
    Plant {
        kind,
        states: names(&linear.states),
        inputs: channels(&linear.inputs),
        disturbances: channels(&linear.disturbances),
        outputs: names(&linear.outputs),
        output_units: linear.outputs.iter().map(|n| n.unit.clone()).collect(),
        a: linear.a,
        b: linear.b,
        f: linear.f,
        c: linear.c,
        d: linear.d,
        e: linear.e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quarter() -> Plant {
        QuarterCar {
            mb: 390.0,
            mw: 40.0,
            ks: 19_500.0,
            cs: 1900.0,
            kt: 185_000.0,
        }
        .plant()
    }

    #[test]
    fn a_quarter_car_rebuilt_with_its_own_values_is_itself() {
        let p = quarter();
        let same = p.with_parameters(&[("mb".into(), 390.0)]).unwrap();
        assert_eq!(same, p);
        let heavier = p.with_parameters(&[("mb".into(), 468.0)]).unwrap();
        assert_eq!(heavier.a[0][0], -1900.0 / 468.0);
        assert_eq!(heavier.b[0][0], 1.0 / 468.0);
        assert_eq!(heavier.a[1], p.a[1]);
        assert!(p.with_parameters(&[("mb".into(), 0.0)]).is_err());
        assert!(p.with_parameters(&[("sprung_mass".into(), 1.0)]).is_err());
        assert_eq!(
            p.parameter("kt"),
            Some((185_000.0, ParameterRule::Positive))
        );
        assert_eq!(p.parameter("front.spring"), None);
    }

    #[test]
    fn state_space_entries_are_indexed_from_zero() {
        let mut p = quarter();
        p.kind = PlantKind::StateSpace;
        assert_eq!(
            p.parameter("a[0][2]"),
            Some((p.a[0][2], ParameterRule::Any))
        );
        assert_eq!(p.parameter("b[3][0]"), Some((0.0, ParameterRule::Any)));
        for bad in [
            "a[4][0]", "b[0][1]", "a[0]", "a[][1]", "g[0][0]", "a[+1][0]", "a[0][0]x",
        ] {
            assert_eq!(p.parameter(bad), None, "{bad}");
        }
        let q = p.with_parameters(&[("a[1][3]".into(), -7.0)]).unwrap();
        assert_eq!(q.a[1][3], -7.0);
        assert_eq!(q.b, p.b);
        assert_eq!(p.parameter_keys()[0], "a[i][j] (i < 4, j < 4)");
    }
}
