//! Rendered perception: each camera query renders that camera's image with wgpu and runs the
//! seed's detectors on the pixels (`mason_sim::vision`), a drop-in for the oracle behind the
//! same `Perception` trait. The behaviours already query each camera at its own rate; a second
//! query of one camera in the same physics step reuses the image.
//!
//! Image measurements become body-frame places the way the vehicle would: the edge's pixel is
//! a ray from the camera, met with the plane the plan says that edge lies in (the vehicle
//! knows its own pose and the wall's layout).
//! - The last laid brick: seen from beyond its end (the UAV's side camera looking back), the
//!   end face shows and the image extreme is the face's bottom edge, so the ray meets the
//!   slot's bottom plane and the point reported is straight above, on the top, where the
//!   oracle puts it; seen from back over the brick (the UGV's arm camera), the top's edge
//!   bounds the blob and the ray meets the top.
//! - An empty first layer (layers count from 1): the channel's start, whose image extreme is the top of its side
//!   walls there; the ray meets the plane of those tops, and the point drops to the floor.
//! - An empty upper layer: the start of the layer below, on its top.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use glam::{DVec2, DVec3};
use image::RgbaImage;
use mason_planner::colour::{Colour, WallKind};
use mason_planner::layout::Run;
use mason_sim::camera::PinholeCamera;
use mason_sim::perception::{EdgeKind, PlaceTarget, true_pick, true_place};
use mason_sim::site::SitePart;
use mason_sim::vision::edge::{EdgeClass, EdgeEnd, EdgeFound, EdgeTarget, detect_edge, detect_line};
use mason_sim::vision::front::detect_front;
use mason_sim::vision::pick::detect_pick;
use mason_sim::{BlobDetection, CameraId, EdgeDetection, Frame, Perception, SimError, World};

use crate::render::{DrawList, RenderError, Renderer, ViewCamera};

/// Which sensors the vehicles see through: the oracle's (the truth through the camera model,
/// with noise and dropouts) or cameras rendered on the GPU and the vision that reads them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptionKind {
    Oracle,
    Rendered,
}

/// Time spent, for the benchmarks and the run summary.
#[derive(Debug, Clone, Copy, Default)]
pub struct SensorStats {
    pub frames: u64,
    pub render: Duration,
    pub detect: Duration,
    /// The place detector against the oracle's truth, metres in the body frame's plane.
    pub place: TruthCheck,
    /// The pick detector against the oracle's truth, pixels of centre.
    pub pick: TruthCheck,
    /// The place detector's line of the run against the truth's, metres across the run.
    pub line: TruthCheck,
}

/// How a detector's answers compared with the truth over a run: the debugging figure behind a
/// controller that misbehaves only on rendered images.
#[derive(Debug, Clone, Copy, Default)]
pub struct TruthCheck {
    /// Both found something: errors summed over these.
    pub compared: u64,
    pub error_sum: f64,
    pub error_max: f64,
    /// Answers off by more than the check's threshold.
    pub off: u64,
    /// The truth is in view and the detector found nothing.
    pub missed: u64,
    /// The detector found something the truth does not have.
    pub spurious: u64,
}

impl TruthCheck {
    fn record(&mut self, error: Option<f64>, truth: bool, found: bool, threshold: f64) {
        match (truth, found, error) {
            (true, true, Some(e)) => {
                self.compared += 1;
                self.error_sum += e;
                self.error_max = self.error_max.max(e);
                if e > threshold {
                    self.off += 1;
                }
            }
            (true, false, _) => self.missed += 1,
            (false, true, _) => self.spurious += 1,
            _ => {}
        }
    }

    pub fn mean(&self) -> f64 {
        self.error_sum / self.compared.max(1) as f64
    }
}

/// Half the corridor an edge is looked for in, in run widths: the run and a margin.
pub const CORRIDOR_HALF_WIDTHS: f64 = 0.7;

/// An edge found this close to the image border is cut by it, and refused.
pub const BORDER_PX: f64 = 3.0;
/// The run's line beyond a last brick's end is fitted from this far past the end, clear of
/// the end's own blurred pixels.
pub const LINE_GAP_PX: f64 = 3.0;

