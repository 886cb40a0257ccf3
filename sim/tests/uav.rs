//! The quadrotor in the physics world: hover, loop step responses, speed limits and payload.

// clippy's test allowance covers `#[test]` functions, not the helpers beside them; a failure
// in a helper is a failed test all the same.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::DVec3;
use mason_planner::mission::{AgentId, Mission, VehicleModel, iris};
use mason_sim::uav::UavSetpoint;
use mason_sim::{Frame, World};

fn uav1() -> AgentId {
    AgentId::new("uav1")
}

fn quiet_mission() -> Mission {
    let mut m = Mission::default();
    m.simulation.gps_sigma_xy_m = 0.0;
    m.simulation.gps_sigma_z_m = 0.0;
    m
}

/// A world with uav1 hovering at `at` after a few seconds of position hold.
fn hovering(mission: &Mission, at: DVec3) -> World {
    let mut w = World::new(mission).unwrap();
    w.teleport_vehicle(&uav1(), Frame::yaw(at, 0.0)).unwrap();
    w.command_uav(
        &uav1(),
        UavSetpoint::Position {
            p_m: at,
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    w.step(6.0).unwrap();
    w
}

#[test]
fn hover_thrust_and_throttle_match_the_parameters() {
    let m = quiet_mission();
    let at = DVec3::new(25.0, 20.0, 5.0);
    let w = hovering(&m, at);
    let u = w.uav(&uav1()).unwrap();
    let model = &u.model;
    let weight = model.mass_kg * mason_sim::GRAVITY;
    assert!(
        (u.thrust_n() - weight).abs() / weight < 0.01,
        "thrust {} vs weight {weight}",
        u.thrust_n()
    );
    let hover_w = (weight / (model.rotors.len() as f64 * model.thrust_coef)).sqrt();
    let throttle = hover_w / model.max_rotor_speed_rad_s;
    assert!(
        (u.throttle() - throttle).abs() < 0.01,
        "throttle {} vs {throttle}",
        u.throttle()
    );
    let p = w.vehicle_frame(&uav1()).unwrap().p_m;
    assert!(p.distance(at) < 0.05, "holds its position: {p}");
}

#[test]
fn velocity_step_response_rises_without_large_overshoot() {
    let m = quiet_mission();
    let mut w = hovering(&m, DVec3::new(10.0, 10.0, 6.0));
    let target = 3.0;
    w.command_uav(
        &uav1(),
        UavSetpoint::Velocity {
            v_mps: DVec3::new(target, 0.0, 0.0),
            yaw_rate_rad_s: 0.0,
        },
    )
    .unwrap();
    let (mut rise, mut peak) = (None, 0.0f64);
    let start = w.time_secs();
    for _ in 0..(4.0 / w.step_secs()) as usize {
        w.step(w.step_secs()).unwrap();
        let v = w.vehicle_velocity(&uav1()).unwrap().x;
        peak = peak.max(v);
        if rise.is_none() && v >= 0.9 * target {
            rise = Some(w.time_secs() - start);
        }
    }
    let v = w.vehicle_velocity(&uav1()).unwrap();
    let rise = rise.expect("reaches 90 % of the set point");
    assert!(rise < 2.0, "rise time {rise} s");
    assert!(peak < target * 1.2, "overshoot: peak {peak}");
    assert!((v.x - target).abs() < 0.05 * target, "settles: {v}");
    assert!(v.z.abs() < 0.1, "keeps its height: {v}");
}

#[test]
fn attitude_loop_follows_a_yaw_step_and_the_demanded_tilt() {
    let m = quiet_mission();
    let at = DVec3::new(10.0, 10.0, 6.0);
    let mut w = hovering(&m, at);
    let target = 90f64.to_radians();
    w.command_uav(
        &uav1(),
        UavSetpoint::Position {
            p_m: at,
            yaw_rad: target,
        },
    )
    .unwrap();
    let mut worst_overshoot = 0.0f64;
    let mut settled_at = None;
    let start = w.time_secs();
    for _ in 0..(7.0 / w.step_secs()) as usize {
        w.step(w.step_secs()).unwrap();
        let yaw = mason_sim::bricks::brick_yaw(&w.vehicle_frame(&uav1()).unwrap());
        worst_overshoot = worst_overshoot.max(yaw - target);
        let err = (yaw - target).abs();
        if err < 2f64.to_radians() {
            settled_at.get_or_insert(w.time_secs() - start);
        } else {
            settled_at = None;
        }
    }
    let settled = settled_at.expect("settles within 2 degrees");
    assert!(settled < 5.0, "yaw settles after {settled} s");
    assert!(
        worst_overshoot < 10f64.to_radians(),
        "overshoot {} deg",
        worst_overshoot.to_degrees()
    );

    // Roll and pitch: while the set point ramps to a sideways speed, the demanded thrust
    // direction is steady and the body follows it.
    w.command_uav(
        &uav1(),
        UavSetpoint::Velocity {
            v_mps: DVec3::new(0.0, 4.0, 0.0),
            yaw_rate_rad_s: 0.0,
        },
    )
    .unwrap();
    w.step(1.0).unwrap();
    let u = w.uav(&uav1()).unwrap();
    let a = u.trace.a_sp_mps2;
    let demanded = (a + DVec3::Z * mason_sim::GRAVITY).normalize();
    let actual = w.vehicle_frame(&uav1()).unwrap().q * DVec3::Z;
    assert!(
        demanded.truncate().length() > 0.1,
        "a real tilt demand: {demanded}"
    );
    assert!(
        demanded.angle_between(actual) < 3f64.to_radians(),
        "{demanded} vs {actual}"
    );
}

#[test]
fn the_15_kmh_rule_and_climb_limits_hold() {
    let m = quiet_mission();
    let mut w = hovering(&m, DVec3::new(5.0, 20.0, 4.0));
    w.command_uav(
        &uav1(),
        UavSetpoint::Position {
            p_m: DVec3::new(45.0, 20.0, 12.0),
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    let (mut top_h, mut top_up) = (0.0f64, 0.0f64);
    for _ in 0..(12.0 / w.step_secs()) as usize {
        w.step(w.step_secs()).unwrap();
        let v = w.vehicle_velocity(&uav1()).unwrap();
        top_h = top_h.max(v.truncate().length());
        top_up = top_up.max(v.z);
    }
    let limit = 15.0 / 3.6;
    assert!(
        top_h <= limit * 1.01,
        "horizontal {top_h} m/s over the limit {limit}"
    );
    assert!(top_h > limit * 0.95, "cruises near the limit: {top_h}");
    assert!(top_up <= 3.0 * 1.1, "climb {top_up}");
}

#[test]
fn a_payload_needs_more_thrust_and_the_iris_cannot_lift_orange() {
    let m = quiet_mission();
    let at = DVec3::new(20.0, 20.0, 3.0);
    let mut w = hovering(&m, at);
    let empty = w.uav(&uav1()).unwrap().thrust_n();
    // Hang an orange brick under the gripper: put it at the pad and switch the magnet on.
    let orange = w
        .bricks()
        .iter()
        .find(|b| b.colour == mason_planner::colour::Colour::Orange)
        .unwrap()
        .id;
    let face = at - DVec3::Z * w.uav(&uav1()).unwrap().model.gripper_offset_m;
    let h = w.bricks()[orange.0 as usize].size_m.z;
    w.teleport_brick(orange, Frame::yaw(face - DVec3::Z * (h / 2.0 + 0.005), 0.0))
        .unwrap();
    w.set_magnet(&uav1(), true).unwrap();
    w.step(0.02).unwrap();
    assert!(matches!(
        w.magnet_status(&uav1()).unwrap(),
        mason_sim::magnet::MagnetStatus::Holding { .. }
    ));
    w.step(6.0).unwrap();
    let laden = w.uav(&uav1()).unwrap().thrust_n();
    let brick_weight = 2.0 * mason_sim::GRAVITY;
    assert!(
        (laden - empty - brick_weight).abs() / brick_weight < 0.05,
        "{empty} -> {laden}"
    );
    let p = w.vehicle_frame(&uav1()).unwrap().p_m;
    assert!(p.distance(at) < 0.1, "heavy-lift holds with orange: {p}");

    // The same with the true IRIS: it sinks.
    let mut m = quiet_mission();
    m.presets.insert("iris".into(), VehicleModel::Uav(iris()));
    m.vehicles.get_mut(&uav1()).unwrap().preset = "iris".into();
    let mut w = hovering(&m, at);
    let face = at - DVec3::Z * w.uav(&uav1()).unwrap().model.gripper_offset_m;
    w.teleport_brick(orange, Frame::yaw(face - DVec3::Z * (h / 2.0 + 0.005), 0.0))
        .unwrap();
    w.set_magnet(&uav1(), true).unwrap();
    w.step(3.0).unwrap();
    let p = w.vehicle_frame(&uav1()).unwrap().p_m;
    assert!(p.z < at.z - 1.0, "IRIS cannot hold an orange brick: {p}");
}
