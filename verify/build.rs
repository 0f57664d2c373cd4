//! Exercises the build-script route of `synth::pipeline`: the state-space
//! example is generated into OUT_DIR at build time, and `tests/build_rs.rs`
//! checks it against the checked-in module.

fn main() {
    let spec = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../spec/examples/state_space.toml"
    );
    if let Err(e) = synth::pipeline::compile_to_out_dir(spec) {
        panic!("{e}");
    }
}
