//! What the development examples share: the sim-time limit from the first argument and the
//! default mission with `MASON_SEED=N` (and `MASON_TRIP_LOAD=K`, the UGV's bricks per trip, and
//! `MASON_SOLVER_ITERATIONS=K`, the rigid-body solver's iterations per step) applied, and the
//! fault schedule `MASON_FAULTS=FILE` names (the `[[fault]]` tables `mason run --faults` reads).

use std::collections::BTreeMap;

use mason_planner::mission::Mission;
use mason_sim::Fault;

/// The limit (first argument, else `default_limit_secs`) and the default mission on the seed
/// `MASON_SEED` names, if any.
pub fn limit_and_mission(default_limit_secs: f64) -> (f64, Mission) {
    let limit = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(default_limit_secs);
    let mut mission = Mission::default();
    if let Some(seed) = std::env::var("MASON_SEED").ok().and_then(|s| s.parse().ok()) {
        mission.seed = seed;
    }
    if let Some(load) = std::env::var("MASON_TRIP_LOAD").ok().and_then(|s| s.parse().ok()) {
        mission.planner.ugv_trip_load = load;
    }
    if let Some(k) = std::env::var("MASON_SOLVER_ITERATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        mission.simulation.solver_iterations = k;
    }
    (limit, mission)
}

/// The schedule in the file `MASON_FAULTS` names, or none.
pub fn faults() -> Vec<Fault> {
    let Ok(path) = std::env::var("MASON_FAULTS") else {
        return Vec::new();
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut script: BTreeMap<String, Vec<Fault>> =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    script.remove("fault").unwrap_or_default()
}
