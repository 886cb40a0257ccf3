//! The UAV's onboard behaviour: take off, lawn-mower exploration reporting what the down camera
//! sees, corridor transits, the seed's camera PD alignment over a plate, grip and confirm, the
//! place camera's channel or edge detection with the drop pose update, release and report.

use std::collections::VecDeque;

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::layout::{Layout, SlotId};
use mason_planner::messages::{FailReason, PlaceLook, PlaceReference, SiteObject, TaskKind, ToStation};
use mason_planner::mission::{AgentId, UavModel, VehicleModel};

use super::look::CHECK_LOOKS;
use super::pd::Pd;
use super::shared::{nearest_heading, nominal_reference};
use super::{ControlSample, Ctx, StageResult};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::perception::{CameraId, EdgeKind, PlaceTarget, polygon::normalise_axis_deg};
use crate::uav::UavSetpoint;
use crate::world::{SimError, World};

/// Height of the down camera above a plate while the seed's PD laws align over it.
pub const ALIGN_HEIGHT_M: f64 = 1.0;
/// Height of the down camera above a plate when the alignment starts.
pub const APPROACH_HEIGHT_M: f64 = 1.6;
/// Speed of the final descent onto a plate.
pub const TOUCH_DOWN_MPS: f64 = 0.35;
/// Height of the gripper face above the slot's top while the place camera observes.
pub const OBSERVE_HEIGHT_M: f64 = 1.0;
/// How far above its resting place a brick is let go.
pub const RELEASE_GAP_M: f64 = 0.04;
/// After letting go, the UAV rises this far over the drop and looks down at the brick.
pub const CHECK_RISE_M: f64 = 0.6;
/// ... for at most this long.
pub const CHECK_SECS: f64 = 2.0;
/// How close and how long the vehicle holds over a drop pose before it lets go.
pub const SETTLE_TOLERANCE_M: f64 = 0.03;
pub const SETTLE_SECS: f64 = 0.4;
/// The points of a transit: up to the corridor over the start, across, down over the target.
const TRANSIT_POINTS: usize = 3;
/// A vehicle that cannot settle (gusts of its own downwash off the wall) lets go anyway.
pub const SETTLE_TIMEOUT_SECS: f64 = 6.0;
/// Largest believable distance between a seen reference edge and where the layout puts it:
/// five standard deviations of the GPS drift, short of the 0.3 m of the shortest brick (the
/// edge before it, seen when the last brick missed). At four, a fix 0.198 m off along the run
/// had its edge refused, and the brick went down where the fix put it (seed 2, slot 28).
pub const MAX_REFERENCE_SHIFT_M: f64 = 0.25;
/// Detections averaged for the drop pose update.
pub const OBSERVE_FRAMES: usize = 8;
/// How far each place-camera frame moves a tracked drop towards where that frame puts it.
pub const TRACK_GAIN: f64 = 0.5;

/// What a settle over a drop keeps looking at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub slot: SlotId,
    pub reference: PlaceReference,
}

/// One place-camera detection in the vehicle's estimated world frame (its GPS error included,
/// as the drop it aims is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// The reference edge: the run's start or the last brick's far end.
    pub edge_m: DVec3,
    /// A point on the run's centre line, where the detector measures it.
    pub line_m: Option<DVec3>,
    /// The run's heading.
    pub yaw_rad: f64,
}

impl Seen {
    /// The mean of several detections (headings on the circle); the line only if every one
    /// measured it.
    fn mean(samples: &[Seen]) -> Option<Seen> {
        let n = samples.len();
        if n == 0 {
            return None;
        }
        let edge_m = samples.iter().map(|s| s.edge_m).sum::<DVec3>() / n as f64;
        let line_m = samples
            .iter()
            .map(|s| s.line_m)
            .sum::<Option<DVec3>>()
            .map(|sum| sum / n as f64);
        let (sx, sy) = samples
            .iter()
            .fold((0.0, 0.0), |(x, y), s| (x + s.yaw_rad.cos(), y + s.yaw_rad.sin()));
        Some(Seen {
            edge_m,
            line_m,
            yaw_rad: sy.atan2(sx),
        })
    }
}

