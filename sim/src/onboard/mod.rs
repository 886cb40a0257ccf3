//! Onboard autonomy: one state machine per vehicle. It hears the ground station only through
//! the link, sees the world only through its sensors (GPS fix, the magnet's status, the
//! `Perception` detectors) and acts only through the world's vehicle commands.

pub mod pd;
pub mod route;
pub mod uav;
pub mod ugv;

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::layout::Layout;
use mason_planner::messages::{
    Command, FailReason, PlaceLook, ReportedStatus, TaskId, TaskKind, Telemetry, ToStation, ToVehicle,
};
use mason_planner::mission::{AgentId, Plate};
use serde::Serialize;

use crate::camera::PinholeCamera;
use crate::convert::Frame;
use crate::perception::{BlobDetection, Perception};
use crate::world::{SimError, World};

/// A query with no answer is sent again after this long.
pub const QUERY_RESEND_SECS: f64 = 3.0;
/// A task's final status is sent this many times, a telemetry period apart, before the
/// vehicle asks for new work: one lost report must not look like a vehicle that forgot its task.
/// So is its engagement: the station takes back a task it does not hear engaged in time, and a
/// task can take longer than that.
pub const STATUS_REPEATS: u32 = 3;

/// What a vehicle's controller is doing now, for plots and the report: the seed's image errors
/// and the commands its PD laws produced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ControlSample {
    pub e_cx_px: f64,
    pub e_cy_px: f64,
    pub e_yaw_deg: f64,
    pub e_area_px: f64,
    pub cmd_v_mps: [f64; 3],
    pub cmd_yaw_rate_rad_s: f64,
    /// A detection was used this frame.
    pub seen: bool,
}

/// What the behaviours need each step.
#[allow(missing_debug_implementations)]
pub struct Ctx<'a> {
    pub now: f64,
    pub dt: f64,
    pub world: &'a mut World,
    pub perception: &'a mut dyn Perception,
    pub layout: &'a Layout,
    pub out: &'a mut Vec<ToStation>,
}

/// How a stage of a task ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StageResult {
    Running,
    Done,
    Failed(FailReason),
}

/// Faults the trial arms on a vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Armed {
    /// The magnet lets go during the final descent of the next place.
    pub slip_next_place: bool,
}

#[derive(Debug, Clone)]
pub enum Machine {
    Uav(uav::UavMachine),
    Ugv(ugv::UgvMachine),
}

/// One vehicle's onboard computer.
#[derive(Debug, Clone)]
pub struct Onboard {
    pub agent: AgentId,
    pub machine: Machine,
    /// The task in hand.
    pub task: Option<(TaskId, TaskKind)>,
    pub frozen: bool,
    pub down_until: Option<f64>,
    pub picks: u32,
    pub places: u32,
    pub armed: Armed,
    pub control: ControlSample,
    pub home_m: DVec2,
    query_at: f64,
    next_telemetry: f64,
    /// The last status (a task's engagement or its end), still being repeated.
    unconfirmed: Option<(ToStation, u32)>,
    telemetry_period: f64,
    /// When the station was last heard (any message: it sends a heartbeat every second).
    last_heard: f64,
    /// Nothing heard from the station for this long, the vehicle holds where it is, keeping
    /// its task, until it hears again: the lost-link failsafe.
    link_timeout: f64,
    /// Holding for the failsafe now.
    link_hold: bool,
}

impl Onboard {
    pub fn new(
        agent: AgentId,
        machine: Machine,
        home_m: DVec2,
        telemetry_period: f64,
        link_timeout: f64,
    ) -> Self {
        Self {
            agent,
            machine,
            task: None,
            frozen: false,
            down_until: None,
            picks: 0,
            places: 0,
            armed: Armed::default(),
            control: ControlSample::default(),
            home_m,
            query_at: 0.0,
            next_telemetry: 0.0,
            unconfirmed: None,
            telemetry_period,
            last_heard: 0.0,
            link_timeout,
            link_hold: false,
        }
    }

    pub fn is_down(&self) -> bool {
        self.down_until.is_some()
    }

    /// Holding where it is because the station has not been heard for the link time-out.
    pub fn holding_for_link(&self) -> bool {
        self.link_hold
    }

