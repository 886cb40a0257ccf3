//! A whole headless trial: the physical world, the ground station, each vehicle's onboard
//! autonomy, the radio link between them and a fault schedule, stepped at the world's fixed
//! rate until the walls are built or the time runs out.

use std::collections::BTreeMap;

use glam::DVec3;
use mason_planner::colour::WallKind;
use mason_planner::layout::SlotId;
use mason_planner::messages::{STATION_HEARTBEAT_SECS, TaskKind, ToStation};
use mason_planner::mission::{AgentId, Mission, VehicleModel};
use mason_planner::rng::{RunRng, subsystem_rng};
use mason_planner::station::{GroundStation, StationError};
use serde::{Deserialize, Serialize};

use crate::bricks::Balance;
use crate::faults::Fault;
use crate::link::{Link, LinkStats};
use crate::onboard::{Ctx, Machine, Onboard, TaskInHand, uav::UavMachine, ugv::UgvMachine};
use crate::perception::{Oracle, Perception};
use crate::scoring::{self, Score};
use crate::world::{SimError, Vehicle, World};

/// How often the ground station's planner runs.
pub const STATION_TICK_SECS: f64 = 0.1;
/// How long after a fault the station's events about its agent count as its handling.
pub const HANDLING_WINDOW_SECS: f64 = 60.0;
/// A UAV counts as flying above this height (for the separation figure).
pub const AIRBORNE_M: f64 = 0.8;

#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Station(#[from] StationError),
}

/// Sim time with no brick changing hands or coming to rest after which a trial is stopped as
/// stalled: longer than any wait of a trial that is going somewhere (exploration, a UGV's trip
/// with its deck full, a lost link's hold).
pub const STALL_SECS: f64 = 600.0;

/// A fault of the schedule, when it fired and what the station did about it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultRecord {
    pub fault: Fault,
    pub fired_at_secs: Option<f64>,
    /// The kinds of the station's events about the agent from the fault until
    /// [`HANDLING_WINDOW_SECS`] after it (after the link is back, for a comm loss).
    pub handled: Vec<String>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AgentCounts {
    pub picks_started: u32,
    pub places_started: u32,
    pub placed: u32,
    /// Of those, laid on the wall its kind does not build (a UAV helping on the UGV wall).
    #[serde(default)]
    pub placed_on_other_wall: u32,
    /// Bricks it laid in the drop zone's staging spots for another agent to pick.
    #[serde(default)]
    pub staged: u32,
    #[serde(default)]
    pub is_uav: bool,
    /// Sim seconds in each activity: the stages of its tasks by name, "idle" (no task), "give
    /// way" (the airspace's yield), "held" (a hold, or the lost-link failsafe) and "down"
    /// (after a crash).
    #[serde(default)]
    pub secs_by_activity: BTreeMap<String, f64>,
}

/// The moment two flying UAVs came closest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosestApproach {
    pub time_secs: f64,
    pub agents: [AgentId; 2],
    pub positions_m: [DVec3; 2],
}

/// What a trial ended with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// Every slot of the pattern was reported laid.
    pub completed: bool,
    pub points: f64,
    pub max_points: f64,
    pub placed_uav_wall: usize,
    pub expected_uav_wall: usize,
    pub placed_ugv_wall: usize,
    pub expected_ugv_wall: usize,
    /// Places the vehicles' look after the place saw land out of their slots: the station
    /// counts them as laid without points.
    pub places_seen_missed: usize,
    /// Places after which the look saw the brick off the wall's top, or did not see it: the
    /// station opened those slots again.
    pub places_seen_fallen: usize,
    /// Slots where the station's picture of the walls differs from what stands at the end: laid
    /// in place as it believes, or not. A brick knocked out after its look is one.
    pub station_view_errors: usize,
    pub sim_time_secs: f64,
    /// Set when the trial's watchdog stopped it: the sim time since which no brick had changed
    /// hands or come to rest for [`STALL_SECS`] with slots still to lay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stalled_since_secs: Option<f64>,
    /// When the station saw each wall's last brick laid.
    pub uav_wall_done_secs: Option<f64>,
    pub ugv_wall_done_secs: Option<f64>,
    pub per_agent: BTreeMap<AgentId, AgentCounts>,
    pub faults: Vec<FaultRecord>,
    pub placement_errors: crate::scoring::ErrorStats,
    /// The smallest distance between two flying UAVs, from their true positions (a UAV down
    /// after a crash, falling or on the ground, is not flying).
    pub min_uav_separation_m: f64,
    /// When and where that was.
    pub closest_approach: Option<ClosestApproach>,
    pub ledger: Balance,
    pub link_messages: u64,
    pub link_lost: u64,
    pub station_events: usize,
    pub manual_mode: bool,
}

