//! What the vehicles report of their tasks, and what follows on the dashboard: tasks engaged
//! and done, bricks picked and laid (or fallen, or laid out of place), slots given up or left
//! without bricks, and site objects discovered.

use super::GroundStation;
use super::events::EventKind;
use crate::colour::{Colour, WallKind};
use crate::dashboard::{BrickState, FALLS_BEFORE_GIVING_UP, SlotStatus, SpotStatus};
use crate::geometry::Pose2;
use crate::layout::{Layout, PileBrickId, SlotId, SpotId};
use crate::messages::{PlaceLook, ReportedStatus, SiteObject, TaskId, TaskKind};
use crate::mission::AgentId;
use crate::tasks::TaskState;

impl GroundStation {
    pub(super) fn on_discovery(&mut self, now: f64, agent: &AgentId, object: SiteObject, pose: Pose2) {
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

    pub(super) fn on_status(&mut self, now: f64, agent: &AgentId, task: TaskId, status: ReportedStatus) {
        if let ReportedStatus::Laid { look } = status
            && self
                .tasks
                .get(task)
                .is_some_and(|t| t.state == TaskState::Cancelled && &t.agent == agent)
        {
            self.laid_after_cancel(now, agent, task, look);
            return;
        }
        // Vehicles repeat a task's last status until they are sure it arrived (the link loses
        // messages): a repeat of the state the task is already in changes nothing.
        // So is an engagement repeated into a silence, heard after the station took the task
        // back.
        let repeat = matches!(
            (self.tasks.get(task).map(|t| t.state), status),
            (
                Some(TaskState::Engaged | TaskState::Cancelled),
                ReportedStatus::Engaged
            ) | (
                Some(TaskState::Completed),
                ReportedStatus::Completed | ReportedStatus::Laid { .. }
            ) | (Some(TaskState::Failed), ReportedStatus::Failed(_))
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
                self.staging_picked(spot, true);
            }
            TaskKind::Stage { staging, colour, .. } => self.staged(now, agent, task, staging, colour),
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

    /// The report of a place that `agent` finished while its link was down, after the station
    /// had taken the task back: the brick went where its look says, if its slot is still open
    /// and the station still counts the brick on the vehicle (a repeat of the report changes
    /// nothing). Without the report the station could only guess from where the vehicle was
    /// (`LATE_PLACE_M`), and booked laid a brick that came to rest propped askew on the wall.
    /// Test: `a_place_reported_after_its_task_was_taken_back_is_judged_by_its_look`.
    fn laid_after_cancel(&mut self, now: f64, agent: &AgentId, task: TaskId, look: PlaceLook) {
        let Some(TaskKind::Place { slot, colour, .. }) = self.tasks.get(task).map(|t| t.kind.clone()) else {
            return;
        };
        if self.dashboard.slot(slot).status != SlotStatus::Open {
            return;
        }
        if let Some(brick) = self.take_carried(agent, colour) {
            self.laid(now, agent, task, slot, Some(brick), Some(look));
        }
    }

    /// Removes and returns the first carried brick of a colour.
    pub(super) fn take_carried(&mut self, agent: &AgentId, colour: Colour) -> Option<PileBrickId> {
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

    pub(super) fn release_spot_selection(&mut self, now: f64, spot: crate::layout::SpotId) {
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
    pub(super) fn give_up(&mut self, now: f64, slot: SlotId) {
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

    pub(super) fn unblock(&mut self, wall: WallKind, run: u32, agent: &AgentId) {
        if self.dashboard.blocked.get(&(wall, run)) == Some(agent) {
            self.dashboard.blocked.remove(&(wall, run));
        }
    }

    pub(super) fn mark_unfillable(&mut self, now: f64) {
        for wall in WallKind::ALL {
            for colour in Colour::ALL {
                let supply = self
                    .dashboard
                    .bricks
                    .iter()
                    .enumerate()
                    .filter(|(i, b)| b.colour == colour && self.supplies(*i, wall))
                    .count();
                let mut open: Vec<usize> = (0..self.dashboard.slots.len())
                    .filter(|i| {
                        let s = &self.dashboard.slots[*i];
                        s.wall == wall
                            && s.colour == colour
                            && matches!(s.status, SlotStatus::Open | SlotStatus::Reserved { .. })
                    })
                    .collect();
                if open.len() <= supply {
                    continue;
                }
                // The last slots in laying order go without.
                open.sort_by_key(|i| {
                    let s = &self.dashboard.slots[*i];
                    (std::cmp::Reverse(s.layer), std::cmp::Reverse(s.slot.index))
                });
                let short = open.len() - supply;
                let unreserved: Vec<usize> = open
                    .into_iter()
                    .filter(|i| self.dashboard.slots[*i].status == SlotStatus::Open)
                    .take(short)
                    .collect();
                for i in unreserved {
                    self.dashboard.slots[i].status = SlotStatus::Unfillable;
                    let slot = self.dashboard.slots[i].id;
                    self.log(now, None, EventKind::SlotUnfillable { slot });
                }
            }
        }
        // What rests on an unfillable slot, or follows it in its layer, cannot be laid either.
        loop {
            let next = self.dashboard.slots.iter().position(|s| {
                s.status == SlotStatus::Open
                    && s.slot
                        .precedence()
                        .any(|p| self.dashboard.slot(p).status == SlotStatus::Unfillable)
            });
            let Some(i) = next else { break };
            self.dashboard.slots[i].status = SlotStatus::Unfillable;
            let slot = self.dashboard.slots[i].id;
            self.log(now, None, EventKind::SlotUnfillable { slot });
        }
    }
}
