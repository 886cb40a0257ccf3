//! The ground station: the seed's mission planner. It owns the dashboard, the score matrix and
//! the task handler, takes [`ToStation`] messages and operator commands with the time passed in,
//! and answers with [`Envelope`]s. Faults (link loss, failed picks and places, collisions, pause,
//! reset) are handled in [`faults`]; separation supervision runs on every tick.

mod airspace;
mod events;
mod faults;
mod supervise;

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

pub use airspace::Column;
pub use events::{Event, EventKind};

use crate::colour::{Colour, WallKind};
use crate::corridor::{self, Leg};
use crate::dashboard::{BrickState, Dashboard, FALLS_BEFORE_GIVING_UP, SlotStatus, SpotStatus};
use crate::explore;
use crate::geometry::Pose2;
use crate::layout::{Layout, PileBrickId, SitePoses, SlotId, SpotId};
use crate::messages::{
    Command, Envelope, PlaceLook, PlaceReference, ReportedStatus, SiteObject, TaskId, TaskKind, Telemetry,
    ToStation, ToVehicle,
};
use crate::mission::{AgentId, Mission, VehicleModel};
use crate::scheduler::{self, AgentView, Context, Demand, PickChoice, SeedStrategy, Strategy};
use crate::score::{Kernel, ScoreMatrix};
use crate::tasks::{TaskHandler, TaskState};

/// Who an agent must give way to: the agent, when, and the predicted distances.
type YieldTo = (AgentId, f64, f64, f64);

/// Seconds a vehicle waits before asking again when there is nothing to do.
const RETRY_SECS: f64 = 1.0;