pub struct Trial {
    world: World,
    station: GroundStation,
    link: Link,
    link_rng: RunRng,
    /// The heartbeats' losses, drawn apart from the other messages' so that a trial whose
    /// vehicles never miss the station runs as it would without them.
    heartbeat_rng: RunRng,
    onboard: Vec<Onboard>,
    perception: Box<dyn Perception>,
    faults: Vec<Fault>,
    fired: Vec<Option<f64>>,
    /// An attach failure armed on the magnet, not yet met at a plate.
    armed: Vec<bool>,
    next_tick: f64,
    next_heartbeat: f64,
    min_separation: f64,
    closest: Option<ClosestApproach>,
    /// Where the watchdog stopped the trial ([`TrialReport::stalled_since_secs`]).
    stalled_since_secs: Option<f64>,
}

impl std::fmt::Debug for Trial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trial")
            .field("world", &self.world)
            .finish_non_exhaustive()
    }
}

impl Trial {
    /// A trial of `mission` with the oracle perception.
    pub fn new(mission: &Mission, faults: Vec<Fault>) -> Result<Trial, TrialError> {
        let world = World::new(mission)?;
        let oracle = Oracle::new(&world);
        Self::with_perception(world, Box::new(oracle), faults)
    }

    /// A trial in a built world with the given perception (the app passes rendered cameras).
    pub fn with_perception(
        world: World,
        perception: Box<dyn Perception>,
        faults: Vec<Fault>,
    ) -> Result<Trial, TrialError> {
        let mission = world.mission().clone();
        let station = GroundStation::new(&mission)?;
        let sim = &mission.simulation;
        let mut onboard = Vec::new();
        for (agent, v) in &mission.vehicles {
            let machine = match mission.model(agent) {
                Some(VehicleModel::Uav(m)) => Machine::Uav(UavMachine::new(m.clone())),
                Some(VehicleModel::Ugv(m)) => Machine::Ugv(UgvMachine::new(m.clone())),
                None => continue,
            };
            onboard.push(Onboard::new(
                agent.clone(),
                machine,
                v.start_m,
                sim.telemetry_period_secs,
                mission.planner.heartbeat_timeout_secs,
            ));
        }
        Ok(Trial {
            link: Link::new(sim.link_latency_secs, sim.link_loss_prob),
            link_rng: subsystem_rng(mission.seed, "link"),
            heartbeat_rng: subsystem_rng(mission.seed, "heartbeat"),
            fired: vec![None; faults.len()],
            armed: vec![false; faults.len()],
            faults,
            world,
            station,
            onboard,
            perception,
            next_tick: 0.0,
            next_heartbeat: 0.0,
            min_separation: f64::INFINITY,
            closest: None,
            stalled_since_secs: None,
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn station(&self) -> &GroundStation {
        &self.station
    }

    pub fn onboard(&self) -> &[Onboard] {
        &self.onboard
    }

    pub fn time_secs(&self) -> f64 {
        self.world.time_secs()
    }

    pub fn finished(&self) -> bool {
        self.station.finished()
    }

    /// Adds a fault to the schedule while the trial runs (the app's fault buttons).
    pub fn inject(&mut self, fault: Fault) {
        self.faults.push(fault);
        self.fired.push(None);
        self.armed.push(false);
    }

    fn cut_agents(&self, now: f64) -> Vec<AgentId> {
        let mut cut: Vec<AgentId> = self
            .faults
            .iter()
            .filter_map(|f| match f {
                Fault::CommLoss {
                    agent,
                    from_secs,
                    to_secs,
                } if now >= *from_secs && now < *to_secs => Some(agent.clone()),
                _ => None,
            })
            .collect();
        cut.extend(
            self.onboard
                .iter()
                .filter(|o| o.is_down())
                .map(|o| o.agent.clone()),
        );
        cut
    }

    fn fire_faults(&mut self, now: f64) -> Result<(), TrialError> {
        for i in 0..self.faults.len() {
            if self.fired[i].is_some() {
                continue;
            }
            let fault = self.faults[i].clone();
            let fired = match &fault {
                Fault::CommLoss { from_secs, .. } => now >= *from_secs,
                Fault::AttachFail { agent, nth } => {
                    // Armed when the nth pick starts, before the magnet can touch the plate; it
                    // fires when the magnet meets a plate and fails to hold it, which may be
                    // minutes later for a pick that waits its turn.
                    if self.armed[i] {
                        !self.world.attach_fail_armed(agent)?
                    } else {
                        let due = self.onboard_of(agent).is_some_and(|o| {
                            o.picks == *nth
                                && matches!(
                                    o.task,
                                    Some(TaskInHand {
                                        kind: TaskKind::Pick { .. },
                                        ..
                                    })
                                )
                        });
                        if due {
                            self.world.fail_next_attach(agent)?;
                            self.armed[i] = true;
                        }
                        false
                    }
                }
                Fault::PlaceSlip { agent, nth } => {
                    let due = self.onboard_of(agent).is_some_and(|o| {
                        o.places == *nth
                            && matches!(
                                o.task,
                                Some(TaskInHand {
                                    kind: TaskKind::Place { .. },
                                    ..
                                })
                            )
                    });
                    if due && let Some(o) = self.onboard.iter_mut().find(|o| &o.agent == agent) {
                        o.armed.slip_next_place = true;
                    }
                    due
                }
                Fault::Crash {
                    agent,
                    at_secs,
                    reboot_secs,
                } if now >= *at_secs => {
                    if let Some(o) = self.onboard.iter_mut().find(|o| &o.agent == agent) {
                        o.crash(&mut self.world, now + reboot_secs)?;
                    }
                    true
                }
                Fault::Collision {
                    agent,
                    other,
                    at_secs,
                } if now >= *at_secs => {
                    // A bump: both are pushed apart, and each reports it.
                    let a = self.world.vehicle_frame(agent)?.p_m;
                    let b = self.world.vehicle_frame(other)?.p_m;
                    let apart = (a - b).try_normalize().unwrap_or(DVec3::X);
                    self.world.push_vehicle(agent, apart * 2.0)?;
                    self.world.push_vehicle(other, -apart * 2.0)?;
                    let cut = self.cut_agents(now);
                    for (who, with, at) in [(agent, other, a), (other, agent, b)] {
                        let msg = ToStation::Collision {
                            agent: who.clone(),
                            other: Some(with.clone()),
                            position_m: at,
                        };
                        self.link.send_up(now, msg, &mut self.link_rng, cut.contains(who));
                    }
                    true
                }
                Fault::Operator { at_secs, command } if now >= *at_secs => {
                    let out = self.station.operator(now, command.clone());
                    let cut = self.cut_agents(now);
                    for env in out {
                        let c = cut.contains(&env.to);
                        self.link.send_down(now, env, &mut self.link_rng, c);
                    }
                    true
                }
                _ => false,
            };
            if fired {
                self.fired[i] = Some(now);
            }
        }
        Ok(())
    }

    fn onboard_of(&self, agent: &AgentId) -> Option<&Onboard> {
        self.onboard.iter().find(|o| &o.agent == agent)
    }

    /// One step of the world's fixed rate.
    pub fn step(&mut self) -> Result<(), TrialError> {
        let now = self.world.time_secs();
        let dt = self.world.step_secs();
        self.fire_faults(now)?;
        let cut = self.cut_agents(now);
        let mut out: Vec<ToStation> = Vec::new();
        for env in self.link.arrivals_down(now, |a| cut.contains(a)) {
            if let Some(o) = self.onboard.iter_mut().find(|o| o.agent == env.to) {
                o.receive(now, &mut self.world, env.message, &mut out)?;
            }
        }
        let layout = self.world.shared_layout();
        for o in &mut self.onboard {
            let mut ctx = Ctx {
                now,
                dt,
                world: &mut self.world,
                perception: self.perception.as_mut(),
                layout: &layout,
                out: &mut out,
            };
            o.step(&mut ctx)?;
        }
        for msg in out {
            let c = cut.contains(msg.agent());
            self.link.send_up(now, msg, &mut self.link_rng, c);
        }
        self.world.step(dt)?;
        let now = self.world.time_secs();
        let cut = self.cut_agents(now);
        for msg in self.link.arrivals_up(now, |a| cut.contains(a)) {
            for env in self.station.handle(now, msg) {
                let c = cut.contains(&env.to);
                self.link.send_down(now, env, &mut self.link_rng, c);
            }
        }
        if now >= self.next_heartbeat {
            self.next_heartbeat = now + STATION_HEARTBEAT_SECS;
            for env in self.station.heartbeats() {
                let c = cut.contains(&env.to);
                self.link.send_down(now, env, &mut self.heartbeat_rng, c);
            }
        }
        if now >= self.next_tick {
            self.next_tick = now + STATION_TICK_SECS;
            for env in self.station.tick(now) {
                let c = cut.contains(&env.to);
                self.link.send_down(now, env, &mut self.link_rng, c);
            }
        }
        self.track_separation();
        Ok(())
    }

    fn track_separation(&mut self) {
        // A UAV that crashed (a fault: its motors cut until it reboots) falls where it was; it
        // does not fly, and nobody can give way to its fall.
        let down = |agent: &AgentId| self.onboard.iter().any(|o| &o.agent == agent && o.is_down());
        let flying: Vec<(&AgentId, DVec3)> = self
            .world
            .vehicles()
            .iter()
            .filter_map(|v| match v {
                Vehicle::Uav(u) => Some((&u.agent, u.frame(self.world.bodies()).p_m)),
                Vehicle::Ugv(_) => None,
            })
            .filter(|(a, p)| p.z > AIRBORNE_M && !down(a))
            .collect();
        for (i, (a, pa)) in flying.iter().enumerate() {
            for (b, pb) in &flying[i + 1..] {
                let d = pa.distance(*pb);
                if d < self.min_separation {
                    self.min_separation = d;
                    self.closest = Some(ClosestApproach {
                        time_secs: self.world.time_secs(),
                        agents: [(*a).clone(), (*b).clone()],
                        positions_m: [*pa, *pb],
                    });
                }
            }
        }
    }

    /// Runs until every slot is laid or `limit_secs` of sim time pass, then lets the last
    /// bricks settle. `observe` sees the trial after every step (progress bars, recordings).
    pub fn run(
        &mut self,
        limit_secs: f64,
        mut observe: impl FnMut(&Trial),
    ) -> Result<TrialReport, TrialError> {
        while self.time_secs() < limit_secs && !self.finished() {
            self.step()?;
            observe(self);
            // The watchdog: a trial in which nothing has moved a brick for this long cannot
            // finish, and would otherwise idle out a time limit of up to a day.
            let since = self.world.last_brick_change_secs();
            if self.time_secs() - since > STALL_SECS {
                self.stalled_since_secs = Some(since);
                break;
            }
        }
        for _ in 0..(1.0 / self.world.step_secs()) as usize {
            self.step()?;
        }
        observe(self);
        Ok(self.report())
    }

    pub fn score(&self) -> Score {
        scoring::score(&self.world)
    }

    /// The slots of `score` where the station's picture of the walls differs from what stands:
    /// laid in place as it believes, or not (the report's `station_view_errors` counts them).
    pub fn station_view_errors(&self, score: &Score) -> Vec<SlotId> {
        use mason_planner::dashboard::SlotStatus;
        let d = self.station.dashboard();
        score
            .slots
            .iter()
            .filter(|stands| {
                let laid = matches!(
                    d.slot(stands.slot).status,
                    SlotStatus::Completed {
                        missed_by_m: None,
                        ..
                    }
                );
                laid != stands.brick.is_some()
            })
            .map(|stands| stands.slot)
            .collect()
    }

    pub fn report(&self) -> TrialReport {
        use mason_planner::dashboard::SlotStatus;
        let score = self.score();
        let d = self.station.dashboard();
        let done = |w: WallKind| {
            let of: Vec<_> = d.slots.iter().filter(|s| s.wall == w).collect();
            of.iter()
                .map(|s| match s.status {
                    SlotStatus::Completed { at_secs, .. } => Some(at_secs),
                    _ => None,
                })
                .try_fold(0.0f64, |m, t| t.map(|t| m.max(t)))
        };
        let mut per_agent = BTreeMap::new();
        for o in &self.onboard {
            let is_uav = matches!(o.machine, crate::onboard::Machine::Uav(_));
            let own_wall = if is_uav { WallKind::Uav } else { WallKind::Ugv };
            let laid: Vec<WallKind> = self
                .station
                .events()
                .iter()
                .filter(|e| e.agent.as_ref() == Some(&o.agent))
                .filter_map(|e| match e.kind {
                    mason_planner::station::EventKind::Placed { slot, .. } => Some(d.slot(slot).wall),
                    _ => None,
                })
                .collect();
            let placed = laid.len() as u32;
            let placed_on_other_wall = laid.iter().filter(|w| **w != own_wall).count() as u32;
            let staged = self
                .station
                .events()
                .iter()
                .filter(|e| e.agent.as_ref() == Some(&o.agent))
                .filter(|e| matches!(e.kind, mason_planner::station::EventKind::Staged { .. }))
                .count() as u32;
            per_agent.insert(
                o.agent.clone(),
                AgentCounts {
                    picks_started: o.picks,
                    places_started: o.places,
                    placed,
                    placed_on_other_wall,
                    staged,
                    is_uav,
                    secs_by_activity: o
                        .secs_by_activity
                        .iter()
                        .map(|(k, v)| ((*k).to_string(), *v))
                        .collect(),
                },
            );
        }
        let faults = self
            .faults
            .iter()
            .zip(&self.fired)
            .map(|(f, t)| FaultRecord {
                fault: f.clone(),
                fired_at_secs: *t,
                handled: t.map(|t| self.handling(f, t)).unwrap_or_default(),
            })
            .collect();
        TrialReport {
            completed: self.station.finished(),
            points: score.points,
            max_points: score.max_points,
            placed_uav_wall: score.uav_wall.placed,
            expected_uav_wall: score.uav_wall.expected,
            placed_ugv_wall: score.ugv_wall.placed,
            expected_ugv_wall: score.ugv_wall.expected,
            sim_time_secs: self.time_secs(),
            stalled_since_secs: self.stalled_since_secs,
            uav_wall_done_secs: done(WallKind::Uav),
            ugv_wall_done_secs: done(WallKind::Ugv),
            per_agent,
            faults,
            placement_errors: score.errors,
            places_seen_missed: d
                .slots
                .iter()
                .filter(|s| {
                    matches!(
                        s.status,
                        SlotStatus::Completed {
                            missed_by_m: Some(_),
                            ..
                        }
                    )
                })
                .count(),
            places_seen_fallen: self
                .station
                .events()
                .iter()
                .filter(|e| matches!(e.kind, mason_planner::station::EventKind::PlaceFell { .. }))
                .count(),
            station_view_errors: self.station_view_errors(&score).len(),
            min_uav_separation_m: self.min_separation,
            closest_approach: self.closest.clone(),
            ledger: self.world.balance(),
            link_messages: self.link.stats.sent,
            link_lost: self.link.stats.lost_random + self.link.stats.lost_cut,
            station_events: self.station.events().len(),
            manual_mode: self.station.manual_mode(),
        }
    }

    /// The kinds of the station's events about a fault's agent in the minute after it fired.
    fn handling(&self, fault: &Fault, at: f64) -> Vec<String> {
        let agent = match fault {
            Fault::CommLoss { agent, .. }
            | Fault::AttachFail { agent, .. }
            | Fault::PlaceSlip { agent, .. }
            | Fault::Crash { agent, .. }
            | Fault::Collision { agent, .. } => Some(agent),
            Fault::Operator { .. } => None,
        };
        // A comm loss is handled when the link comes back, too.
        let until = match fault {
            Fault::CommLoss { to_secs, .. } => to_secs + HANDLING_WINDOW_SECS,
            _ => at + HANDLING_WINDOW_SECS,
        };
        let mut kinds: Vec<String> = Vec::new();
        for e in self.station.events() {
            if e.t_secs < at || e.t_secs > until || (agent.is_some() && e.agent.as_ref() != agent) {
                continue;
            }
            let name = format!("{:?}", e.kind);
            let name = name.split([' ', '{', '(']).next().unwrap_or_default().to_string();
            if !kinds.contains(&name) {
                kinds.push(name);
            }
        }
        kinds
    }

    pub fn link_stats(&self) -> &LinkStats {
        &self.link.stats
    }
}