    /// A message from the station.
    pub fn receive(
        &mut self,
        now: f64,
        world: &mut World,
        msg: ToVehicle,
        out: &mut Vec<ToStation>,
    ) -> Result<(), SimError> {
        if self.is_down() {
            return Ok(());
        }
        self.last_heard = now;
        match msg {
            ToVehicle::Heartbeat => {}
            ToVehicle::Assign { task, kind } => {
                if self.task.as_ref().is_some_and(|(t, _)| *t == task) {
                    // A repeat of the assignment we are doing: confirm again.
                } else {
                    match &mut self.machine {
                        Machine::Uav(m) => m.start(world, &self.agent, &kind)?,
                        Machine::Ugv(m) => m.start(world, &self.agent, &kind)?,
                    }
                    if matches!(kind, TaskKind::Pick { .. }) {
                        self.picks += 1;
                    }
                    if matches!(kind, TaskKind::Place { .. }) {
                        self.places += 1;
                    }
                    self.task = Some((task, kind));
                }
                let engaged = ToStation::TaskStatus {
                    agent: self.agent.clone(),
                    task,
                    status: ReportedStatus::Engaged,
                };
                out.push(engaged.clone());
                self.unconfirmed = Some((engaged, STATUS_REPEATS - 1));
            }
            ToVehicle::NoTask { retry_after_secs, .. } => {
                if self.task.is_none() {
                    self.query_at = now + retry_after_secs;
                }
            }
            ToVehicle::Command(command) => match command {
                Command::Hold { .. } => self.frozen = true,
                Command::Yield { hold_at_m, .. } => {
                    if let Machine::Uav(m) = &mut self.machine {
                        match hold_at_m {
                            Some(at) => m.hold_at(world, &self.agent, at)?,
                            // Stop where it is now, not where an earlier hold was.
                            None if !self.frozen => m.forget_hold(),
                            None => {}
                        }
                    }
                    self.frozen = true;
                }
                Command::Resume => {
                    if let Machine::Uav(m) = &mut self.machine {
                        m.resume(world, &self.agent)?;
                    }
                    self.frozen = false;
                }
                Command::Cancel { task } => {
                    if self.task.as_ref().is_some_and(|(t, _)| *t == task) {
                        self.task = None;
                        self.unconfirmed = None;
                        self.idle(world)?;
                        self.query_at = now + 0.5;
                    }
                }
                Command::Reset { home_m } => {
                    self.reset(world, home_m)?;
                    self.query_at = now + 1.0;
                }
            },
        }
        Ok(())
    }

    fn idle(&mut self, world: &mut World) -> Result<(), SimError> {
        match &mut self.machine {
            Machine::Uav(m) => m.hover_here(world, &self.agent),
            Machine::Ugv(m) => m.stop(world, &self.agent),
        }
    }

    /// The operator's reset: the crew carries the vehicle to `home_m`, takes off what it carries,
    /// and it starts afresh.
    pub fn reset(&mut self, world: &mut World, home_m: DVec2) -> Result<(), SimError> {
        self.task = None;
        self.frozen = false;
        match &mut self.machine {
            Machine::Uav(m) => m.reset(world, &self.agent, home_m)?,
            Machine::Ugv(m) => m.reset(world, &self.agent, home_m)?,
        }
        Ok(())
    }

    /// A crash: motors off, the magnet lets go, the radio is silent until the reboot.
    pub fn crash(&mut self, world: &mut World, until: f64) -> Result<(), SimError> {
        self.task = None;
        self.down_until = Some(until);
        world.set_magnet(&self.agent, false)?;
        match &mut self.machine {
            Machine::Uav(m) => m.crash(world, &self.agent),
            Machine::Ugv(m) => m.stop(world, &self.agent),
        }
    }