/// A brick that left the gripper before the vehicle let it go, and the look down that follows
/// (a [`Stage::Check`]): did it come to rest in its slot anyway, or where on the ground is it?
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slip {
    /// The GPS fix when the vehicle found its gripper empty.
    at_m: DVec3,
    /// Whether the look is the one planned over the slot (the brick may lie in it), or one
    /// from where the vehicle was (it slipped on the way).
    over_slot: bool,
}

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    /// Through waypoints (GPS frame) with a heading; `explore` reports what it sees on the way.
    Fly {
        path: VecDeque<DVec3>,
        yaw: f64,
        explore: bool,
        elapsed: f64,
    },
    /// To one point and settle there: within [`SETTLE_TOLERANCE_M`], nearly still, for
    /// [`SETTLE_SECS`] (where a brick is let go).
    Settle {
        to: DVec3,
        yaw: f64,
        still: f64,
        elapsed: f64,
        /// Over a drop: keep looking at the reference and move `to` with it, so that the GPS
        /// fix drifting while the vehicle settles and goes down does not move the drop.
        track: Option<Track>,
    },
    /// The seed's PD laws over the plate until centred, aligned and at the grip height.
    AlignPick {
        colour: Colour,
        desired_area: f64,
        stable: f64,
        elapsed: f64,
    },
    /// Magnet on, straight down at a fixed speed, still re-centring, until it holds.
    TouchDown {
        colour: Colour,
        start_z: f64,
        elapsed: f64,
    },
    /// Just after letting go, up a little and a look down: where did the brick land? The
    /// distance of its plate from where it was dropped goes to the station.
    Check {
        drop: DVec3,
        colour: Colour,
        /// The brick's top face.
        top_z: f64,
        /// The brick's heading (its plates lie along it).
        yaw_rad: f64,
        elapsed: f64,
        /// Frames looked at since the vehicle got there.
        looks: u32,
        /// Set when the brick left the gripper before it was let go (see [`Slip`]).
        slipped: Option<Slip>,
    },
    /// The place camera's detections of the reference, averaged.
    Observe { samples: Vec<Seen>, elapsed: f64 },
    /// Magnet off above the drop pose; wait for the brick to leave.
    Release { elapsed: f64 },
    /// Down to the ground and motors off.
    Land { elapsed: f64 },
}

#[derive(Debug, Clone)]
pub struct UavMachine {
    pub model: UavModel,
    stages: VecDeque<Stage>,
    /// What the vehicle believes it carries.
    pub carrying: Option<Colour>,
    pub slip_armed: bool,
    slipped_at: Option<DVec3>,
    next_frame: f64,
    pd: [Pd; 4],
    /// Heading the vehicle holds while hovering.
    hold: Option<(DVec3, f64)>,
    reported: Vec<SiteObject>,
    /// What the look after the last place found, for its report.
    pub look: Option<PlaceLook>,
}

impl UavMachine {
    pub fn new(model: UavModel) -> Self {
        let g = model.vision_pd.clone();
        Self {
            pd: [
                Pd::new(g.centre),
                Pd::new(g.centre),
                Pd::new(g.yaw),
                Pd::new(g.area),
            ],
            model,
            stages: VecDeque::new(),
            carrying: None,
            slip_armed: false,
            slipped_at: None,
            next_frame: 0.0,
            hold: None,
            reported: Vec::new(),
            look: None,
        }
    }

    fn camera_period(&self, name: &str) -> f64 {
        1.0 / self
            .model
            .cameras
            .iter()
            .find(|c| c.name == name)
            .map_or(30.0, |c| c.rate_hz)
    }

    fn down_camera_z(&self) -> f64 {
        self.model.cameras.first().map_or(0.0, |c| c.mount_xyz_m.z)
    }

    fn estimate(world: &World, agent: &AgentId) -> Result<Frame, SimError> {
        let truth = world.vehicle_frame(agent)?;
        Ok(Frame::new(world.gps_fix(agent)?, truth.q))
    }

    pub fn hover_here(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.hold(world, agent)
    }

    /// Hover where it is (held, yielding, or between tasks in the air).
    pub fn hold(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        let est = Self::estimate(world, agent)?;
        if est.p_m.z - self.model.gripper_offset_m < 0.1 {
            return world.command_uav(agent, UavSetpoint::Off);
        }
        let (p, yaw) = *self.hold.get_or_insert((est.p_m, crate::bricks::brick_yaw(&est)));
        world.command_uav(agent, UavSetpoint::Position { p_m: p, yaw_rad: yaw })
    }

    /// The next hold is where it is then, not where the last one was.
    pub fn forget_hold(&mut self) {
        self.hold = None;
    }

    /// Goes on after a hold or a yield. One still on the climb to its corridor climbs where it
    /// is now: the point it set off from may be metres back, where it gave way from (over a
    /// pile spot another UAV has gone down to since), and the station expects it to go on from
    /// where it waited.
    pub fn resume(&mut self, world: &World, agent: &AgentId) -> Result<(), SimError> {
        self.hold = None;
        let est = Self::estimate(world, agent)?;
        if let Some(Stage::Fly {
            path, explore: false, ..
        }) = self.stages.front_mut()
            && path.len() == TRANSIT_POINTS
            && let Some(climb) = path.front_mut()
        {
            *climb = est.p_m.truncate().extend(climb.z);
        }
        Ok(())
    }

