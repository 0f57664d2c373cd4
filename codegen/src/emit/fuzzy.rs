//! The emitted T–S fuzzy layer (§6, Tables 2–5): the tables printed from the IR, the logic
//! (memberships, rule firing, weighted mean) from the template `runtime/fuzzy.rs`.

use proc_macro2::TokenStream;
use quote::quote;

use super::template;
use crate::error::CodegenError;
use crate::ir::{FuzzyInputIr, MpcIr};
use crate::literal::{float, size, stacked, vector};

/// Consts and `pub fn schedule(input) -> [f64; N_WEIGHTS]` (nominal weights when the
/// controller has no fuzzy layer).
pub fn layer(m: &MpcIr) -> Result<TokenStream, CodegenError> {
    let Some(fz) = m.fuzzy() else {
        return Ok(quote! {
            /// The weights `step` uses: this controller schedules none, so the nominal ones.
            pub fn schedule(_input: &Input) -> [f64; N_WEIGHTS] {
                NOMINAL_WEIGHTS
            }
            /// [`schedule`] of an input already checked finite.
            fn schedule_finite(_input: &Input) -> [f64; N_WEIGHTS] {
                NOMINAL_WEIGHTS
            }
        });
    };
    let module = m.module_name();
    let what = |s: &str| format!("{module}::{s}");
    let row = input_consts(&fz.rows, "ROW", &what("ROW"), "row")?;
    let col = input_consts(&fz.columns, "COL", &what("COL"), "column")?;
    let (nr, nc) = (fz.rows.peaks.len(), fz.columns.peaks.len());
    let mut tables = Vec::new();
    let mut targets = Vec::new();
    let mut gains = Vec::new();
    for table in &fz.tables {
        let Some(name) = m.weight_names.get(table.weight) else {
            return Err(CodegenError::Invalid(format!(
                "{module}: a fuzzy table schedules weight {} of {}",
                table.weight,
                m.weight_names.len()
            )));
        };
        targets.push(table.weight);
        tables.push((&table.values, what(&format!("TABLES[{name}]"))));
        gains.push(table.gain);
    }
    let tables = stacked(&tables, nr, nc)?;
    let n_tables = size(fz.tables.len());
    let scheduled: Vec<&str> = targets
        .iter()
        .map(|&k| m.weight_names[k].as_str())
        .collect();
    let scheduled = scheduled.join(", ");
    let targets = targets.into_iter().map(size);
    let gains = vector(&gains, &what("TABLE_GAINS"))?;
    let tables_doc = format!(" Consequents `P[row][column]` of the tables for {scheduled}.");
    let logic = template::for_inputs(template::FUZZY, template::FUZZY_INPUTS, m.n_inputs)?;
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
        pub const TABLES: [[[f64; COL_SETS]; ROW_SETS]; N_TABLES] = #tables;

        #logic
    })
}

/// `<P>_C`, `<P>_D`, `<P>_SETS`, `<P>_PEAKS`, `<P>_WIDTH` for one fuzzy input (its peaks
/// checked increasing and evenly spaced by the lowering).
fn input_consts(
    input: &FuzzyInputIr,
    prefix: &str,
    what: &str,
    role: &str,
) -> Result<TokenStream, CodegenError> {
    let n = input.peaks.len();
    let width = input.width;
    let c_name = quote::format_ident!("{prefix}_C");
    let d_name = quote::format_ident!("{prefix}_D");
    let sets = quote::format_ident!("{prefix}_SETS");
    let peaks_name = quote::format_ident!("{prefix}_PEAKS");
    let width_name = quote::format_ident!("{prefix}_WIDTH");
    let c = vector(&input.c, &format!("{what}_C"))?;
    let (d, d_type) = match input.d.as_slice() {
        [one] => (float(*one, &format!("{what}_D"))?, quote! { f64 }),
        all => (vector(all, &format!("{what}_D"))?, quote! { [f64; NU] }),
    };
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
        pub const #d_name: #d_type = #d;
        /// Number of membership sets.
        pub const #sets: usize = #n;
        /// Triangle peaks, evenly spaced over the domain (ends included).
        pub const #peaks_name: [f64; #sets] = #peaks;
        /// Spacing of the peaks (half-width of each triangle).
        pub const #width_name: f64 = #width;
    })
}