    /// One control step.
    pub fn step(&mut self, ctx: &mut Ctx<'_>) -> Result<(), SimError> {
        if let Some(until) = self.down_until {
            if ctx.now < until {
                return Ok(());
            }
            // Rebooted at home: it remembers nothing and asks for work.
            self.down_until = None;
            let home = self.home_m;
            self.reset(ctx.world, home)?;
            self.query_at = ctx.now;
            self.last_heard = ctx.now;
        }
        if ctx.now >= self.next_telemetry {
            self.next_telemetry = ctx.now + self.telemetry_period;
            ctx.out.push(ToStation::Heartbeat {
                agent: self.agent.clone(),
            });
            ctx.out.push(self.telemetry(ctx.world)?);
            if let Some((msg, left)) = &mut self.unconfirmed {
                ctx.out.push(msg.clone());
                *left -= 1;
                if *left == 0 {
                    self.unconfirmed = None;
                }
            }
        }
        // The lost-link failsafe: hold from where it is when the silence runs out; go on where
        // it held once the station is heard again (unless the station holds it too).
        let silent = ctx.now - self.last_heard > self.link_timeout;
        if silent != self.link_hold {
            self.link_hold = silent;
            if let Machine::Uav(m) = &mut self.machine
                && !self.frozen
            {
                if silent {
                    m.forget_hold();
                } else {
                    m.resume(ctx.world, &self.agent)?;
                }
            }
        }
        if self.frozen || self.link_hold {
            return match &mut self.machine {
                Machine::Uav(m) => m.hold(ctx.world, &self.agent),
                Machine::Ugv(m) => m.stop(ctx.world, &self.agent),
            };
        }
        let Some((task, kind)) = self.task.clone() else {
            if ctx.now >= self.query_at && self.unconfirmed.is_none() {
                self.query_at = ctx.now + QUERY_RESEND_SECS;
                ctx.out.push(ToStation::TaskQuery {
                    agent: self.agent.clone(),
                });
            }
            return Ok(());
        };
        let slip = std::mem::take(&mut self.armed.slip_next_place) && matches!(kind, TaskKind::Place { .. });
        let agent = self.agent.clone();
        let result = match &mut self.machine {
            Machine::Uav(m) => {
                if slip {
                    m.slip_armed = true;
                }
                m.step(ctx, &agent, &kind, &mut self.control)?
            }
            Machine::Ugv(m) => {
                if slip {
                    m.slip_armed = true;
                }
                m.step(ctx, &agent, &kind, &mut self.control)?
            }
        };
        let status = match result {
            StageResult::Running => return Ok(()),
            StageResult::Done => {
                let look = match &mut self.machine {
                    Machine::Uav(m) => m.look.take(),
                    Machine::Ugv(m) => m.look.take(),
                };
                match (look, &kind) {
                    (Some(look), TaskKind::Place { .. }) => ReportedStatus::Laid { look },
                    _ => ReportedStatus::Completed,
                }
            }
            StageResult::Failed(reason) => ReportedStatus::Failed(reason),
        };
        self.task = None;
        self.query_at = ctx.now;
        let report = ToStation::TaskStatus { agent, task, status };
        ctx.out.push(report.clone());
        ctx.out.push(self.telemetry(ctx.world)?);
        self.unconfirmed = Some((report, STATUS_REPEATS - 1));
        Ok(())
    }

    /// What the vehicle believes of itself: GPS position, velocity, heading, what it carries.
    pub fn telemetry(&self, world: &World) -> Result<ToStation, SimError> {
        let frame = world.vehicle_frame(&self.agent)?;
        let carrying: Vec<Colour> = match &self.machine {
            Machine::Uav(m) => m.carrying.into_iter().collect(),
            Machine::Ugv(m) => m.carrying(),
        };
        Ok(ToStation::Telemetry {
            agent: self.agent.clone(),
            telemetry: Telemetry {
                position_m: world.gps_fix(&self.agent)?,
                velocity_mps: world.vehicle_velocity(&self.agent)?,
                yaw_rad: crate::bricks::brick_yaw(&frame),
                carrying,
                stopped: self.frozen,
            },
        })
    }
}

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
/// sends a second brick onto a full slot: at three sigmas, 2 of 45 looks in a trial fell
/// falsely (seed 3).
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