    /// Hover at `at` from now on while held or yielding (a point out of the others' way).
    pub fn hold_at(&mut self, world: &mut World, agent: &AgentId, at: DVec3) -> Result<(), SimError> {
        let est = Self::estimate(world, agent)?;
        self.hold = Some((at, crate::bricks::brick_yaw(&est)));
        Ok(())
    }

    pub fn crash(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        self.stages.clear();
        self.carrying = None;
        world.command_uav(agent, UavSetpoint::Off)
    }

    pub fn reset(&mut self, world: &mut World, agent: &AgentId, home_m: DVec2) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.slip_armed = false;
        if let Some(brick) = world.release_now(agent)? {
            // The crew takes the brick off and lays it beside the take-off point.
            world.teleport_brick(
                brick,
                Frame::yaw(home_m.extend(0.1) + DVec3::new(0.0, -1.5, 0.0), 0.0),
            )?;
        }
        world.set_magnet(agent, false)?;
        self.carrying = None;
        world.teleport_vehicle(agent, Frame::yaw(home_m.extend(self.model.gripper_offset_m), 0.0))?;
        world.command_uav(agent, UavSetpoint::Off)
    }

    /// Plans a task.
    pub fn start(&mut self, world: &mut World, agent: &AgentId, kind: &TaskKind) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.slipped_at = None;
        self.look = None;
        let est = Self::estimate(world, agent)?;
        let here = est.p_m;
        let yaw_now = crate::bricks::brick_yaw(&est);
        let corridor = kind.corridor_m().unwrap_or(5.0).max(here.z);
        let transit = |to: DVec2, arrive_z: f64| {
            VecDeque::from(vec![
                here.truncate().extend(corridor),
                to.extend(corridor),
                to.extend(arrive_z),
            ])
        };
        match kind {
            TaskKind::Explore { waypoints_m } => {
                let mut path: VecDeque<DVec3> = waypoints_m.iter().copied().collect();
                if let Some(first) = path.front().copied() {
                    path.push_front(here.truncate().extend(first.z));
                }
                self.stages.push_back(Stage::Fly {
                    path,
                    yaw: yaw_now,
                    explore: true,
                    elapsed: 0.0,
                });
            }
            TaskKind::Pick { colour, pose, .. } => {
                let brick = world.mission().bricks.get(*colour).clone();
                let top = pose.p_m.z + brick.height_m / 2.0;
                let yaw = nearest_heading(pose.yaw_rad + std::f64::consts::FRAC_PI_2, yaw_now);
                let approach = top + APPROACH_HEIGHT_M - self.down_camera_z();
                self.stages.push_back(Stage::Fly {
                    path: transit(pose.xy(), approach),
                    yaw,
                    explore: false,
                    elapsed: 0.0,
                });
                let fx = self.down_fx();
                let plate = brick.largest_plate_area_m2();
                self.stages.push_back(Stage::AlignPick {
                    colour: *colour,
                    desired_area: fx * fx * plate / (ALIGN_HEIGHT_M * ALIGN_HEIGHT_M),
                    stable: 0.0,
                    elapsed: 0.0,
                });
                // Done once the magnet holds: the place task climbs out in its corridor.
                self.stages.push_back(Stage::TouchDown {
                    colour: *colour,
                    start_z: 0.0,
                    elapsed: 0.0,
                });
            }
            TaskKind::Place { slot, colour, .. } => {
                let layout = world.layout();
                let s = layout.slot(*slot);
                let Some(run) = layout.run(s.wall, s.run).cloned() else {
                    return Ok(());
                };
                // Above the slot, the brick (across the body) along the run, the body's y and the
                // place camera looking back along the run at the reference edge.
                let h = world.mission().bricks.get(*colour).height_m;
                let above = s.pose.p_m.z + h / 2.0 + OBSERVE_HEIGHT_M + self.model.gripper_offset_m;
                let obs_yaw = run.yaw_rad() + std::f64::consts::FRAC_PI_2;
                self.stages.push_back(Stage::Fly {
                    path: transit(s.pose.xy(), above),
                    yaw: obs_yaw,
                    explore: false,
                    elapsed: 0.0,
                });
                self.stages.push_back(Stage::Observe {
                    samples: Vec::new(),
                    elapsed: 0.0,
                });
            }
            TaskKind::ReturnHome { position_m, .. } => {
                self.stages.push_back(Stage::Fly {
                    path: transit(*position_m, 1.0 + self.model.gripper_offset_m),
                    yaw: yaw_now,
                    explore: false,
                    elapsed: 0.0,
                });
                self.stages.push_back(Stage::Land { elapsed: 0.0 });
            }
        }
        Ok(())
    }

    fn down_fx(&self) -> f64 {
        self.model.cameras.first().map_or(1.0, |c| {
            f64::from(c.width_px) / 2.0 / (c.hfov_deg.to_radians() / 2.0).tan()
        })
    }

    /// One control step of the task `kind`.
    pub fn step(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        kind: &TaskKind,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        if self.slip_due() {
            // The injected slip: the magnet lets go on the way down to the drop.
            self.slip_armed = false;
            ctx.world.release_now(agent)?;
        }
        // A brick that left the gripper on the way is a slip, whatever the stage.
        let holding = matches!(ctx.world.magnet_status(agent)?, MagnetStatus::Holding { .. });
        if self.carrying.is_some() && !holding && !matches!(self.stages.front(), Some(Stage::Release { .. }))
        {
            self.carrying = None;
            let at = ctx.world.gps_fix(agent)?;
            self.slipped_at.get_or_insert(at);
        }
        let dt = ctx.dt;
        let est = Self::estimate(ctx.world, agent)?;
        if let Some(at_m) = self.slipped_at.take()
            && let TaskKind::Place { colour, .. } = kind
        {
            // The release the look skips past would have turned the magnet off.
            ctx.world.set_magnet(agent, false)?;
            self.look_for_slipped(at_m, *colour, &est, ctx.world);
        }
        let (down_period, side_period) = (self.camera_period("down"), self.camera_period("side"));
        let Some(stage) = self.stages.front_mut() else {
            return Ok(StageResult::Done);
        };
        let outcome = match stage {
            Stage::Fly {
                path,
                yaw,
                explore,
                elapsed,
            } => {
                *elapsed += dt;
                if *explore {
                    report_sightings(ctx, agent, &mut self.reported)?;
                }
                let Some(target) = path.front().copied() else {
                    return self.advance();
                };
                let last = path.len() == 1;
                let speed = ctx.world.vehicle_velocity(agent)?.length();
                // Through a corner within a quarter metre: a climb to a corridor ends near its
                // height before the transit leg begins, so corridors keep their spacing.
                let tol = if last { 0.12 } else { 0.25 };
                if reached(est.p_m, target, tol) && (!last || speed < 0.25) {
                    path.pop_front();
                    *elapsed = 0.0;
                    if path.is_empty() {
                        return self.advance();
                    }
                }
                if *elapsed > 120.0 {
                    StageResult::Failed(FailReason::Aborted)
                } else {
                    ctx.world.command_uav(
                        agent,
                        UavSetpoint::Position {
                            p_m: target,
                            yaw_rad: *yaw,
                        },
                    )?;
                    StageResult::Running
                }
            }
            Stage::Settle {
                to,
                yaw,
                still,
                elapsed,
                track,
            } => {
                *elapsed += dt;
                if let Some(t) = *track
                    && ctx.now >= self.next_frame
                {
                    self.next_frame = ctx.now + side_period;
                    let seen = look_at_reference(ctx, agent, t.slot, t.reference, &est)?;
                    if let Some((shift, _)) = drop_shift(ctx.world, ctx.layout, t.slot, t.reference, seen) {
                        let aim = ctx.layout.slot(t.slot).pose.p_m.truncate() + shift;
                        let xy = to.truncate() + (aim - to.truncate()) * TRACK_GAIN;
                        *to = xy.extend(to.z);
                    }
                }
                let speed = ctx.world.vehicle_velocity(agent)?.length();
                *still = if reached(est.p_m, *to, SETTLE_TOLERANCE_M) && speed < 0.1 {
                    *still + dt
                } else {
                    0.0
                };
                if *still >= SETTLE_SECS || *elapsed > SETTLE_TIMEOUT_SECS {
                    let (xy, tracked) = (to.truncate(), track.is_some());
                    if tracked {
                        // The later stages over the same drop follow where it has moved.
                        for later in self.stages.iter_mut().skip(1) {
                            match later {
                                Stage::Settle {
                                    to, track: Some(_), ..
                                } => *to = xy.extend(to.z),
                                Stage::Check { drop, .. } => *drop = xy.extend(drop.z),
                                _ => {}
                            }
                        }
                    }
                    return self.advance();
                }
                ctx.world.command_uav(
                    agent,
                    UavSetpoint::Position {
                        p_m: *to,
                        yaw_rad: *yaw,
                    },
                )?;
                StageResult::Running
            }
            Stage::AlignPick {
                colour,
                desired_area,
                stable,
                elapsed,
            } => {
                *elapsed += dt;
                let outcome = if *elapsed > 25.0 {
                    StageResult::Failed(FailReason::NotFound)
                } else if ctx.now >= self.next_frame {
                    self.next_frame = ctx.now + down_period;
                    let cam = CameraId::new(agent, "down");
                    match ctx.perception.pick(ctx.world, &cam, Some(*colour))? {
                        Some(d) => {
                            let (cx, cy) = (320.0f64, 240.0f64);
                            let (w, h) = self.model.cameras.first().map_or((cx * 2.0, cy * 2.0), |c| {
                                (f64::from(c.width_px), f64::from(c.height_px))
                            });
                            let e_cx = d.centre_px.x - w / 2.0;
                            let e_cy = d.centre_px.y - h / 2.0;
                            // The brick is taken across the body (along its y), which is the
                            // image's x: then the place camera, looking along the body's y, sees
                            // the edge the brick goes beside.
                            let e_yaw = normalise_axis_deg(-d.yaw_deg);
                            let e_area = d.area_px - *desired_area;
                            let vx_b = -self.pd[1].update(e_cy);
                            let vy_b = -self.pd[0].update(e_cx);
                            let wz = self.pd[2].update(e_yaw);
                            let vz = self.pd[3].update(e_area).clamp(-0.8, 0.8);
                            let yaw = crate::bricks::brick_yaw(&est);
                            let v = DVec2::from_angle(yaw)
                                .rotate(DVec2::new(vx_b, vy_b))
                                .clamp_length_max(1.0);
                            let cmd = DVec3::new(v.x, v.y, vz);
                            *control = ControlSample {
                                e_cx_px: e_cx,
                                e_cy_px: e_cy,
                                e_yaw_deg: e_yaw,
                                e_area_px: e_area,
                                cmd_v_mps: cmd.to_array(),
                                cmd_yaw_rate_rad_s: wz.to_radians(),
                                seen: true,
                            };
                            ctx.world.command_uav(
                                agent,
                                UavSetpoint::Velocity {
                                    v_mps: cmd,
                                    yaw_rate_rad_s: wz.to_radians(),
                                },
                            )?;
                            let good = e_cx.abs() < 6.0
                                && e_cy.abs() < 6.0
                                && e_yaw.abs() < 1.0
                                && e_area.abs() < 0.08 * *desired_area;
                            *stable = if good { *stable + down_period } else { 0.0 };
                        }
                        None => {
                            control.seen = false;
                            self.pd.iter_mut().for_each(Pd::reset);
                            // Nothing in view: hold still and look again.
                            ctx.world.command_uav(
                                agent,
                                UavSetpoint::Velocity {
                                    v_mps: DVec3::ZERO,
                                    yaw_rate_rad_s: 0.0,
                                },
                            )?;
                        }
                    }
                    StageResult::Running
                } else {
                    StageResult::Running
                };
                if *stable >= 0.5 {
                    return self.advance();
                }
                outcome
            }
            Stage::TouchDown {
                colour,
                start_z,
                elapsed,
            } => {
                if *elapsed == 0.0 {
                    *start_z = est.p_m.z;
                    ctx.world.set_magnet(agent, true)?;
                }
                *elapsed += dt;
                let status = ctx.world.magnet_status(agent)?;
                if let MagnetStatus::Holding { .. } = status {
                    self.carrying = Some(*colour);
                    return self.advance();
                }
                let fell_short = est.p_m.z < *start_z - (ALIGN_HEIGHT_M + 0.3);
                if matches!(status, MagnetStatus::Failed { .. }) || *elapsed > 8.0 || fell_short {
                    ctx.world.set_magnet(agent, false)?;
                    self.stages.clear();
                    return Ok(StageResult::Failed(FailReason::AttachFailed));
                }
                let mut v = DVec3::new(0.0, 0.0, -TOUCH_DOWN_MPS);
                if ctx.now >= self.next_frame {
                    self.next_frame = ctx.now + down_period;
                    let cam = CameraId::new(agent, "down");
                    if let Some(d) = ctx.perception.pick(ctx.world, &cam, Some(*colour))? {
                        let vx_b = -self.pd[1].update(d.centre_px.y - 240.0);
                        let vy_b = -self.pd[0].update(d.centre_px.x - 320.0);
                        let yaw = crate::bricks::brick_yaw(&est);
                        let h = DVec2::from_angle(yaw)
                            .rotate(DVec2::new(vx_b, vy_b))
                            .clamp_length_max(0.3);
                        v = DVec3::new(h.x, h.y, v.z);
                        control.cmd_v_mps = v.to_array();
                    }
                    ctx.world.command_uav(
                        agent,
                        UavSetpoint::Velocity {
                            v_mps: v,
                            yaw_rate_rad_s: 0.0,
                        },
                    )?;
                }
                StageResult::Running
            }
            Stage::Observe { samples, elapsed } => {
                *elapsed += dt;
                let TaskKind::Place {
                    slot,
                    reference,
                    colour,
                    ..
                } = kind
                else {
                    return self.advance();
                };
                let (slot, reference, colour) = (*slot, *reference, *colour);
                if ctx.now >= self.next_frame {
                    self.next_frame = ctx.now + side_period;
                    if let Some(seen) = look_at_reference(ctx, agent, slot, reference, &est)? {
                        samples.push(seen);
                    }
                }
                let n = samples.len();
                if n >= OBSERVE_FRAMES || *elapsed > 4.0 {
                    let found = Seen::mean(samples);
                    self.plan_drop(ctx.world, ctx.layout, slot, reference, colour, found, est)?;
                    return self.advance();
                }
                ctx.world.command_uav(
                    agent,
                    UavSetpoint::Position {
                        p_m: est.p_m,
                        yaw_rad: crate::bricks::brick_yaw(&est),
                    },
                )?;
                StageResult::Running
            }
            Stage::Check {
                drop,
                colour,
                top_z,
                yaw_rad,
                elapsed,
                looks,
                slipped,
            } => {
                *elapsed += dt;
                let look_from = *drop + DVec3::Z * CHECK_RISE_M;
                ctx.world.command_uav(
                    agent,
                    UavSetpoint::Position {
                        p_m: look_from,
                        yaw_rad: crate::bricks::brick_yaw(&est),
                    },
                )?;
                let there = reached(est.p_m, look_from, 0.15);
                if there || *elapsed > CHECK_SECS {
                    let cam = CameraId::new(agent, "down");
                    let blob = ctx.perception.pick(ctx.world, &cam, Some(*colour))?;
                    *looks += 1;
                    // A frame can miss what is there: only several in a row say it is gone.
                    if blob.is_some() || *looks >= CHECK_LOOKS {
                        let let_go = super::LetGo {
                            colour: *colour,
                            top_m: drop.truncate().extend(*top_z),
                            yaw_rad: *yaw_rad,
                        };
                        let (camera, _) = ctx.world.camera(&cam)?;
                        let optical = est.compose(&camera.mount);
                        // Its height is the GPS fix's.
                        let sigma = ctx.world.mission().simulation.gps_sigma_z_m;
                        let over_slot = slipped.is_none_or(|s| s.over_slot);
                        let look = if over_slot {
                            super::look_at_place(ctx.world, &camera, &optical, blob, &let_go, sigma)
                        } else {
                            None
                        };
                        if let Some(slip) = *slipped
                            && !matches!(look, Some(PlaceLook::OnWall { .. }))
                        {
                            // Not in its slot: where its plate's ray meets the top of a brick
                            // lying on the ground, if it was seen there; where the vehicle was,
                            // and not to be picked again, if not.
                            let brick = ctx.world.mission().bricks.get(*colour);
                            let (h, half_length) = (brick.height_m, brick.length_m / 2.0);
                            let seen = blob
                                .and_then(|b| super::fallen_at(ctx.world, &camera, &optical, &b, *colour));
                            // Seen neither lying in the slot nor on the ground, but over the
                            // slot: propped askew on the wall where it should lie.
                            let in_slot = slip.over_slot
                                && seen.is_none()
                                && blob.is_some_and(|b| {
                                    super::at_height(&camera, &optical, b.centre_px, *top_z)
                                        .is_some_and(|p| p.distance(drop.truncate()) <= half_length)
                                });
                            let dropped_at_m = match seen {
                                Some(at) => at.extend(h / 2.0),
                                None if in_slot => drop.truncate().extend(*top_z - h / 2.0),
                                None => slip.at_m.truncate().extend(h / 2.0),
                            };
                            self.stages.clear();
                            return Ok(StageResult::Failed(FailReason::BrickSlipped {
                                dropped_at_m,
                                intact: seen.is_some(),
                                in_slot,
                            }));
                        }
                        // Laid, or slipped and came to rest in its slot all the same: the look
                        // goes to the station with the place.
                        self.look = look;
                        return self.advance();
                    }
                }
                StageResult::Running
            }
            Stage::Release { elapsed } => {
                if *elapsed == 0.0 {
                    ctx.world.set_magnet(agent, false)?;
                    self.carrying = None;
                }
                *elapsed += dt;
                if *elapsed >= 0.6 {
                    return self.advance();
                }
                StageResult::Running
            }
            Stage::Land { elapsed } => {
                *elapsed += dt;
                let low = est.p_m.z - self.model.gripper_offset_m < 0.05;
                if low || *elapsed > 10.0 {
                    ctx.world.command_uav(agent, UavSetpoint::Off)?;
                    return self.advance();
                }
                ctx.world.command_uav(
                    agent,
                    UavSetpoint::Velocity {
                        v_mps: DVec3::new(0.0, 0.0, -0.5),
                        yaw_rate_rad_s: 0.0,
                    },
                )?;
                StageResult::Running
            }
        };
        if let StageResult::Failed(_) = outcome {
            self.stages.clear();
        }
        Ok(outcome)
    }

    fn advance(&mut self) -> Result<StageResult, SimError> {
        self.stages.pop_front();
        self.pd.iter_mut().for_each(Pd::reset);
        self.next_frame = 0.0;
        self.hold = None;
        Ok(if self.stages.is_empty() {
            StageResult::Done
        } else {
            StageResult::Running
        })
    }

    /// The drop pose update: the slot's nominal pose moved by how far the reference was seen
    /// from where the layout puts it ([`drop_shift`]), turned to the run's seen heading; then
    /// down, let go, up, looking at the reference all the way down.
    #[allow(clippy::too_many_arguments)]
    fn plan_drop(
        &mut self,
        world: &World,
        layout: &Layout,
        slot: SlotId,
        reference: PlaceReference,
        colour: Colour,
        seen: Option<Seen>,
        est: Frame,
    ) -> Result<(), SimError> {
        let s = layout.slot(slot);
        let (shift, yaw) =
            drop_shift(world, layout, slot, reference, seen).unwrap_or((DVec2::ZERO, s.pose.yaw_rad));
        // Followed on the way down only where the detector measures the run's line: one that
        // fits its line on the last brick sees it worse from low down, beside the brick carried.
        let track = seen.and_then(|s| s.line_m).map(|_| Track { slot, reference });
        let h = world.mission().bricks.get(colour).height_m;
        let drop = (s.pose.p_m.truncate() + shift)
            .extend(s.pose.p_m.z + h / 2.0 + RELEASE_GAP_M + self.model.gripper_offset_m);
        // The brick lies across the body: the body's heading is the run's plus a right angle.
        let run_yaw = yaw;
        let yaw = nearest_heading(yaw + std::f64::consts::FRAC_PI_2, crate::bricks::brick_yaw(&est));
        let corridor = est.p_m.z.max(drop.z + 1.0);
        let above = drop.truncate().extend(est.p_m.z);
        self.stages.insert(
            1,
            Stage::Fly {
                path: VecDeque::from(vec![above]),
                yaw,
                explore: false,
                elapsed: 0.0,
            },
        );
        // Settle over the drop first, then straight down into the channel: coming in at a slant,
        // the brick would catch the channel's side.
        self.stages.insert(
            2,
            Stage::Settle {
                to: above,
                yaw,
                still: 0.0,
                elapsed: 0.0,
                track,
            },
        );
        self.stages.insert(
            3,
            Stage::Settle {
                to: drop,
                yaw,
                still: 0.0,
                elapsed: 0.0,
                track,
            },
        );
        self.stages.insert(4, Stage::Release { elapsed: 0.0 });
        self.stages.insert(
            5,
            Stage::Check {
                drop,
                colour,
                top_z: s.pose.p_m.z + h / 2.0,
                yaw_rad: run_yaw,
                elapsed: 0.0,
                looks: 0,
                slipped: None,
            },
        );
        self.stages.insert(
            6,
            Stage::Fly {
                path: VecDeque::from(vec![drop.truncate().extend(corridor)]),
                yaw,
                explore: false,
                elapsed: 0.0,
            },
        );
        Ok(())
    }

    /// The brick of `colour` left the gripper, at `at_m`, during a place: before the place's
    /// report, the vehicle looks down where the place's look was planned (it may have come to
    /// rest in its slot), or, where it slipped on the way, from where it is.
    fn look_for_slipped(&mut self, at_m: DVec3, colour: Colour, est: &Frame, world: &World) {
        self.hold = None;
        let planned = self.stages.iter().position(|s| matches!(s, Stage::Check { .. }));
        match planned {
            Some(i) => {
                self.stages.drain(..i);
            }
            None => {
                let h = world.mission().bricks.get(colour).height_m;
                self.stages.clear();
                self.stages.push_back(Stage::Check {
                    drop: est.p_m - DVec3::Z * CHECK_RISE_M,
                    colour,
                    top_z: h,
                    yaw_rad: crate::bricks::brick_yaw(est),
                    elapsed: 0.0,
                    looks: 0,
                    slipped: None,
                });
            }
        }
        if let Some(Stage::Check { slipped, .. }) = self.stages.front_mut() {
            *slipped = Some(Slip {
                at_m,
                over_slot: planned.is_some(),
            });
        }
        self.pd.iter_mut().for_each(Pd::reset);
        self.next_frame = 0.0;
    }

    /// True when the slip fault is due: the magnet lets go on the way down to the drop.
    pub fn slip_due(&self) -> bool {
        self.slip_armed
            && matches!(self.stages.front(), Some(Stage::Settle { .. }))
            && self.carrying.is_some()
    }
}

