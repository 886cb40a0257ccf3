//! The ground station: the seed's mission planner. It owns the dashboard, the score matrix and
//! the task handler, takes [`ToStation`] messages and operator commands with the time passed in,
//! and answers with [`Envelope`]s.
//!
//! The [`GroundStation`]'s work is spread over files by what it does: assigning tasks
//! (`assign`), taking the vehicles' task reports (`progress`) and telemetry (`telemetry`),
//! handling faults (link loss, failed picks and places, collisions, pause, reset: `faults`), and
//! supervising separation on every tick (`supervise`), which runs the separation rules of
//! `airspace` (pure functions over plain data) and acts on their answers.

mod agent;
mod airspace;
mod assign;
mod collaboration;
mod events;
mod faults;
mod progress;
mod staging;
mod supervise;
mod telemetry;

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

pub use agent::{AgentRecord, Link, Mode};
pub use airspace::columns::Column;
pub use collaboration::ArmSpace;
pub use events::{Event, EventKind};

use crate::colour::Colour;
use crate::dashboard::{Dashboard, SpotStatus};
use crate::explore;
use crate::layout::{Layout, SitePoses};
use crate::messages::{Command, Envelope, SiteObject, TaskId, ToStation, ToVehicle};
use crate::mission::{AgentId, Mission, VehicleModel};
use crate::scheduler::{SeedStrategy, Strategy};
use crate::score::{Kernel, ScoreMatrix};
use crate::tasks::TaskHandler;

/// The mission cannot be planned as given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StationError {
    #[error("vehicles.{agent}.preset: unknown preset \"{preset}\"")]
    UnknownPreset { agent: AgentId, preset: String },
}

/// One exploration strip of the arena, between two corners, and the task sweeping it, if any.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Strip {
    min_m: DVec2,
    max_m: DVec2,
    task: Option<TaskId>,
}

/// The mission planner at the ground control station.
#[derive(Debug)]
pub struct GroundStation {
    mission: Mission,
    layout: Layout,
    dashboard: Dashboard,
    scores: ScoreMatrix,
    tasks: TaskHandler,
    agents: BTreeMap<AgentId, AgentRecord>,
    strategy: Box<dyn Strategy>,
    events: Vec<Event>,
    /// Exploration strips, and the task sweeping each.
    strips: Vec<Strip>,
    paused: bool,
    /// Set by any operator intervention (the rules' "manual mode").
    manual_mode: bool,
    finished: bool,
    min_separation_m: f64,
    /// Where each yielding UAV waits, out of the way of the agents passing it.
    escapes: BTreeMap<AgentId, DVec3>,
    /// The air over UAV work points, reserved.
    columns: Vec<Column>,
    /// How far round a UGV its arm, holding the longest brick, may sweep: no UAV works in that
    /// space, nor a UGV beside a UAV's work.
    arm_space: collaboration::ArmSpace,
}

impl GroundStation {
    /// A station for `mission` with the seed's strategy. Validate the mission first: this refuses
    /// only what it cannot plan with at all.
    pub fn new(mission: &Mission) -> Result<GroundStation, StationError> {
        GroundStation::with_strategy(mission, Box::new(SeedStrategy))
    }

    pub fn with_strategy(
        mission: &Mission,
        strategy: Box<dyn Strategy>,
    ) -> Result<GroundStation, StationError> {
        let layout = Layout::new(mission);
        let mut dashboard = Dashboard::new(mission, &layout);
        let mut agents = BTreeMap::new();
        for (id, vehicle) in &mission.vehicles {
            let model = mission
                .presets
                .get(&vehicle.preset)
                .ok_or_else(|| StationError::UnknownPreset {
                    agent: id.clone(),
                    preset: vehicle.preset.clone(),
                })?;
            let can_carry = Colour::ALL
                .into_iter()
                .filter(|c| {
                    model.lift_margin(mission.bricks.get(*c).mass_kg) >= mission.rules.min_lift_margin
                })
                .collect();
            let capacity = match model {
                VehicleModel::Uav(_) => 1,
                VehicleModel::Ugv(u) => u.deck_capacity.max(1) as usize,
            };
            agents.insert(
                id.clone(),
                AgentRecord {
                    id: id.clone(),
                    builds: model.wall(),
                    wall: model.wall(),
                    capacity,
                    cruise_speed_mps: model.cruise_speed_mps(),
                    vertical_speeds_mps: model.vertical_speeds_mps(),
                    can_carry,
                    home_m: vehicle.start_m,
                    link: Link::Up,
                    last_heard_secs: 0.0,
                    telemetry: None,
                    carrying: Vec::new(),
                    mode: Mode::Active,
                    leg: None,
                    is_uav: matches!(model, VehicleModel::Uav(_)),
                },
            );
        }
        let p = &mission.planner;
        let scores = ScoreMatrix::new(
            Colour::SEED_ROWS.len(),
            mission.uav_pile.partitions.max(1) as usize,
            Kernel {
                centre: p.kernel_centre,
                cross: p.kernel_cross,
                other: p.kernel_other,
            },
        );
        let uavs = agents.values().filter(|a| a.is_uav).count();
        let strips = explore::strips(mission.arena.size_m.truncate(), uavs)
            .into_iter()
            .map(|(min_m, max_m)| Strip {
                min_m,
                max_m,
                task: None,
            })
            .collect();
        if p.exploration.layout_known {
            let poses = SitePoses::nominal(mission);
            dashboard.known = BTreeMap::from([
                (SiteObject::UavPile, poses.uav_pile),
                (SiteObject::UgvPile, poses.ugv_pile),
                (SiteObject::UavWall, poses.uav_wall),
                (SiteObject::UgvWall, poses.ugv_wall),
            ]);
        }
        Ok(GroundStation {
            mission: mission.clone(),
            layout,
            dashboard,
            scores,
            tasks: TaskHandler::default(),
            agents,
            strategy,
            events: Vec::new(),
            strips,
            paused: false,
            manual_mode: false,
            finished: false,
            min_separation_m: f64::INFINITY,
            arm_space: collaboration::ArmSpace::of(mission),
            escapes: BTreeMap::new(),
            columns: Vec::new(),
        })
    }