/// Whether `p` lies within `tol_m` of `target`.
pub fn reached(p: DVec3, target: DVec3, tol_m: f64) -> bool {
    p.distance(target) <= tol_m
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::messages::TaskId;
    use mason_planner::mission::{Mission, VehicleModel};

    /// The default world, its oracle, and ugv1's onboard computer with the telemetry period
    /// and link time-out given, at ugv1's start (returned).
    fn ugv1_onboard(period: f64, link_timeout: f64) -> (World, crate::Oracle, Onboard, DVec2) {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let oracle = crate::Oracle::new(&world);
        let agent = AgentId::new("ugv1");
        let Some(VehicleModel::Ugv(model)) = world.mission().model(&agent).cloned() else {
            panic!("ugv1 is a UGV")
        };
        let home = world
            .vehicle_frame(&agent)
            .unwrap_or_else(|e| panic!("{e}"))
            .p_m
            .truncate();
        let machine = Machine::Ugv(ugv::UgvMachine::new(model));
        let onboard = Onboard::new(agent, machine, home, period, link_timeout);
        (world, oracle, onboard, home)
    }

    /// Steps `onboard` and the world to `until`, its messages to the station into `out`.
    fn run_to(
        world: &mut World,
        onboard: &mut Onboard,
        oracle: &mut crate::Oracle,
        out: &mut Vec<ToStation>,
        until: f64,
    ) {
        let layout = world.layout().clone();
        let dt = world.step_secs();
        while world.time_secs() < until {
            let mut ctx = Ctx {
                now: world.time_secs(),
                dt,
                world: &mut *world,
                perception: &mut *oracle,
                layout: &layout,
                out: &mut *out,
            };
            onboard.step(&mut ctx).unwrap_or_else(|e| panic!("{e}"));
            world.step(dt).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn a_vehicle_repeats_its_engagement_as_it_repeats_a_tasks_end() {
        let period = 0.5;
        let (mut world, mut oracle, mut onboard, home) = ugv1_onboard(period, 3.0);
        let task = TaskId(7);
        // A drive of 8 m: longer than the repeats take.
        let kind = TaskKind::ReturnHome {
            position_m: home + DVec2::new(0.0, 8.0),
            corridor_m: None,
            discard: false,
        };
        let mut out = Vec::new();
        onboard
            .receive(0.0, &mut world, ToVehicle::Assign { task, kind }, &mut out)
            .unwrap_or_else(|e| panic!("{e}"));
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, 4.0 * period);
        let engaged = out
            .iter()
            .filter(|m| {
                matches!(m, ToStation::TaskStatus { task: t, status: ReportedStatus::Engaged, .. } if *t == task)
            })
            .count();
        assert_eq!(engaged as u32, STATUS_REPEATS, "{out:?}");
        assert!(onboard.task.is_some(), "the drive is still under way");
        assert!(!out.iter().any(|m| matches!(m, ToStation::TaskQuery { .. })));
    }

    #[test]
    fn a_vehicle_that_hears_nothing_from_the_station_holds_and_goes_on_when_heard() {
        let timeout = 3.0;
        let (mut world, mut oracle, mut onboard, home) = ugv1_onboard(0.5, timeout);
        let agent = onboard.agent.clone();
        let at = |w: &World| w.vehicle_frame(&agent).unwrap_or_else(|e| panic!("{e}")).p_m;
        let kind = TaskKind::ReturnHome {
            position_m: home + DVec2::new(0.0, 30.0),
            corridor_m: None,
            discard: false,
        };
        let mut out = Vec::new();
        onboard
            .receive(
                0.0,
                &mut world,
                ToVehicle::Assign {
                    task: TaskId(7),
                    kind,
                },
                &mut out,
            )
            .unwrap_or_else(|e| panic!("{e}"));
        // Under way while the station was heard lately; stopped once the silence runs out.
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout);
        let moved = at(&world).distance(home.extend(at(&world).z));
        assert!(moved > 0.2, "the drive got under way: {moved:.2} m");
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout + 4.0);
        let held = at(&world);
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout + 6.0);
        assert!(
            at(&world).distance(held) < 0.02,
            "held: {held} then {}",
            at(&world)
        );
        assert!(onboard.task.is_some(), "it keeps its task while it holds");
        assert!(onboard.holding_for_link());
        // The station's heartbeat again: it goes on with the task.
        let now = world.time_secs();
        onboard
            .receive(now, &mut world, ToVehicle::Heartbeat, &mut Vec::new())
            .unwrap_or_else(|e| panic!("{e}"));
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, now + 2.0);
        assert!(
            at(&world).distance(held) > 0.2,
            "went on: {held} to {}",
            at(&world)
        );
        assert!(!onboard.holding_for_link());
    }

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