/// A line of the run further across than this from the truth's counts as off.
pub const LINE_OFF_M: f64 = 0.02;
/// A place answer further than this from the truth counts as off.
pub const PLACE_OFF_M: f64 = 0.05;
/// A pick centre further than this from the truth counts as off.
pub const PICK_OFF_PX: f64 = 3.0;

/// Cameras rendered on the GPU, their images run through the detectors.
#[derive(Debug)]
pub struct RenderedPerception {
    renderer: Renderer,
    /// The last image of each camera, and the physics step (and state hash) it shows.
    frames: HashMap<(String, String), ((u64, u64), RgbaImage)>,
    pub stats: SensorStats,
}

impl RenderedPerception {
    pub fn new(renderer: Renderer) -> Self {
        Self {
            renderer,
            frames: HashMap::new(),
            stats: SensorStats::default(),
        }
    }

    /// A renderer on the first adapter; fails with what to install when there is none.
    pub fn headless() -> Result<Self, RenderError> {
        Ok(Self::new(Renderer::headless()?))
    }

    pub fn gpu_name(&self) -> String {
        self.renderer.gpu.describe()
    }

    /// The camera's image now, its model and optical frame.
    pub fn image(
        &mut self,
        world: &World,
        id: &CameraId,
    ) -> Result<(&RgbaImage, PinholeCamera, Frame), SimError> {
        let (camera, optical) = world.camera(id)?;
        let key = (id.agent.to_string(), id.camera.clone());
        // The same world state: the step count alone would confuse two worlds.
        let step = (world.steps(), world.state_hash());
        let fresh = self.frames.get(&key).is_some_and(|(s, _)| *s == step);
        if !fresh {
            let started = Instant::now();
            let view = ViewCamera::pinhole(&camera, optical);
            let list = DrawList::world(world, Some(&id.agent));
            let img = self
                .renderer
                .render(&list, &view)
                .map_err(|e| SimError::Sensor(format!("camera {}/{}: {e}", id.agent, id.camera)))?;
            self.stats.frames += 1;
            self.stats.render += started.elapsed();
            self.frames.insert(key.clone(), (step, img));
        }
        let img = self
            .frames
            .get(&key)
            .map(|(_, img)| img)
            .ok_or_else(|| SimError::Sensor("camera image missing after rendering".into()))?;
        Ok((img, camera, optical))
    }
}

/// Where the pixel's ray from the camera meets the horizontal plane at `z`, if in front.
pub fn ray_to_plane(camera: &PinholeCamera, optical: &Frame, px: DVec2, z: f64) -> Option<DVec3> {
    let dir = optical.q * camera.ray(px);
    if dir.z.abs() < 1e-9 {
        return None;
    }
    let t = (z - optical.p_m.z) / dir.z;
    (t > 0.0).then(|| optical.p_m + dir * t)
}

/// Whether another run of the wall ends or starts where `run` starts (a zig-zag corner), so
/// that the channel runs on past its start.
fn starts_at_corner(world: &World, run: &Run) -> bool {
    let start = run.start_m.truncate();
    world.layout().runs.iter().any(|r| {
        let (a, b) = (r.start_m.truncate(), r.start_m.truncate() + r.dir * r.length_m);
        r.wall == run.wall
            && r.number != run.number
            && (a.distance(start) < run.width_m || b.distance(start) < run.width_m)
    })
}

/// What the plan says the place camera should find for `target`, and where.
struct Expected {
    kind: EdgeKind,
    class: EdgeClass,
    end: EdgeEnd,
    /// The point the oracle reports (top of the brick's end, or the run's start at its layer).
    point: DVec3,
    /// The plane the image extreme lies in when the end's face is seen (the camera is beyond
    /// the end, along the run)...
    plane_z: f64,
    /// ... and when it is not (the camera is back over the brick): the top's edge then bounds
    /// the blob.
    unseen_face_z: f64,
}