    pub fn dashboard(&self) -> &Dashboard {
        &self.dashboard
    }

    pub fn scores(&self) -> &ScoreMatrix {
        &self.scores
    }

    pub fn tasks(&self) -> &TaskHandler {
        &self.tasks
    }

    pub fn agents(&self) -> &BTreeMap<AgentId, AgentRecord> {
        &self.agents
    }

    /// The station's heartbeat to every vehicle on the roster ([`ToVehicle::Heartbeat`]), for
    /// the link to carry each [`crate::messages::STATION_HEARTBEAT_SECS`].
    pub fn heartbeats(&self) -> Vec<Envelope> {
        self.agents
            .keys()
            .map(|agent| Envelope {
                to: agent.clone(),
                message: ToVehicle::Heartbeat,
            })
            .collect()
    }

    pub fn events(&self) -> &[Event] {
        &self.events
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    pub fn manual_mode(&self) -> bool {
        self.manual_mode
    }

    /// Every slot completed or unfillable.
    pub fn finished(&self) -> bool {
        self.dashboard.finished()
    }

    /// The smallest 3D distance between two UAVs seen in telemetry so far.
    pub fn min_uav_separation_m(&self) -> f64 {
        self.min_separation_m
    }

    fn log(&mut self, now: f64, agent: Option<&AgentId>, kind: EventKind) {
        self.events.push(Event {
            t_secs: now,
            agent: agent.cloned(),
            kind,
        });
    }

    /// Takes one message from a vehicle.
    pub fn handle(&mut self, now: f64, msg: ToStation) -> Vec<Envelope> {
        let agent = msg.agent().clone();
        let Some(record) = self.agents.get_mut(&agent) else {
            self.log(
                now,
                Some(&agent),
                EventKind::Rejected {
                    why: "message from an agent not on the roster".into(),
                },
            );
            return Vec::new();
        };
        record.last_heard_secs = now;
        let mut out = Vec::new();
        if let Link::Lost { took_back, .. } = record.link {
            record.link = Link::Up;
            self.log(now, Some(&agent), EventKind::AgentReinstated);
            // The vehicle held on to its task through the silence (its failsafe) and would go
            // on with it, a task the station has given to another.
            if let Some(task) = took_back {
                out.push(Envelope {
                    to: agent.clone(),
                    message: ToVehicle::Command(Command::Cancel { task }),
                });
            }
        }
        match msg {
            ToStation::Heartbeat { .. } => {}
            ToStation::Telemetry { telemetry, .. } => {
                let stopped = telemetry.stopped;
                self.on_telemetry(now, &agent, telemetry);
                self.repeat_lost_command(&agent, stopped, &mut out);
            }
            ToStation::TaskQuery { .. } => out.push(self.on_query(now, &agent)),
            ToStation::TaskStatus { task, status, .. } => self.on_status(now, &agent, task, status),
            ToStation::Discovery { object, pose, .. } => self.on_discovery(now, &agent, object, pose),
            ToStation::Collision { other, .. } => self.on_collision(now, &agent, other, &mut out),
        }
        out
    }

    /// Time-driven work: link and engage time-outs, holds and rests running out, separation.
    pub fn tick(&mut self, now: f64) -> Vec<Envelope> {
        let mut out = Vec::new();
        self.check_links(now, &mut out);
        self.check_engage_timeouts(now, &mut out);
        self.check_holds(now, &mut out);
        for spot in &mut self.dashboard.spots {
            if let SpotStatus::Rested { until_secs } = spot.status
                && now >= until_secs
            {
                spot.status = if spot.remaining.is_empty() {
                    SpotStatus::Empty
                } else {
                    SpotStatus::Available
                };
            }
        }
        self.supervise_separation(now, &mut out);
        self.mark_unfillable(now);
        if !self.finished && self.dashboard.finished() {
            self.finished = true;
            let points = self.dashboard.points;
            self.log(now, None, EventKind::MissionFinished { points });
        }
        out
    }
}

#[cfg(test)]
mod tests;