/// The place camera's view of a placement's reference now, in the estimated frame; `None` when
/// it sees nothing or another kind of reference than the task names.
fn look_at_reference(
    ctx: &mut Ctx<'_>,
    agent: &AgentId,
    slot: SlotId,
    reference: PlaceReference,
    est: &Frame,
) -> Result<Option<Seen>, SimError> {
    let s = ctx.layout.slot(slot);
    let target = PlaceTarget {
        wall: s.wall,
        run: s.run,
        layer: s.layer,
    };
    let cam = CameraId::new(agent, "side");
    let Some(d) = ctx.perception.place(ctx.world, &cam, target)? else {
        return Ok(None);
    };
    let expected = match reference {
        PlaceReference::Channel => EdgeKind::Channel,
        PlaceReference::LastBrick { .. } => EdgeKind::BrickEdge,
    };
    Ok((d.kind == expected).then(|| Seen {
        edge_m: est.transform_point(d.point_body_m),
        line_m: d.line_body_m.map(|l| est.transform_point(l)),
        yaw_rad: crate::bricks::brick_yaw(est) + d.yaw_body_rad,
    }))
}

/// How far to move a slot's nominal drop, in the plane, and the run's heading, from what the
/// place camera saw. Along the run the shift follows the reference edge, so that the brick
/// abuts the last one; across it, the run's centre line where the detector measured it, else
/// the edge too. A reference seen farther from where the layout puts it than the position
/// estimate can be wrong is another edge (the brick before missed its slot): the layout's place
/// is trusted there instead. `None` when nothing was seen, or only such an edge and no line.
pub fn drop_shift(
    world: &World,
    layout: &Layout,
    slot: SlotId,
    reference: PlaceReference,
    seen: Option<Seen>,
) -> Option<(DVec2, f64)> {
    let s = layout.slot(slot);
    let nominal_ref = nominal_reference(world, layout, s.wall, s.run, s.layer, reference);
    let seen = seen?;
    let by_edge = (seen.edge_m - nominal_ref).truncate();
    let shift = match (seen.line_m, layout.run(s.wall, s.run)) {
        // With the line measured, only the edge's place along the run is in question.
        // An edge too far along is another one: the layout's place along the run stands, the
        // line's across it still holds.
        (Some(line), Some(run)) => {
            let along = by_edge.dot(run.dir);
            let along = if along.abs() > MAX_REFERENCE_SHIFT_M {
                0.0
            } else {
                along
            };
            let across = run.dir.perp();
            run.dir * along + across * (line - nominal_ref).truncate().dot(across)
        }
        _ if by_edge.length() > MAX_REFERENCE_SHIFT_M => return None,
        _ => by_edge,
    };
    Some((shift, seen.yaw_rad))
}

