//! The emitted T–S fuzzy layer (§6, Tables 2–5): triangular memberships of two measured
//! signals, product rule firing, weighted mean of the zero-order consequents.

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::CodegenError;
use crate::ir::{FuzzyInputIr, MpcIr};
use crate::literal::{float, matrix, size, vector};

/// Consts and `pub fn schedule(input) -> [f64; N_WEIGHTS]` (nominal weights when the
/// controller has no fuzzy layer).
pub fn layer(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let Some(fz) = &m.fuzzy else {
        return Ok(quote! {
            /// The weights `step` uses: this controller schedules none, so the nominal ones.
            pub fn schedule(_input: &Input) -> [f64; N_WEIGHTS] {
                NOMINAL_WEIGHTS
            }
        });
    };
    let what = |s: &str| format!("{}::{s}", m.name);
    let row = input_consts(&fz.rows, m.nx, "ROW", &what("ROW"), "row")?;
    let col = input_consts(&fz.columns, m.nx, "COL", &what("COL"), "column")?;
    let (nr, nc) = (fz.rows.peaks.len(), fz.columns.peaks.len());
    let mut tables = Vec::new();
    let mut targets = Vec::new();
    let mut gains = Vec::new();
    for (t, table) in fz.tables.iter().enumerate() {
        if table.weight >= m.weight_names.len() {
            return Err(CodegenError::Invalid(format!(
                "{}: fuzzy table {t} schedules weight {} of {}",
                m.name,
                table.weight,
                m.weight_names.len()
            )));
        }
        if targets.contains(&table.weight) {
            return Err(CodegenError::Invalid(format!(
                "{}: two fuzzy tables schedule `{}`",
                m.name, m.weight_names[table.weight]
            )));
        }
        targets.push(table.weight);
        let name = &m.weight_names[table.weight];
        tables.push(matrix(
            &table.values,
            nr,
            nc,
            &what(&format!("TABLES[{name}]")),
        )?);
        gains.push(table.gain);
    }
    let n_tables = size(fz.tables.len());
    let scheduled: Vec<&str> = targets
        .iter()
        .map(|&k| m.weight_names[k].as_str())
        .collect();
    let scheduled = scheduled.join(", ");
    let targets = targets.into_iter().map(size);
    let gains = vector(&gains, &what("TABLE_GAINS"))?;
    let tables_doc = format!(" Consequents `P[row][column]` of the tables for {scheduled}.");
    Ok(quote! {
        #row
        #col
        /// Number of rule tables.
        pub const N_TABLES: usize = #n_tables;
        /// The weight (index into `WEIGHT_NAMES`) each table schedules.
        pub const TABLE_WEIGHTS: [usize; N_TABLES] = [#(#targets),*];
        /// Output gain of each table (weight = gain · weighted mean).
        pub const TABLE_GAINS: [f64; N_TABLES] = #gains;
        #[doc = #tables_doc]
        pub const TABLES: [[[f64; COL_SETS]; ROW_SETS]; N_TABLES] = [#(#tables),*];

        /// `|x|` without `std`.
        fn abs(x: f64) -> f64 {
            if x < 0.0 { -x } else { x }
        }

        /// Triangular memberships `max(0, 1 − |e − p_a| / width)` of `e` clamped to
        /// `[lo, hi]` (§6): neighbours overlap at 0.5, they sum to 1.
        fn memberships<const N: usize>(
            e: f64,
            peaks: &[f64; N],
            lo: f64,
            hi: f64,
            width: f64,
        ) -> [f64; N] {
            let e = if e < lo { lo } else if e > hi { hi } else { e };
            let mut mu = [0.0; N];
            for a in 0..N {
                let dist = abs(e - peaks[a]) / width;
                mu[a] = if dist < 1.0 { 1.0 - dist } else { 0.0 };
            }
            mu
        }

        /// A fuzzy input `e = c·x + d·u(k−1)`.
        fn signal(c: &[f64; NX], d: f64, input: &Input) -> f64 {
            let mut e = d * input.u_prev;
            for j in 0..NX {
                e += c[j] * input.x[j];
            }
            e
        }

        /// The T–S fuzzy layer alone (§6): for each table, `gain · Σ μ_r μ_c P_rc / Σ μ_r μ_c`
        /// with `μ` the memberships of the row and column signals; the other weights stay
        /// nominal. Non-finite input, or a non-finite result, keeps the nominal weight.
        pub fn schedule(input: &Input) -> [f64; N_WEIGHTS] {
            let mut weights = NOMINAL_WEIGHTS;
            if !input_finite(input) {
                return weights;
            }
            let mu_r = memberships(
                signal(&ROW_C, ROW_D, input),
                &ROW_PEAKS,
                ROW_PEAKS[0],
                ROW_PEAKS[ROW_SETS - 1],
                ROW_WIDTH,
            );
            let mu_c = memberships(
                signal(&COL_C, COL_D, input),
                &COL_PEAKS,
                COL_PEAKS[0],
                COL_PEAKS[COL_SETS - 1],
                COL_WIDTH,
            );
            for t in 0..N_TABLES {
                let mut num = 0.0;
                let mut den = 0.0;
                for r in 0..ROW_SETS {
                    for c in 0..COL_SETS {
                        let w = mu_r[r] * mu_c[c];
                        num += w * TABLES[t][r][c];
                        den += w;
                    }
                }
                let value = TABLE_GAINS[t] * num / den;
                if den > 0.0 && value.is_finite() {
                    weights[TABLE_WEIGHTS[t]] = value;
                }
            }
            weights
        }
    })
}

/// `<P>_C`, `<P>_D`, `<P>_SETS`, `<P>_PEAKS`, `<P>_WIDTH` for one fuzzy input, after checking
/// that the peaks are increasing and evenly spaced.
fn input_consts(
    input: &FuzzyInputIr,
    nx: usize,
    prefix: &str,
    what: &str,
    role: &str,
) -> Result<TokenStream, CodegenError> {
    let n = input.peaks.len();
    if n < 2 {
        return Err(CodegenError::Invalid(format!(
            "{what}: fewer than two fuzzy sets"
        )));
    }
    if input.c.len() != nx {
        return Err(CodegenError::Invalid(format!(
            "{what}: output row has {} entries for {nx} states",
            input.c.len()
        )));
    }
    let width = (input.peaks[n - 1] - input.peaks[0]) / (n - 1) as f64;
    for (a, pair) in input.peaks.windows(2).enumerate() {
        let gap = pair[1] - pair[0];
        if gap.is_nan() || gap <= 0.0 || (gap - width).abs() > 1e-9 * width.abs() {
            return Err(CodegenError::Invalid(format!(
                "{what}: peaks {a} and {} are not evenly spaced (gap {gap:?}, expected {width:?})",
                a + 1
            )));
        }
    }
    let c_name = quote::format_ident!("{prefix}_C");
    let d_name = quote::format_ident!("{prefix}_D");
    let sets = quote::format_ident!("{prefix}_SETS");
    let peaks_name = quote::format_ident!("{prefix}_PEAKS");
    let width_name = quote::format_ident!("{prefix}_WIDTH");
    let c = vector(&input.c, &format!("{what}_C"))?;
    let d = float(input.d, &format!("{what}_D"))?;
    let peaks = vector(&input.peaks, &format!("{what}_PEAKS"))?;
    let width = float(width, &format!("{what}_WIDTH"))?;
    let n = size(n);
    let c_doc = format!(
        " Output row `c` of the table-{role} signal `{}`: `e = c·x + d·u(k−1)`.",
        input.signal
    );
    Ok(quote! {
        #[doc = #c_doc]
        pub const #c_name: [f64; NX] = #c;
        /// Feedthrough `d` of the signal (applied to the previous input).
        pub const #d_name: f64 = #d;
        /// Number of membership sets.
        pub const #sets: usize = #n;
        /// Triangle peaks, evenly spaced over the domain (ends included).
        pub const #peaks_name: [f64; #sets] = #peaks;
        /// Spacing of the peaks (half-width of each triangle).
        pub const #width_name: f64 = #width;
    })
}
