//! Assignment: answering a free vehicle's query with the scheduler's decision (a pick, a place,
//! an exploration strip, or the way home), or why there is none, and reserving what the task
//! needs (the pile brick, the slot and its run, the transit leg).

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use super::GroundStation;
use super::agent::{Link, Mode};
use super::events::EventKind;
use crate::colour::{Colour, WallKind};
use crate::corridor::{self, Leg};
use crate::dashboard::{BrickState, SlotStatus};
use crate::explore;
use crate::layout::PileBrickId;
use crate::messages::{Envelope, PlaceReference, SiteObject, TaskId, TaskKind, ToVehicle};
use crate::mission::AgentId;
use crate::scheduler::{self, AgentView, Context, Demand, DropChoice, PickChoice};
use crate::tasks::TaskState;

/// Seconds a vehicle waits before asking again when there is nothing to do.
const RETRY_SECS: f64 = 1.0;

/// What the strategy offers a free agent now ([`GroundStation::options`]), and what the agent
/// is and carries.
struct Options {
    /// The pick to go for now: the strategy's, where it has no drop or a UGV loads on first.
    pick: Option<PickChoice>,
    drop: Option<DropChoice>,
    /// It carries bricks, none of which an open slot of its wall wants.
    surplus: bool,
    /// The colours it carries.
    carrying: Vec<Colour>,
    position: DVec2,
    wall: WallKind,
    is_uav: bool,
}

