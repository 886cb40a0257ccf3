//! The physical world: piles at rest, bricks in channels, the magnet, the UGV and its arm,
//! determinism, and the ledger.

// clippy's test allowance covers `#[test]` functions, not the helpers beside them; a failure
// in a helper is a failed test all the same.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DVec2, DVec3};
use mason_planner::colour::{Colour, WallKind};
use mason_planner::mission::{AgentId, Mission};
use mason_sim::magnet::MagnetStatus;
use mason_sim::uav::UavSetpoint;
use mason_sim::{BrickId, BrickState, Frame, World, WorldEventKind};

fn agent(name: &str) -> AgentId {
    AgentId::new(name)
}

fn world() -> World {
    World::new(&Mission::default()).unwrap()
}

fn first(w: &World, colour: Colour, pile: WallKind) -> BrickId {
    w.bricks()
        .iter()
        .find(|b| b.colour == colour && b.pile == pile)
        .unwrap()
        .id
}

#[test]
fn the_default_world_has_every_brick_in_its_pile() {
    let w = world();
    assert_eq!(w.bricks().len(), 91);
    let b = w.balance();
    assert_eq!((b.in_pile, b.total()), (91, 91));
    assert_eq!(w.vehicles().len(), 4);
    // Real sizes and masses.
    let orange = &w.bricks()[first(&w, Colour::Orange, WallKind::Uav).0 as usize];
    assert_eq!(orange.size_m, DVec3::new(1.8, 0.2, 0.2));
    assert_eq!(orange.plates.len(), 3);
    let body = &w.bodies()[orange.body];
    assert!((body.mass() - 2.0).abs() < 1e-5);
}

#[test]
fn piles_stand_still_for_a_simulated_minute() {
    let mut w = world();
    let start: Vec<Frame> = w.bricks().iter().map(|b| w.brick_frame(b.id)).collect();
    w.step(60.0).unwrap();
    let worst = w
        .bricks()
        .iter()
        .zip(&start)
        .map(|(b, s)| w.brick_frame(b.id).p_m.distance(s.p_m))
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "a pile brick moved {worst} m");
    assert_eq!(w.balance().in_pile, 91);
}

#[test]
fn a_brick_dropped_in_a_channel_comes_to_rest_inside_it() {
    for (offset_m, skew_rad, flat) in [(0.01, 0.02, true), (0.06, 0.1, false), (-0.04, -0.05, false)] {
        let mut w = world();
        let run = w.layout().run(WallKind::Uav, 2).unwrap().clone();
        let channel = w.mission().uav_wall.channels[1].clone();
        let id = first(&w, Colour::Green, WallKind::Uav);
        let side = run.dir.perp().extend(0.0);
        w.teleport_brick(
            id,
            Frame::yaw(run.point(1.0, 0.4) + side * offset_m, run.yaw_rad() + skew_rad),
        )
        .unwrap();
        w.step(4.0).unwrap();
        let f = w.brick_frame(id);
        let across = (f.p_m - run.start_m).dot(side);
        let b = &w.bricks()[id.0 as usize];
        let floor = run.start_m.z + b.size_m.z / 2.0;
        assert!(
            across.abs() <= (channel.top_width_m - b.size_m.y) / 2.0,
            "{offset_m}: {across} m off the axis is outside the channel"
        );
        assert!(
            f.p_m.z >= floor - 0.01 && f.p_m.z <= floor + channel.depth_m,
            "{offset_m}: z {}",
            f.p_m.z
        );
        let body = &w.bodies()[b.body];
        assert!(body.linvel().length() < 0.02, "{offset_m}: still moving");
        if flat {
            assert!(
                (f.p_m.z - floor).abs() < 0.005,
                "lies flat on the floor: z {}",
                f.p_m.z
            );
            assert!(
                across.abs() <= (channel.bottom_width_m - b.size_m.y) / 2.0 + 0.005,
                "{across}"
            );
        }
    }
}

/// Puts uav1 hovering with its gripper face `gap_m` above `face_target`.
fn hover_over(w: &mut World, face_target: DVec3, gap_m: f64) {
    let off = w.uav(&agent("uav1")).unwrap().model.gripper_offset_m;
    let p = face_target + DVec3::Z * (off + gap_m);
    w.teleport_vehicle(&agent("uav1"), Frame::yaw(p, 0.0)).unwrap();
    w.command_uav(&agent("uav1"), UavSetpoint::Position { p_m: p, yaw_rad: 0.0 })
        .unwrap();
}

