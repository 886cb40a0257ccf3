//! Image regression on lavapipe: the overview and three onboard cameras in staged scenes of the
//! default mission, each compared with its golden in `assets/golden/` (see
//! `mason_tests::snapshot` for the tolerance; `UPDATE_SNAPSHOTS=1` refreshes them).

use glam::DVec3;
use mason::render::Renderer;
use mason::render::capture::{Viewpoint, capture};
use mason_planner::colour::{Colour, WallKind};
use mason_sim::CameraId;
use mason_tests::snapshot::{Tolerance, assert_matches};
use mason_tests::stage;

fn renderer() -> Renderer {
    Renderer::headless().unwrap_or_else(|e| panic!("{e}"))
}

fn shot(
    r: &mut Renderer,
    world: &mason_sim::World,
    view: &Viewpoint,
    size: Option<(u32, u32)>,
) -> image::RgbaImage {
    capture(r, world, None, view, size).unwrap_or_else(|e| panic!("{e}"))
}

fn check(name: &str, img: &image::RgbaImage) {
    assert_matches(name, img, Tolerance::default_for(img));
}

/// Pixels of a colour class, to check a golden shows what it claims to.
fn count(img: &image::RgbaImage, class: impl Fn([u8; 3]) -> bool) -> usize {
    img.pixels().filter(|p| class([p.0[0], p.0[1], p.0[2]])).count()
}

#[test]
fn overview() {
    let mut r = renderer();
    let world = stage::default_world();
    let img = shot(&mut r, &world, &Viewpoint::Overview, Some((960, 540)));
    assert!(count(&img, |c| mason_sim::vision::masks::brick_colour_of(c).is_some()) > 2000);
    check("overview", &img);
}

#[test]
fn uav_down_camera_over_the_pile() {
    let mut r = renderer();
    let mut world = stage::default_world();
    let brick = stage::brick_of(&world, WallKind::Uav, Colour::Green);
    stage::uav_over_brick(&mut world, brick, DVec3::new(0.05, -0.03, 0.0), 1.2, 0.2);
    let img = shot(
        &mut r,
        &world,
        &Viewpoint::Camera(CameraId::new(&stage::uav1(), "down")),
        None,
    );
    assert!(
        count(&img, mason_sim::vision::masks::is_plate) > 500,
        "no plate in view"
    );
    check("uav_down_pile", &img);
}

#[test]
fn uav_side_camera_at_the_wall() {
    let mut r = renderer();
    let mut world = stage::default_world();
    stage::uav_at_wall(&mut world, 2, 1.5);
    let img = shot(
        &mut r,
        &world,
        &Viewpoint::Camera(CameraId::new(&stage::uav1(), "side")),
        None,
    );
    assert!(
        count(&img, mason_sim::vision::masks::is_steel) > 500,
        "no channel in view"
    );
    assert!(
        count(&img, |c| mason_sim::vision::masks::brick_colour_of(c).is_some()) > 500,
        "no brick in view"
    );
    check("uav_side_wall", &img);
}

#[test]
fn ugv_front_camera_facing_the_pile() {
    let mut r = renderer();
    let mut world = stage::default_world();
    stage::ugv_facing_pile(&mut world, 3.0);
    let img = shot(
        &mut r,
        &world,
        &Viewpoint::Camera(CameraId::new(&stage::ugv1(), "front")),
        None,
    );
    assert!(count(&img, |c| mason_sim::vision::masks::brick_colour_of(c).is_some()) > 2000);
    check("ugv_front_pile", &img);
}
