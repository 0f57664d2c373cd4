//! `spec/vehicle_zoh.toml` at another prediction horizon: the scaling benchmark's specs
//! (written by `build.rs` for the compiled modules, and by `benches/scaling.rs` for the
//! synthesis times at horizons too long to compile).

use std::path::Path;

/// The spec text of `source` (`spec/vehicle_zoh.toml`, in `spec_dir`) at horizon `np`:
/// the name `vehicle_zoh_np<np>`, `prediction_horizon = np`, `control_horizon = np / 5`
/// (so `N_VAR` grows with `Np`), and the CSV road's path made absolute (the copy lives
/// elsewhere).
pub fn scaled(source: &str, np: usize, spec_dir: &Path) -> Result<String, String> {
    let mut out = String::new();
    let mut replaced = 0;
    for line in source.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        let new = match key {
            "name" if replaced == 0 => {
                replaced += 1;
                format!("name = \"vehicle_zoh_np{np}\"")
            }
            "prediction_horizon" => {
                replaced += 1;
                format!("prediction_horizon = {np}")
            }
            "control_horizon" => {
                replaced += 1;
                format!("control_horizon = {}", (np / 5).max(1))
            }
            "file" => {
                let rel = line
                    .split('"')
                    .nth(1)
                    .ok_or_else(|| format!("unquoted road file: {line}"))?;
                format!("file = {:?}", spec_dir.join(rel).display().to_string())
            }
            _ => line.to_string(),
        };
        out.push_str(&new);
        out.push('\n');
    }
    if replaced != 3 {
        return Err(
            "vehicle_zoh.toml: `name`, `prediction_horizon` or `control_horizon` not found".into(),
        );
    }
    Ok(out)
}
