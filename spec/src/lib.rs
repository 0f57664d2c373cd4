//! The controller-spec language.
//!
//! A spec is a TOML file (see `spec/README.md` for every key); [`parse_str`]
//! and [`load`] turn it into a validated [`model::Spec`] or a list of located
//! [`Diagnostic`]s — all of them, not just the first.

pub mod model;

pub use model::*;
