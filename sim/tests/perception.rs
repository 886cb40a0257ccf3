//! The oracle perception: ground truth through the pinhole model, in the conventions of
//! `docs/reference/vehicles.md`, with noise and dropouts from the mission.

// clippy's test allowance covers `#[test]` functions, not the helpers beside them; a failure
// in a helper is a failed test all the same.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DVec2, DVec3};
use mason_planner::colour::{Colour, WallKind};
use mason_planner::mission::{AgentId, CameraNoise, Mission};
use mason_sim::perception::EdgeKind;
use mason_sim::{BrickId, BrickState, CameraId, Frame, Oracle, Perception, PlaceTarget, World};

fn quiet() -> CameraNoise {
    CameraNoise {
        centre_sigma_px: 0.0,
        yaw_sigma_deg: 0.0,
        area_sigma: 0.0,
        dropout_prob: 0.0,
    }
}

fn uav1() -> AgentId {
    AgentId::new("uav1")
}

fn brick(w: &World, colour: Colour, pile: WallKind) -> BrickId {
    w.bricks()
        .iter()
        .find(|b| b.colour == colour && b.pile == pile)
        .unwrap()
        .id
}

/// uav1 frozen in the air with its down camera `height_m` above the top of `id`'s plate.
fn above(w: &mut World, id: BrickId, height_m: f64, yaw_rad: f64) -> f64 {
    let cam = w.mission().presets["heavy-lift"].clone();
    let mount_z = match cam {
        mason_planner::mission::VehicleModel::Uav(m) => m.cameras[0].mount_xyz_m.z,
        _ => unreachable!(),
    };
    let b = &w.bricks()[id.0 as usize];
    let top = w.brick_frame(id).p_m + DVec3::Z * (b.size_m.z / 2.0);
    w.teleport_vehicle(
        &uav1(),
        Frame::yaw(top + DVec3::Z * (height_m - mount_z), yaw_rad),
    )
    .unwrap();
    height_m
}

#[test]
fn a_plate_below_the_down_camera_is_centred_with_the_area_of_its_depth() {
    let mut w = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&w).with_noise(quiet());
    let blue = brick(&w, Colour::Blue, WallKind::Uav);
    let z = above(&mut w, blue, 1.5, 0.0);
    let (cam, _) = w.camera(&CameraId::new(&uav1(), "down")).unwrap();
    let d = oracle
        .pick(&w, &CameraId::new(&uav1(), "down"), Some(Colour::Blue))
        .unwrap()
        .unwrap();
    assert!(
        (d.centre_px - DVec2::new(320.0, 240.0)).length() < 1e-3,
        "{:?}",
        d.centre_px
    );
    let plate = &w.bricks()[blue.0 as usize].plates[0];
    let real = plate.length_m * plate.width_m;
    let expected = cam.fx_px * cam.fx_px * real / (z * z);
    assert!(
        (d.area_px / expected - 1.0).abs() < 1e-4,
        "{} vs {expected}",
        d.area_px
    );
    // The depth cue of `docs/reference/vehicles.md` gives the height back.
    let depth = cam.fx_px * (real / d.area_px).sqrt();
    assert!((depth - z).abs() < 1e-4);
    // The brick's length runs along the body's x, which is up in this image: yaw 90.
    assert!((d.yaw_deg - 90.0).abs() < 1e-3, "{}", d.yaw_deg);
    // Yaw the vehicle by 30 degrees: the plate's axis turns in the image.
    above(&mut w, blue, 1.5, 30f64.to_radians());
    let d = oracle
        .pick(&w, &CameraId::new(&uav1(), "down"), Some(Colour::Blue))
        .unwrap()
        .unwrap();
    assert!((d.yaw_deg.abs() - 60.0).abs() < 1e-3, "{}", d.yaw_deg);
}

#[test]
fn only_the_wanted_colour_and_not_the_gripped_brick_is_seen() {
    let mut w = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&w).with_noise(quiet());
    let blue = brick(&w, Colour::Blue, WallKind::Uav);
    above(&mut w, blue, 0.3, 0.0);
    let cam = CameraId::new(&uav1(), "down");
    assert!(oracle.pick(&w, &cam, Some(Colour::Orange)).unwrap().is_none());
    assert!(oracle.pick(&w, &cam, None).unwrap().is_some());
    let err = oracle
        .pick(&w, &CameraId::new(&uav1(), "belly"), None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("belly") && err.contains("down, side"), "{err}");
}

