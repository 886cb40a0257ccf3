//! Fault handling: the seed's connectivity loss, pick fail, place fail, collision and
//! pause/reset, plus the time-outs that detect them. Every path returns what the fault held
//! (task, slot, channel block, score-matrix selection) so the trial goes on.

use glam::DVec3;

use super::{GroundStation, Link, Mode};
use crate::colour::{Colour, WallKind};
use crate::dashboard::{ABORTS_BEFORE_GIVING_UP, BrickState, SlotStatus, SpotStatus};
use crate::layout::SlotId;
use crate::messages::{
    Command, Envelope, FailReason, HoldReason, OperatorCommand, TaskId, TaskKind, ToVehicle,
};
use crate::mission::AgentId;
use crate::station::EventKind;
use crate::tasks::TaskState;

impl GroundStation {
    /// Undoes what a live task reserved: the pile brick goes back to the front of its spot, the
    /// score matrix selection is released, the slot reopens and its run is unblocked.
    fn release(&mut self, now: f64, agent: &AgentId, kind: &TaskKind) {
        match kind {
            TaskKind::Pick { spot, brick, .. } => {
                self.release_spot_selection(now, *spot);
                if matches!(self.dashboard.brick(*brick).state, BrickState::Picking { .. }) {
                    self.dashboard
                        .set_brick(*brick, BrickState::InPile { spot: *spot });
                    let record = self.dashboard.spot_mut(*spot);
                    record.remaining.insert(0, *brick);
                    if record.status == SpotStatus::Empty {
                        record.status = SpotStatus::Available;
                    }
                }
            }
            TaskKind::Place { slot, .. } => {
                let (wall, run) = {
                    let s = self.dashboard.slot(*slot);
                    (s.wall, s.run)
                };
                if matches!(self.dashboard.slot(*slot).status, SlotStatus::Reserved { .. }) {
                    self.dashboard.slot_mut(*slot).status = SlotStatus::Open;
                }
                self.unblock(wall, run, agent);
            }
            TaskKind::Stage { staging, .. } => self.stage_failed(*staging),
            TaskKind::Explore { .. } | TaskKind::ReturnHome { .. } => {}
        }
        if let Some(record) = self.agents.get_mut(agent) {
            record.leg = None;
        }
    }

    /// Cancels a live task and returns what it held.
    pub(super) fn cancel_task(&mut self, now: f64, task: TaskId, why: &str) {
        let Ok(t) = self.tasks.advance(now, task, TaskState::Cancelled, None) else {
            return;
        };
        let (agent, kind) = (t.agent.clone(), t.kind.clone());
        self.release(now, &agent, &kind);
        self.log(
            now,
            Some(&agent),
            EventKind::TaskCancelled {
                task,
                why: why.into(),
            },
        );
    }

    /// A vehicle gave a task up.
    pub(super) fn fail(&mut self, now: f64, agent: &AgentId, task: TaskId, reason: FailReason) {
        let kind = match self.tasks.advance(now, task, TaskState::Failed, Some(agent)) {
            Ok(t) => t.kind.clone(),
            Err(e) => {
                self.log(now, Some(agent), EventKind::Rejected { why: e.to_string() });
                return;
            }
        };
        match &kind {
            TaskKind::Pick { spot, brick, .. } => {
                self.release(now, agent, &kind);
                if reason == FailReason::NotFound {
                    self.staging_picked(*spot, false);
                    // The brick is not where the dashboard thought: take it out of the spot.
                    self.dashboard.spot_mut(*spot).remaining.retain(|b| b != brick);
                    self.dashboard.set_brick(*brick, BrickState::Removed);
                }
                let limit = self.mission.planner.pick_retry_limit;
                let rest = self.mission.planner.spot_rest_secs;
                let record = self.dashboard.spot_mut(*spot);
                record.failures += 1;
                let failures = record.failures;
                if record.remaining.is_empty() {
                    record.status = SpotStatus::Empty;
                } else if failures >= limit {
                    record.status = SpotStatus::Rested {
                        until_secs: now + rest,
                    };
                    record.failures = 0;
                }
                let spot = *spot;
                self.log(
                    now,
                    Some(agent),
                    EventKind::PickFailed {
                        task,
                        spot,
                        reason,
                        failures,
                    },
                );
                if failures >= limit {
                    self.log(
                        now,
                        None,
                        EventKind::SpotRested {
                            spot,
                            until_secs: now + rest,
                        },
                    );
                }
            }
            TaskKind::Place { slot, colour, .. } => {
                self.release(now, agent, &kind);
                let slot = *slot;
                self.log(now, Some(agent), EventKind::PlaceFailed { task, slot, reason });
                if reason == FailReason::PlaceAborted {
                    let record = self.dashboard.slot_mut(slot);
                    record.aborts += 1;
                    if record.aborts >= ABORTS_BEFORE_GIVING_UP
                        && matches!(record.status, SlotStatus::Open | SlotStatus::Reserved { .. })
                    {
                        self.give_up(now, slot);
                    }
                }
                if let FailReason::BrickSlipped {
                    dropped_at_m,
                    intact,
                    in_slot,
                } = reason
                {
                    // Propped askew where the slot is: another brick would only fall off it,
                    // and none laid on it would lie in its slot, however the rest of its
                    // support stands.
                    let carried = self.agents.get(agent).is_some_and(|a| {
                        a.carrying
                            .iter()
                            .any(|b| self.dashboard.brick(*b).colour == *colour)
                    });
                    if carried
                        && in_slot
                        && matches!(
                            self.dashboard.slot(slot).status,
                            SlotStatus::Open | SlotStatus::Reserved { .. }
                        )
                    {
                        self.give_up_round_propped(now, slot);
                    }
                    let wall = self.dashboard.slot(slot).wall;
                    self.slipped(now, agent, *colour, wall, dropped_at_m, intact);
                }
            }
            TaskKind::Stage { staging, colour, .. } => {
                self.release(now, agent, &kind);
                if let FailReason::BrickSlipped {
                    dropped_at_m, intact, ..
                } = reason
                {
                    self.slipped(now, agent, *colour, WallKind::Ugv, dropped_at_m, intact);
                }
                let staging = *staging;
                self.log(
                    now,
                    Some(agent),
                    EventKind::StageFailed {
                        task,
                        staging,
                        reason,
                    },
                );
            }
            TaskKind::Explore { .. } | TaskKind::ReturnHome { .. } => self.release(now, agent, &kind),
        }
    }

