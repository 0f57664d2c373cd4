//! A crate that embeds the controller of its own spec (`spec/suv.toml`),
//! generated at build time (see `build.rs`): the module `suv`.

include!(concat!(env!("OUT_DIR"), "/suv.rs"));

/// The text of the module as compiled, for `verify::embedded::Suite::new`
/// (which refuses a module that is not what the spec generates).
pub const SUV_SOURCE: &str = include_str!(concat!(env!("OUT_DIR"), "/suv.rs"));
