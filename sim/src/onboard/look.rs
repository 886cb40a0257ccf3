//! The look after a place, shared by both vehicles: the plate a camera sees just after the
//! brick is let go, ranged from its apparent size and judged against where the brick should lie
//! (laid, off its slot, or fallen), and where a fallen brick lies on the ground.

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::messages::PlaceLook;
use mason_planner::mission::Plate;

use crate::camera::PinholeCamera;
use crate::convert::Frame;
use crate::perception::BlobDetection;
use crate::world::World;

/// Frames in a row without the brick before the look after a place says it is not there: a
/// detector can miss a brick that is there for a few frames in a row, and a false "gone" sends
/// a second brick onto a full slot.
pub const CHECK_LOOKS: u32 = 10;

/// How far a plate seen at `seen` lies from the nearest plate of a brick of `colour` centred at
/// `centre` along `yaw_rad`: the look after a place sees whichever plate is nearest the image's
/// centre, and an orange brick has three, 0.8 m apart.
pub fn plate_offset(world: &World, colour: Colour, centre: DVec2, yaw_rad: f64, seen: DVec2) -> f64 {
    nearest_plate(world, colour, centre, yaw_rad, seen).map_or(seen.distance(centre), |(d, _)| d)
}

/// The plate of a brick of `colour` centred at `centre` along `yaw_rad` nearest `seen` in plan:
/// its distance and its index.
fn nearest_plate(
    world: &World,
    colour: Colour,
    centre: DVec2,
    yaw_rad: f64,
    seen: DVec2,
) -> Option<(f64, usize)> {
    let along = DVec2::from_angle(yaw_rad);
    world
        .mission()
        .bricks
        .get(colour)
        .plates
        .iter()
        .enumerate()
        .map(|(i, p)| (seen.distance(centre + along * p.offset_m), i))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// How many sigmas of a vehicle's own height error a brick seen lower than it should lie must
/// pass to count as fallen. A GPS fix's height wanders for a minute at a time, and one false fall
/// sends a second brick onto a full slot; three sigmas still judge about one look in twenty
/// fallen falsely. How the sigma widens what a look can tell is held by
/// `the_look_after_a_place_ranges_the_plate_and_tells_a_fallen_brick` (below).
pub const HEIGHT_SIGMAS: f64 = 4.0;

/// A brick just let go over its slot, as it should lie: its colour, its top's centre and its
/// heading (its plates lie along it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LetGo {
    pub colour: Colour,
    pub top_m: DVec3,
    pub yaw_rad: f64,
}

/// What the look just after a place makes of `blob`, the plate of the brick `let_go` that
/// `camera` saw from `optical` (where the vehicle believes its camera is), for a vehicle that
/// knows its own height to `height_sigma_m`. `None`: no look to judge by (where the brick
/// should lie out of view, or a ray that does not point down).
///
/// The plate is ranged from its apparent size: a plate of area A parallel to the image at depth
/// z covers fx·fy·A/z² pixels, wherever it lies in the image. A brick that fell off the wall (or
/// into the layer below) shows its plate lower than the top it should have. It counts as fallen
/// when lower by half its height and [`HEIGHT_SIGMAS`] of the vehicle's height sigmas; one as
/// much higher is off its slot by the height too.
pub fn look_at_place(
    world: &World,
    camera: &PinholeCamera,
    optical: &Frame,
    blob: Option<BlobDetection>,
    let_go: &LetGo,
    height_sigma_m: f64,
) -> Option<PlaceLook> {
    let Some(blob) = blob else {
        // Gone only if where it should lie was in view (a vehicle moved off its look point by
        // the station sees nothing of the wall, and says nothing of it).
        let in_view = camera
            .project(optical, let_go.top_m)
            .is_some_and(|px| camera.in_image(px));
        return in_view.then_some(PlaceLook::Fell { low_m: None });
    };
    let ray = optical.q * camera.ray(blob.centre_px);
    if ray.z > -1e-6 || blob.area_px <= 0.0 {
        return None;
    }
    let LetGo {
        colour,
        top_m,
        yaw_rad,
    } = *let_go;
    let centre = top_m.truncate();
    // Which plate it is, from where its ray meets the top the brick should have.
    let on_top = optical.p_m + ray * ((top_m.z - optical.p_m.z) / ray.z);
    let (_, i) = nearest_plate(world, colour, centre, yaw_rad, on_top.truncate())?;
    let brick = world.mission().bricks.get(colour);
    let depth_m = plate_depth_m(camera, &brick.plates[i], blob.area_px);
    let seen = optical.p_m + ray * depth_m;
    let low_m = top_m.z - seen.z;
    let trust_m = brick.height_m / 2.0 + HEIGHT_SIGMAS * height_sigma_m;
    if low_m > trust_m {
        return Some(PlaceLook::Fell { low_m: Some(low_m) });
    }
    // Off in plan; and off in height too where that is more than the vehicle can be wrong by
    // (a brick that came to rest on another, or on something in the channel).
    let plan_m = plate_offset(world, colour, centre, yaw_rad, seen.truncate());
    let offset_m = if low_m.abs() > trust_m {
        plan_m.hypot(low_m)
    } else {
        plan_m
    };
    Some(PlaceLook::OnWall { offset_m })
}