/// The mission cannot be planned as given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StationError {
    #[error("vehicles.{agent}.preset: unknown preset \"{preset}\"")]
    UnknownPreset { agent: AgentId, preset: String },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Link {
    Up,
    /// Silent since then; `took_back` is the task the station took back from it then, whose
    /// cancel went out while the link was down and is sent again when the agent is heard.
    Lost {
        since_secs: f64,
        took_back: Option<TaskId>,
        /// Where it was told to wait, if it was giving way: it may have flown there since.
        waiting_at_m: Option<DVec3>,
        /// The transit leg it was flying, if any: it may have flown on along it since.
        leg: Option<Leg>,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    Active,
    /// Held after a collision, until the time given or, with `None`, until the operator releases.
    Held {
        until_secs: Option<f64>,
    },
    Yielding {
        to: AgentId,
    },
}

/// What the station knows of one agent.
#[derive(Debug, Clone)]
pub struct AgentRecord {
    pub id: AgentId,
    pub wall: WallKind,
    pub capacity: usize,
    pub cruise_speed_mps: f64,
    /// Fastest climb and descent, m/s.
    pub vertical_speeds_mps: (f64, f64),
    pub can_carry: Vec<Colour>,
    pub home_m: DVec2,
    pub link: Link,
    pub last_heard_secs: f64,
    pub telemetry: Option<Telemetry>,
    pub carrying: Vec<PileBrickId>,
    pub mode: Mode,
    /// The transit leg of the live task, for corridors and separation.
    pub leg: Option<Leg>,
    pub is_uav: bool,
}

impl AgentRecord {
    pub fn position_m(&self) -> DVec3 {
        self.telemetry
            .as_ref()
            .map_or(self.home_m.extend(0.0), |t| t.position_m)
    }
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
    strips: Vec<(DVec2, DVec2, Option<TaskId>)>,
    paused: bool,
    /// Set by any operator intervention (the rules' "manual mode").
    manual_mode: bool,
    finished: bool,
    min_separation_m: f64,
    /// Where each yielding UAV waits, out of the way of the agents passing it.
    escapes: BTreeMap<AgentId, DVec3>,
    /// The air over UAV work points, reserved.
    columns: Vec<Column>,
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
            .map(|(a, b)| (a, b, None))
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

    fn on_discovery(&mut self, now: f64, agent: &AgentId, object: SiteObject, pose: Pose2) {
        if self.dashboard.known.contains_key(&object) {
            return;
        }
        self.dashboard.known.insert(object, pose);
        self.log(now, Some(agent), EventKind::Discovered { object, pose });
        let mut poses = self.layout.poses;
        match object {
            SiteObject::UavPile => poses.uav_pile = pose,
            SiteObject::UgvPile => poses.ugv_pile = pose,
            SiteObject::UavWall => poses.uav_wall = pose,
            SiteObject::UgvWall => poses.ugv_wall = pose,
        }
        self.layout = Layout::with_poses(&self.mission, poses);
        self.dashboard.update_poses(&self.layout);
    }

    fn site_known(&self, wall: WallKind) -> bool {
        SiteObject::needed_by(wall)
            .iter()
            .all(|o| self.dashboard.known.contains_key(o))
    }

    fn no_task(to: &AgentId, reason: &str) -> Envelope {
        Envelope {
            to: to.clone(),
            message: ToVehicle::NoTask {
                reason: reason.into(),
                retry_after_secs: RETRY_SECS,
            },
        }
    }

    /// The bricks wanted next and what is already on its way to them. A run's look-ahead passes
    /// a given-up slot, as precedence does, and ends at an unfillable one.
    pub fn demand(&self) -> Demand {
        let mut lookahead: BTreeMap<WallKind, usize> = BTreeMap::new();
        for a in self.agents.values() {
            let l = lookahead.entry(a.wall).or_insert(1);
            *l = (*l).max(a.capacity);
        }
        let mut demand = Demand::default();
        for run in &self.layout.runs {
            let n = lookahead.get(&run.wall).copied().unwrap_or(1);
            let mut open = self
                .dashboard
                .slots
                .iter()
                .filter(|s| s.wall == run.wall && s.run == run.number)
                .filter(|s| {
                    !matches!(
                        s.status,
                        SlotStatus::Completed { .. } | SlotStatus::Reserved { .. } | SlotStatus::GivenUp
                    )
                })
                .collect::<Vec<_>>();
            open.sort_by_key(|s| (s.layer, s.slot.index));
            for s in open
                .into_iter()
                .take_while(|s| s.status == SlotStatus::Open)
                .take(n)
            {
                demand.wanted.push(s.id);
                *demand.unmet.entry((s.wall, s.colour)).or_default() += 1;
            }
        }
        for a in self.agents.values().filter(|a| a.link == Link::Up) {
            for brick in &a.carrying {
                *demand
                    .unmet
                    .entry((a.wall, self.dashboard.brick(*brick).colour))
                    .or_default() -= 1;
            }
            if let Some(task) = self.tasks.live(&a.id)
                && let TaskKind::Pick { colour, .. } = task.kind
            {
                *demand.unmet.entry((a.wall, colour)).or_default() -= 1;
            }
            // A brick being placed already has its slot reserved, so it is out of `wanted` too.
            if let Some(task) = self.tasks.live(&a.id)
                && let TaskKind::Place { colour, .. } = task.kind
            {
                *demand.unmet.entry((a.wall, colour)).or_default() += 1;
            }
        }
        demand
    }

    fn others(&self, agent: &AgentId) -> Vec<(AgentId, DVec3)> {
        self.agents
            .values()
            .filter(|a| &a.id != agent && a.link == Link::Up)
            .map(|a| (a.id.clone(), a.position_m()))
            .collect()
    }

    fn legs_except(&self, agent: &AgentId) -> Vec<Leg> {
        self.agents
            .values()
            .filter(|a| &a.id != agent && a.is_uav)
            .filter_map(|a| a.leg)
            .collect()
    }

    /// Answers a free vehicle's query: the scheduler's decision, or why there is none.
    fn on_query(&mut self, now: f64, agent: &AgentId) -> Envelope {
        if self.paused {
            return Self::no_task(agent, "paused by the operator");
        }
        let Some(record) = self.agents.get(agent) else {
            return Self::no_task(agent, "not on the roster");
        };
        if matches!(record.mode, Mode::Held { .. }) {
            return Self::no_task(agent, "held after a collision");
        }
        let wall = record.wall;
        // A vehicle that asks while it has a live task has lost it (a reboot): take it back.
        if let Some(task) = self.tasks.live(agent).map(|t| t.id) {
            self.cancel_task(now, task, "the agent asked for new work");
        }
        if !self.site_known(wall) {
            return self.explore_or_wait(now, agent);
        }
        self.decide(now, agent)
    }

    fn explore_or_wait(&mut self, now: f64, agent: &AgentId) -> Envelope {
        let is_uav = self.agents.get(agent).is_some_and(|a| a.is_uav);
        if !is_uav {
            return Self::no_task(agent, "waiting for exploration to find the UGV pile and wall");
        }
        // A strip nobody sweeps now; every strip swept already means another round.
        let live: Vec<Option<TaskId>> = self.strips.iter().map(|s| s.2).collect();
        let free = live
            .iter()
            .position(|t| t.is_none_or(|t| self.tasks.get(t).is_some_and(|t| t.state.is_terminal())));
        let Some(strip) = free else {
            return Self::no_task(agent, "every strip is being explored");
        };
        let params = &self.mission.planner.exploration;
        let footprint = self
            .mission
            .model(agent)
            .and_then(|m| m.cameras().first().map(|c| c.ground_width_m(params.altitude_m)))
            .unwrap_or(params.altitude_m);
        let (min, max, _) = self.strips[strip];
        let waypoints_m = explore::lawnmower(
            min,
            max,
            explore::track_width_m(footprint, params.overlap),
            params.altitude_m,
        );
        let kind = TaskKind::Explore { waypoints_m };
        match self.start_task(now, agent, kind.clone()) {
            Some(task) => {
                self.strips[strip].2 = Some(task);
                self.log(now, Some(agent), EventKind::ExploreAssigned { task, strip });
                Self::assign(agent, task, kind)
            }
            None => Self::no_task(agent, "busy"),
        }
    }

    fn assign(agent: &AgentId, task: TaskId, kind: TaskKind) -> Envelope {
        Envelope {
            to: agent.clone(),
            message: ToVehicle::Assign { task, kind },
        }
    }

    fn start_task(&mut self, now: f64, agent: &AgentId, kind: TaskKind) -> Option<TaskId> {
        let id = self.tasks.queue(now, agent, kind).ok()?;
        self.tasks.advance(now, id, TaskState::Assigned, None).ok()?;
        Some(id)
    }

    fn decide(&mut self, now: f64, agent_id: &AgentId) -> Envelope {
        let demand = self.demand();
        let others = self.others(agent_id);
        let Some(record) = self.agents.get(agent_id) else {
            return Self::no_task(agent_id, "not on the roster");
        };
        let carrying: Vec<Colour> = record
            .carrying
            .iter()
            .map(|b| self.dashboard.brick(*b).colour)
            .collect();
        let view = AgentView {
            id: agent_id,
            wall: record.wall,
            position_m: record.position_m(),
            carrying: carrying.clone(),
            capacity: record.capacity,
            can_carry: &record.can_carry,
        };
        let others_targets: Vec<DVec3> = self
            .tasks
            .live_tasks()
            .filter(|t| &t.agent != agent_id)
            .filter_map(|t| match &t.kind {
                TaskKind::Pick { pose, .. } | TaskKind::Place { pose, .. } => Some(pose.p_m),
                _ => None,
            })
            .collect();
        let ctx = Context {
            dashboard: &self.dashboard,
            scores: &self.scores,
            params: &self.mission.planner,
            demand: &demand,
            others: &others,
            others_targets: &others_targets,
            target_clearance_m: self.mission.planner.separation.min_horizontal_m,
        };
        let pick = self
            .strategy
            .choose_pick(&ctx, &view, &scheduler::pick_candidates(&ctx, &view));
        let drop = if carrying.is_empty() {
            None
        } else {
            self.strategy
                .choose_drop(&ctx, &view, &scheduler::drop_candidates(&ctx, &view))
        };
        let surplus = !carrying.is_empty()
            && carrying.iter().all(|c| {
                !self
                    .dashboard
                    .slots
                    .iter()
                    .any(|s| s.wall == view.wall && s.colour == *c && s.status == SlotStatus::Open)
            });
        let position = view.position_m.truncate();
        let (wall, is_uav) = (record.wall, record.is_uav);
        // A UAV carries one brick. A UGV loads its trip's bricks (`ugv_trip_load`, up to its
        // deck) while it is nearer the pile than the wall, and lays them while it is nearer
        // the wall: one round trip per load. (By distance, not by the choices' travel costs: a
        // pick's counts the carry to the wall.) With nothing it may lay yet, it loads on.
        let load = (self.mission.planner.ugv_trip_load.max(1) as usize).min(view.capacity);
        let fill = |p: &PickChoice| {
            wall == WallKind::Ugv
                && carrying.len() < load
                && drop.as_ref().is_none_or(|d| {
                    let spot = self.dashboard.spot(p.spot).pose.p_m.truncate();
                    let slot = self.dashboard.slot(d.slot).pose.p_m.truncate();
                    position.distance(spot) <= position.distance(slot)
                })
        };
        if let Some(choice) = pick.filter(|p| drop.is_none() || fill(p)) {
            let spot = self.dashboard.spot(choice.spot);
            let (colour, brick) = (spot.colour, spot.remaining[0]);
            let pose = self
                .layout
                .pile_bricks
                .get(brick.0 as usize)
                .map_or(spot.pose, |b| b.pose);
            let pose = if spot.recovered { spot.pose } else { pose };
            let corridor_m = is_uav.then(|| {
                corridor::assign(
                    &self.mission.corridors,
                    &self.mission.bricks,
                    carrying.first().copied(),
                    position,
                    pose.xy(),
                    &self.legs_except(agent_id),
                )
            });
            let kind = TaskKind::Pick {
                spot: choice.spot,
                brick,
                colour,
                pose,
                corridor_m,
            };
            let Some(task) = self.start_task(now, agent_id, kind.clone()) else {
                return Self::no_task(agent_id, "busy");
            };
            self.reserve_pick(agent_id, choice.spot, brick);
            self.set_leg(agent_id, position, pose.xy(), corridor_m);
            self.log(
                now,
                Some(agent_id),
                EventKind::PickAssigned {
                    task,
                    colour,
                    choice,
                    corridor_m,
                },
            );
            return Self::assign(agent_id, task, kind);
        }
        if let Some(choice) = drop {
            let slot = self.dashboard.slot(choice.slot);
            let (colour, pose, run) = (slot.colour, slot.pose, slot.run);
            let reference = match slot.slot.predecessor {
                Some(prev) => PlaceReference::LastBrick { slot: prev },
                None => PlaceReference::Channel,
            };
            let corridor_m = is_uav.then(|| {
                corridor::assign(
                    &self.mission.corridors,
                    &self.mission.bricks,
                    Some(colour),
                    position,
                    pose.xy(),
                    &self.legs_except(agent_id),
                )
            });
            let kind = TaskKind::Place {
                slot: choice.slot,
                colour,
                pose,
                reference,
                corridor_m,
            };
            let Some(task) = self.start_task(now, agent_id, kind.clone()) else {
                return Self::no_task(agent_id, "busy");
            };
            self.dashboard.slot_mut(choice.slot).status = SlotStatus::Reserved {
                agent: agent_id.clone(),
                task,
            };
            self.dashboard.blocked.insert((wall, run), agent_id.clone());
            self.set_leg(agent_id, position, pose.xy(), corridor_m);
            self.log(
                now,
                Some(agent_id),
                EventKind::PlaceAssigned {
                    task,
                    colour,
                    choice,
                    corridor_m,
                },
            );
            return Self::assign(agent_id, task, kind);
        }
        // Nothing to do now: an empty-handed agent parks at home, out of the others' way.
        if surplus || carrying.is_empty() {
            let home = self.agents.get(agent_id).map_or(DVec2::ZERO, |a| a.home_m);
            let at_home = position.distance(home) < 0.5;
            if at_home && carrying.is_empty() {
                let why = if self.wall_done(wall) {
                    "the wall is finished"
                } else {
                    "no brick wanted now"
                };
                return Self::no_task(agent_id, why);
            }
            let corridor_m =
                is_uav.then(|| corridor::preferred(&self.mission.corridors, &self.mission.bricks, None));
            let kind = TaskKind::ReturnHome {
                position_m: home,
                corridor_m,
                discard: surplus,
            };
            let Some(task) = self.start_task(now, agent_id, kind.clone()) else {
                return Self::no_task(agent_id, "busy");
            };
            self.set_leg(agent_id, position, home, corridor_m);
            self.log(
                now,
                Some(agent_id),
                EventKind::ReturnAssigned {
                    task,
                    discard: surplus,
                },
            );
            return Self::assign(agent_id, task, kind);
        }
        Self::no_task(
            agent_id,
            if carrying.is_empty() {
                "no brick wanted now"
            } else {
                "no slot ready for the brick"
            },
        )
    }

    fn wall_done(&self, wall: WallKind) -> bool {
        self.dashboard.slots.iter().filter(|s| s.wall == wall).all(|s| {
            matches!(
                s.status,
                SlotStatus::Completed { .. } | SlotStatus::Unfillable | SlotStatus::GivenUp
            )
        })
    }

    fn reserve_pick(&mut self, agent: &AgentId, spot: crate::layout::SpotId, brick: PileBrickId) {
        let record = self.dashboard.spot_mut(spot);
        record.remaining.retain(|b| *b != brick);
        let (pile, recovered, colour, partition) = (
            record.spot.pile,
            record.recovered,
            record.colour,
            record.spot.partition,
        );
        self.dashboard.set_brick(
            brick,
            BrickState::Picking {
                agent: agent.clone(),
                spot,
            },
        );
        if pile == WallKind::Uav && !recovered {
            self.scores.select(colour.seed_row(), partition as usize);
        }
    }

    fn set_leg(&mut self, agent: &AgentId, from: DVec2, to: DVec2, corridor_m: Option<f64>) {
        if let Some(record) = self.agents.get_mut(agent) {
            record.leg = corridor_m.map(|altitude_m| Leg {
                from_m: from,
                to_m: to,
                altitude_m,
            });
        }
    }

    fn on_status(&mut self, now: f64, agent: &AgentId, task: TaskId, status: ReportedStatus) {
        // Vehicles repeat a task's last status until they are sure it arrived (the link loses
        // messages): a repeat of the state the task is already in changes nothing.
        let repeat = matches!(
            (self.tasks.get(task).map(|t| t.state), status),
            (Some(TaskState::Engaged), ReportedStatus::Engaged)
                | (
                    Some(TaskState::Completed),
                    ReportedStatus::Completed | ReportedStatus::Laid { .. }
                )
                | (Some(TaskState::Failed), ReportedStatus::Failed(_))
        );
        if repeat && self.tasks.get(task).is_some_and(|t| &t.agent == agent) {
            return;
        }
        // The vehicle's Engaged was lost on the link, but it worked on the task: it was engaged.
        let finished = matches!(
            status,
            ReportedStatus::Completed | ReportedStatus::Laid { .. } | ReportedStatus::Failed(_)
        );
        if finished
            && self
                .tasks
                .get(task)
                .is_some_and(|t| t.state == TaskState::Assigned && &t.agent == agent)
        {
            self.on_status(now, agent, task, ReportedStatus::Engaged);
        }
        match status {
            ReportedStatus::Engaged => match self.tasks.advance(now, task, TaskState::Engaged, Some(agent)) {
                Ok(_) => self.log(now, Some(agent), EventKind::Engaged { task }),
                Err(e) => self.log(now, Some(agent), EventKind::Rejected { why: e.to_string() }),
            },
            ReportedStatus::Completed => self.complete(now, agent, task, None),
            ReportedStatus::Laid { look } => self.complete(now, agent, task, Some(look)),
            ReportedStatus::Failed(reason) => self.fail(now, agent, task, reason),
        }
    }

    /// A brick taken from `spot` by `agent` for `task`: off the pile, onto the agent.
    pub(super) fn picked(
        &mut self,
        now: f64,
        agent: &AgentId,
        task: TaskId,
        spot: SpotId,
        brick: PileBrickId,
    ) {
        self.after_pick(spot);
        self.dashboard
            .set_brick(brick, BrickState::Carried { agent: agent.clone() });
        if let Some(record) = self.agents.get_mut(agent) {
            record.carrying.push(brick);
        }
        self.log(now, Some(agent), EventKind::Picked { task, brick });
    }

    /// A task done; for a place, with what the vehicle's look found, if it looked.
    fn complete(&mut self, now: f64, agent: &AgentId, task: TaskId, look: Option<PlaceLook>) {
        let kind = match self.tasks.advance(now, task, TaskState::Completed, Some(agent)) {
            Ok(t) => t.kind.clone(),
            Err(e) => {
                self.log(now, Some(agent), EventKind::Rejected { why: e.to_string() });
                return;
            }
        };
        if let Some(record) = self.agents.get_mut(agent) {
            record.leg = None;
        }
        match kind {
            TaskKind::Pick { spot, brick, .. } => {
                self.release_spot_selection(now, spot);
                self.picked(now, agent, task, spot, brick);
            }
            TaskKind::Place { slot, colour, .. } => {
                let brick = self.take_carried(agent, colour);
                self.laid(now, agent, task, slot, brick, look);
            }
            TaskKind::Explore { .. } => self.log(now, Some(agent), EventKind::Explored { task }),
            TaskKind::ReturnHome { discard, .. } => {
                if discard && let Some(record) = self.agents.get_mut(agent) {
                    let bricks = std::mem::take(&mut record.carrying);
                    let count = bricks.len();
                    for brick in bricks {
                        self.dashboard.set_brick(brick, BrickState::Removed);
                    }
                    self.log(now, Some(agent), EventKind::BricksRemoved { count });
                }
            }
        }
    }

    /// `agent` let `brick` go over `slot` for `task`, and its look (if it looked) found `look`:
    /// laid, laid out of place, or fallen: the slot open again, or given up after
    /// [`FALLS_BEFORE_GIVING_UP`] falls.
    pub(super) fn laid(
        &mut self,
        now: f64,
        agent: &AgentId,
        task: TaskId,
        slot: SlotId,
        brick: Option<PileBrickId>,
        look: Option<PlaceLook>,
    ) {
        let (wall, run, colour) = {
            let s = self.dashboard.slot(slot);
            (s.wall, s.run, s.colour)
        };
        self.unblock(wall, run, agent);
        let offset_m = match look {
            None => 0.0,
            Some(PlaceLook::OnWall { offset_m }) => offset_m,
            Some(PlaceLook::Fell { low_m }) => {
                // Not on the wall where it belongs: the slot is still empty, and another brick
                // goes there. Nothing is laid on a slot only believed full. After a few falls,
                // though, the wall goes on without it, rather than spend every brick of the
                // colour on it and hold up the rest of its layer.
                let record = self.dashboard.slot_mut(slot);
                record.falls += 1;
                let given_up = record.falls >= FALLS_BEFORE_GIVING_UP;
                record.status = SlotStatus::Open;
                let at_m = record.pose.p_m;
                if let Some(brick) = brick {
                    self.dashboard.set_brick(brick, BrickState::Dropped { at_m });
                }
                self.log(now, Some(agent), EventKind::PlaceFell { task, slot, low_m });
                if given_up {
                    self.give_up(now, slot);
                }
                return;
            }
        };
        let tolerance = self.mission.rules.scoring.position_tolerance_m;
        let missed_by_m = (offset_m > tolerance).then_some(offset_m);
        self.dashboard.slot_mut(slot).status = SlotStatus::Completed {
            at_secs: now,
            by: agent.clone(),
            missed_by_m,
        };
        if let Some(brick) = brick {
            self.dashboard.set_brick(brick, BrickState::Placed { slot });
        }
        match missed_by_m {
            None => {
                let points = self.mission.bricks.get(colour).points(wall);
                self.dashboard.points += points;
                self.log(now, Some(agent), EventKind::Placed { task, slot, points });
            }
            Some(offset_m) => {
                self.log(now, Some(agent), EventKind::PlaceMissed { task, slot, offset_m });
            }
        }
    }

    /// Removes and returns the first carried brick of a colour.
    fn take_carried(&mut self, agent: &AgentId, colour: Colour) -> Option<PileBrickId> {
        let record = self.agents.get_mut(agent)?;
        let i = record
            .carrying
            .iter()
            .position(|b| self.dashboard.bricks[b.0 as usize].colour == colour)?;
        Some(record.carrying.remove(i))
    }

    fn after_pick(&mut self, spot: crate::layout::SpotId) {
        let record = self.dashboard.spot_mut(spot);
        record.failures = 0;
        if record.remaining.is_empty() && record.status == SpotStatus::Available {
            record.status = SpotStatus::Empty;
        }
    }

    fn release_spot_selection(&mut self, now: f64, spot: crate::layout::SpotId) {
        let record = self.dashboard.spot(spot);
        if record.spot.pile == WallKind::Uav && !record.recovered {
            let (row, col) = (record.colour.seed_row(), record.spot.partition as usize);
            // A release always follows its select; an error would mean a bookkeeping bug, which
            // the event log shows rather than a panic.
            if let Err(e) = self.scores.release(row, col) {
                self.log(now, None, EventKind::Rejected { why: e.to_string() });
            }
        }
    }

    /// Gives a slot up, and with it every open slot above that it leaves without support: one
    /// whose supports are all given up or unfillable would only take a brick that falls.
    fn give_up(&mut self, now: f64, slot: SlotId) {
        let mut next = vec![slot];
        while let Some(slot) = next.pop() {
            self.dashboard.slot_mut(slot).status = SlotStatus::GivenUp;
            self.log(now, None, EventKind::SlotGivenUp { slot });
            for s in &self.dashboard.slots {
                let unsupported = s.status == SlotStatus::Open
                    && s.slot.supports.contains(&slot)
                    && s.slot.supports.iter().all(|k| {
                        matches!(
                            self.dashboard.slot(*k).status,
                            SlotStatus::GivenUp | SlotStatus::Unfillable
                        ) || next.contains(k)
                    });
                if unsupported && !next.contains(&s.id) {
                    next.push(s.id);
                }
            }
        }
    }

    fn unblock(&mut self, wall: WallKind, run: u32, agent: &AgentId) {
        if self.dashboard.blocked.get(&(wall, run)) == Some(agent) {
            self.dashboard.blocked.remove(&(wall, run));
        }
    }
}

#[cfg(test)]
mod tests;
