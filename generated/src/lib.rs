//! Controllers emitted by `synth build` from the specs in `spec/`: one module per spec,
//! standalone (`::core` only, no allocation, no panics, bounded loops). Their API is
//! described in `codegen/API.md`. Do not edit the modules by hand: regenerate them.
#![no_std]
#![deny(missing_docs, warnings)]

#[rustfmt::skip] pub mod fixture_lqr;
#[rustfmt::skip] pub mod fixture_plain;
#[rustfmt::skip] pub mod mass_spring;
#[rustfmt::skip] pub mod vehicle;
#[rustfmt::skip] pub mod vehicle_f32;
#[rustfmt::skip] pub mod vehicle_tuned;
#[rustfmt::skip] pub mod vehicle_zoh;
#[rustfmt::skip] pub mod vehicle_zoh_f32;
