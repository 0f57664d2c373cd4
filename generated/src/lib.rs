//! Controllers emitted by `synth build` from the specs in `spec/`: one module per spec,
//! standalone (`::core` only, no allocation, no panics, bounded loops). Their API is
//! described in `codegen/API.md`. Do not edit the modules by hand: regenerate them.
#![no_std]
#![deny(missing_docs, warnings)]

pub mod fixture_lqr;
pub mod fixture_plain;
pub mod mass_spring;
pub mod vehicle;
pub mod vehicle_zoh;