fn plate_top(w: &World, id: BrickId, along_m: f64) -> DVec3 {
    let b = &w.bricks()[id.0 as usize];
    w.brick_frame(id)
        .transform_point(DVec3::new(along_m, 0.0, b.size_m.z / 2.0))
}

#[test]
fn the_magnet_grips_only_on_a_plate() {
    let uav1 = agent("uav1");
    // Between the orange brick's plates: steel-free, so nothing holds.
    let mut w = world();
    let orange = first(&w, Colour::Orange, WallKind::Uav);
    let top = plate_top(&w, orange, 0.4);
    hover_over(&mut w, top, 0.005);
    w.set_magnet(&uav1, true).unwrap();
    w.step(0.5).unwrap();
    assert_eq!(w.magnet_status(&uav1).unwrap(), MagnetStatus::On);
    // Over the end plate (at +0.805 m) it grips, and reports which plate.
    let mut w = world();
    let top = plate_top(&w, orange, 0.805);
    hover_over(&mut w, top, 0.005);
    w.set_magnet(&uav1, true).unwrap();
    w.step(0.1).unwrap();
    assert_eq!(
        w.magnet_status(&uav1).unwrap(),
        MagnetStatus::Holding { brick: orange }
    );
    let attached = w.drain_events().into_iter().find_map(|e| match e.kind {
        WorldEventKind::Attached { plate, .. } => Some(plate),
        _ => None,
    });
    assert!(attached.is_some_and(|p| w.bricks()[orange.0 as usize].plates[p].offset_m > 0.8));
    assert_eq!(
        w.bricks()[orange.0 as usize].state,
        BrickState::Gripped { agent: uav1.clone() }
    );
    // Too far above the plate: no grip.
    let mut w = world();
    let red = first(&w, Colour::Red, WallKind::Uav);
    let top = plate_top(&w, red, 0.0);
    hover_over(&mut w, top, 0.1);
    w.set_magnet(&uav1, true).unwrap();
    w.step(0.3).unwrap();
    assert_eq!(w.magnet_status(&uav1).unwrap(), MagnetStatus::On);
}

#[test]
fn a_failed_attach_is_reported_and_a_new_cycle_grips() {
    let uav1 = agent("uav1");
    let mut w = world();
    let red = first(&w, Colour::Red, WallKind::Uav);
    let top = plate_top(&w, red, 0.0);
    hover_over(&mut w, top, 0.005);
    w.fail_next_attach(&uav1).unwrap();
    w.set_magnet(&uav1, true).unwrap();
    w.step(0.2).unwrap();
    assert_eq!(
        w.magnet_status(&uav1).unwrap(),
        MagnetStatus::Failed { brick: red }
    );
    assert!(
        w.drain_events()
            .iter()
            .any(|e| matches!(e.kind, WorldEventKind::AttachFailed { brick, .. } if brick == red))
    );
    assert!(matches!(
        w.bricks()[red.0 as usize].state,
        BrickState::InPile { .. }
    ));
    w.set_magnet(&uav1, false).unwrap();
    w.step(0.05).unwrap();
    w.set_magnet(&uav1, true).unwrap();
    w.step(0.1).unwrap();
    assert_eq!(
        w.magnet_status(&uav1).unwrap(),
        MagnetStatus::Holding { brick: red }
    );
}

