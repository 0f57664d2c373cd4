//! The host: lines on stdout, no instruction counts.

use std::io::{BufWriter, Stdout, Write};

use super::{Cost, opaque};
use crate::replay::Line;

/// Buffered stdout.
pub struct Platform {
    out: BufWriter<Stdout>,
}

impl Platform {
    /// Always available on the host.
    pub fn new() -> Option<Self> {
        Some(Platform {
            out: BufWriter::new(std::io::stdout()),
        })
    }
    /// Print one line.
    pub fn print(&mut self, line: &Line) {
        let _ = self.out.write_all(line.as_bytes());
    }
    /// Whether [`Platform::measure`] counts instructions.
    pub fn measures(&self) -> bool {
        false
    }
    /// Run `f` (not measured on the host).
    pub fn measure<R>(&mut self, f: impl FnOnce() -> R) -> (R, Cost) {
        (opaque(f), Cost::NotMeasured)
    }
    /// Nothing to calibrate on the host.
    pub fn calibrate(&mut self) -> bool {
        true
    }
    /// End the program: status 0 when `ok`.
    pub fn exit(mut self, ok: bool) -> ! {
        let _ = self.out.flush();
        std::process::exit(if ok { 0 } else { 1 })
    }
}
