//! The paper's own results (Tables 8 and 9, synth/MATH.md §7), shown beside ours
//! when a scenario asks for them (`compare = "liu2024.table8"` / `"liu2024.table9"`).

use spec::PaperTable;

use crate::controllers::ControllerKind;

/// RMS `[z̈b (m/s²), zb − zw (m), kt(zw − zr) (N)]` of `table` for `controller`.
pub fn rms_of(table: PaperTable, controller: ControllerKind) -> Option<[f64; 3]> {
    let road = match table {
        PaperTable::Liu2024Table8 => "random",
        PaperTable::Liu2024Table9 => "bump",
    };
    rms(road, controller)
}

/// "Table 8" or "Table 9".
pub fn name_of(table: PaperTable) -> &'static str {
    match table {
        PaperTable::Liu2024Table8 => "Table 8",
        PaperTable::Liu2024Table9 => "Table 9",
    }
}

/// RMS `[z̈b (m/s²), zb − zw (m), kt(zw − zr) (N)]` of Table 8 (random road) or
/// Table 9 (bump) for `controller`; `None` for other roads.
pub fn rms(road: &str, controller: ControllerKind) -> Option<[f64; 3]> {
    use ControllerKind::*;
    let row = match (road, controller) {
        ("random", Passive) => [0.2739, 0.0170, 316.83],
        ("random", Lqr) => [0.2499, 0.0150, 282.61],
        ("random", Mpc) => [0.1988, 0.0127, 230.30],
        ("random", TsfoMpc) => [0.1699, 0.0114, 197.07],
        ("bump", Passive) => [0.3185, 0.0196, 364.98],
        ("bump", Lqr) => [0.3035, 0.0180, 339.62],
        ("bump", Mpc) => [0.2536, 0.0159, 289.92],
        ("bump", TsfoMpc) => [0.2223, 0.0147, 253.71],
        _ => return None,
    };
    Some(row)
}

/// "Table 8" or "Table 9".
pub fn table_name(road: &str) -> Option<&'static str> {
    match road {
        "random" => Some("Table 8"),
        "bump" => Some("Table 9"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::percent_change;

    /// The reductions the paper states in its Section 4 (results) follow from its tables.
    #[test]
    fn stated_reductions_match_the_tables() {
        let (p, t) = (
            rms("random", ControllerKind::Passive).unwrap(),
            rms("random", ControllerKind::TsfoMpc).unwrap(),
        );
        let stated = [-37.97, -32.94, -37.80];
        for i in 0..3 {
            assert!((percent_change(t[i], p[i]) - stated[i]).abs() < 0.02, "{i}");
        }
        let (p, t) = (
            rms("bump", ControllerKind::Passive).unwrap(),
            rms("bump", ControllerKind::TsfoMpc).unwrap(),
        );
        let stated = [-30.20, -25.00, -30.49];
        for i in 0..3 {
            assert!((percent_change(t[i], p[i]) - stated[i]).abs() < 0.02, "{i}");
        }
    }
}
