//! A kinematic rehearsal of a trial: stand-in vehicles that fly and drive in straight lines at
//! their top speeds, take fixed times to pick and place, and talk to the ground station only
//! through the planner's messages, over a link that a fault script can cut. No physics: it
//! exercises the planner end to end (`mason plan`, the planner tests) until the rigid-body world
//! takes its place.

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use mason_planner::colour::Colour;
use mason_planner::geometry::Pose2;
use mason_planner::layout::SitePoses;
use mason_planner::messages::{
    Command, Envelope, FailReason, ReportedStatus, SiteObject, TaskId, TaskKind, Telemetry, ToStation,
    ToVehicle,
};
use mason_planner::mission::{AgentId, Mission, VehicleModel};
use mason_planner::station::{GroundStation, StationError};

pub use crate::faults::Fault;

/// A query with no answer is sent again after this long.
const QUERY_RESEND_SECS: f64 = 3.0;

/// Timings of the stand-in vehicles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RehearsalParams {
    pub step_secs: f64,
    pub pick_secs: f64,
    pub place_secs: f64,
    pub telemetry_period_secs: f64,
    /// How close a sweeping camera must pass an object's centre to report it.
    pub discovery_radius_m: f64,
}

impl Default for RehearsalParams {
    fn default() -> Self {
        Self {
            step_secs: 0.1,
            pick_secs: 5.0,
            place_secs: 6.0,
            telemetry_period_secs: 0.5,
            discovery_radius_m: 8.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Activity {
    Idle {
        query_at_secs: f64,
    },
    Moving {
        task: TaskId,
        kind: TaskKind,
        path: Vec<DVec3>,
    },
    Working {
        task: TaskId,
        kind: TaskKind,
        until_secs: f64,
    },
    Down {
        until_secs: f64,
    },
}

#[derive(Debug, Clone)]
struct StandIn {
    id: AgentId,
    is_uav: bool,
    position_m: DVec3,
    velocity_mps: DVec3,
    speed_mps: f64,
    climb_mps: f64,
    descend_mps: f64,
    carrying: Vec<Colour>,
    activity: Activity,
    frozen: bool,
    /// Where a stand-in told to give way waits (it flies there while frozen).
    hold_at: Option<DVec3>,
    picks: u32,
    places: u32,
    next_telemetry_secs: f64,
}

/// What a rehearsal ended with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RehearsalReport {
    pub finished: bool,
    pub sim_time_secs: f64,
    pub points: f64,
    pub max_points: f64,
    pub placed_uav_wall: usize,
    pub placed_ugv_wall: usize,
    pub expected_uav_wall: usize,
    pub expected_ugv_wall: usize,
    /// When the last brick of each wall was laid, if any was.
    pub uav_wall_last_placed_secs: Option<f64>,
    pub ugv_wall_last_placed_secs: Option<f64>,
    pub tasks_completed: usize,
    pub tasks_failed: usize,
    pub tasks_cancelled: usize,
    pub min_uav_separation_m: f64,
    pub manual_mode: bool,
    pub events: usize,
}

/// The station and its stand-in fleet, stepped with a fixed time step.
#[derive(Debug)]
pub struct Rehearsal {
    station: GroundStation,
    agents: BTreeMap<AgentId, StandIn>,
    truth: SitePoses,
    faults: Vec<Fault>,
    fired: Vec<bool>,
    params: RehearsalParams,
    now_secs: f64,
    /// Every message the station sent, with the time, for tests and recordings.
    pub log: Vec<(f64, Envelope)>,
}

impl Rehearsal {
    pub fn new(
        mission: &Mission,
        params: RehearsalParams,
        faults: Vec<Fault>,
    ) -> Result<Rehearsal, StationError> {
        let station = GroundStation::new(mission)?;
        let agents = mission
            .vehicles
            .iter()
            .filter_map(|(id, v)| {
                let model = mission.presets.get(&v.preset)?;
                let (is_uav, speed, climb, descend) = match model {
                    VehicleModel::Uav(u) => (
                        true,
                        u.limits.max_horizontal_speed_mps,
                        u.limits.max_up_mps,
                        u.limits.max_down_mps,
                    ),
                    VehicleModel::Ugv(u) => (false, u.limits.max_speed_mps, 0.0, 0.0),
                };
                Some((
                    id.clone(),
                    StandIn {
                        id: id.clone(),
                        is_uav,
                        position_m: v.start_m.extend(0.0),
                        velocity_mps: DVec3::ZERO,
                        speed_mps: speed,
                        climb_mps: climb,
                        descend_mps: descend,
                        carrying: Vec::new(),
                        activity: Activity::Idle { query_at_secs: 0.0 },
                        frozen: false,
                        hold_at: None,
                        picks: 0,
                        places: 0,
                        next_telemetry_secs: 0.0,
                    },
                ))
            })
            .collect();
        Ok(Rehearsal {
            station,
            agents,
            truth: SitePoses::nominal(mission),
            fired: vec![false; faults.len()],
            faults,
            params,
            now_secs: 0.0,
            log: Vec::new(),
        })
    }

    pub fn station(&self) -> &GroundStation {
        &self.station
    }

    pub fn now_secs(&self) -> f64 {
        self.now_secs
    }

    fn link_up(&self, agent: &AgentId) -> bool {
        let t = self.now_secs;
        !self.faults.iter().any(|f| match f {
            Fault::CommLoss {
                agent: a,
                from_secs,
                to_secs,
            } => a == agent && t >= *from_secs && t < *to_secs,
            _ => false,
        }) && !self
            .agents
            .get(agent)
            .is_some_and(|a| matches!(a.activity, Activity::Down { .. }))
    }

    fn send(&mut self, msg: ToStation) {
        if !self.link_up(msg.agent()) {
            return;
        }
        let replies = self.station.handle(self.now_secs, msg);
        self.deliver(replies);
    }

    fn deliver(&mut self, envelopes: Vec<Envelope>) {
        for env in envelopes {
            self.log.push((self.now_secs, env.clone()));
            if self.link_up(&env.to) {
                self.receive(env);
            }
        }
    }

    /// Runs until the station has nothing left to lay or `limit_secs` of sim time pass.
    pub fn run(&mut self, limit_secs: f64) -> RehearsalReport {
        while self.now_secs < limit_secs && !self.station.finished() {
            self.step();
        }
        self.report()
    }

    pub fn report(&self) -> RehearsalReport {
        use mason_planner::colour::WallKind;
        use mason_planner::tasks::TaskState;
        let d = self.station.dashboard();
        let expected = |w| d.slots.iter().filter(|s| s.wall == w).count();
        let last_placed = |w| {
            d.slots
                .iter()
                .filter(|s| s.wall == w)
                .filter_map(|s| match s.status {
                    mason_planner::dashboard::SlotStatus::Completed { at_secs, .. } => Some(at_secs),
                    _ => None,
                })
                .reduce(f64::max)
        };
        RehearsalReport {
            finished: self.station.finished(),
            sim_time_secs: self.now_secs,
            points: d.points,
            max_points: d.max_points,
            placed_uav_wall: d.completed(WallKind::Uav),
            placed_ugv_wall: d.completed(WallKind::Ugv),
            expected_uav_wall: expected(WallKind::Uav),
            expected_ugv_wall: expected(WallKind::Ugv),
            uav_wall_last_placed_secs: last_placed(WallKind::Uav),
            ugv_wall_last_placed_secs: last_placed(WallKind::Ugv),
            tasks_completed: self.station.tasks().count(TaskState::Completed),
            tasks_failed: self.station.tasks().count(TaskState::Failed),
            tasks_cancelled: self.station.tasks().count(TaskState::Cancelled),
            min_uav_separation_m: self.station.min_uav_separation_m(),
            manual_mode: self.station.manual_mode(),
            events: self.station.events().len(),
        }
    }

    /// One fixed time step: faults due, each stand-in's motion and reports, the station's tick.
    pub fn step(&mut self) {
        let dt = self.params.step_secs;
        self.fire_faults();
        let ids: Vec<AgentId> = self.agents.keys().cloned().collect();
        for id in &ids {
            self.step_agent(id, dt);
        }
        self.now_secs += dt;
        let out = self.station.tick(self.now_secs);
        self.deliver(out);
    }

    fn fire_faults(&mut self) {
        let now = self.now_secs;
        for i in 0..self.faults.len() {
            if self.fired[i] {
                continue;
            }
            match self.faults[i].clone() {
                Fault::Crash {
                    agent,
                    at_secs,
                    reboot_secs,
                } if now >= at_secs => {
                    self.fired[i] = true;
                    if let Some(a) = self.agents.get_mut(&agent) {
                        a.carrying.clear();
                        a.position_m.z = 0.0;
                        a.velocity_mps = DVec3::ZERO;
                        a.activity = Activity::Down {
                            until_secs: now + reboot_secs,
                        };
                    }
                }
                Fault::Collision {
                    agent,
                    other,
                    at_secs,
                } if now >= at_secs => {
                    self.fired[i] = true;
                    let position_m = self.agents.get(&agent).map_or(DVec3::ZERO, |a| a.position_m);
                    self.send(ToStation::Collision {
                        agent,
                        other: Some(other),
                        position_m,
                    });
                }
                Fault::Operator { at_secs, command } if now >= at_secs => {
                    self.fired[i] = true;
                    let out = self.station.operator(now, command);
                    self.deliver(out);
                }
                _ => {}
            }
        }
    }

    fn fault_due(&self, agent: &AgentId, pick: bool, nth: u32) -> bool {
        self.faults.iter().any(|f| match f {
            Fault::AttachFail { agent: a, nth: n } => pick && a == agent && *n == nth,
            Fault::PlaceSlip { agent: a, nth: n } => !pick && a == agent && *n == nth,
            _ => false,
        })
    }

    fn step_agent(&mut self, id: &AgentId, dt: f64) {
        let now = self.now_secs;
        let Some(agent) = self.agents.get(id).cloned() else {
            return;
        };
        let mut agent = agent;
        let mut outgoing = Vec::new();
        if agent.frozen
            && let Some(at) = agent.hold_at
            && matches!(agent.activity, Activity::Moving { .. } | Activity::Idle { .. })
        {
            let before = agent.position_m;
            let mut path = vec![at];
            advance(&mut agent, &mut path, dt);
            agent.velocity_mps = (agent.position_m - before) / dt;
        }
        match agent.activity.clone() {
            Activity::Down { until_secs } => {
                if now >= until_secs {
                    // Rebooted: it remembers nothing and asks for work.
                    agent.activity = Activity::Idle { query_at_secs: now };
                    agent.frozen = false;
                }
            }
            Activity::Idle { query_at_secs } => {
                if !agent.frozen || agent.hold_at.is_none() {
                    agent.velocity_mps = DVec3::ZERO;
                }
                if now >= query_at_secs {
                    // Asked again if no answer comes (a lost link drops the query).
                    agent.activity = Activity::Idle {
                        query_at_secs: now + QUERY_RESEND_SECS,
                    };
                    outgoing.push(ToStation::TaskQuery { agent: id.clone() });
                }
            }
            Activity::Moving { task, kind, mut path } if !agent.frozen => {
                let before = agent.position_m;
                advance(&mut agent, &mut path, dt);
                agent.velocity_mps = (agent.position_m - before) / dt;
                if let TaskKind::Explore { .. } = kind {
                    outgoing.extend(self.discoveries(id, agent.position_m));
                }
                agent.activity = if path.is_empty() {
                    let work = match kind {
                        TaskKind::Pick { .. } => self.params.pick_secs,
                        TaskKind::Place { .. } | TaskKind::Stage { .. } => self.params.place_secs,
                        _ => 0.0,
                    };
                    Activity::Working {
                        task,
                        kind,
                        until_secs: now + work,
                    }
                } else {
                    Activity::Moving { task, kind, path }
                };
            }
            Activity::Moving { .. } if agent.hold_at.is_none() => agent.velocity_mps = DVec3::ZERO,
            Activity::Moving { .. } => {}
            Activity::Working {
                task,
                kind,
                until_secs,
            } if !agent.frozen && now >= until_secs => {
                let status = match &kind {
                    TaskKind::Pick { colour, .. } => {
                        agent.picks += 1;
                        if self.fault_due(id, true, agent.picks) {
                            ReportedStatus::Failed(FailReason::AttachFailed)
                        } else {
                            agent.carrying.push(*colour);
                            ReportedStatus::Completed
                        }
                    }
                    TaskKind::Place { colour, pose, .. } => {
                        agent.places += 1;
                        if let Some(i) = agent.carrying.iter().position(|c| c == colour) {
                            agent.carrying.remove(i);
                        }
                        if self.fault_due(id, false, agent.places) {
                            let beside = pose.p_m.truncate() + DVec2::from_angle(pose.yaw_rad).perp() * 1.5;
                            ReportedStatus::Failed(FailReason::BrickSlipped {
                                dropped_at_m: beside.extend(0.1),
                                intact: true,
                                in_slot: false,
                            })
                        } else {
                            ReportedStatus::Completed
                        }
                    }
                    TaskKind::Stage { colour, .. } => {
                        if let Some(i) = agent.carrying.iter().position(|c| c == colour) {
                            agent.carrying.remove(i);
                        }
                        ReportedStatus::Completed
                    }
                    TaskKind::ReturnHome { discard: true, .. } => {
                        agent.carrying.clear();
                        ReportedStatus::Completed
                    }
                    _ => ReportedStatus::Completed,
                };
                agent.activity = Activity::Idle { query_at_secs: now };
                outgoing.push(ToStation::TaskStatus {
                    agent: id.clone(),
                    task,
                    status,
                });
                outgoing.push(telemetry(&agent));
            }
            Activity::Working { .. } => agent.velocity_mps = DVec3::ZERO,
        }
        if !matches!(agent.activity, Activity::Down { .. }) && now >= agent.next_telemetry_secs {
            agent.next_telemetry_secs = now + self.params.telemetry_period_secs;
            outgoing.push(ToStation::Heartbeat { agent: id.clone() });
            outgoing.push(telemetry(&agent));
        }
        self.agents.insert(id.clone(), agent);
        for msg in outgoing {
            self.send(msg);
        }
    }

    fn discoveries(&self, id: &AgentId, p: DVec3) -> Vec<ToStation> {
        let known = &self.station.dashboard().known;
        [
            (SiteObject::UavPile, self.truth.uav_pile),
            (SiteObject::UgvPile, self.truth.ugv_pile),
            (SiteObject::UavWall, self.truth.uav_wall),
            (SiteObject::UgvWall, self.truth.ugv_wall),
        ]
        .into_iter()
        .filter(|(o, pose): &(SiteObject, Pose2)| {
            !known.contains_key(o) && pose.p_m.distance(p.truncate()) < self.params.discovery_radius_m
        })
        .map(|(object, pose)| ToStation::Discovery {
            agent: id.clone(),
            object,
            pose,
        })
        .collect()
    }

    fn receive(&mut self, env: Envelope) {
        let now = self.now_secs;
        let Some(agent) = self.agents.get_mut(&env.to) else {
            return;
        };
        if matches!(agent.activity, Activity::Down { .. }) {
            return;
        }
        let mut engaged = None;
        match env.message {
            ToVehicle::Assign { task, kind } => {
                let path = path_for(agent, &kind);
                agent.activity = Activity::Moving { task, kind, path };
                engaged = Some(task);
            }
            // The rehearsal's agents keep no lost-link failsafe, so it sends no heartbeats.
            ToVehicle::Heartbeat => {}
            ToVehicle::NoTask { retry_after_secs, .. } => {
                if matches!(agent.activity, Activity::Idle { .. }) {
                    agent.activity = Activity::Idle {
                        query_at_secs: now + retry_after_secs,
                    };
                }
            }
            ToVehicle::Command(command) => match command {
                Command::Hold { .. } => agent.frozen = true,
                Command::Yield { hold_at_m, .. } => {
                    if hold_at_m.is_some() || !agent.frozen {
                        agent.hold_at = hold_at_m;
                    }
                    agent.frozen = true;
                }
                Command::Resume => {
                    agent.frozen = false;
                    agent.hold_at = None;
                }
                Command::Cancel { task } => {
                    let live = match &agent.activity {
                        Activity::Moving { task: t, .. } | Activity::Working { task: t, .. } => Some(*t),
                        _ => None,
                    };
                    if live == Some(task) {
                        agent.activity = Activity::Idle {
                            query_at_secs: now + 0.5,
                        };
                    }
                }
                Command::Reset { home_m } => {
                    agent.position_m = home_m.extend(0.0);
                    agent.carrying.clear();
                    agent.frozen = false;
                    agent.activity = Activity::Idle {
                        query_at_secs: now + 1.0,
                    };
                }
            },
        }
        if let Some(task) = engaged {
            let id = env.to.clone();
            self.send(ToStation::TaskStatus {
                agent: id,
                task,
                status: ReportedStatus::Engaged,
            });
        }
    }
}

fn telemetry(agent: &StandIn) -> ToStation {
    ToStation::Telemetry {
        agent: agent.id.clone(),
        telemetry: Telemetry {
            position_m: agent.position_m,
            velocity_mps: agent.velocity_mps,
            yaw_rad: 0.0,
            carrying: agent.carrying.clone(),
            stopped: agent.frozen,
        },
    }
}

/// Waypoints for a task: UAVs climb to the corridor, cruise, then descend; UGVs drive.
fn path_for(agent: &StandIn, kind: &TaskKind) -> Vec<DVec3> {
    let target = match kind {
        TaskKind::Explore { waypoints_m } => {
            let mut path = vec![
                agent
                    .position_m
                    .truncate()
                    .extend(waypoints_m.first().map_or(10.0, |p| p.z)),
            ];
            path.extend(waypoints_m.iter().copied());
            return path;
        }
        TaskKind::Pick { pose, .. } => pose.p_m + DVec3::Z * 0.1,
        TaskKind::Place { pose, .. } | TaskKind::Stage { pose, .. } => pose.p_m + DVec3::Z * 0.1,
        TaskKind::ReturnHome { position_m, .. } => position_m.extend(0.0),
    };
    if !agent.is_uav {
        return vec![target.truncate().extend(0.0)];
    }
    let alt = kind.corridor_m().unwrap_or(5.0);
    vec![
        agent.position_m.truncate().extend(alt),
        target.truncate().extend(alt),
        target,
    ]
}

/// Moves towards the next waypoint at the vehicle's speed limits, dropping reached ones.
fn advance(agent: &mut StandIn, path: &mut Vec<DVec3>, dt: f64) {
    let mut budget = dt;
    while budget > 1e-12 && !path.is_empty() {
        let to = path[0] - agent.position_m;
        let horizontal = to.truncate().length();
        // Vertical legs go at the climb or descent limit, horizontal ones at the speed limit.
        let speed = if horizontal < 1e-9 && agent.is_uav {
            if to.z > 0.0 {
                agent.climb_mps
            } else {
                agent.descend_mps
            }
        } else {
            agent.speed_mps
        };
        let dist = to.length();
        let step = speed * budget;
        if step >= dist {
            agent.position_m = path.remove(0);
            budget -= dist / speed.max(1e-9);
        } else {
            agent.position_m += to / dist * step;
            budget = 0.0;
        }
    }
}