fn reached(p: DVec3, target: DVec3, tol: f64) -> bool {
    super::reached(p, target, tol)
}

/// Objects of the site under the down camera: reported once each, at the pose the vehicle
/// estimates (its GPS error included).
fn report_sightings(
    ctx: &mut Ctx<'_>,
    agent: &AgentId,
    reported: &mut Vec<SiteObject>,
) -> Result<(), SimError> {
    let (cam, optical) = ctx.world.camera(&CameraId::new(agent, "down"))?;
    let gps_error = ctx.world.gps_fix(agent)? - ctx.world.vehicle_frame(agent)?.p_m;
    let poses = ctx.world.layout().poses;
    for (object, pose) in [
        (SiteObject::UavPile, poses.uav_pile),
        (SiteObject::UgvPile, poses.ugv_pile),
        (SiteObject::UavWall, poses.uav_wall),
        (SiteObject::UgvWall, poses.ugv_wall),
    ] {
        if reported.contains(&object) {
            continue;
        }
        let seen = cam
            .project(&optical, pose.p_m.extend(0.0))
            .is_some_and(|px| cam.in_image(px));
        if seen {
            reported.push(object);
            let mut pose = pose;
            pose.p_m += gps_error.truncate();
            ctx.out.push(ToStation::Discovery {
                agent: agent.clone(),
                object,
                pose,
            });
        }
    }
    Ok(())
}

/// The UAV model of `agent`, if it is one.
pub fn model_of(world: &World, agent: &AgentId) -> Option<UavModel> {
    match world.mission().model(agent) {
        Some(VehicleModel::Uav(m)) => Some(m.clone()),
        _ => None,
    }
}