/// Where a brick of `colour` that fell lies, from `blob`, its plate as `camera` saw it from
/// `optical`: where the blob's ray meets the top of a brick lying flat on the ground. `None`
/// where the ray does not point down to it, or where the plate's size in the image does not
/// agree with that depth to within [`FALLEN_DEPTH_TOLERANCE`] (the blob is of another brick,
/// nearer the camera: one on the wall, say).
pub fn fallen_at(
    world: &World,
    camera: &PinholeCamera,
    optical: &Frame,
    blob: &BlobDetection,
    colour: Colour,
) -> Option<DVec2> {
    let brick = world.mission().bricks.get(colour);
    let (at, depth_m) = ray_at_height(camera, optical, blob.centre_px, brick.height_m)?;
    if blob.area_px <= 0.0 {
        return None;
    }
    let agrees = brick.plates.iter().any(|plate| {
        (plate_depth_m(camera, plate, blob.area_px) - depth_m).abs() <= FALLEN_DEPTH_TOLERANCE * depth_m
    });
    agrees.then_some(at)
}

/// The depth at which `plate`, parallel to the image, covers `area_px` pixels of `camera`:
/// fx·fy·A/z² pixels at depth z.
fn plate_depth_m(camera: &PinholeCamera, plate: &Plate, area_px: f64) -> f64 {
    (camera.fx_px * camera.fy_px * plate.length_m * plate.width_m / area_px).sqrt()
}

/// Where the ray through pixel `px` of `camera` at `optical` meets the level `z_m`, in plan;
/// `None` where it does not point down to it.
pub fn at_height(camera: &PinholeCamera, optical: &Frame, px: DVec2, z_m: f64) -> Option<DVec2> {
    ray_at_height(camera, optical, px, z_m).map(|(at, _)| at)
}

/// [`at_height`], and the depth there along the camera's axis.
fn ray_at_height(camera: &PinholeCamera, optical: &Frame, px: DVec2, z_m: f64) -> Option<(DVec2, f64)> {
    let ray = optical.q * camera.ray(px);
    let depth_m = (z_m - optical.p_m.z) / ray.z;
    (ray.z < -1e-6 && depth_m > 0.0).then(|| ((optical.p_m + ray * depth_m).truncate(), depth_m))
}

