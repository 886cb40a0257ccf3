//! A fault schedule's file: `[[fault]]` tables in TOML, as `assets/faults/example.toml`.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultScript {
    #[serde(default)]
    fault: Vec<mason_sim::Fault>,
}

/// The faults of a fault script's text; `name` is the file its errors name, located
/// `file:line:col`.
pub fn parse_faults(text: &str, name: &str) -> anyhow::Result<Vec<mason_sim::Fault>> {
    let script: FaultScript = toml::from_str(text).map_err(|e| {
        let (line, col) = e
            .span()
            .map_or((1, 1), |s| mason_planner::mission::line_column(text, s.start));
        anyhow::anyhow!("{name}:{line}:{col}: {}", e.message().trim())
    })?;
    Ok(script.fault)
}
