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

const RUNS: usize = 5;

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

    // The machines this runs on are shared and their speed wanders by a tenth or more from
    // one run to the next: the trial runs five times, and the median is the figure.
    let mut factors = Vec::new();
    let mut report = None;
    for _ in 0..RUNS {
        let mut trial = Trial::new(&mission, Vec::new()).unwrap_or_else(|e| panic!("{e}"));
        let start = Instant::now();
        let r = trial.run(limit, |_| {}).unwrap_or_else(|e| panic!("{e}"));
        factors.push(r.sim_time_secs / start.elapsed().as_secs_f64());
        report = Some(r);
    }
    let report = report.unwrap_or_else(|| unreachable!());
    let mut sorted = factors.clone();
    sorted.sort_by(f64::total_cmp);
    let factor = sorted[RUNS / 2];
    let wall = report.sim_time_secs / factor;
    println!("full default trial, seed {}, {limit} s simulated:", mission.seed);
    println!(
        "  trial (station, link, autonomy, world): {factor:8.1} sim s per wall s, median of {RUNS} ({wall:.1} s wall)"
    );
    let each: Vec<String> = factors.iter().map(|f| format!("{f:.1}")).collect();
    println!("    each run: {}", each.join(", "));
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