fn expected(world: &World, target: PlaceTarget) -> Option<Expected> {
    let layout = world.layout();
    let run = layout.run(target.wall, target.run)?;
    let last = world
        .placed(target.wall)
        .into_keys()
        .map(|slot| layout.slot(slot))
        .filter(|s| s.run == target.run && s.layer == target.layer)
        .max_by(|a, b| a.end_m.total_cmp(&b.end_m));
    let height = |colour: Colour| world.mission().bricks.get(colour).height_m;
    if let Some(slot) = last {
        let h = height(slot.colour);
        let bottom = slot.pose.p_m.z - h / 2.0;
        let end = run.point(slot.end_m, 0.0);
        return Some(Expected {
            kind: EdgeKind::BrickEdge,
            class: EdgeClass::Brick(slot.colour),
            end: EdgeEnd::End,
            point: DVec3::new(end.x, end.y, bottom + h),
            plane_z: bottom,
            unseen_face_z: bottom + h,
        });
    }
    let first = layout
        .slots
        .iter()
        .find(|s| s.wall == target.wall && s.run == target.run && s.layer == target.layer)?;
    let base = first.pose.p_m.z - height(first.colour) / 2.0;
    let start = run.point(0.0, base - run.start_m.z);
    if target.layer <= 1 {
        // The UGV wall's first layer lies on its bare L base: no channel to measure; its arm
        // camera places by the base's known pose.
        if target.wall != WallKind::Uav {
            return None;
        }
        let side_top = world
            .site()
            .iter()
            .filter(|b| b.part == SitePart::UavWallChannelSide)
            .filter(|b| (b.frame.p_m - start).truncate().length() < 1.0 + b.half_m.max_element())
            .map(|b| b.frame.p_m.z + b.half_m.z)
            .fold(base, f64::max);
        return Some(Expected {
            kind: EdgeKind::Channel,
            class: EdgeClass::Steel,
            end: EdgeEnd::Start,
            point: start,
            plane_z: side_top.min(base + 0.3),
            unseen_face_z: side_top.min(base + 0.3),
        });
    }
    Some(Expected {
        kind: EdgeKind::Channel,
        class: EdgeClass::AnyBrick,
        end: EdgeEnd::Start,
        point: start,
        plane_z: base,
        unseen_face_z: base,
    })
}

impl RenderedPerception {
    /// The place camera's edge, measured on the rendered image, with the run's line where it
    /// is measured ([`find_edge_and_line`]); the trial's answers ([`Perception::place`]) leave
    /// the line out.
    pub fn measure_place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError> {
        let (Some(exp), Some(run)) = (
            expected(world, target),
            world.layout().run(target.wall, target.run),
        ) else {
            return Ok(None);
        };
        let (img, cam, optical) = self.image(world, camera)?;
        let started = Instant::now();
        let found = find_edge_and_line(world, &cam, &optical, img, target);
        self.stats.detect += started.elapsed();
        let Some((found, line_px)) = found else {
            return Ok(None);
        };
        let plane_z = if (optical.p_m - exp.point).truncate().dot(run.dir) > 0.0 {
            exp.plane_z
        } else {
            exp.unseen_face_z
        };
        let (s, c) = found.angle_deg.to_radians().sin_cos();
        let along = found.point_px + DVec2::new(c, s) * 20.0;
        let (Some(p), Some(q)) = (
            ray_to_plane(&cam, &optical, found.point_px, plane_z),
            ray_to_plane(&cam, &optical, along, plane_z),
        ) else {
            return Ok(None);
        };
        let point = DVec3::new(p.x, p.y, exp.point.z);
        let body = world.mount_frames(&camera.agent)?.body;
        let run_dir = body.q.conjugate() * (q - p).normalize_or(run.dir.extend(0.0));
        // The line's point, level with the edge's: in the plane the last brick stands on (the
        // channel's floor), or for a channel's start in the edge's own.
        let line_z = match exp.kind {
            EdgeKind::Channel => plane_z,
            EdgeKind::BrickEdge => exp.plane_z,
        };
        let line = line_px
            .and_then(|px| ray_to_plane(&cam, &optical, px, line_z))
            .map(|l| DVec3::new(l.x, l.y, exp.point.z));
        Ok(Some(EdgeDetection {
            kind: exp.kind,
            point_px: found.point_px,
            angle_deg: found.angle_deg,
            point_body_m: body.inverse_transform_point(point),
            yaw_body_rad: run_dir.y.atan2(run_dir.x),
            line_body_m: line.map(|l| body.inverse_transform_point(l)),
        }))
    }
}

