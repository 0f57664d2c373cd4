//! Generated controllers.
#![no_std]
