//! What the seed's controllers consume from cameras, behind one interface. The [`Oracle`] projects
//! ground truth through the camera model; the renderer's images and detectors (in the app) are a
//! drop-in behind the same [`Perception`] trait.

pub mod polygon;

use glam::{DVec2, DVec3};
use mason_planner::colour::{Colour, WallKind};
use mason_planner::mission::{AgentId, CameraNoise, MountLink, VehicleModel};
use mason_planner::rng::{RunRng, subsystem_rng};
use rand::Rng;
use serde::Serialize;

use crate::bricks::{Brick, BrickState};
use crate::camera::{NEAR_M, PinholeCamera};
use crate::convert::Frame;
use crate::noise::gaussian;
use crate::world::{SimError, World};
use polygon::{Moments, clip_near, clip_rect, convex_hull, normalise_axis_deg};

/// A camera of an agent, by name.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CameraId {
    pub agent: AgentId,
    pub camera: String,
}

impl CameraId {
    pub fn new(agent: &AgentId, camera: &str) -> Self {
        Self {
            agent: agent.clone(),
            camera: camera.into(),
        }
    }
}

/// A blob in the image, in the conventions of `docs/reference/vehicles.md`: centre = first
/// moments, area =
/// pixels covered, yaw = major axis from the second central moments in (-90, 90].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlobDetection {
    pub centre_px: DVec2,
    pub yaw_deg: f64,
    pub area_px: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeKind {
    /// An empty run: the channel (or the layer below) from its start.
    Channel,
    /// The far end of the last brick laid in the layer.
    BrickEdge,
}

/// Where to put the next brick of a layer, as the place camera sees it: a point on the edge and
/// the run's direction, in the image and in the vehicle's body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EdgeDetection {
    pub kind: EdgeKind,
    pub point_px: DVec2,
    /// Direction of the run in the image, degrees from image x towards image y.
    pub angle_deg: f64,
    pub point_body_m: DVec3,
    /// Heading of the run relative to the body's x axis.
    pub yaw_body_rad: f64,
    /// A point on the run's centre line level with `point_body_m`, in the body frame, where
    /// the detector measures the line itself (the channel, which also guides the layers above
    /// it) apart from the last brick. The behaviour then takes the drop's sideways place from
    /// it, so that one brick's sideways error is not handed on to the next.
    pub line_body_m: Option<DVec3>,
}

/// The run and layer a vehicle is about to place in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PlaceTarget {
    pub wall: WallKind,
    pub run: u32,
    pub layer: u32,
}

/// The detectors the behaviours call. Each returns `Ok(None)` when nothing is seen.
pub trait Perception {
    /// The white plate the pick camera sees (of a brick of `colour`, if given): of the large
    /// blobs, the one nearest the image centre.
    fn pick(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Option<Colour>,
    ) -> Result<Option<BlobDetection>, SimError>;
    /// The channel, or the last laid brick's edge, of `target`.
    fn place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError>;
    /// A brick of `colour` in the UGV's front camera (see [`right_candidate`]).
    fn front(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Colour,
    ) -> Result<Option<BlobDetection>, SimError>;
}