/// The place camera's edge of `target` in `img`, taken by `cam` with its optical frame at
/// `optical`, in pixels: the plan says what to look for and where (the run's corridor in the
/// image), the pixels say where it is. `None` when the plan's edge is out of view, at a zig-zag
/// corner (no start to see), or cut by the image border.
pub fn find_edge(
    world: &World,
    cam: &PinholeCamera,
    optical: &Frame,
    img: &RgbaImage,
    target: PlaceTarget,
) -> Option<EdgeFound> {
    find_edge_and_line(world, cam, optical, img, target).map(|(edge, _)| edge)
}

/// As [`find_edge`], with the point of the run's centre line across from the edge where the
/// pixels measure it apart from the last brick, on the first layer: for a channel's start, the
/// line fitted through the channel's centres just inside it, which gave the edge's place
/// across; for a last brick's end, the line fitted through the bare channel just beyond it,
/// where the next brick goes. A brick laid off the line then need not hand its error on to the
/// next (the trial does not use it yet: see [`RenderedPerception::measure_place`]).
pub fn find_edge_and_line(
    world: &World,
    cam: &PinholeCamera,
    optical: &Frame,
    img: &RgbaImage,
    target: PlaceTarget,
) -> Option<(EdgeFound, Option<DVec2>)> {
    let exp = expected(world, target)?;
    let run = world.layout().run(target.wall, target.run)?;
    let dir = run.dir.extend(0.0);
    let near = cam.project(optical, exp.point)?;
    let ahead = cam.project(optical, exp.point + dir * 0.1)?;
    // The plan's edge out of view: whatever blob extreme is found is not it.
    if !cam.in_image(near) {
        return None;
    }
    // Joined to the run before it: there is no end to see, and the neighbour's steel runs
    // into this run's corridor. The plan's place stands (the behaviour places by its pose
    // estimate when the camera gives nothing).
    if exp.kind == EdgeKind::Channel && starts_at_corner(world, run) {
        return None;
    }
    // The run's corridor in the image: its width at the expected edge, a little wider.
    let across = DVec3::new(-dir.y, dir.x, 0.0) * run.width_m * CORRIDOR_HALF_WIDTHS;
    let band = cam
        .project(optical, exp.point + across)
        .map_or(f64::INFINITY, |p| p.distance(near));
    let query = EdgeTarget {
        class: exp.class,
        end: exp.end,
        run_dir_px: (ahead - near).normalize_or(DVec2::X),
        near_px: near,
        band_px: Some(band),
    };
    // The end from its extreme; across and direction from a line fitted through the run's
    // centres just inside it (an end slanted in the image shows only a corner at its extreme).
    let end = detect_edge(img, query)?;
    let inside = match exp.end {
        EdgeEnd::End => (-band * 4.0, -2.0),
        EdgeEnd::Start => (2.0, band * 4.0),
    };
    let at_end = EdgeTarget {
        near_px: end.point_px,
        ..query
    };
    let fitted = detect_line(img, at_end, inside.0, inside.1);
    let found = fitted.clone().unwrap_or(end);
    // An extreme on the image border is where the view ends, not where the blob does.
    let (w, h) = (f64::from(cam.width_px), f64::from(cam.height_px));
    let on_border =
        |p: DVec2| p.x < BORDER_PX || p.y < BORDER_PX || p.x > w - BORDER_PX || p.y > h - BORDER_PX;
    if on_border(found.point_px) {
        return None;
    }
    let line = match exp.kind {
        // Only the steel channel of the first layer: the layer below's bricks show one side
        // face as well as their tops, and a brick dropped beyond the last joins them.
        _ if target.layer > 1 => None,
        EdgeKind::Channel => fitted.map(|f| f.point_px),
        EdgeKind::BrickEdge => {
            // Beyond the end, where the next brick goes: the bare channel.
            let beyond = EdgeTarget {
                class: EdgeClass::Steel,
                near_px: found.point_px,
                ..query
            };
            let (from, to) = match exp.end {
                EdgeEnd::End => (LINE_GAP_PX, band * 4.0),
                EdgeEnd::Start => (-band * 4.0, -LINE_GAP_PX),
            };
            detect_line(img, beyond, from, to)
                .map(|l| l.point_px)
                .filter(|p| !on_border(*p))
        }
    };
    Some((found, line))
}

