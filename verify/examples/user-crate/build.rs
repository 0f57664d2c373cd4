//! Generates the controller of `spec/suv.toml` into OUT_DIR at build time.

fn main() {
    if let Err(e) = synth::pipeline::compile_to_out_dir("spec/suv.toml") {
        panic!("{e}");
    }
}