impl GroundStation {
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
        // A UGV-pile brick a UAV ferries to the drop zone is on its way to the UGV wall.
        for a in self.agents.values().filter(|a| a.link == Link::Up) {
            for brick in &a.carrying {
                let wall = Self::duty_wall(a, self.home_pile(*brick));
                *demand
                    .unmet
                    .entry((wall, self.dashboard.brick(*brick).colour))
                    .or_default() -= 1;
            }
            if let Some(task) = self.tasks.live(&a.id)
                && let TaskKind::Pick { colour, spot, .. } = task.kind
            {
                let wall = Self::duty_wall(a, self.dashboard.spot(spot).spot.pile);
                *demand.unmet.entry((wall, colour)).or_default() -= 1;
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

    /// Answers a free vehicle's query: the scheduler's decision, or why there is none.
    pub(super) fn on_query(&mut self, now: f64, agent: &AgentId) -> Envelope {
        if self.paused {
            return Self::no_task(agent, "paused by the operator");
        }
        let Some(record) = self.agents.get(agent) else {
            return Self::no_task(agent, "not on the roster");
        };
        if matches!(record.mode, Mode::Held { .. }) {
            return Self::no_task(agent, "held after a collision");
        }
        // A vehicle that asks while it has a live task has lost it (a reboot): take it back.
        if let Some(task) = self.tasks.live(agent).map(|t| t.id) {
            self.cancel_task(now, task, "the agent asked for new work");
        }
        self.choose_wall(agent);
        let Some(wall) = self.agents.get(agent).map(|r| r.wall) else {
            return Self::no_task(agent, "not on the roster");
        };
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
        let live: Vec<Option<TaskId>> = self.strips.iter().map(|s| s.task).collect();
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
        let (min, max) = (self.strips[strip].min_m, self.strips[strip].max_m);
        let waypoints_m = explore::lawnmower(
            min,
            max,
            explore::track_width_m(footprint, params.overlap),
            params.altitude_m,
        );
        let kind = TaskKind::Explore { waypoints_m };
        match self.start_task(now, agent, kind.clone()) {
            Some(task) => {
                self.strips[strip].task = Some(task);
                self.log(now, Some(agent), EventKind::ExploreAssigned { task, strip });
                Self::assign(agent, task, kind)
            }
            None => Self::no_task(agent, "busy"),
        }
    }

    /// The scheduler's decision for a free agent, assigned: a pick, a place, or the way home;
    /// else why there is none.
    fn decide(&mut self, now: f64, agent_id: &AgentId) -> Envelope {
        if let Some(brick) = self.ferried_brick(agent_id) {
            return self.assign_stage(now, agent_id, brick);
        }
        let Some(options) = self.options(agent_id) else {
            return Self::no_task(agent_id, "not on the roster");
        };
        if let Some(choice) = options.pick {
            return self.assign_pick(now, agent_id, &options, choice);
        }
        if let Some(choice) = options.drop {
            return self.assign_place(now, agent_id, &options, choice);
        }
        // No pick of its own now: a UAV ferries a brick to the drop zone, if it has one.
        if options.carrying.is_empty()
            && let Some(choice) = self.ferry_pick(agent_id, &self.keep_out(agent_id))
        {
            return self.assign_pick(now, agent_id, &options, choice);
        }
        // Nothing to do now: an empty-handed agent parks at home, out of the others' way.
        if options.surplus || options.carrying.is_empty() {
            return self.send_home(now, agent_id, &options);
        }
        Self::no_task(
            agent_id,
            if options.carrying.is_empty() {
                "no brick wanted now"
            } else {
                "no slot ready for the brick"
            },
        )
    }

    /// What the strategy offers `agent_id` now: its pick and its drop, with what the agent is
    /// and carries. `None` for an agent not on the roster.
    fn options(&self, agent_id: &AgentId) -> Option<Options> {
        let wanted = self.demand();
        let closed = self.closed_runs(agent_id, &wanted);
        let demand = self.demand_open_to(&wanted, &closed.for_picks);
        let others = self.others(agent_id);
        let record = self.agents.get(agent_id)?;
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
        let keep_out = self.keep_out(agent_id);
        let ctx = Context {
            dashboard: &self.dashboard,
            scores: &self.scores,
            params: &self.mission.planner,
            demand: &demand,
            others: &others,
            keep_out: &keep_out,
            closed_runs: &closed.for_drops,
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
        let pick = pick.filter(|p| drop.is_none() || fill(p));
        Some(Options {
            pick,
            drop,
            surplus,
            carrying,
            position,
            wall,
            is_uav,
        })
    }

    /// Assigns the pick `choice`: the spot's front brick, by a corridor for a UAV.
    fn assign_pick(
        &mut self,
        now: f64,
        agent_id: &AgentId,
        options: &Options,
        choice: PickChoice,
    ) -> Envelope {
        let Options {
            carrying,
            position,
            is_uav,
            ..
        } = options;
        let (position, is_uav) = (*position, *is_uav);
        let spot = self.dashboard.spot(choice.spot);
        let (colour, brick) = (spot.colour, spot.remaining[0]);
        let pose = self
            .layout
            .pile_bricks
            .get(brick.0 as usize)
            .map_or(spot.pose, |b| b.pose);
        let pose = if spot.recovered { spot.pose } else { pose };
        let corridor_m =
            is_uav.then(|| self.corridor_for(agent_id, carrying.first().copied(), position, pose.xy()));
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
        Self::assign(agent_id, task, kind)
    }

    /// Assigns the place `choice`: the slot reserved and its run blocked, by a corridor for a
    /// UAV.
    fn assign_place(
        &mut self,
        now: f64,
        agent_id: &AgentId,
        options: &Options,
        choice: DropChoice,
    ) -> Envelope {
        let (position, is_uav, wall) = (options.position, options.is_uav, options.wall);
        let slot = self.dashboard.slot(choice.slot);
        let (colour, pose, run) = (slot.colour, slot.pose, slot.run);
        let reference = match slot.slot.predecessor {
            Some(prev) => PlaceReference::LastBrick { slot: prev },
            None => PlaceReference::Channel,
        };
        let corridor_m = is_uav.then(|| self.corridor_for(agent_id, Some(colour), position, pose.xy()));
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
        Self::assign(agent_id, task, kind)
    }

    /// Sends an agent with nothing to do home, discarding what it carries if its wall wants none
    /// of it (`surplus`); one already home empty-handed is told why there is nothing.
    fn send_home(&mut self, now: f64, agent_id: &AgentId, options: &Options) -> Envelope {
        let Options {
            surplus,
            carrying,
            position,
            wall,
            is_uav,
            ..
        } = options;
        let (surplus, position, wall, is_uav) = (*surplus, *position, *wall, *is_uav);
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
        Self::assign(agent_id, task, kind)
    }

    pub(super) fn site_known(&self, wall: WallKind) -> bool {
        SiteObject::needed_by(wall)
            .iter()
            .all(|o| self.dashboard.known.contains_key(o))
    }

    pub(super) fn no_task(to: &AgentId, reason: &str) -> Envelope {
        Envelope {
            to: to.clone(),
            message: ToVehicle::NoTask {
                reason: reason.into(),
                retry_after_secs: RETRY_SECS,
            },
        }
    }

    fn others(&self, agent: &AgentId) -> Vec<(AgentId, DVec3)> {
        self.agents
            .values()
            .filter(|a| &a.id != agent && a.link == Link::Up)
            .map(|a| (a.id.clone(), a.position_m()))
            .collect()
    }

    /// The corridor `agent` flies from `from_m` to `to_m` carrying `carrying`, clear of the
    /// other UAVs' legs ([`corridor::assign`]).
    pub(super) fn corridor_for(
        &self,
        agent: &AgentId,
        carrying: Option<Colour>,
        from_m: DVec2,
        to_m: DVec2,
    ) -> f64 {
        corridor::assign(
            &self.mission.corridors,
            &self.mission.bricks,
            carrying,
            from_m,
            to_m,
            &self.legs_except(agent),
        )
    }

    pub(super) fn legs_except(&self, agent: &AgentId) -> Vec<Leg> {
        self.agents
            .values()
            .filter(|a| &a.id != agent && a.is_uav)
            .filter_map(|a| a.leg)
            .collect()
    }

    pub(super) fn assign(agent: &AgentId, task: TaskId, kind: TaskKind) -> Envelope {
        Envelope {
            to: agent.clone(),
            message: ToVehicle::Assign { task, kind },
        }
    }

    pub(super) fn start_task(&mut self, now: f64, agent: &AgentId, kind: TaskKind) -> Option<TaskId> {
        let id = self.tasks.queue(now, agent, kind).ok()?;
        self.tasks.advance(now, id, TaskState::Assigned, None).ok()?;
        Some(id)
    }

    pub(super) fn wall_done(&self, wall: WallKind) -> bool {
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

    pub(super) fn set_leg(&mut self, agent: &AgentId, from: DVec2, to: DVec2, corridor_m: Option<f64>) {
        if let Some(record) = self.agents.get_mut(agent) {
            record.leg = corridor_m.map(|altitude_m| Leg {
                from_m: from,
                to_m: to,
                altitude_m,
            });
        }
    }
}
