//! Items every generated file shares: the step status and the private helpers.

use proc_macro2::TokenStream;
use quote::quote;

/// `pub enum Status` (synth/MATH.md, "Generated-controller behaviour").
pub fn status() -> TokenStream {
    quote! {
        /// Why a controller step returned what it returned.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Status {
            /// The QP was solved and every slack is ≤ 1e-9 (LQR: the gain was applied).
            Optimal,
            /// The QP was solved with a soft output constraint violated (a slack > 1e-9).
            SoftConstraintsActive,
            /// The hard constraints cannot hold: the returned move is the optimum under the
            /// input bounds alone.
            Infeasible,
            /// The solver hit its iteration bound: the returned move is the optimum under the
            /// input bounds alone.
            IterationLimit,
            /// NaN or an infinity in the input (or in data computed from it): `u = 0`.
            InvalidInput,
        }
    }
}

/// Private helpers used by the controller modules.
pub fn support() -> TokenStream {
    quote! {
        /// Saturate a force to `±max`; NaN becomes 0 (passive).
        fn clamp_force(u: f64, max: f64) -> f64 {
            if u.is_nan() {
                0.0
            } else if u > max {
                max
            } else if u < -max {
                -max
            } else {
                u
            }
        }

        /// Whether every entry is finite.
        fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
            let mut ok = true;
            for i in 0..N {
                ok &= v[i].is_finite();
            }
            ok
        }
    }
}
