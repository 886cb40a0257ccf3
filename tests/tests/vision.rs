//! The seed's detectors on rendered images with known truth: a brick at a random pose on open
//! ground, a UAV hovering level above it at a random height, offset and heading. The truth is
//! the oracle's exact projection of the plate; depth comes from the area, Z = f sqrt(A / a).

use glam::{DQuat, DVec3};
use mason::render::Renderer;
use mason::render::capture::{Viewpoint, capture};
use mason_planner::colour::{Colour, WallKind};
use mason_sim::perception::{polygon::normalise_axis_deg, true_pick};
use mason_sim::vision::pick::detect_pick;
use mason_sim::{CameraId, Frame};
use mason_tests::stage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Default)]
struct Errors {
    n: usize,
    centre: Vec<f64>,
    yaw: Vec<f64>,
    depth: Vec<f64>,
}

fn stats(v: &[f64]) -> (f64, f64) {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (mean, v.iter().copied().fold(0.0, f64::max))
}

#[test]
fn pick_detector_accuracy_on_rendered_plates() {
    let mut r = Renderer::headless().unwrap_or_else(|e| panic!("{e}"));
    let mut world = stage::default_world();
    let camera = CameraId::new(&stage::uav1(), "down");
    let (cam, _) = world.camera(&camera).unwrap();
    let arena = world.mission().arena.size_m;
    let spot = DVec3::new(arena.x / 2.0, arena.y / 2.0, 0.0);
    let brick = stage::brick_of(&world, WallKind::Uav, Colour::Blue);
    let b = world.bricks()[brick.0 as usize].clone();
    let plate_area = b.plates[0].length_m * b.plates[0].width_m;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut e = Errors::default();
    for _ in 0..60 {
        let yaw = rng.random_range(-3.1..3.1);
        world
            .teleport_brick(
                brick,
                Frame::new(spot + DVec3::Z * (b.size_m.z / 2.0), DQuat::from_rotation_z(yaw)),
            )
            .unwrap();
        let height = rng.random_range(0.6..2.5);
        let offset = DVec3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), 0.0) * height;
        stage::uav_over_brick(&mut world, brick, offset, height, rng.random_range(-3.1..3.1));
        let truth = true_pick(&world, &camera, Some(Colour::Blue)).unwrap().unwrap();
        let img = capture(&mut r, &world, None, &Viewpoint::Camera(camera.clone()), None).unwrap();
        let found =
            detect_pick(&img, Some(Colour::Blue)).unwrap_or_else(|| panic!("no plate at height {height}"));
        e.n += 1;
        if truth.area_px < 500.0 {
            continue;
        }
        e.centre.push(found.centre_px.distance(truth.centre_px));
        e.yaw
            .push(normalise_axis_deg(found.yaw_deg - truth.yaw_deg).abs());
        let depth = cam.fx_px * (plate_area / found.area_px).sqrt();
        // The plate stands proud of the brick's top, where the height is measured from.
        let truth_depth = height - mason_sim::scene::PLATE_PROUD_M;
        e.depth.push((depth - truth_depth).abs() / truth_depth);
    }
    let (c, y, d) = (stats(&e.centre), stats(&e.yaw), stats(&e.depth));
    println!(
        "{} poses, {} with plates of 500 px or more: centre error mean {:.3} max {:.3} px; yaw mean {:.3} max {:.3} deg; depth mean {:.2} % max {:.2} %",
        e.n,
        e.centre.len(),
        c.0,
        c.1,
        y.0,
        y.1,
        d.0 * 100.0,
        d.1 * 100.0
    );
    assert!(e.centre.len() >= 40, "too few large plates: {}", e.centre.len());
    assert!(c.1 < 1.0, "centre error up to {:.3} px", c.1);
    assert!(y.1 < 1.0, "yaw error up to {:.3} deg", y.1);
    assert!(d.1 < 0.03, "depth error up to {:.2} %", d.1 * 100.0);
}