impl World {
    /// A camera's model and its optical frame in the world now.
    pub fn camera(&self, id: &CameraId) -> Result<(PinholeCamera, Frame), SimError> {
        let cameras = match self.mission().model(&id.agent) {
            Some(VehicleModel::Uav(m)) => &m.cameras,
            Some(VehicleModel::Ugv(m)) => &m.cameras,
            None => return Err(SimError::NoSuchAgent(id.agent.clone())),
        };
        let Some(spec) = cameras.iter().find(|c| c.name == id.camera) else {
            return Err(SimError::NoSuchCamera {
                agent: id.agent.clone(),
                camera: id.camera.clone(),
                available: cameras
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let camera = PinholeCamera::new(spec);
        let crate::world::MountFrames { body, tool } = self.mount_frames(&id.agent)?;
        let link = match (spec.mount_link, tool) {
            (MountLink::Tool, Some(tool)) => tool,
            _ => body,
        };
        let optical = link.compose(&camera.mount);
        Ok((camera, optical))
    }
}

/// Ground truth through the camera model, clipped to the image, with noise and dropouts.
/// Occlusion is not modelled, except that a gripper hides the brick it holds.
#[derive(Debug, Clone)]
pub struct Oracle {
    noise: CameraNoise,
    rng: RunRng,
}

impl Oracle {
    /// The oracle of a run: its noise from the mission, its draws from the run seed.
    pub fn new(world: &World) -> Self {
        let m = world.mission();
        Self {
            noise: m.simulation.camera_noise.clone(),
            rng: subsystem_rng(m.seed, "perception"),
        }
    }

    pub fn with_noise(mut self, noise: CameraNoise) -> Self {
        self.noise = noise;
        self
    }

    fn dropped(&mut self) -> bool {
        self.rng.random::<f64>() < self.noise.dropout_prob
    }

    fn noisy(&mut self, b: BlobDetection) -> BlobDetection {
        let n = self.noise.clone();
        BlobDetection {
            centre_px: b.centre_px
                + DVec2::new(gaussian(&mut self.rng), gaussian(&mut self.rng)) * n.centre_sigma_px,
            yaw_deg: normalise_axis_deg(b.yaw_deg + gaussian(&mut self.rng) * n.yaw_sigma_deg),
            area_px: b.area_px * (1.0 + gaussian(&mut self.rng) * n.area_sigma).max(0.0),
        }
    }

    fn finish(&mut self, found: Option<BlobDetection>) -> Option<BlobDetection> {
        let found = found?;
        if self.dropped() {
            return None;
        }
        Some(self.noisy(found))
    }
}

/// Bricks a camera of `agent` can see: all but the one its own gripper holds.
fn visible<'a>(
    world: &'a World,
    agent: &'a AgentId,
    colour: Option<Colour>,
) -> impl Iterator<Item = &'a Brick> + 'a {
    world.bricks().iter().filter(move |b| {
        !matches!(&b.state, BrickState::Gripped { agent: a } if a == agent)
            && colour.is_none_or(|c| c == b.colour)
    })
}

/// Whether another brick lies on the point `p` of `brick`'s top (a plate under a brick above it
/// cannot be seen).
fn covered(world: &World, brick: &Brick, p: DVec3) -> bool {
    world.bricks().iter().any(|other| {
        if other.id == brick.id {
            return false;
        }
        let h = other.size_m / 2.0;
        // Every point the test below accepts lies within this of the other brick's centre: a
        // brick farther off is passed over without turning `p` into its frame.
        let reach_sq = h.x * h.x + h.y * h.y + (h.z + 0.05) * (h.z + 0.05);
        if world.brick_position(other.id).distance_squared(p) > reach_sq * (1.0 + 1e-9) {
            return false;
        }
        let local = world.brick_frame(other.id).inverse_transform_point(p);
        local.x.abs() <= h.x && local.y.abs() <= h.y && local.z >= -h.z - 0.05 && local.z <= h.z
    })
}

/// The blob a convex world polygon makes in the image, clipped; `None` if none of it shows.
pub fn project_polygon(
    camera: &PinholeCamera,
    optical: &Frame,
    world_pts: &[DVec3],
) -> Option<BlobDetection> {
    let local: Vec<DVec3> = world_pts
        .iter()
        .map(|p| optical.inverse_transform_point(*p))
        .collect();
    let front = clip_near(&local, NEAR_M);
    let px: Vec<DVec2> = front.iter().filter_map(|p| camera.project_optical(*p)).collect();
    let clipped = clip_rect(&px, f64::from(camera.width_px), f64::from(camera.height_px));
    let m = Moments::of(&clipped)?;
    Some(BlobDetection {
        centre_px: m.centroid,
        yaw_deg: m.yaw_deg(),
        area_px: m.area,
    })
}

/// Ground truth for the pick detector: of the plate blobs facing the camera, the one nearest the
/// image centre among those at least half as large as the largest. Taking the plain largest
/// would jump between an orange brick's three equal plates; this keeps the one being aimed at.
pub fn true_pick(
    world: &World,
    camera: &CameraId,
    colour: Option<Colour>,
) -> Result<Option<BlobDetection>, SimError> {
    let (cam, optical) = world.camera(camera)?;
    let view = optical.q * DVec3::Z;
    let mut blobs: Vec<BlobDetection> = Vec::new();
    for b in visible(world, &camera.agent, colour) {
        let pose = world.brick_frame(b.id);
        let up = pose.q * DVec3::Z;
        if up.dot(view) >= 0.0 {
            continue;
        }
        for plate in &b.plates {
            let (hl, hw, z) = (plate.length_m / 2.0, plate.width_m / 2.0, b.size_m.z / 2.0);
            let corners = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
                .map(|(x, y)| pose.transform_point(DVec3::new(plate.offset_m + x, y, z)));
            // The image first: most plates are out of view, and the cover check reads every brick.
            let Some(blob) = project_polygon(&cam, &optical, &corners) else {
                continue;
            };
            if !covered(world, b, pose.transform_point(DVec3::new(plate.offset_m, 0.0, z))) {
                blobs.push(blob);
            }
        }
    }
    Ok(right_candidate(blobs, DVec2::new(cam.cx_px, cam.cy_px)))
}

/// Ground truth for the UGV's front detector: the silhouette of a brick of `colour`, chosen as
/// [`right_candidate`] does.
pub fn true_front(
    world: &World,
    camera: &CameraId,
    colour: Colour,
) -> Result<Option<BlobDetection>, SimError> {
    let (cam, optical) = world.camera(camera)?;
    let mut blobs: Vec<BlobDetection> = Vec::new();
    for b in visible(world, &camera.agent, Some(colour)) {
        let pose = world.brick_frame(b.id);
        let h = b.size_m / 2.0;
        let corners: Vec<DVec3> = (0..8)
            .map(|k| {
                let s = DVec3::new(
                    if k & 1 == 0 { -1.0 } else { 1.0 },
                    if k & 2 == 0 { -1.0 } else { 1.0 },
                    if k & 4 == 0 { -1.0 } else { 1.0 },
                );
                optical.inverse_transform_point(pose.transform_point(h * s))
            })
            .collect();
        // A box partly behind the camera is too close to be a target.
        if corners.iter().any(|p| p.z < NEAR_M) {
            continue;
        }
        let px: Vec<DVec2> = corners.iter().filter_map(|p| cam.project_optical(*p)).collect();
        let hull = convex_hull(&px);
        let clipped = clip_rect(&hull, f64::from(cam.width_px), f64::from(cam.height_px));
        if let Some(m) = Moments::of(&clipped) {
            blobs.push(BlobDetection {
                centre_px: m.centroid,
                yaw_deg: m.yaw_deg(),
                area_px: m.area,
            });
        }
    }
    Ok(right_candidate(blobs, DVec2::new(cam.cx_px, cam.cy_px)))
}

/// Of several blobs, the one nearest the image centre among those at least half as large as
/// the largest: the target being aimed at, not whichever neighbour happens to be biggest.
pub fn right_candidate(blobs: Vec<BlobDetection>, centre: DVec2) -> Option<BlobDetection> {
    let largest = blobs.iter().map(|b| b.area_px).fold(0.0, f64::max);
    blobs
        .into_iter()
        .filter(|b| b.area_px >= largest / 2.0)
        .min_by(|a, b| {
            a.centre_px
                .distance(centre)
                .total_cmp(&b.centre_px.distance(centre))
        })
}

/// Ground truth for the place detector.
pub fn true_place(
    world: &World,
    camera: &CameraId,
    target: PlaceTarget,
) -> Result<Option<EdgeDetection>, SimError> {
    let (cam, optical) = world.camera(camera)?;
    let Some(run) = world.layout().run(target.wall, target.run) else {
        return Ok(None);
    };
    let dir = run.dir.extend(0.0);
    // The last brick laid in the layer, furthest along the run.
    let last = world
        .placed(target.wall)
        .into_iter()
        .map(|(slot, brick)| (world.layout().slot(slot), brick))
        .filter(|(s, _)| s.run == target.run && s.layer == target.layer)
        .max_by(|a, b| a.0.end_m.total_cmp(&b.0.end_m));
    let (kind, point) = match last {
        Some((_, brick)) => {
            let b = &world.bricks()[brick.0 as usize];
            let pose = world.brick_frame(brick);
            let x = pose.q * DVec3::X;
            let sign = if x.dot(dir) >= 0.0 { 1.0 } else { -1.0 };
            let edge = pose.transform_point(DVec3::new(sign * b.size_m.x / 2.0, 0.0, b.size_m.z / 2.0));
            (EdgeKind::BrickEdge, edge)
        }
        None => {
            let height: f64 = world
                .layout()
                .slots
                .iter()
                .find(|s| s.wall == target.wall && s.run == target.run && s.layer == target.layer)
                .map_or(0.0, |s| {
                    s.pose.p_m.z - run.start_m.z - world.mission().bricks.get(s.colour).height_m / 2.0
                });
            (EdgeKind::Channel, run.point(0.0, height))
        }
    };
    let Some(point_px) = cam.project(&optical, point) else {
        return Ok(None);
    };
    let Some(ahead_px) = cam.project(&optical, point + dir * 0.1) else {
        return Ok(None);
    };
    if !cam.in_image(point_px) {
        return Ok(None);
    }
    let body = world.mount_frames(&camera.agent)?.body;
    let d = ahead_px - point_px;
    let body_dir = body.q.conjugate() * dir;
    let along = (point - run.start_m).truncate().dot(run.dir);
    let line = run.point(along, 0.0).truncate().extend(point.z);
    Ok(Some(EdgeDetection {
        kind,
        point_px,
        angle_deg: d.y.atan2(d.x).to_degrees(),
        point_body_m: body.inverse_transform_point(point),
        yaw_body_rad: body_dir.y.atan2(body_dir.x),
        line_body_m: Some(body.inverse_transform_point(line)),
    }))
}

impl Perception for Oracle {
    fn pick(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Option<Colour>,
    ) -> Result<Option<BlobDetection>, SimError> {
        let truth = true_pick(world, camera, colour)?;
        Ok(self.finish(truth))
    }

    fn place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError> {
        let Some(truth) = true_place(world, camera, target)? else {
            return Ok(None);
        };
        if self.dropped() {
            return Ok(None);
        }
        let n = self.noise.clone();
        Ok(Some(EdgeDetection {
            point_px: truth.point_px
                + DVec2::new(gaussian(&mut self.rng), gaussian(&mut self.rng)) * n.centre_sigma_px,
            angle_deg: truth.angle_deg + gaussian(&mut self.rng) * n.yaw_sigma_deg,
            ..truth
        }))
    }

    fn front(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Colour,
    ) -> Result<Option<BlobDetection>, SimError> {
        let truth = true_front(world, camera, colour)?;
        Ok(self.finish(truth))
    }
}
