//! Names and units of the plant's signals, for the IR and the emitted docs.

use crate::ir::Signal;
use spec::{Plant, PlantKind};

/// The plant's input, disturbance, states and outputs, named and (where known) with units.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlantSignals {
    /// The control input `u`.
    pub input: Signal,
    /// The disturbance `w`.
    pub disturbance: Signal,
    /// The states, in order.
    pub states: Vec<Signal>,
    /// The outputs, in order.
    pub outputs: Vec<Signal>,
}

/// The signals of `plant`. The quarter car (§1) knows its units: force in N, road velocity
/// in m/s, states `[żb, żw, zb−zw, zw−zr]` in m/s, m/s, m, m, outputs in m/s², m, m, N. A
/// state-space plant has the names of its spec and no units.
// The spec has no keys yet for the input's name and unit: when it gets them, they are read
// here and nowhere else.
pub fn plant_signals(plant: &Plant) -> PlantSignals {
    let unitless = |names: &[String]| names.iter().map(|n| Signal::new(n, None)).collect();
    match plant.kind {
        PlantKind::QuarterCar(_) => {
            let with_units = |names: &[String], units: &[&str]| {
                names
                    .iter()
                    .zip(
                        units
                            .iter()
                            .map(|u| Some(*u))
                            .chain(std::iter::repeat(None)),
                    )
                    .map(|(n, u)| Signal::new(n, u))
                    .collect()
            };
            PlantSignals {
                input: Signal::new("force", Some("N")),
                disturbance: Signal::new(&plant.disturbance, Some("m/s")),
                states: with_units(&plant.states, &["m/s", "m/s", "m", "m"]),
                outputs: with_units(&plant.outputs, &["m/s²", "m", "m", "N"]),
            }
        }
        PlantKind::StateSpace => PlantSignals {
            input: Signal::new(&plant.input, None),
            disturbance: Signal::new(&plant.disturbance, None),
            states: unitless(&plant.states),
            outputs: unitless(&plant.outputs),
        },
    }
}