/// The rendered place detector against the oracle's truth, beside the wall: the edge of the
/// last laid brick, and the channel's start of an empty run.
#[test]
fn place_detector_finds_the_last_brick_and_the_channel_start() {
    use mason_sim::perception::{EdgeKind, true_place};
    let (mut p, camera, target) = side_camera_on_the_first_run();
    for (n, kind) in [
        (2, EdgeKind::BrickEdge),
        (1, EdgeKind::BrickEdge),
        (0, EdgeKind::Channel),
    ] {
        for height in [1.2, 1.8] {
            let mut world = stage::default_world();
            stage::uav_at_wall(&mut world, n, height);
            assert_eq!(
                world.placed(WallKind::Uav).len(),
                n,
                "staged bricks did not settle in their slots"
            );
            let truth = true_place(&world, &camera, target).unwrap().unwrap();
            let found = p
                .measure_place(&world, &camera, target)
                .unwrap()
                .unwrap_or_else(|| panic!("{n} bricks, {height} m: nothing found"));
            assert_eq!(found.kind, kind);
            assert_eq!(truth.kind, kind);
            let err = (found.point_body_m - truth.point_body_m).truncate().length();
            let yaw = (found.yaw_body_rad - truth.yaw_body_rad).to_degrees();
            println!(
                "{n} bricks at {height} m: edge {err:.3} m from the truth, run heading off by {yaw:.2} deg"
            );
            assert!(err < 0.03, "{n} bricks at {height} m: the edge is {err:.3} m off");
            assert!(
                yaw.abs() < 3.0,
                "{n} bricks at {height} m: heading {yaw:.2} deg off"
            );
            let line = found
                .line_body_m
                .unwrap_or_else(|| panic!("{n} bricks at {height} m: no centre line"));
            let line_err = across_off(&world, line, truth.line_body_m.unwrap());
            println!("  the run's centre line {line_err:.3} m across from the truth");
            assert!(
                line_err.abs() < 0.02,
                "{n} bricks at {height} m: the line is {line_err:.3} m off"
            );
        }
    }
}

/// Rendered perception, uav1's side camera, and the first layer of the UAV wall's first run.
fn side_camera_on_the_first_run() -> (
    mason::sensors::RenderedPerception,
    CameraId,
    mason_sim::perception::PlaceTarget,
) {
    let p = mason::sensors::RenderedPerception::headless().unwrap_or_else(|e| panic!("{e}"));
    let target = mason_sim::perception::PlaceTarget {
        wall: WallKind::Uav,
        run: 1,
        layer: 1,
    };
    (p, CameraId::new(&stage::uav1(), "side"), target)
}

/// How far `line` lies across the first run from `truth` (both in uav1's body frame).
fn across_off(world: &mason_sim::World, line: DVec3, truth: DVec3) -> f64 {
    let body = world
        .vehicle_frame(&stage::uav1())
        .unwrap_or_else(|e| panic!("{e}"));
    let Some(run) = world.layout().run(WallKind::Uav, 1) else {
        panic!("the mission has no first run on the UAV wall")
    };
    (body.transform_point(line) - body.transform_point(truth))
        .truncate()
        .dot(run.dir.perp())
}

/// A last brick laid 2 cm off the run's line: its edge is off across with it, the line beyond
/// it (the bare channel) is not, so the next brick goes on the line.
#[test]
fn place_detector_measures_the_run_s_line_apart_from_a_last_brick_off_it() {
    use mason_sim::Perception;
    use mason_sim::perception::true_place;
    let (mut p, camera, target) = side_camera_on_the_first_run();
    for height in [1.2, 1.8] {
        let mut world = stage::default_world();
        stage::fill_wall_last_off(&mut world, 2, 0.02);
        assert_eq!(
            world.placed(WallKind::Uav).len(),
            2,
            "staged bricks did not settle in their slots"
        );
        stage::uav_above_slot(&mut world, 2, height);
        let truth = true_place(&world, &camera, target).unwrap().unwrap();
        let found = p.measure_place(&world, &camera, target).unwrap().unwrap();
        let edge = across_off(&world, found.point_body_m, truth.line_body_m.unwrap());
        let line = found.line_body_m.expect("the line beyond the last brick");
        let line = across_off(&world, line, truth.line_body_m.unwrap());
        println!("{height} m: the edge {edge:.3} m across the line, the line measured {line:.3} m off");
        assert!(edge.abs() > 0.012, "the edge follows the brick: {edge:.3} m");
        assert!(line.abs() < 0.008, "the line does not: {line:.3} m");
        // The trial's answer leaves the line out (measured, not yet used: see the README).
        let answer = p.place(&world, &camera, target).unwrap().unwrap();
        assert_eq!(answer.point_body_m, found.point_body_m);
        assert!(answer.line_body_m.is_none());
    }
}
