//! One vehicle's onboard computer: its state between the link and its state machine, the
//! faults the trial strikes it with (a crash, the operator's reset), and its control step, a
//! list of named phases: reboot, the link's periodic messages, the lost-link failsafe, the
//! task's stage, its report.

use std::collections::BTreeMap;

use glam::DVec2;
use mason_planner::colour::Colour;
use mason_planner::messages::{ReportedStatus, TaskId, TaskKind, Telemetry, ToStation};
use mason_planner::mission::AgentId;

use super::link::{QUERY_RESEND_SECS, STATUS_REPEATS, Unconfirmed};
use super::{Armed, ControlSample, Ctx, Machine, StageResult};
use crate::world::{SimError, World};

/// The activities of the time breakdown that are not a task's stage: no task, the airspace's
/// give-way, a hold (the station's, the operator's, or the lost-link failsafe), and down after
/// a crash.
pub const IDLE: &str = "idle";
pub const GIVING_WAY: &str = "give way";
pub const HELD: &str = "held";
pub const DOWN: &str = "down";

/// The task a vehicle has in hand: the station's id for it and what it asks.
#[derive(Debug, Clone)]
pub struct TaskInHand {
    pub id: TaskId,
    pub kind: TaskKind,
}

/// One vehicle's onboard computer.
#[derive(Debug, Clone)]
pub struct Onboard {
    pub agent: AgentId,
    pub machine: Machine,
    /// The task in hand.
    pub task: Option<TaskInHand>,
    pub frozen: bool,
    /// Frozen by the airspace's give-way (a `Yield`), not by a hold.
    pub(super) giving_way: bool,
    pub down_until: Option<f64>,
    pub picks: u32,
    pub places: u32,
    pub armed: Armed,
    pub control: ControlSample,
    pub home_m: DVec2,
    pub(super) query_at: f64,
    pub(super) next_telemetry: f64,
    /// The last status (a task's engagement or its end), still being repeated.
    pub(super) unconfirmed: Option<Unconfirmed>,
    pub(super) telemetry_period: f64,
    /// When the station was last heard (any message: it sends a heartbeat every second).
    pub(super) last_heard: f64,
    /// Nothing heard from the station for this long, the vehicle holds where it is, keeping
    /// its task, until it hears again: the lost-link failsafe.
    pub(super) link_timeout: f64,
    /// Holding for the failsafe now.
    pub(super) link_hold: bool,
    /// Sim seconds spent in each activity: a task's stages by name, [`IDLE`], [`GIVING_WAY`],
    /// [`HELD`] and [`DOWN`].
    pub secs_by_activity: BTreeMap<&'static str, f64>,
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
            giving_way: false,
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
            secs_by_activity: BTreeMap::new(),
        }
    }

    pub fn is_down(&self) -> bool {
        self.down_until.is_some()
    }

    /// Holding where it is because the station has not been heard for the link time-out.
    pub fn holding_for_link(&self) -> bool {
        self.link_hold
    }

    pub(super) fn idle(&mut self, world: &mut World) -> Result<(), SimError> {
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
        self.giving_way = false;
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

    /// What the vehicle is doing, for the report's time breakdown.
    fn activity(&self) -> &'static str {
        if self.down_until.is_some() {
            return DOWN;
        }
        if self.frozen && self.giving_way && !self.link_hold {
            return GIVING_WAY;
        }
        if self.frozen || self.link_hold {
            return HELD;
        }
        if self.task.is_none() {
            return IDLE;
        }
        let stage = match &self.machine {
            Machine::Uav(m) => m.stage_name(),
            Machine::Ugv(m) => m.stage_name(),
        };
        stage.unwrap_or("between stages")
    }

    /// One control step, counted in the time breakdown under what the vehicle was doing.
    pub fn step(&mut self, ctx: &mut Ctx<'_>) -> Result<(), SimError> {
        *self.secs_by_activity.entry(self.activity()).or_insert(0.0) += ctx.dt;
        self.step_inner(ctx)
    }

    fn step_inner(&mut self, ctx: &mut Ctx<'_>) -> Result<(), SimError> {
        if self.still_down(ctx)? {
            return Ok(());
        }
        self.send_when_due(ctx)?;
        self.lost_link_failsafe(ctx)?;
        let looking = matches!(&self.machine, Machine::Uav(m) if m.looking_after_place());
        if self.frozen || self.link_hold && !looking {
            return match &mut self.machine {
                Machine::Uav(m) => m.hold(ctx.world, &self.agent),
                Machine::Ugv(m) => m.stop(ctx.world, &self.agent),
            };
        }
        let Some(TaskInHand { id: task, kind }) = self.task.clone() else {
            if ctx.now >= self.query_at && !self.unconfirmed.as_ref().is_some_and(|u| u.repeating()) {
                self.query_at = ctx.now + QUERY_RESEND_SECS;
                ctx.out.push(ToStation::TaskQuery {
                    agent: self.agent.clone(),
                });
            }
            return Ok(());
        };
        let result = self.step_machine(ctx, &kind)?;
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
        self.report_end(ctx, task, status)
    }

    /// Whether the vehicle is still down after a crash. At the end of its down time it reboots
    /// at home: it remembers nothing and asks for work.
    fn still_down(&mut self, ctx: &mut Ctx<'_>) -> Result<bool, SimError> {
        if let Some(until) = self.down_until {
            if ctx.now < until {
                return Ok(true);
            }
            self.down_until = None;
            let home = self.home_m;
            self.reset(ctx.world, home)?;
            self.query_at = ctx.now;
            self.last_heard = ctx.now;
        }
        Ok(false)
    }

    /// The task's stage this step, with the slip fault armed for a place passed on to the
    /// machine.
    fn step_machine(&mut self, ctx: &mut Ctx<'_>, kind: &TaskKind) -> Result<StageResult, SimError> {
        let slip = std::mem::take(&mut self.armed.slip_next_place) && matches!(kind, TaskKind::Place { .. });
        let agent = self.agent.clone();
        match &mut self.machine {
            Machine::Uav(m) => {
                if slip {
                    m.slip_armed = true;
                }
                m.step(ctx, &agent, kind, &mut self.control)
            }
            Machine::Ugv(m) => {
                if slip {
                    m.slip_armed = true;
                }
                m.step(ctx, &agent, kind, &mut self.control)
            }
        }
    }

    /// The task's end: its status and fresh telemetry to the station, the status to be repeated
    /// (see [`STATUS_REPEATS`]), and a query for new work at once.
    fn report_end(
        &mut self,
        ctx: &mut Ctx<'_>,
        task: TaskId,
        status: ReportedStatus,
    ) -> Result<(), SimError> {
        self.task = None;
        self.query_at = ctx.now;
        let report = ToStation::TaskStatus {
            agent: self.agent.clone(),
            task,
            status,
        };
        ctx.out.push(report.clone());
        ctx.out.push(self.telemetry(ctx.world)?);
        self.unconfirmed = Some(Unconfirmed {
            msg: report,
            repeats_left: STATUS_REPEATS - 1,
            sent_at_secs: ctx.now,
        });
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
