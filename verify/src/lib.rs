//! Closed-loop verification of the generated controllers.
//!
//! A plant simulator of the spec's continuous model ([`plant`]) driven by a
//! road ([`road`]) runs every controller ([`mod@controllers`]: passive, and the
//! generated `lqr`, `mpc`, `tsfo_mpc` controllers of any module through the interface
//! they implement, [`controllers::generated`]); at every step
//! the MPC move is compared with an independent rebuild of the QP from the spec
//! ([`qp`], [`reference`](mod@reference)) solved with clarabel ([`solve`]), and the fuzzy
//! weights with an independent evaluation of the tables ([`fuzzy`]) —
//! [`crosscheck`]. The reference modules are re-exported from the crate
//! `verify-reference`, which cannot depend on synth or codegen. [`metrics`] and [`report`] turn runs into the paper's tables
//! and figures. Section numbers (§) refer to `synth/MATH.md`.
#![deny(missing_docs)]

pub mod bound;
pub mod controllers;
pub mod crosscheck;
pub mod distance;
pub mod embedded;
pub mod error;
pub mod estimation;
pub mod metrics;
pub mod output;
pub mod paper;
pub mod plots;
pub mod preview;
pub mod reference_controllers;
pub mod registry;
#[cfg(test)]
mod registry_gen;
pub mod report;
pub use synth::road;
pub mod sim;
pub mod statistics;
pub mod sweep;
pub mod target_inputs;
pub mod tune;
pub mod variation;

pub use error::{Result, VerifyError};
// The independent reference, a crate of its own that cannot depend on synth or codegen.
pub use verify_reference::mpc as reference;
pub use verify_reference::{discrete, fixture, fractional, fuzzy, lqr, plant, qp, solve};
