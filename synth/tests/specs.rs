//! `synthesize` on the example specs of the repository.

use std::path::Path;
use synth::ir::Severity;

fn load(rel: &str) -> spec::Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    spec::load(&path).unwrap_or_else(|e| panic!("{rel}: {e:?}"))
}

#[test]
fn print_summaries() {
    for rel in [
        "spec/vehicle.toml",
        "spec/vehicle_zoh.toml",
        "spec/examples/state_space.toml",
    ] {
        let s = load(rel);
        match synth::synthesize(&s, rel) {
            Ok(ir) => println!("{}", synth::summary(&s, &ir)),
            Err(e) => println!("{rel}: ERROR {e}"),
        }
    }
    let _ = Severity::Info;
}
