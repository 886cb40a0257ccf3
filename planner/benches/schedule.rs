//! One scheduling decision (a free agent's task query, answered with a pick) on the default
//! mission with 4 agents, and on a large synthetic mission with 100 agents and about 1,000 slots.
//! Each iteration is one query from the same agent; the station first takes back the agent's
//! previous task (a vehicle that asks again has lost it), so every decision starts from the same
//! state and includes that release. Run with `cargo bench -p mason-planner`.

use std::hint::black_box;
use std::time::Instant;

use glam::{DVec2, DVec3};
use mason_planner::messages::{Telemetry, ToStation, ToVehicle};
use mason_planner::mission::{AgentId, PileRow, Vehicle, WallChannel};
use mason_planner::{Colour, GroundStation, Mission, Pattern};

fn station_for(mission: &Mission) -> GroundStation {
    let mut station = GroundStation::new(mission).unwrap_or_else(|e| panic!("{e}"));
    for (id, v) in &mission.vehicles {
        let telemetry = Telemetry {
            position_m: v.start_m.extend(0.0),
            velocity_mps: DVec3::ZERO,
            yaw_rad: 0.0,
            carrying: Vec::new(),
            stopped: false,
        };
        station.handle(
            0.0,
            ToStation::Telemetry {
                agent: id.clone(),
                telemetry,
            },
        );
    }
    station
}

fn large_mission() -> Mission {
    let mut m = Mission::default();
    m.planner.exploration.layout_known = true;
    m.arena.size_m = DVec3::new(1000.0, 200.0, 20.0);
    m.uav_wall.base_centre_m = DVec2::new(500.0, 150.0);
    m.uav_wall.channels = vec![
        WallChannel {
            length_m: 4.0,
            top_width_m: 0.4,
            bottom_width_m: 0.25,
            depth_m: 0.1
        };
        143
    ];
    m.uav_wall.layers = 1;
    m.uav_wall.orange_channel = 143;
    m.uav_pile.rows = Colour::ALL
        .iter()
        .map(|&colour| PileRow { colour, count: 600 })
        .collect();
    m.pattern = Pattern::generate(1, &m.pattern_spec());
    m.vehicles = (1..=100)
        .map(|i| {
            let vehicle = Vehicle {
                preset: "heavy-lift".into(),
                start_m: DVec2::new(5.0 * f64::from(i), 5.0),
                start_yaw_deg: 0.0,
            };
            (AgentId::new(&format!("uav{i}")), vehicle)
        })
        .collect();
    m
}

/// Mean time of one decision in microseconds, over `iterations` after a warm-up.
fn time_decision(station: &mut GroundStation, agent: &AgentId, iterations: u32) -> f64 {
    let decide = |station: &mut GroundStation| {
        let out = station.handle(1.0, ToStation::TaskQuery { agent: agent.clone() });
        let Some(ToVehicle::Assign { .. }) = out.first().map(|e| &e.message) else {
            panic!("no assignment: {out:?}");
        };
        black_box(out);
    };
    for _ in 0..iterations / 10 {
        decide(station);
    }
    let start = Instant::now();
    for _ in 0..iterations {
        decide(station);
    }
    start.elapsed().as_secs_f64() * 1e6 / f64::from(iterations)
}

fn main() {
    let mut small = Mission::default();
    small.planner.exploration.layout_known = true;
    let mut station = station_for(&small);
    let slots = station.layout().slots.len();
    let us = time_decision(&mut station, &AgentId::new("uav1"), 20_000);
    println!(
        "decision, default mission ({} agents, {slots} slots): {us:.2} us (goal 20 us)",
        small.vehicles.len()
    );

    let large = large_mission();
    let mut station = station_for(&large);
    let slots = station.layout().slots.len();
    let us = time_decision(&mut station, &AgentId::new("uav50"), 500);
    println!(
        "decision, large mission ({} agents, {slots} slots): {us:.2} us = {:.3} ms (goal 1 ms)",
        large.vehicles.len(),
        us / 1000.0
    );
}