    /// A brick of `colour` for `wall` that slipped from `agent` and came to rest at
    /// `dropped_at_m`: dropped, and a pickup spot made for it where it can be picked again
    /// (intact, inside the arena, and the mission recovers dropped bricks).
    fn slipped(
        &mut self,
        now: f64,
        agent: &AgentId,
        colour: Colour,
        wall: WallKind,
        dropped_at_m: DVec3,
        intact: bool,
    ) {
        let Some(brick) = self.take_carried(agent, colour) else {
            return;
        };
        self.dashboard
            .set_brick(brick, BrickState::Dropped { at_m: dropped_at_m });
        self.log(
            now,
            Some(agent),
            EventKind::BrickDropped {
                brick,
                at_m: dropped_at_m,
            },
        );
        let arena = self.mission.arena.size_m;
        let inside = dropped_at_m.x >= 0.0
            && dropped_at_m.y >= 0.0
            && dropped_at_m.x <= arena.x
            && dropped_at_m.y <= arena.y;
        if self.mission.planner.recover_dropped_bricks && intact && inside {
            let points = self.mission.bricks.get(colour).points(wall);
            let spot = self
                .dashboard
                .add_recovered_spot(brick, wall, dropped_at_m, points);
            self.log(now, None, EventKind::BrickRecovered { brick, spot });
        }
    }

    /// A brick propped askew in `slot`: the slot is given up, and so is what the brick may
    /// reach into. Propped, it rides on a neighbour or sticks out over one by up to the scoring
    /// tolerance, so the open neighbours in its layer cannot take a brick, and no brick laid on
    /// it or on a neighbour would lie in its slot, however the rest of its support stands.
    fn give_up_round_propped(&mut self, now: f64, slot: SlotId) {
        self.give_up(now, slot);
        let s = self.dashboard.slot(slot).slot.clone();
        let beside: Vec<SlotId> = self
            .dashboard
            .slots
            .iter()
            .filter(|r| r.slot.wall == s.wall && r.slot.run == s.run && r.slot.layer == s.layer)
            .filter(|r| r.slot.index.abs_diff(s.index) == 1)
            .map(|r| r.id)
            .collect();
        let reached: Vec<SlotId> = std::iter::once(slot).chain(beside.iter().copied()).collect();
        let doomed: Vec<SlotId> = self
            .dashboard
            .slots
            .iter()
            .filter(|r| r.status == SlotStatus::Open)
            .filter(|r| beside.contains(&r.id) || r.slot.supports.iter().any(|k| reached.contains(k)))
            .map(|r| r.id)
            .collect();
        for other in doomed {
            if self.dashboard.slot(other).status == SlotStatus::Open {
                self.give_up(now, other);
            }
        }
    }

    /// A collision report: both agents stop and are held; what they were doing is taken back.
    pub(super) fn on_collision(
        &mut self,
        now: f64,
        agent: &AgentId,
        other: Option<AgentId>,
        out: &mut Vec<Envelope>,
    ) {
        let hold = self.mission.planner.collision_hold_secs;
        let until_secs = (hold > 0.0).then_some(now + hold);
        let involved: Vec<AgentId> = std::iter::once(agent.clone()).chain(other.clone()).collect();
        for id in &involved {
            let Some(record) = self.agents.get_mut(id) else {
                continue;
            };
            if matches!(record.mode, Mode::Held { .. }) {
                continue;
            }
            record.mode = Mode::Held { until_secs };
            if let Some(task) = self.tasks.live(id).map(|t| t.id) {
                self.cancel_task(now, task, "collision");
                out.push(command(id, Command::Cancel { task }));
            }
            out.push(command(
                id,
                Command::Hold {
                    reason: HoldReason::Collision,
                },
            ));
        }
        self.log(now, Some(agent), EventKind::Collision { with: other });
    }

