//! Stepping the default world: all 91 bricks, three UAVs flying between the piles and the
//! walls, the UGV driving. Reports simulated seconds per wall-clock second (the real-time
//! factor), against the same world with every vehicle idle, measured in the same run.
//!
//! `cargo bench -p mason-sim --bench world` (release).

use std::time::Instant;

use glam::DVec3;
use mason_planner::mission::{AgentId, Mission};
use mason_sim::World;
use mason_sim::uav::UavSetpoint;

const SIM_SECS: f64 = 60.0;

fn active(w: &mut World, t: f64) {
    // Each UAV shuttles between two points at 5 m; the UGV drives a slow circle.
    for (k, name) in ["uav1", "uav2", "uav3"].iter().enumerate() {
        let phase = ((t / 12.0).floor() as usize + k) % 2;
        let x = if phase == 0 { 12.0 } else { 34.0 };
        let p = DVec3::new(x, 12.0 + 8.0 * k as f64, 5.0 + 2.0 * k as f64);
        w.command_uav(
            &AgentId::new(name),
            UavSetpoint::Position { p_m: p, yaw_rad: 0.0 },
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }
    w.command_drive(&AgentId::new("ugv1"), 0.8, 0.3)
        .unwrap_or_else(|e| panic!("{e}"));
}

fn run(with_vehicles: bool) -> (f64, u64) {
    let mut w = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    let start = Instant::now();
    let mut t = 0.0;
    while t < SIM_SECS {
        if with_vehicles {
            active(&mut w, t);
        }
        w.step(0.1).unwrap_or_else(|e| panic!("{e}"));
        t += 0.1;
    }
    (SIM_SECS / start.elapsed().as_secs_f64(), w.steps())
}

fn main() {
    let (idle, steps) = run(false);
    let (busy, _) = run(true);
    println!("world step, default mission, {steps} steps of {SIM_SECS} s simulated:");
    println!("  idle (bricks at rest, vehicles off): {idle:8.1} sim s per wall s");
    println!("  active (3 UAVs flying, UGV driving): {busy:8.1} sim s per wall s");
    println!("  active costs {:.2}x the idle world", idle / busy);
}
