//! A whole default trial headless: the ground station, the simulated link, the onboard autonomy
//! of three UAVs and the UGV with the oracle perception, and the rigid-body world, for the
//! rules' 30 minutes. Reports simulated seconds per wall-clock second, against the bare world
//! stepped with its vehicles idle for the same sim time in the same run (what the autonomy and
//! the station add).
//!
//! `cargo bench -p mason-sim --bench trial` (release; one core: nothing here is parallel).

use std::time::Instant;

use mason_planner::mission::Mission;
use mason_sim::{Trial, World};

fn main() {
    let mission = Mission::default();
    let limit = mission.rules.time_limit_secs;

    let mut world = World::new(&mission).unwrap_or_else(|e| panic!("{e}"));
    let start = Instant::now();
    let mut t = 0.0;
    while t < limit {
        world.step(0.1).unwrap_or_else(|e| panic!("{e}"));
        t += 0.1;
    }
    let idle = limit / start.elapsed().as_secs_f64();

    let mut trial = Trial::new(&mission, Vec::new()).unwrap_or_else(|e| panic!("{e}"));
    let start = Instant::now();
    let report = trial.run(limit, |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let wall = start.elapsed().as_secs_f64();
    let factor = report.sim_time_secs / wall;

    println!("full default trial, seed {}, {limit} s simulated:", mission.seed);
    println!("  trial (station, link, autonomy, world): {factor:8.1} sim s per wall s ({wall:.1} s wall)");
    println!("  bare world, vehicles idle, same sim time: {idle:8.1} sim s per wall s");
    println!("  the trial costs {:.2}x the bare world", idle / factor);
    println!(
        "  outcome: {} points, UAV wall {}/{}, UGV wall {}/{}",
        report.points,
        report.placed_uav_wall,
        report.expected_uav_wall,
        report.placed_ugv_wall,
        report.expected_ugv_wall
    );
}
