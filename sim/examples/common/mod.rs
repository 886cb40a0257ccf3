//! What the development examples share: the sim-time limit from the first argument and the
//! default mission with `MASON_SEED=N` (and `MASON_TRIP_LOAD=K`, the UGV's bricks per trip) applied.

use mason_planner::mission::Mission;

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
    (limit, mission)
}
