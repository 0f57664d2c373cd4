//! The independent reference of the verification: everything verify checks
//! the generated controllers against, rebuilt from the spec alone.
//!
//! This crate depends on the spec language (and nalgebra, clarabel) but not on
//! `synth` or `codegen`, so the compiler — not discipline — guarantees that no
//! number of the reference comes from the code under test: its own
//! discretization ([`discrete`]), plant simulator ([`plant`]), fractional weights
//! ([`fractional`]), QP rebuilt by rolling the model out ([`qp`]) and solved with
//! clarabel ([`solve`]), the reference MPC step ([`mpc`]), fuzzy layer ([`fuzzy`]),
//! LQR gain ([`lqr`]), steady-state Kalman filter ([`kalman`]), the steady state of a
//! reference ([`target`]), and the paper's spec transcribed by hand ([`fixture`]).
//! Section numbers (§) refer to `synth/MATH.md`.
#![deny(missing_docs)]

pub mod discrete;
pub mod error;
pub mod fixture;
pub mod fractional;
pub mod fuzzy;
pub mod kalman;
pub mod kind;
pub mod lqr;
pub mod mpc;
pub mod plant;
pub mod qp;
pub mod solve;
pub mod target;

pub use error::{Error, Result};
pub use kind::{ControllerKind, Status};