/// How far, as a share of the depth, a fallen brick's plate ranged from its size in the image
/// may be from the ground's depth along its ray ([`fallen_at`]): a plate tilted on a brick
/// lying askew covers fewer pixels and ranges farther.
pub const FALLEN_DEPTH_TOLERANCE: f64 = 0.3;

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::Mission;

    #[test]
    fn a_look_at_any_plate_of_a_brick_in_place_sees_it_in_place() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let centre = DVec2::new(10.0, 5.0);
        let yaw = 0.7;
        let along = DVec2::from_angle(yaw);
        // An orange brick has three plates: one at either end is as good as the middle one.
        for offset in [-0.805, 0.0, 0.805] {
            let seen = centre + along * offset;
            assert!(plate_offset(&world, Colour::Orange, centre, yaw, seen) < 1e-9);
        }
        // Half-way between two plates is off by half their spacing.
        let between = plate_offset(&world, Colour::Orange, centre, yaw, centre + along * 0.4);
        assert!((between - 0.4).abs() < 0.01, "{between}");
        // A red brick has only its middle plate.
        let red = plate_offset(&world, Colour::Red, centre, yaw, centre + along * 0.805);
        assert!((red - 0.805).abs() < 1e-9, "{red}");
    }

    /// A camera 0.6 m over the top of a red brick, looking straight down, and the blob its plate
    /// makes when the plate's centre is at `plate_m`.
    fn looking_down(world: &World, top_m: DVec3, plate_m: DVec3) -> (PinholeCamera, Frame, BlobDetection) {
        let camera = PinholeCamera {
            name: "down".into(),
            width_px: 640,
            height_px: 480,
            fx_px: 400.0,
            fy_px: 410.0,
            cx_px: 320.0,
            cy_px: 240.0,
            mount: Frame::yaw(DVec3::ZERO, 0.0),
        };
        let optical = Frame::new(
            top_m + DVec3::new(0.03, -0.02, 0.6),
            glam::DQuat::from_rotation_x(std::f64::consts::PI),
        );
        let c = optical.inverse_transform_point(plate_m);
        let plate = &world.mission().bricks.get(Colour::Red).plates[0];
        let blob = BlobDetection {
            centre_px: DVec2::new(
                camera.fx_px * c.x / c.z + camera.cx_px,
                camera.fy_px * c.y / c.z + camera.cy_px,
            ),
            yaw_deg: 0.0,
            area_px: camera.fx_px * camera.fy_px * plate.length_m * plate.width_m / (c.z * c.z),
        };
        (camera, optical, blob)
    }

    #[test]
    fn the_look_after_a_place_ranges_the_plate_and_tells_a_fallen_brick() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let top_m = DVec3::new(10.0, 5.0, 1.9);
        let let_go = LetGo {
            colour: Colour::Red,
            top_m,
            yaw_rad: 0.3,
        };
        let look = |plate_m: DVec3, sigma_m: f64| {
            let (camera, optical, blob) = looking_down(&world, top_m, plate_m);
            look_at_place(&world, &camera, &optical, Some(blob), &let_go, sigma_m)
        };
        // Where it was let go: on the wall, no offset.
        let Some(PlaceLook::OnWall { offset_m }) = look(top_m, 0.0) else {
            panic!("a brick in place is on the wall")
        };
        assert!(offset_m < 1e-6, "{offset_m}");
        // 4 cm aside: off by that, in plan.
        let Some(PlaceLook::OnWall { offset_m }) = look(top_m + DVec3::new(0.0, 0.04, 0.0), 0.0) else {
            panic!("a brick 4 cm aside is on the wall")
        };
        assert!((offset_m - 0.04).abs() < 1e-6, "{offset_m}");
        // A layer lower (0.2 m), right below: fallen, and ranged by how much.
        let low = top_m - DVec3::Z * 0.2;
        let Some(PlaceLook::Fell { low_m: Some(low_m) }) = look(low, 0.0) else {
            panic!("a brick a layer lower fell")
        };
        assert!((low_m - 0.2).abs() < 1e-6, "{low_m}");
        // A vehicle whose height is known only to 8 cm cannot tell a layer; it can tell a fall
        // to the ground.
        assert!(matches!(look(low, 0.08), Some(PlaceLook::OnWall { .. })));
        assert!(matches!(
            look(top_m - DVec3::Z * 0.35, 0.08),
            Some(PlaceLook::OnWall { .. })
        ));
        assert!(matches!(
            look(top_m - DVec3::Z * 1.5, 0.08),
            Some(PlaceLook::Fell { low_m: Some(_) })
        ));
        // Resting 0.15 m high, on something: off its slot by the height.
        let Some(PlaceLook::OnWall { offset_m }) = look(top_m + DVec3::Z * 0.15, 0.0) else {
            panic!("a brick resting high is on the wall")
        };
        assert!((offset_m - 0.15).abs() < 1e-6, "{offset_m}");
        // Nothing in view: fell, where to unknown.
        let (camera, optical, _) = looking_down(&world, top_m, top_m);
        assert_eq!(
            look_at_place(&world, &camera, &optical, None, &let_go, 0.0),
            Some(PlaceLook::Fell { low_m: None })
        );
        // Nothing seen from somewhere else, where the slot is out of view: no judgement.
        let away = Frame::new(optical.p_m + DVec3::new(5.0, 0.0, 0.0), optical.q);
        assert_eq!(look_at_place(&world, &camera, &away, None, &let_go, 0.0), None);
    }

    #[test]
    fn a_brick_that_fell_is_found_where_its_plate_lies_on_the_ground_and_only_there() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let h = world.mission().bricks.get(Colour::Red).height_m;
        // A camera 0.6 m over the top of a red brick lying on the ground.
        let top_m = DVec3::new(10.0, 5.0, h);
        let plate_m = top_m + DVec3::new(0.12, -0.07, 0.0);
        let (camera, optical, blob) = looking_down(&world, top_m, plate_m);
        let at = fallen_at(&world, &camera, &optical, &blob, Colour::Red)
            .unwrap_or_else(|| panic!("on the ground"));
        assert!(at.distance(plate_m.truncate()) < 1e-9, "{at}");
        // Lying askew, its plate a fifth smaller in the image: still there.
        let askew = BlobDetection {
            area_px: blob.area_px * 0.8,
            ..blob
        };
        assert!(fallen_at(&world, &camera, &optical, &askew, Colour::Red).is_some());
        // A plate 0.3 m higher (a brick on something, nearer the camera) along the same ray is
        // not a brick on the ground.
        let (_, _, higher) = looking_down(&world, top_m, plate_m + (plate_m - optical.p_m) * -0.5);
        assert_eq!(fallen_at(&world, &camera, &optical, &higher, Colour::Red), None);
        // A camera looking up sees nothing on the ground.
        let up = Frame::new(optical.p_m, glam::DQuat::IDENTITY);
        assert_eq!(fallen_at(&world, &camera, &up, &blob, Colour::Red), None);
    }
}