impl Perception for RenderedPerception {
    fn pick(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Option<Colour>,
    ) -> Result<Option<BlobDetection>, SimError> {
        let (img, _, _) = self.image(world, camera)?;
        let started = Instant::now();
        let found = detect_pick(img, colour).map(|b| b.detection());
        self.stats.detect += started.elapsed();
        let truth = true_pick(world, camera, colour)?;
        let error = truth.zip(found).map(|(t, f)| t.centre_px.distance(f.centre_px));
        self.stats
            .pick
            .record(error, truth.is_some(), found.is_some(), PICK_OFF_PX);
        Ok(found)
    }

    fn place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError> {
        let found = self.measure_place(world, camera, target)?;
        let truth = true_place(world, camera, target)?;
        let error = truth
            .zip(found)
            .map(|(t, f)| (t.point_body_m - f.point_body_m).truncate().length());
        self.stats
            .place
            .record(error, truth.is_some(), found.is_some(), PLACE_OFF_M);
        // The line across the run from the truth's, where both have one.
        let line = |d: Option<EdgeDetection>| d.and_then(|d| d.line_body_m.map(|l| (l, d.yaw_body_rad)));
        let line_error = line(truth).zip(line(found)).map(|((t, yaw), (f, _))| {
            let across = DVec2::from_angle(yaw).perp();
            (f - t).truncate().dot(across).abs()
        });
        self.stats.line.record(
            line_error,
            line(truth).is_some() && found.is_some(),
            line(found).is_some(),
            LINE_OFF_M,
        );
        // Measured, not yet handed to the behaviour: in rendered trials that placed across the
        // run from it, the UAVs laid fewer bricks (seeds 2020 and 1: 33 and 28 of 46 against 34
        // and 32; followed down as well, 30 of 46). See the README.
        Ok(found.map(|f| EdgeDetection {
            line_body_m: None,
            ..f
        }))
    }

    fn front(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Colour,
    ) -> Result<Option<BlobDetection>, SimError> {
        let (img, _, _) = self.image(world, camera)?;
        let started = Instant::now();
        let found = detect_front(img, colour).map(|b| b.detection());
        self.stats.detect += started.elapsed();
        Ok(found)
    }
}

/// A handle on rendered perception that a trial can own while the caller still reads its
/// [`SensorStats`].
#[derive(Debug, Clone)]
pub struct SharedPerception(pub std::rc::Rc<std::cell::RefCell<RenderedPerception>>);

impl SharedPerception {
    pub fn new(p: RenderedPerception) -> Self {
        Self(std::rc::Rc::new(std::cell::RefCell::new(p)))
    }

    pub fn stats(&self) -> SensorStats {
        self.0.borrow().stats
    }
}

impl Perception for SharedPerception {
    fn pick(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Option<Colour>,
    ) -> Result<Option<BlobDetection>, SimError> {
        self.0.borrow_mut().pick(world, camera, colour)
    }

    fn place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError> {
        self.0.borrow_mut().place(world, camera, target)
    }

    fn front(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Colour,
    ) -> Result<Option<BlobDetection>, SimError> {
        self.0.borrow_mut().front(world, camera, colour)
    }
}
