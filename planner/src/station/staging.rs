//! The drop zone (`strategy.kind = "drop-zone"`): a UAV with no pick for its own wall ferries a
//! UGV-pile brick to a staging spot near the UGV wall, in the order the UGV wall wants them, and
//! the UGV picks it there as from its pile. The rules and their reasons are in
//! `docs/design/collaboration.md`.

use glam::DVec2;

use super::GroundStation;
use super::agent::{AgentRecord, Link};
use super::events::EventKind;
use crate::colour::{Colour, WallKind};
use crate::dashboard::{BrickState, SlotStatus, SpotStatus, StagingStatus};
use crate::layout::{PileBrickId, SpotId};
use crate::messages::{Envelope, TaskId, TaskKind};
use crate::mission::{AgentId, StrategyKind};
use crate::scheduler::{KeepOut, PickChoice};
use crate::staging::StagingId;

impl GroundStation {
    /// The pile a brick was laid out in at the start (a recovered brick keeps its first pile).
    pub(super) fn home_pile(&self, brick: PileBrickId) -> WallKind {
        self.layout
            .pile_bricks
            .get(brick.0 as usize)
            .map_or(WallKind::Uav, |b| self.layout.spot(b.spot).pile)
    }

    /// The wall a brick `agent` holds, or is picking from a spot of `pile`, is for: the UGV's for
    /// a UGV-pile brick a UAV working on its own wall ferries to the drop zone, else the wall
    /// the agent works on.
    pub(super) fn duty_wall(agent: &AgentRecord, pile: WallKind) -> WallKind {
        if agent.is_uav && agent.wall == WallKind::Uav && pile == WallKind::Ugv {
            WallKind::Ugv
        } else {
            agent.wall
        }
    }

    /// The brick `agent` carries to the drop zone, if it carries one.
    pub(super) fn ferried_brick(&self, agent: &AgentId) -> Option<PileBrickId> {
        let record = self.agents.get(agent)?;
        record
            .carrying
            .iter()
            .copied()
            .find(|b| Self::duty_wall(record, self.home_pile(*b)) != record.wall)
    }

    fn drop_zone_on(&self) -> bool {
        self.mission.strategy.kind == StrategyKind::DropZone && !self.dashboard.staging.is_empty()
    }

    /// The colours the UGV wall wants staged, in laying order: its open slots by layer, then
    /// index, then run (the seed's placement cost grows with the layer and the index, so the UGV
    /// lays its runs side by side, and a short run's bricks are wanted as early as a long
    /// one's first), less one for every brick already on its way to one (on a UGV's deck or
    /// being picked by it, lying in a staging spot, or ferried there).
    pub(super) fn staging_wants(&self) -> Vec<Colour> {
        let mut wants: Vec<Colour> = self.ugv_wall_open().iter().map(|s| s.colour).collect();
        let mut on_the_way: Vec<Colour> = Vec::new();
        for a in self.agents.values().filter(|a| a.link == Link::Up) {
            let live = self.tasks.live(&a.id).map(|t| &t.kind);
            for brick in &a.carrying {
                if Self::duty_wall(a, self.home_pile(*brick)) == WallKind::Ugv {
                    on_the_way.push(self.dashboard.brick(*brick).colour);
                }
            }
            match live {
                // Its slot is reserved already, so out of `open`, but the brick is still carried.
                Some(TaskKind::Place { colour, .. }) if a.wall == WallKind::Ugv => {
                    if let Some(i) = on_the_way.iter().position(|c| c == colour) {
                        on_the_way.remove(i);
                    }
                }
                Some(TaskKind::Pick { spot, colour, .. })
                    if Self::duty_wall(a, self.dashboard.spot(*spot).spot.pile) == WallKind::Ugv
                        && self.dashboard.spot(*spot).staging.is_none() =>
                {
                    on_the_way.push(*colour);
                }
                _ => {}
            }
        }
        // Lying in a staging spot, or being picked there by the UGV (its pick above counts only
        // picks from the pile): the spot holds it until the pick is done.
        for record in &self.dashboard.staging {
            if let StagingStatus::Holding { spot } = record.status {
                on_the_way.push(self.dashboard.spot(spot).colour);
            }
        }
        for colour in on_the_way {
            if let Some(i) = wants.iter().position(|c| *c == colour) {
                wants.remove(i);
            }
        }
        wants
    }