#[test]
fn noise_and_dropouts_follow_the_mission() {
    let mut m = Mission::default();
    m.simulation.camera_noise = CameraNoise {
        centre_sigma_px: 2.0,
        yaw_sigma_deg: 1.0,
        area_sigma: 0.05,
        dropout_prob: 0.25,
    };
    let mut w = World::new(&m).unwrap();
    let blue = brick(&w, Colour::Blue, WallKind::Uav);
    above(&mut w, blue, 1.5, 0.0);
    let mut oracle = Oracle::new(&w);
    let cam = CameraId::new(&uav1(), "down");
    let n = 4000;
    let seen: Vec<_> = (0..n)
        .filter_map(|_| oracle.pick(&w, &cam, Some(Colour::Blue)).unwrap())
        .collect();
    let dropped = 1.0 - seen.len() as f64 / f64::from(n);
    assert!((dropped - 0.25).abs() < 0.03, "{dropped}");
    let sx = (seen.iter().map(|d| (d.centre_px.x - 320.0).powi(2)).sum::<f64>() / seen.len() as f64).sqrt();
    assert!((sx - 2.0).abs() < 0.15, "{sx}");
    // The same seed draws the same noise.
    let mut again = Oracle::new(&w);
    let first: Vec<_> = (0..20).map(|_| again.pick(&w, &cam, None).unwrap()).collect();
    let mut third = Oracle::new(&w);
    let second: Vec<_> = (0..20).map(|_| third.pick(&w, &cam, None).unwrap()).collect();
    assert_eq!(first, second);
}

#[test]
fn the_side_camera_finds_the_empty_channel_then_the_last_brick_edge() {
    let mut w = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&w).with_noise(quiet());
    let run = w.layout().run(WallKind::Uav, 1).unwrap().clone();
    // Beside the channel, 3 m above it, heading along it: the side camera looks left and down.
    let height = 3.0;
    let left = run.dir.perp().extend(0.0);
    let at = run.point(1.0, height) - left * (height / 60f64.to_radians().tan() + 0.25);
    w.teleport_vehicle(&uav1(), Frame::yaw(at, run.yaw_rad()))
        .unwrap();
    let cam = CameraId::new(&uav1(), "side");
    let target = PlaceTarget {
        wall: WallKind::Uav,
        run: 1,
        layer: 1,
    };
    let d = oracle.place(&w, &cam, target).unwrap().expect("channel in view");
    assert_eq!(d.kind, EdgeKind::Channel);
    let body = w.vehicle_frame(&uav1()).unwrap();
    assert!((d.point_body_m - body.inverse_transform_point(run.start_m)).length() < 1e-6);
    assert!(d.yaw_body_rad.abs() < 1e-6);
    // Lay the first brick of the layer in its slot; the detector moves to its far edge.
    let slot = w
        .layout()
        .slots
        .iter()
        .find(|s| s.wall == WallKind::Uav && s.run == 1 && s.layer == 1)
        .unwrap()
        .clone();
    let id = w
        .bricks()
        .iter()
        .find(|b| b.colour == slot.colour && b.pile == WallKind::Uav)
        .unwrap()
        .id;
    w.teleport_brick(
        id,
        Frame::yaw(slot.pose.p_m + DVec3::Z * 0.002, slot.pose.yaw_rad),
    )
    .unwrap();
    w.step(1.0).unwrap();
    assert_eq!(
        w.bricks()[id.0 as usize].state,
        BrickState::Placed { slot: slot.id }
    );
    // The stepping let the unpowered UAV fall: put it back.
    w.teleport_vehicle(&uav1(), Frame::yaw(at, run.yaw_rad()))
        .unwrap();
    let d = oracle
        .place(&w, &cam, target)
        .unwrap()
        .expect("brick edge in view");
    assert_eq!(d.kind, EdgeKind::BrickEdge);
    let body = w.vehicle_frame(&uav1()).unwrap();
    let edge = run.point(slot.end_m, w.bricks()[id.0 as usize].size_m.z);
    assert!(
        body.transform_point(d.point_body_m).distance(edge) < 0.01,
        "{}",
        d.point_body_m
    );
}

#[test]
fn the_ugv_front_camera_sees_a_brick_of_the_wanted_colour_growing_as_it_nears() {
    let mut w = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&w).with_noise(quiet());
    let ugv1 = AgentId::new("ugv1");
    let green = w
        .layout()
        .spots
        .iter()
        .find(|s| s.pile == WallKind::Ugv && s.colour == Colour::Green)
        .unwrap()
        .pose;
    let cam = CameraId::new(&ugv1, "front");
    let mut areas = Vec::new();
    for dist in [6.0, 4.0, 2.0] {
        // Facing the block along the pile's y.
        let heading = green.yaw_rad;
        let at = green.p_m.truncate() - DVec2::from_angle(heading) * dist;
        w.teleport_vehicle(&ugv1, Frame::yaw(at.extend(0.0), heading))
            .unwrap();
        let d = oracle
            .front(&w, &cam, Colour::Green)
            .unwrap()
            .expect("green in view");
        assert!(
            (0.0..=640.0).contains(&d.centre_px.x),
            "{dist}: {:?}",
            d.centre_px
        );
        areas.push(d.area_px);
    }
    assert!(areas[0] < areas[1] && areas[1] < areas[2], "{areas:?}");
}
