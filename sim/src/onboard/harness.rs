//! For the onboard computer's unit tests: a vehicle of the default world with its onboard
//! computer, stepped with the world while nobody answers it.

use glam::DVec2;
use mason_planner::messages::ToStation;
use mason_planner::mission::{AgentId, Mission, VehicleModel};

use super::{Ctx, Machine, Onboard, uav, ugv};
use crate::world::World;

/// The default world, its oracle, and `agent`'s onboard computer with the telemetry period and
/// link time-out given, at the vehicle's start (returned).
pub fn onboard_at_start(
    agent: &str,
    period: f64,
    link_timeout: f64,
) -> (World, crate::Oracle, Onboard, DVec2) {
    let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    let oracle = crate::Oracle::new(&world);
    let agent = AgentId::new(agent);
    let machine = match world.mission().model(&agent).cloned() {
        Some(VehicleModel::Ugv(model)) => Machine::Ugv(ugv::UgvMachine::new(model)),
        Some(VehicleModel::Uav(model)) => Machine::Uav(uav::UavMachine::new(model)),
        None => panic!("{agent} is not on the roster"),
    };
    let home = world
        .vehicle_frame(&agent)
        .unwrap_or_else(|e| panic!("{e}"))
        .p_m
        .truncate();
    let onboard = Onboard::new(agent, machine, home, period, link_timeout);
    (world, oracle, onboard, home)
}

/// Steps `onboard` and the world to `until`, its messages to the station into `out`.
pub fn run_to(
    world: &mut World,
    onboard: &mut Onboard,
    oracle: &mut crate::Oracle,
    out: &mut Vec<ToStation>,
    until: f64,
) {
    let layout = world.layout().clone();
    let dt = world.step_secs();
    while world.time_secs() < until {
        let mut ctx = Ctx {
            now: world.time_secs(),
            dt,
            world: &mut *world,
            perception: &mut *oracle,
            layout: &layout,
            out: &mut *out,
        };
        onboard.step(&mut ctx).unwrap_or_else(|e| panic!("{e}"));
        world.step(dt).unwrap_or_else(|e| panic!("{e}"));
    }
}