#[test]
fn a_uav_picks_carries_and_drops_a_brick() {
    let uav1 = agent("uav1");
    let mut w = world();
    let blue = first(&w, Colour::Blue, WallKind::Uav);
    let top = plate_top(&w, blue, 0.0);
    hover_over(&mut w, top, 1.0);
    w.step(3.0).unwrap();
    w.set_magnet(&uav1, true).unwrap();
    // Descend slowly until the magnet holds, as the seed's area law would.
    let mut t = 0.0;
    while !matches!(w.magnet_status(&uav1).unwrap(), MagnetStatus::Holding { .. }) {
        w.command_uav(
            &uav1,
            UavSetpoint::Velocity {
                v_mps: DVec3::new(0.0, 0.0, -0.3),
                yaw_rate_rad_s: 0.0,
            },
        )
        .unwrap();
        w.step(0.05).unwrap();
        t += 0.05;
        assert!(t < 10.0, "never gripped: {:?}", w.magnet_status(&uav1));
    }
    let away = DVec3::new(20.0, 20.0, 4.0);
    w.command_uav(
        &uav1,
        UavSetpoint::Position {
            p_m: away,
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    w.step(12.0).unwrap();
    let f = w.brick_frame(blue);
    assert!(f.p_m.distance(away) < 0.6, "carried: brick at {}", f.p_m);
    assert_eq!(
        w.bricks()[blue.0 as usize].state,
        BrickState::Gripped { agent: uav1.clone() }
    );
    w.set_magnet(&uav1, false).unwrap();
    w.step(4.0).unwrap();
    match &w.bricks()[blue.0 as usize].state {
        BrickState::Dropped { at_m } => assert!(
            at_m.z < 0.2 && at_m.truncate().distance(away.truncate()) < 1.0,
            "{at_m}"
        ),
        s => panic!("expected dropped, got {s:?}"),
    }
    assert_eq!(w.balance().dropped, 1);
}

#[test]
fn the_ugv_drives_within_its_limits() {
    let ugv1 = agent("ugv1");
    let mut w = world();
    let start = w.vehicle_frame(&ugv1).unwrap();
    w.command_drive(&ugv1, 5.0, 0.0).unwrap();
    w.step(3.0).unwrap();
    let v = w.vehicle_velocity(&ugv1).unwrap();
    assert!((v.length() - 1.0).abs() < 1e-3, "top speed 1 m/s: {v}");
    let moved = w.vehicle_frame(&ugv1).unwrap().p_m.distance(start.p_m);
    // 3 s at 1 m/s, less the ramp at 3 m/s^2: 3 - 1/6 m.
    assert!((moved - (3.0 - 1.0 / 6.0)).abs() < 0.02, "moved {moved}");
    w.command_drive(&ugv1, 0.0, 9.0).unwrap();
    w.step(2.0).unwrap();
    let before = mason_sim::bricks::brick_yaw(&w.vehicle_frame(&ugv1).unwrap());
    w.step(1.0).unwrap();
    let after = mason_sim::bricks::brick_yaw(&w.vehicle_frame(&ugv1).unwrap());
    let turned = mason_planner::geometry::wrap_angle(after - before);
    assert!((turned - 2.0).abs() < 0.01, "2 rad/s: turned {turned}");
}

/// Parks the UGV beside its pile's top brick of `colour`, the arm base 0.55 m to its side and
/// facing along the pile, and grips the brick by its middle plate: the brick, that plate's top
/// and the brick's heading.
/// ugv1 grips the top red brick of its pile, lifts it, swings it over deck fixture 0 and lowers
/// it into the fixture, the magnet still on: the brick and its size.
fn hold_a_red_brick_on_fixture_0(w: &mut World) -> (BrickId, DVec3) {
    let ugv1 = agent("ugv1");
    let (id, target, yaw) = grip_the_top_brick(w, Colour::Red);
    w.command_arm_face_down(&ugv1, target + DVec3::Z * 0.2, yaw)
        .unwrap();
    w.step(3.0).unwrap();
    let chassis = w.vehicle_frame(&ugv1).unwrap();
    let size = w.bricks()[id.0 as usize].size_m;
    let slot = chassis.compose(&w.ugv(&ugv1).unwrap().deck_slot(0, size.x, size.z));
    let slot_yaw = mason_sim::bricks::brick_yaw(&slot);
    let slot_top = slot.p_m + DVec3::Z * (size.z / 2.0);
    w.command_arm_face_down(&ugv1, slot_top + DVec3::Z * 0.2, slot_yaw)
        .unwrap();
    w.step(4.0).unwrap();
    w.command_arm_face_down(&ugv1, slot_top, slot_yaw).unwrap();
    w.step(2.0).unwrap();
    (id, size)
}

fn grip_the_top_brick(w: &mut World, colour: Colour) -> (BrickId, DVec3, f64) {
    grip_the_top_brick_from(w, colour, 0.002)
}

/// As [`grip_the_top_brick`], the magnet's face brought down to `above_m` over the plate.
fn grip_the_top_brick_from(w: &mut World, colour: Colour, above_m: f64) -> (BrickId, DVec3, f64) {
    let ugv1 = agent("ugv1");
    let spot = w
        .layout()
        .spots
        .iter()
        .find(|s| s.pile == WallKind::Ugv && s.colour == colour)
        .unwrap();
    let id = BrickId(spot.bricks[0].0);
    let target = plate_top(w, id, 0.0);
    let yaw = mason_sim::bricks::brick_yaw(&w.brick_frame(id));
    let mount_x = match &w.mission().presets["husky-ur5"] {
        mason_planner::mission::VehicleModel::Ugv(m) => m.arm.mount_xyz_m.x,
        _ => unreachable!(),
    };
    let heading = yaw + std::f64::consts::FRAC_PI_2;
    let dir = DVec2::from_angle(heading);
    let base_xy = target.truncate() - dir.perp() * 0.55 - dir * mount_x;
    w.teleport_vehicle(&ugv1, Frame::yaw(base_xy.extend(0.0), heading))
        .unwrap();
    w.step(0.05).unwrap();
    // Above the plate, then down onto it with the magnet on.
    w.command_arm_face_down(&ugv1, target + DVec3::Z * 0.15, yaw)
        .unwrap();
    w.step(4.0).unwrap();
    w.set_magnet(&ugv1, true).unwrap();
    w.command_arm_face_down(&ugv1, target + DVec3::Z * above_m, yaw)
        .unwrap();
    w.step(2.0).unwrap();
    assert_eq!(
        w.magnet_status(&ugv1).unwrap(),
        MagnetStatus::Holding { brick: id }
    );
    (id, target, yaw)
}

#[test]
fn the_magnet_pulls_a_plate_within_its_reach_up_against_the_face() {
    let ugv1 = agent("ugv1");
    let mut w = world();
    // The face stops 1.5 cm over the plate, within the magnet's 2 cm reach.
    let (id, target, yaw) = grip_the_top_brick_from(&mut w, Colour::Red, 0.015);
    let face = |w: &World| w.mount_frames(&ugv1).unwrap().tool.unwrap().p_m;
    let top = plate_top(&w, id, 0.0);
    assert!(
        (top.z - face(&w).z).abs() < 0.002,
        "the plate's top at {:.4} m, the face at {:.4} m",
        top.z,
        face(&w).z
    );
    assert!(top.z > target.z + 0.01, "the brick was not lifted to the face");
    // And held so: lifted, it stays against the face.
    w.command_arm_face_down(&ugv1, target + DVec3::Z * 0.15, yaw)
        .unwrap();
    w.step(2.0).unwrap();
    let top = plate_top(&w, id, 0.0);
    assert!(top.z > target.z + 0.1, "not lifted: {:.3}", top.z);
    assert!(
        (top.z - face(&w).z).abs() < 0.002,
        "{:.4} against {:.4}",
        top.z,
        face(&w).z
    );
}

#[test]
fn the_ugv_arm_picks_from_its_pile_onto_the_deck_and_carries_it() {
    let ugv1 = agent("ugv1");
    let mut w = world();
    // Lower into the fixture, let go.
    let (id, size) = hold_a_red_brick_on_fixture_0(&mut w);
    let h = size.z;
    w.stow(&ugv1, 0).unwrap();
    w.step(0.1).unwrap();
    assert_eq!(
        w.bricks()[id.0 as usize].state,
        BrickState::OnDeck {
            agent: ugv1.clone(),
            slot: 0
        }
    );
    // Drive: the brick rides along, held rigidly where the fixture took it.
    let on_chassis = |w: &World| {
        w.vehicle_frame(&ugv1)
            .unwrap()
            .inverse()
            .compose(&w.brick_frame(id))
    };
    let clamped = on_chassis(&w);
    w.command_arm_joints(&ugv1, mason_sim::ugv::arm::HOME_RAD)
        .unwrap();
    w.command_drive(&ugv1, 1.0, 0.3).unwrap();
    w.step(5.0).unwrap();
    let chassis = w.vehicle_frame(&ugv1).unwrap();
    let expected = chassis.compose(&w.ugv(&ugv1).unwrap().deck_slot(0, size.x, h));
    assert!(
        w.brick_frame(id).p_m.distance(expected.p_m) < 0.03,
        "{} vs {}",
        w.brick_frame(id).p_m,
        expected.p_m
    );
    let ridden = on_chassis(&w);
    assert!(
        ridden.p_m.distance(clamped.p_m) < 1e-3 && ridden.q.angle_between(clamped.q) < 1e-3,
        "the clamped brick moved on the deck: {:?} -> {:?}",
        clamped,
        ridden
    );
    assert_eq!(w.balance().on_deck, 1);
    // Out of the fixture (the crew unloading it) it is a free body again: with the chassis
    // stopped it stays on the deck where it was, not flung off by the change.
    w.command_drive(&ugv1, 0.0, 0.0).unwrap();
    w.step(2.0).unwrap();
    w.unclamp(&ugv1, id).unwrap();
    w.step(2.0).unwrap();
    let free = on_chassis(&w);
    assert!(
        free.p_m.distance(ridden.p_m) < 0.02,
        "unclamped on a still chassis, the brick moved {:.3} m",
        free.p_m.distance(ridden.p_m)
    );
    assert!(!matches!(
        w.bricks()[id.0 as usize].state,
        BrickState::OnDeck { .. }
    ));
}

#[test]
fn a_brick_let_go_over_a_free_fixture_is_clamped_only_when_stowed_there() {
    let ugv1 = agent("ugv1");
    // Over fixture 0, let go with the magnet switched off (as over the wall): it is not
    // clamped, it falls onto the deck.
    let mut w = world();
    let (id, _) = hold_a_red_brick_on_fixture_0(&mut w);
    w.set_magnet(&ugv1, false).unwrap();
    w.step(0.1).unwrap();
    assert!(
        matches!(w.bricks()[id.0 as usize].state, BrickState::Dropped { .. }),
        "{:?}",
        w.bricks()[id.0 as usize].state
    );
    assert_eq!(w.balance().on_deck, 0);
    // Stowed into another fixture than the one it lies over: not clamped either.
    let mut w = world();
    let (id, _) = hold_a_red_brick_on_fixture_0(&mut w);
    w.stow(&ugv1, 1).unwrap();
    w.step(0.1).unwrap();
    assert!(!matches!(
        w.bricks()[id.0 as usize].state,
        BrickState::OnDeck { .. }
    ));
}

#[test]
fn the_arm_slows_for_a_long_brick_held_and_not_after_letting_go() {
    let ugv1 = agent("ugv1");
    let mut w = world();
    let (_, target, yaw) = grip_the_top_brick(&mut w, Colour::Orange);
    let full = w.ugv(&ugv1).unwrap().arm.max_speed_rad_s;
    // Held, the 1.8 m brick's ends would whip round at full joint speed.
    w.command_arm_face_down(&ugv1, target + DVec3::Z * 0.05, yaw)
        .unwrap();
    let held = w.ugv(&ugv1).unwrap().arm.speed_rad_s;
    assert!(held < 0.5 * full, "holding a long brick: {held} rad/s of {full}");
    w.step(2.0).unwrap();
    w.set_magnet(&ugv1, false).unwrap();
    w.step(0.5).unwrap();
    assert_eq!(w.magnet_status(&ugv1).unwrap(), MagnetStatus::Off);
    // Let go, the arm goes home at its full speed, not at the speed the brick needed.
    w.command_arm_joints(&ugv1, mason_sim::ugv::arm::HOME_RAD)
        .unwrap();
    let got = w.ugv(&ugv1).unwrap().arm.motion.clone().unwrap();
    assert_eq!(
        got.max_speed_rad_s, full,
        "home at {} rad/s of {full}",
        got.max_speed_rad_s
    );
}

#[test]
fn the_same_mission_and_seed_give_identical_state_traces() {
    let trace = |seed: u64| {
        let m = Mission {
            seed,
            ..Mission::default()
        };
        let mut w = World::new(&m).unwrap();
        let red = first(&w, Colour::Red, WallKind::Uav);
        w.command_uav(
            &agent("uav2"),
            UavSetpoint::Position {
                p_m: DVec3::new(20.0, 10.0, 5.0),
                yaw_rad: 1.0,
            },
        )
        .unwrap();
        w.command_drive(&agent("ugv1"), 0.8, 0.2).unwrap();
        w.teleport_brick(red, Frame::yaw(DVec3::new(30.0, 30.0, 1.0), 0.3))
            .unwrap();
        let mut hashes = Vec::new();
        for _ in 0..40 {
            w.step(0.1).unwrap();
            hashes.push((w.state_hash(), w.gps_fix(&agent("uav2")).unwrap()));
        }
        hashes
    };
    let a = trace(7);
    assert_eq!(a, trace(7));
    // A different seed draws other GPS errors, which the UAV's position loop flies on.
    let b = trace(8);
    assert!(a.iter().zip(&b).any(|(x, y)| x.1 != y.1));
    assert!(a.iter().zip(&b).any(|(x, y)| x.0 != y.0));
}

#[test]
fn splitting_time_differently_gives_the_same_steps() {
    let mut a = world();
    let mut b = world();
    a.command_drive(&agent("ugv1"), 1.0, 0.5).unwrap();
    b.command_drive(&agent("ugv1"), 1.0, 0.5).unwrap();
    a.step(1.0).unwrap();
    for _ in 0..7 {
        b.step(1.0 / 7.0).unwrap();
    }
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.state_hash(), b.state_hash());
    assert!(a.step(f64::NAN).is_err());
}

#[test]
fn an_invalid_mission_is_refused_with_its_diagnostics() {
    let mut m = Mission::default();
    m.simulation.step_hz = 5.0;
    let err = World::new(&m).unwrap_err().to_string();
    assert!(err.contains("simulation.step_hz"), "{err}");
}
