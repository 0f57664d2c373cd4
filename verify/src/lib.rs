//! Closed-loop verification of the generated controllers.
//!
//! A plant simulator of the spec's continuous model ([`plant`]) driven by a
//! road ([`road`]) runs every controller ([`mod@controllers`]: passive, and the
//! generated `lqr`, `mpc`, `tsfo_mpc` modules through [`adapt!`]); at every step
//! the MPC move is compared with an independent rebuild of the QP from the spec
//! ([`qp`], [`reference`](mod@reference)) solved with clarabel ([`solve`]), and the fuzzy
//! weights with an independent evaluation of the tables ([`fuzzy`]) —
//! [`crosscheck`]. [`metrics`] and [`report`] turn runs into the paper's tables
//! and figures. Section numbers (§) refer to `synth/MATH.md`.
#![deny(missing_docs)]

pub mod bench_support;
pub mod bound;
pub mod controllers;
pub mod crosscheck;
pub mod discrete;
pub mod embedded;
pub mod error;
pub mod fixture;
pub mod fractional;
pub mod fuzzy;
pub mod lqr;
pub mod metrics;
pub mod output;
pub mod paper;
pub mod plant;
pub mod plots;
pub mod qp;
pub mod reference;
pub mod reference_controllers;
pub mod registry;
#[cfg(test)]
mod registry_gen;
pub mod report;
pub mod road;
pub mod sim;
pub mod solve;
pub mod statistics;
pub mod sweep;
pub mod target_inputs;
pub mod tune;

pub use error::{Result, VerifyError};
