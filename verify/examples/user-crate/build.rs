//! Generates the controller of `spec/suv.toml` into OUT_DIR at build time: the design's
//! warnings appear as cargo warnings, a spec error fails the build with its location.

fn main() {
    synth::pipeline::BuildScript::new("spec/suv.toml").run_or_exit();
}
