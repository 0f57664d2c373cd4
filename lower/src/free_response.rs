//! How an emitted module moves its output bounds along the free response (the predicted
//! outputs with every move zero) at run time — decided from its sizes when it is generated,
//! and read by `synth`'s footprint and cost model so that they count what is emitted.
//!
//! The bounded output `c` at prediction `j + 1` is `v_cj = C_c ξ_{j+1}` with `ξ_0 = x`,
//! `ξ_{j+1} = Ã ξ_j + F̃ w_j` (`NX` states, horizon `NP`, `NB` output constraints):
//!
//! - by the recursion: `NP·(NX² + NB·NX)` multiply-adds (`+ NP·NX` with road preview), each
//!   step waiting for the one before, over `NX² (+ NX) + NB·NX` constants;
//! - by tables: `C_c Ãʲ⁺¹ x` (`NB·NP·NX`) plus, with preview, the convolution of `w` with the
//!   Markov parameters `C_c Ãᵐ F̃` (`NB·NP(NP + 1)/2`), over `NB·NP·NX (+ NB·NP)` constants.
//!
//! With `ND` disturbances previewed every preview term is `ND` times larger, and a bounded
//! output that reads the disturbance directly (`y = C x + D u + E w`) adds its feedthrough
//! `BOUND_E[c]·w_{j+1}` at every step `j + 1 < NP` (`NB·ND·(NP − 1)`, over `NB·ND` constants)
//! to either form.
//!
//! The tables win without preview at every horizon, and with preview at short ones (the
//! convolution grows as `NP²`): the form with fewer multiply-adds is emitted, the recursion
//! on a tie.

/// The form of a module's free-response computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FreeResponse {
    /// `ξ_{j+1} = Ã ξ_j (+ F̃ w_j)`, then `C_c ξ_{j+1}`.
    Recursion,
    /// `RESPONSE_X·x (+ RESPONSE_W ∗ w)`.
    Table,
}

/// The sizes the choice depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    /// States `NX`.
    pub nx: u64,
    /// Prediction horizon `NP`.
    pub np: u64,
    /// Output constraints `NB`.
    pub n_bounded: u64,
    /// Whether the road preview enters the free response.
    pub preview: bool,
    /// Disturbances the preview holds per step `ND` (1 for the quarter car).
    pub nd: u64,
    /// Whether, with preview, a bounded output reads the disturbance directly (`E ≠ 0` on
    /// its row: `BOUND_E`), which adds `NB·ND·(NP − 1)` multiply-adds to either form.
    pub feedthrough: bool,
}

impl Sizes {
    /// Whether the emitted module stores and reads `BOUND_E`: with a preview of several
    /// disturbances, or of one that a bounded output reads directly (the preview overlay;
    /// its rows are zeros when no bounded output reads the disturbance).
    pub fn reads_bound_e(&self) -> bool {
        self.preview && (self.nd > 1 || self.feedthrough)
    }

    /// The sizes of controller `m`'s free response on `model` (the file's discrete model).
    pub fn of(m: &crate::ir::MpcIr, model: &crate::ir::DiscreteModel) -> Sizes {
        let c = &m.constraints;
        Sizes {
            nx: m.nx as u64,
            np: m.np as u64,
            n_bounded: c.bound_first_rows.len() as u64,
            preview: m.preview,
            nd: model.disturbances.len() as u64,
            feedthrough: m.preview && c.bounded_feedthrough.data.iter().any(|&v| v != 0.0),
        }
    }

    /// The form emitted at these sizes ([`FreeResponse::of`]).
    pub fn form(self) -> FreeResponse {
        FreeResponse::of(self)
    }

    /// Multiply-adds of one evaluation in the emitted form.
    pub fn multiply_adds(self) -> u64 {
        self.form().multiply_adds(self)
    }

    /// Constant floats of the emitted form.
    pub fn table_floats(self) -> u64 {
        self.form().table_floats(self)
    }
}

impl FreeResponse {
    /// The form emitted for `s`: the one with fewer multiply-adds, the recursion on a tie
    /// (and with no output constraint, when there is nothing to compute).
    pub fn of(s: Sizes) -> Self {
        if Self::Table.multiply_adds(s) < Self::Recursion.multiply_adds(s) {
            Self::Table
        } else {
            Self::Recursion
        }
    }

    /// Multiply-adds of one evaluation in this form.
    pub fn multiply_adds(self, s: Sizes) -> u64 {
        let Sizes {
            nx,
            np,
            n_bounded: nb,
            preview,
            nd,
            feedthrough,
        } = s;
        if nb == 0 {
            return 0;
        }
        let direct = if preview && feedthrough {
            nb * nd * np.saturating_sub(1)
        } else {
            0
        };
        direct
            + match self {
                Self::Recursion => np * (nx * nx + nb * nx + if preview { nx * nd } else { 0 }),
                Self::Table => {
                    nb * np * nx
                        + if preview {
                            nb * nd * np * (np + 1) / 2
                        } else {
                            0
                        }
                }
            }
    }

    /// Constant floats this form stores (`BOUND_FIRST_ROWS`, stored by both, not counted).
    pub fn table_floats(self, s: Sizes) -> u64 {
        let Sizes {
            nx,
            np,
            n_bounded: nb,
            preview,
            nd,
            feedthrough: _,
        } = s;
        // `BOUND_E` is stored wherever the module reads it (the preview overlay), zeros too
        let direct = if s.reads_bound_e() { nb * nd } else { 0 };
        direct
            + match self {
                Self::Recursion => nx * nx + nb * nx + if preview { nx * nd } else { 0 },
                Self::Table => nb * np * nx + if preview { nb * np * nd } else { 0 },
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sizes(np: u64, preview: bool) -> Sizes {
        Sizes {
            nx: 4,
            np,
            n_bounded: 2,
            preview,
            nd: 1,
            feedthrough: false,
        }
    }

    /// The counts of the module docs at the quarter car's sizes (`NX = 4`, `NB = 2`), and the
    /// crossover they imply with preview: `8·NP + NP(NP + 1) < 28·NP` until `NP = 18`.
    #[test]
    fn the_cheaper_form_is_chosen() {
        assert_eq!(FreeResponse::Recursion.multiply_adds(sizes(10, false)), 240);
        assert_eq!(FreeResponse::Table.multiply_adds(sizes(10, false)), 80);
        assert_eq!(FreeResponse::Recursion.multiply_adds(sizes(10, true)), 280);
        assert_eq!(FreeResponse::Table.multiply_adds(sizes(10, true)), 190);
        for np in [1, 10, 80, 1000] {
            assert_eq!(
                FreeResponse::of(sizes(np, false)),
                FreeResponse::Table,
                "{np}"
            );
        }
        for np in 1..=18 {
            assert_eq!(
                FreeResponse::of(sizes(np, true)),
                FreeResponse::Table,
                "{np}"
            );
        }
        for np in [19, 20, 80] {
            assert_eq!(
                FreeResponse::of(sizes(np, true)),
                FreeResponse::Recursion,
                "{np}"
            );
        }
        let none = Sizes {
            n_bounded: 0,
            ..sizes(10, true)
        };
        assert_eq!(FreeResponse::of(none), FreeResponse::Recursion);
    }
}
