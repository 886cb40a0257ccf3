//! Staged scenes of the default mission for image tests: vehicles put where a behaviour would
//! be (over the pile, beside the wall, facing the UGV pile) without running the autonomy, so
//! the pictures only change when the world or the renderer does.

use glam::{DQuat, DVec3};
use mason_planner::colour::{Colour, WallKind};
use mason_planner::mission::{AgentId, Mission};
use mason_sim::{BrickId, Frame, World};

pub fn uav1() -> AgentId {
    AgentId::new("uav1")
}

pub fn ugv1() -> AgentId {
    AgentId::new("ugv1")
}

/// The default mission's world at time zero.
pub fn default_world() -> World {
    World::new(&Mission::embedded_default().unwrap()).unwrap()
}

/// Puts a vehicle at `frame` and takes one step, so the tool and arm follow.
pub fn put(world: &mut World, agent: &AgentId, frame: Frame) {
    world.teleport_vehicle(agent, frame).unwrap();
    let dt = world.step_secs();
    world.step(dt).unwrap();
    // The UAV's motors are off: undo the one step of falling.
    world.teleport_vehicle(agent, frame).unwrap();
}

/// The first brick of `colour` in `pile`.
pub fn brick_of(world: &World, pile: WallKind, colour: Colour) -> BrickId {
    world
        .bricks()
        .iter()
        .find(|b| b.pile == pile && b.colour == colour)
        .map(|b| b.id)
        .unwrap()
}

/// uav1 level, `height_m` above a brick's top, offset in the brick's frame and turned by
/// `yaw_rad` from it: where its down camera aligns from.
pub fn uav_over_brick(world: &mut World, brick: BrickId, offset_m: DVec3, height_m: f64, yaw_rad: f64) {
    let pose = world.brick_frame(brick);
    let b = &world.bricks()[brick.0 as usize];
    let top = pose.transform_point(DVec3::new(offset_m.x, offset_m.y, b.size_m.z / 2.0));
    let yaw = mason_sim::bricks::brick_yaw(&pose) + yaw_rad;
    // The down camera is 0.12 m below the body origin.
    let body = top + DVec3::Z * (height_m + 0.12);
    put(world, &uav1(), Frame::yaw(body, yaw));
}

fn first_run_slots(world: &World) -> Vec<mason_planner::layout::Slot> {
    world
        .layout()
        .slots
        .iter()
        .filter(|s| s.wall == WallKind::Uav && s.run == 1 && s.layer == 1)
        .cloned()
        .collect()
}

/// The first `n` slots of the UAV wall's first run and layer filled with bricks moved there
/// from the pile, then a simulated second for them to settle and count as placed.
pub fn fill_wall(world: &mut World, n: usize) {
    fill_wall_last_off(world, n, 0.0);
}

/// As [`fill_wall`], the last brick laid `across_m` to the left of the run's line (a channel
/// leaves a brick 2.5 cm either way).
pub fn fill_wall_last_off(world: &mut World, n: usize, across_m: f64) {
    let mut used = Vec::new();
    let across = world
        .layout()
        .run(WallKind::Uav, 1)
        .unwrap()
        .dir
        .perp()
        .extend(0.0)
        * across_m;
    for (i, slot) in first_run_slots(world).iter().take(n).enumerate() {
        let brick = world
            .bricks()
            .iter()
            .find(|b| b.pile == WallKind::Uav && b.colour == slot.colour && !used.contains(&b.id))
            .map(|b| b.id)
            .unwrap();
        used.push(brick);
        let off = if i + 1 == n { across } else { DVec3::ZERO };
        let to = Frame::new(
            slot.pose.p_m + DVec3::Z * 0.005 + off,
            DQuat::from_rotation_z(slot.pose.yaw_rad),
        );
        world.teleport_brick(brick, to).unwrap();
    }
    world.run_until(world.time_secs() + 1.0).unwrap();
}

/// uav1 `height_m` above slot `n` of the first run and layer, its side camera looking back at
/// the slot before (or the channel's start).
pub fn uav_above_slot(world: &mut World, n: usize, height_m: f64) {
    let run = world.layout().run(WallKind::Uav, 1).unwrap().clone();
    let slots = first_run_slots(world);
    let next = &slots[n.min(slots.len() - 1)];
    let dir = run.dir.extend(0.0);
    // The side camera looks along the body's +y, 70 degrees down: body +y points back along
    // the run, and the body stands ahead of the edge by the camera's horizontal reach.
    let edge = run.point(next.start_m, 0.0);
    let ahead = height_m / 70f64.to_radians().tan();
    let body_y = -dir;
    let yaw = body_y.y.atan2(body_y.x) - std::f64::consts::FRAC_PI_2;
    let body = edge + dir * ahead + DVec3::Z * height_m;
    put(world, &uav1(), Frame::yaw(body, yaw));
}

/// [`fill_wall`] then [`uav_above_slot`] for the next slot.
pub fn uav_at_wall(world: &mut World, n: usize, height_m: f64) {
    fill_wall(world, n);
    uav_above_slot(world, n, height_m);
}

/// ugv1 `distance_m` in front of the UGV pile's first block, facing it.
pub fn ugv_facing_pile(world: &mut World, distance_m: f64) {
    let brick = brick_of(
        world,
        WallKind::Ugv,
        world
            .bricks()
            .iter()
            .find(|b| b.pile == WallKind::Ugv)
            .unwrap()
            .colour,
    );
    let target = world.brick_frame(brick).p_m;
    let pile = &world.mission().ugv_pile;
    let centre = pile.centre_m.extend(0.0);
    let away = (target - centre).truncate().normalize_or(glam::DVec2::NEG_Y);
    let from = (target.truncate() + away * distance_m).extend(0.0);
    let facing = (target - from).truncate();
    put(world, &ugv1(), Frame::yaw(from, facing.y.atan2(facing.x)));
}