    /// Heartbeat loss: an agent silent for longer than the time-out is lost, and its task and
    /// reservations go back to the pool. It is reinstated when heard again.
    pub(super) fn check_links(&mut self, now: f64, out: &mut Vec<Envelope>) {
        let timeout = self.mission.planner.heartbeat_timeout_secs;
        let lost: Vec<(AgentId, f64)> = self
            .agents
            .values()
            .filter(|a| a.link == Link::Up && now - a.last_heard_secs > timeout)
            .map(|a| (a.id.clone(), now - a.last_heard_secs))
            .collect();
        for (agent, silent_secs) in lost {
            let took_back = self.tasks.live(&agent).map(|t| t.id);
            if let Some(record) = self.agents.get_mut(&agent) {
                record.link = Link::Lost {
                    since_secs: now,
                    took_back,
                    waiting_at_m: self.escapes.get(&agent).copied(),
                    leg: record.leg,
                };
                if matches!(record.mode, Mode::Yielding { .. }) {
                    record.mode = Mode::Active;
                }
            }
            self.log(now, Some(&agent), EventKind::AgentLost { silent_secs });
            if let Some(task) = self.tasks.live(&agent).map(|t| t.id) {
                self.cancel_task(now, task, "link lost");
                // Sent now and again when the agent is heard: the vehicle drops the stale task.
                out.push(command(&agent, Command::Cancel { task }));
            }
        }
    }

    /// An assignment never engaged is taken back.
    pub(super) fn check_engage_timeouts(&mut self, now: f64, out: &mut Vec<Envelope>) {
        let timeout = self.mission.planner.engage_timeout_secs;
        let stale: Vec<(TaskId, AgentId)> = self
            .tasks
            .live_tasks()
            .filter(|t| t.state == TaskState::Assigned)
            .filter(|t| t.history.last().is_some_and(|(at, _)| now - at > timeout))
            .map(|t| (t.id, t.agent.clone()))
            .collect();
        for (task, agent) in stale {
            self.cancel_task(now, task, "not engaged in time");
            out.push(command(&agent, Command::Cancel { task }));
        }
    }

    /// Collision holds with a time limit run out.
    pub(super) fn check_holds(&mut self, now: f64, out: &mut Vec<Envelope>) {
        let done: Vec<AgentId> = self
            .agents
            .values()
            .filter(|a| matches!(a.mode, Mode::Held { until_secs: Some(t) } if now >= t))
            .map(|a| a.id.clone())
            .collect();
        for agent in done {
            self.release_hold(now, &agent, out);
        }
    }

    fn release_hold(&mut self, now: f64, agent: &AgentId, out: &mut Vec<Envelope>) {
        if let Some(record) = self.agents.get_mut(agent)
            && matches!(record.mode, Mode::Held { .. })
        {
            record.mode = Mode::Active;
            out.push(command(agent, Command::Resume));
            self.log(now, Some(agent), EventKind::Released);
        }
    }

    /// The operator's pause, resume, reset and release. Each is a human intervention, so the
    /// trial counts as manual from then on.
    pub fn operator(&mut self, now: f64, cmd: OperatorCommand) -> Vec<Envelope> {
        let mut out = Vec::new();
        self.manual_mode = true;
        let ids: Vec<AgentId> = self.agents.keys().cloned().collect();
        match cmd {
            OperatorCommand::Pause => {
                self.paused = true;
                for id in &ids {
                    out.push(command(
                        id,
                        Command::Hold {
                            reason: HoldReason::OperatorPause,
                        },
                    ));
                }
                self.log(now, None, EventKind::Paused);
            }
            OperatorCommand::Resume => {
                self.paused = false;
                for id in &ids {
                    if !matches!(self.agents.get(id).map(|a| &a.mode), Some(Mode::Held { .. })) {
                        out.push(command(id, Command::Resume));
                    }
                }
                self.log(now, None, EventKind::Resumed);
            }
            OperatorCommand::Reset => {
                // The rules' reset: vehicles go back to the start, placed bricks and points stay,
                // bricks in hand are taken out of play.
                self.paused = false;
                for id in &ids {
                    if let Some(task) = self.tasks.live(id).map(|t| t.id) {
                        self.cancel_task(now, task, "reset");
                    }
                    let Some(record) = self.agents.get_mut(id) else {
                        continue;
                    };
                    record.mode = Mode::Active;
                    record.leg = None;
                    let bricks = std::mem::take(&mut record.carrying);
                    let home_m = record.home_m;
                    let count = bricks.len();
                    for brick in bricks {
                        self.dashboard.set_brick(brick, BrickState::Removed);
                    }
                    if count > 0 {
                        self.log(now, Some(id), EventKind::BricksRemoved { count });
                    }
                    out.push(command(id, Command::Reset { home_m }));
                }
                self.log(now, None, EventKind::Reset);
            }
            OperatorCommand::Release { agent } => self.release_hold(now, &agent, &mut out),
        }
        out
    }
}

fn command(to: &AgentId, command: Command) -> Envelope {
    Envelope {
        to: to.clone(),
        message: ToVehicle::Command(command),
    }
}