    /// The UGV wall's open slots in the UGV's laying order ([`Self::staging_wants`]).
    fn ugv_wall_open(&self) -> Vec<&crate::dashboard::SlotRecord> {
        let mut open: Vec<_> = self
            .dashboard
            .slots
            .iter()
            .filter(|s| s.wall == WallKind::Ugv && s.status == SlotStatus::Open)
            .collect();
        open.sort_by_key(|s| (s.layer, s.slot.index, s.run));
        open
    }

    fn free_staging(&self) -> impl Iterator<Item = StagingId> + '_ {
        self.dashboard
            .staging
            .iter()
            .filter(|s| s.status == StagingStatus::Free)
            .map(|s| s.id)
    }

    /// A ferry for an empty-handed UAV whose own wall is laid:
    /// the UGV-pile spot of the first colour the UGV wall wants staged that the UAV can lift,
    /// the nearest of its colour, clear of the others' work; none without a staging spot free.
    pub(super) fn ferry_pick(&self, agent: &AgentId, keep_out: &[KeepOut]) -> Option<PickChoice> {
        if !self.drop_zone_on() || !self.site_known(WallKind::Ugv) {
            return None;
        }
        let record = self.agents.get(agent)?;
        if !record.is_uav || record.wall != WallKind::Uav || !record.carrying.is_empty() {
            return None;
        }
        // Not while its own wall has a slot open, even one it cannot lay yet: a ferry takes a
        // UAV away for a minute, its own bricks score more, and ferrying then, measured over
        // 32 seeds, delayed the UAV wall and disturbed the UGV pile for no gain.
        if !self.wall_done(WallKind::Uav) {
            return None;
        }
        let free = self.free_staging().count();
        let at = record.position_m().truncate();
        let clear = |p: DVec2| keep_out.iter().all(|k| k.centre_m.distance(p) >= k.radius_m);
        self.staging_wants()
            .into_iter()
            .take(free)
            .filter(|c| record.can_carry.contains(c))
            .find_map(|colour| {
                self.dashboard
                    .spots
                    .iter()
                    .filter(|s| s.spot.pile == WallKind::Ugv && s.staging.is_none() && s.colour == colour)
                    .filter(|s| s.status == SpotStatus::Available && !s.remaining.is_empty())
                    .filter(|s| clear(s.pose.xy()))
                    .min_by(|a, b| {
                        a.pose
                            .xy()
                            .distance(at)
                            .total_cmp(&b.pose.xy().distance(at))
                            .then(a.id.cmp(&b.id))
                    })
                    .map(|s| {
                        let travel_cost = self.mission.planner.k_tr * s.pose.xy().distance(at);
                        PickChoice {
                            spot: s.id,
                            spot_cost: 0.0,
                            travel_cost,
                            points: s.points,
                            utility: self.mission.planner.k_points * s.points - travel_cost,
                        }
                    })
            })
    }

    /// Assigns the stage of the ferried `brick` that `agent` carries: to the free staging spot
    /// nearest the UGV wall's next open slot, clear of the others' work; or why there is none.
    pub(super) fn assign_stage(&mut self, now: f64, agent: &AgentId, brick: PileBrickId) -> Envelope {
        let keep_out = self.keep_out(agent);
        let clear = |p: DVec2| keep_out.iter().all(|k| k.centre_m.distance(p) >= k.radius_m);
        let next_slot = self
            .ugv_wall_open()
            .first()
            .map_or(self.layout.poses.ugv_wall.p_m, |s| s.pose.xy());
        let Some(staging) = self
            .free_staging()
            .map(|id| *self.dashboard.staging_spot(id))
            .filter(|s| clear(s.spot.pose.p_m))
            .min_by(|a, b| {
                let d = |s: &crate::dashboard::StagingRecord| s.spot.pose.p_m.distance(next_slot);
                d(a).total_cmp(&d(b)).then(a.id.cmp(&b.id))
            })
        else {
            return Self::no_task(agent, "no staging spot free and clear of the others' work");
        };
        let colour = self.dashboard.brick(brick).colour;
        let pose = staging.spot.brick_pose(&self.mission, colour);
        let position = self
            .agents
            .get(agent)
            .map_or(DVec2::ZERO, |a| a.position_m().truncate());
        let corridor_m = Some(self.corridor_for(agent, Some(colour), position, pose.xy()));
        let kind = TaskKind::Stage {
            staging: staging.id,
            colour,
            pose,
            corridor_m,
        };
        let Some(task) = self.start_task(now, agent, kind.clone()) else {
            return Self::no_task(agent, "busy");
        };
        self.dashboard.staging_mut(staging.id).status = StagingStatus::Reserved { task };
        self.set_leg(agent, position, pose.xy(), corridor_m);
        self.log(
            now,
            Some(agent),
            EventKind::StageAssigned {
                task,
                colour,
                staging: staging.id,
            },
        );
        Self::assign(agent, task, kind)
    }

    /// `agent` laid the brick it ferried in `staging`: a pickup spot of the UGV pile there.
    pub(super) fn staged(
        &mut self,
        now: f64,
        agent: &AgentId,
        task: TaskId,
        staging: StagingId,
        colour: Colour,
    ) {
        let Some(brick) = self.take_carried(agent, colour) else {
            self.dashboard.staging_mut(staging).status = StagingStatus::Free;
            return;
        };
        let spot = *self.dashboard.staging_spot(staging);
        let pose = spot.spot.brick_pose(&self.mission, colour);
        let points = self.mission.bricks.get(colour).points(WallKind::Ugv);
        let id = self.dashboard.add_staged_spot(brick, staging, pose, points);
        self.log(
            now,
            Some(agent),
            EventKind::Staged {
                task,
                staging,
                spot: id,
            },
        );
    }

    /// A stage given up: the staging spot free again. A brick that slipped on the way is
    /// handled as any dropped brick ([`GroundStation::fail`]).
    pub(super) fn stage_failed(&mut self, staging: StagingId) {
        let record = self.dashboard.staging_mut(staging);
        if matches!(record.status, StagingStatus::Reserved { .. }) {
            record.status = StagingStatus::Free;
        }
    }

    /// A pick from a staging spot: done, the spot free for the next brick; found nothing
    /// there, the spot closed (what lies there is not known).
    pub(super) fn staging_picked(&mut self, spot: SpotId, found: bool) {
        let Some(staging) = self.dashboard.spot(spot).staging else {
            return;
        };
        let record = self.dashboard.staging_mut(staging);
        if record.status == (StagingStatus::Holding { spot }) {
            record.status = if found {
                StagingStatus::Free
            } else {
                StagingStatus::Closed
            };
        }
    }

    /// Counts a brick held or being picked for the wall it is for, in [`Self::mark_unfillable`].
    pub(super) fn supplies(&self, brick: usize, wall: WallKind) -> bool {
        let b = &self.dashboard.bricks[brick];
        match &b.state {
            BrickState::InPile { spot } => self.dashboard.spot(*spot).spot.pile == wall,
            BrickState::Picking { agent, spot } => self
                .agents
                .get(agent)
                .is_some_and(|a| Self::duty_wall(a, self.dashboard.spot(*spot).spot.pile) == wall),
            BrickState::Carried { agent } => self
                .agents
                .get(agent)
                .is_some_and(|a| Self::duty_wall(a, self.home_pile(PileBrickId(brick as u32))) == wall),
            _ => false,
        }
    }
}
