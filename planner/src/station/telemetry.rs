//! Telemetry reconciliation: what a vehicle reports it holds against what the station believes
//! it carries (bricks dropped, picks and places that finished while its link was down), commands
//! it missed on the link sent again, and the closest two UAVs have come.

use glam::DVec3;

use super::GroundStation;
use super::agent::Mode;
use super::events::EventKind;
use crate::colour::Colour;
use crate::dashboard::{BrickState, SlotStatus};
use crate::messages::{Command, Envelope, HoldReason, TaskKind, Telemetry, ToVehicle};
use crate::mission::AgentId;
use crate::tasks::TaskState;

/// A vehicle back from a lost link without the brick of the place it was doing, this near the
/// slot in plan, laid it there.
pub const LATE_PLACE_M: f64 = 3.0;
/// So did one last heard this near the slot in plan (over it, within three sigmas of the GPS
/// error): a UAV that crashed at its drop let its brick go into the slot, and booked dropped
/// where it came back after its reboot, that slot was given again and another brick laid on
/// top of the first (the fault schedule's trial,
/// `a_comm_loss_a_failed_pick_and_place_and_a_crash_are_handled_and_the_trial_goes_on`).
pub const LATE_OVER_SLOT_M: f64 = 0.3;

impl GroundStation {
    pub(super) fn on_telemetry(&mut self, now: f64, agent: &AgentId, telemetry: Telemetry) {
        let Some(record) = self.agents.get_mut(agent) else {
            return;
        };
        // The vehicle knows best what it holds: bricks it no longer has were dropped.
        let believed: Vec<Colour> = record
            .carrying
            .iter()
            .map(|b| self.dashboard.brick(*b).colour)
            .collect();
        let mut lost = Vec::new();
        let mut remaining = telemetry.carrying.clone();
        // A brick being placed may leave the gripper before the place is reported done; so may
        // those of a vehicle sent home to discard them (the task's end removes them).
        let live = self.tasks.live(agent).map(|t| &t.kind);
        let mut placing = match live {
            Some(TaskKind::Place { colour, .. } | TaskKind::Stage { colour, .. }) => Some(*colour),
            _ => None,
        };
        let discarding = matches!(live, Some(TaskKind::ReturnHome { discard: true, .. }));
        for (brick, colour) in record.carrying.iter().zip(&believed) {
            if let Some(i) = remaining.iter().position(|c| c == colour) {
                remaining.remove(i);
            } else if placing == Some(*colour) {
                placing = None;
            } else if !discarding {
                lost.push(*brick);
            }
        }
        record.carrying.retain(|b| !lost.contains(b));
        let at = telemetry.position_m;
        let last_heard_m = record.telemetry.as_ref().map(|t| t.position_m);
        record.telemetry = Some(telemetry);
        // A brick the vehicle holds but the station does not know of: a pick that finished
        // while the link was down, after the station had taken the task back.
        for colour in remaining {
            let recent = self
                .tasks
                .all()
                .filter(|t| &t.agent == agent && t.state == TaskState::Cancelled)
                .filter_map(|t| match t.kind {
                    TaskKind::Pick {
                        spot,
                        brick,
                        colour: c,
                        ..
                    } if c == colour => Some((t.id, spot, brick)),
                    _ => None,
                })
                .filter(|(_, _, brick)| {
                    matches!(self.dashboard.brick(*brick).state, BrickState::InPile { .. })
                })
                .last();
            match recent {
                Some((task, spot, brick)) => {
                    self.dashboard.spot_mut(spot).remaining.retain(|b| *b != brick);
                    self.picked(now, agent, task, spot, brick);
                }
                None => self.log(
                    now,
                    Some(agent),
                    EventKind::Rejected {
                        why: format!("reports carrying a {colour} brick the station does not know of"),
                    },
                ),
            }
        }
        for brick in lost {
            // A place that finished while the link was down, after the station had taken the
            // task back: laid, if the vehicle is by the slot and nobody else has it. Its look,
            // if any, was lost with the report.
            let colour = self.dashboard.brick(brick).colour;
            let late = self
                .tasks
                .all()
                .filter(|t| &t.agent == agent && t.state == TaskState::Cancelled)
                .filter_map(|t| match t.kind {
                    TaskKind::Place { slot, colour: c, .. } if c == colour => Some((t.id, slot)),
                    _ => None,
                })
                .last()
                .filter(|(_, slot)| {
                    let s = self.dashboard.slot(*slot);
                    let off = |p: DVec3| s.pose.p_m.truncate().distance(p.truncate());
                    let over_then = last_heard_m.is_some_and(|p| off(p) <= LATE_OVER_SLOT_M);
                    s.status == SlotStatus::Open && (off(at) <= LATE_PLACE_M || over_then)
                });
            match late {
                Some((task, slot)) => self.laid(now, agent, task, slot, Some(brick), None),
                None => {
                    self.dashboard.set_brick(brick, BrickState::Dropped { at_m: at });
                    self.log(now, Some(agent), EventKind::BrickDropped { brick, at_m: at });
                }
            }
        }
        self.track_separation();
    }

    /// A vehicle that holds still when the station wants it moving, or moves when it should
    /// hold, missed a command on the link: send it again.
    pub(super) fn repeat_lost_command(&self, agent: &AgentId, stopped: bool, out: &mut Vec<Envelope>) {
        let Some(record) = self.agents.get(agent) else {
            return;
        };
        let command = match (&record.mode, stopped) {
            (Mode::Active, true) if !self.paused => Command::Resume,
            (Mode::Active, false) if self.paused => Command::Hold {
                reason: HoldReason::OperatorPause,
            },
            (Mode::Yielding { to }, false) => Command::Yield {
                to: to.clone(),
                hold_at_m: self.escapes.get(agent).copied(),
            },
            // Stopped, but not where it was told to wait: that Yield may have been lost.
            (Mode::Yielding { to }, true)
                if self.escapes.get(agent).is_some_and(|p| {
                    record
                        .telemetry
                        .as_ref()
                        .is_some_and(|t| t.position_m.distance(*p) > 1.0)
                }) =>
            {
                Command::Yield {
                    to: to.clone(),
                    hold_at_m: self.escapes.get(agent).copied(),
                }
            }
            (Mode::Held { .. }, false) => Command::Hold {
                reason: HoldReason::Collision,
            },
            _ => return,
        };
        out.push(Envelope {
            to: agent.clone(),
            message: ToVehicle::Command(command),
        });
    }

    pub(super) fn track_separation(&mut self) {
        let uavs: Vec<DVec3> = self
            .agents
            .values()
            .filter(|a| a.is_uav)
            .filter_map(|a| a.telemetry.as_ref().map(|t| t.position_m))
            .collect();
        for (i, a) in uavs.iter().enumerate() {
            for b in &uavs[i + 1..] {
                self.min_separation_m = self.min_separation_m.min(a.distance(*b));
            }
        }
    }
}
