//! The link as the vehicle sees it: what each of the station's messages does, and what the
//! vehicle sends unasked (heartbeat, telemetry, its last status repeated) and when it stops on
//! its own because the station has gone silent (the lost-link failsafe).

use mason_planner::messages::{Command, ReportedStatus, TaskKind, ToStation, ToVehicle};

use super::{Ctx, Machine, Onboard, TaskInHand};
use crate::world::{SimError, World};

/// A query with no answer is sent again after this long.
pub const QUERY_RESEND_SECS: f64 = 3.0;
/// A task's final status is sent at least this many times, a telemetry period apart, before
/// the vehicle asks for new work: one lost report must not look like a vehicle that forgot its
/// task. So is its engagement: the station takes back a task it does not hear engaged in time,
/// and a task can take longer than that.
pub const STATUS_REPEATS: u32 = 3;

/// The last status sent (a task's engagement or its end), and how often it is still to be
/// repeated.
#[derive(Debug, Clone)]
pub(super) struct Unconfirmed {
    pub(super) msg: ToStation,
    /// Telemetry periods it is still to be sent in; none once its repeats are done.
    pub(super) repeats_left: u32,
    /// When it was first sent. A vehicle whose link goes silent with its last status sent after
    /// the last it heard of the station (into the silence, perhaps, and lost with every repeat)
    /// repeats it again through the silence, not counting, and [`STATUS_REPEATS`] times once
    /// heard: without it the station could only guess how the task ended (a place's look above
    /// all). Test: `a_report_made_while_the_station_is_silent_is_sent_until_it_is_heard`.
    pub(super) sent_at_secs: f64,
}

impl Unconfirmed {
    /// Still being repeated: the vehicle asks for no new work meanwhile.
    pub(super) fn repeating(&self) -> bool {
        self.repeats_left > 0
    }
}

impl Onboard {
    /// A message from the station.
    pub fn receive(
        &mut self,
        now: f64,
        world: &mut World,
        msg: ToVehicle,
        out: &mut Vec<ToStation>,
    ) -> Result<(), SimError> {
        if self.is_down() {
            return Ok(());
        }
        self.last_heard = now;
        match msg {
            ToVehicle::Heartbeat => {}
            ToVehicle::Assign { task, kind } => {
                if self.task.as_ref().is_some_and(|t| t.id == task) {
                    // A repeat of the assignment we are doing: confirm again.
                } else {
                    match &mut self.machine {
                        Machine::Uav(m) => m.start(world, &self.agent, &kind)?,
                        Machine::Ugv(m) => m.start(world, &self.agent, &kind)?,
                    }
                    if matches!(kind, TaskKind::Pick { .. }) {
                        self.picks += 1;
                    }
                    if matches!(kind, TaskKind::Place { .. }) {
                        self.places += 1;
                    }
                    self.task = Some(TaskInHand { id: task, kind });
                }
                let engaged = ToStation::TaskStatus {
                    agent: self.agent.clone(),
                    task,
                    status: ReportedStatus::Engaged,
                };
                out.push(engaged.clone());
                self.unconfirmed = Some(Unconfirmed {
                    msg: engaged,
                    repeats_left: STATUS_REPEATS - 1,
                    sent_at_secs: now,
                });
            }
            ToVehicle::NoTask { retry_after_secs, .. } => {
                if self.task.is_none() {
                    self.query_at = now + retry_after_secs;
                }
            }
            ToVehicle::Command(command) => match command {
                Command::Hold { .. } => {
                    self.frozen = true;
                    self.giving_way = false;
                }
                Command::Yield { hold_at_m, .. } => {
                    if let Machine::Uav(m) = &mut self.machine {
                        match hold_at_m {
                            Some(at) => m.hold_at(world, &self.agent, at)?,
                            // Stop where it is now, not where an earlier hold was.
                            None if !self.frozen => m.forget_hold(),
                            None => {}
                        }
                    }
                    self.frozen = true;
                    self.giving_way = true;
                }
                Command::Resume => {
                    if let Machine::Uav(m) = &mut self.machine {
                        m.resume(world, &self.agent)?;
                    }
                    self.frozen = false;
                    self.giving_way = false;
                }
                Command::Cancel { task } => {
                    if self.task.as_ref().is_some_and(|t| t.id == task) {
                        self.task = None;
                        self.unconfirmed = None;
                        self.idle(world)?;
                        self.query_at = now + 0.5;
                    }
                }
                Command::Reset { home_m } => {
                    self.reset(world, home_m)?;
                    self.query_at = now + 1.0;
                }
            },
        }
        Ok(())
    }

    /// Each telemetry period: a heartbeat, telemetry, and the status still being repeated. In a
    /// silence the status goes before the telemetry, as at a task's end: the station, hearing
    /// the vehicle again, reconciles what it carries from its telemetry, and a place's report
    /// must reach it first. (Heard, the order stays as it was: the link draws its losses
    /// message by message, and trials without a silence keep their course.)
    pub(super) fn send_when_due(&mut self, ctx: &mut Ctx<'_>) -> Result<(), SimError> {
        if ctx.now >= self.next_telemetry {
            self.next_telemetry = ctx.now + self.telemetry_period;
            ctx.out.push(ToStation::Heartbeat {
                agent: self.agent.clone(),
            });
            let telemetry = self.telemetry(ctx.world)?;
            let silent = self.link_hold;
            let status = self.unconfirmed.as_mut().filter(|u| u.repeating()).map(|u| {
                if !silent {
                    u.repeats_left -= 1;
                }
                u.msg.clone()
            });
            let (first, second) = if silent {
                (status, Some(telemetry))
            } else {
                (Some(telemetry), status)
            };
            ctx.out.extend(first.into_iter().chain(second));
        }
        Ok(())
    }

    /// The lost-link failsafe: hold from where it is when the silence runs out (a UAV on its
    /// way down to a drop, clear of the wall over it); go on where it held once the station is
    /// heard again (unless the station holds it too).
    pub(super) fn lost_link_failsafe(&mut self, ctx: &mut Ctx<'_>) -> Result<(), SimError> {
        let silent = ctx.now - self.last_heard > self.link_timeout;
        if silent != self.link_hold {
            self.link_hold = silent;
            if let Some(unconfirmed) = &mut self.unconfirmed
                && silent
                && unconfirmed.sent_at_secs > self.last_heard
            {
                unconfirmed.repeats_left = STATUS_REPEATS;
            }
            if let Machine::Uav(m) = &mut self.machine
                && !self.frozen
            {
                if silent {
                    m.hold_for_lost_link(ctx.world, &self.agent)?;
                } else {
                    m.resume(ctx.world, &self.agent)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::onboard::harness::{onboard_at_start, run_to};
    use glam::DVec2;
    use mason_planner::messages::TaskId;

    /// The default world, its oracle, and ugv1's onboard computer with the telemetry period
    /// and link time-out given, at ugv1's start (returned).
    fn ugv1_onboard(period: f64, link_timeout: f64) -> (World, crate::Oracle, Onboard, DVec2) {
        onboard_at_start("ugv1", period, link_timeout)
    }

    #[test]
    fn a_vehicle_repeats_its_engagement_as_it_repeats_a_tasks_end() {
        let period = 0.5;
        let (mut world, mut oracle, mut onboard, home) = ugv1_onboard(period, 3.0);
        // A drive of 8 m: longer than the repeats take.
        let mut out = Vec::new();
        let task = assign_drive(&mut world, &mut onboard, home, 8.0, &mut out);
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, 4.0 * period);
        assert_eq!(
            reports(&out, task, ReportedStatus::Engaged),
            STATUS_REPEATS,
            "{out:?}"
        );
        assert!(onboard.task.is_some(), "the drive is still under way");
        assert!(!out.iter().any(|m| matches!(m, ToStation::TaskQuery { .. })));
    }

    /// The task assigned to `onboard` at time zero: a drive `ahead_m` from `home`.
    fn assign_drive(
        world: &mut World,
        onboard: &mut Onboard,
        home: DVec2,
        ahead_m: f64,
        out: &mut Vec<ToStation>,
    ) -> TaskId {
        let task = TaskId(7);
        let kind = TaskKind::ReturnHome {
            position_m: home + DVec2::new(0.0, ahead_m),
            corridor_m: None,
            discard: false,
        };
        onboard
            .receive(0.0, world, ToVehicle::Assign { task, kind }, out)
            .unwrap_or_else(|e| panic!("{e}"));
        task
    }

    /// How many times `out` reports `task` as `status`.
    fn reports(out: &[ToStation], task: TaskId, status: ReportedStatus) -> u32 {
        out.iter()
            .filter(|m| matches!(m, ToStation::TaskStatus { task: t, status: s, .. } if *t == task && *s == status))
            .count() as u32
    }

    #[test]
    fn a_report_made_while_the_station_is_silent_is_sent_until_it_is_heard() {
        let (period, timeout) = (0.5, 10.0);
        let (mut world, mut oracle, mut onboard, home) = ugv1_onboard(period, timeout);
        // A short drive, over before the vehicle notices the silence that follows its start.
        let mut out = Vec::new();
        let task = assign_drive(&mut world, &mut onboard, home, 0.3, &mut out);
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout - 1.0);
        assert!(onboard.task.is_none(), "the drive is done");
        let reported = |out: &[ToStation]| reports(out, task, ReportedStatus::Completed);
        assert_eq!(reported(&out), STATUS_REPEATS, "{out:?}");
        // Silent past the time-out: the report, sent after the station was last heard, goes
        // again every period, ahead of the telemetry, and no query for new work with it.
        out.clear();
        let heard_at = 2.0 * timeout;
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, heard_at);
        assert!(onboard.holding_for_link());
        assert!(reported(&out) >= 15, "{out:?}");
        let report_then_telemetry = out
            .windows(2)
            .any(|w| matches!(w, [ToStation::TaskStatus { .. }, ToStation::Telemetry { .. }]));
        assert!(report_then_telemetry, "{out:?}");
        assert!(!out.iter().any(|m| matches!(m, ToStation::TaskQuery { .. })));
        // Heard again: its repeats (and the period's copy sent before it noticed), then a query.
        out.clear();
        onboard
            .receive(heard_at, &mut world, ToVehicle::Heartbeat, &mut Vec::new())
            .unwrap_or_else(|e| panic!("{e}"));
        run_to(
            &mut world,
            &mut onboard,
            &mut oracle,
            &mut out,
            heard_at + 4.0 * period,
        );
        assert!(
            (STATUS_REPEATS..=STATUS_REPEATS + 1).contains(&reported(&out)),
            "{out:?}"
        );
        assert!(out.iter().any(|m| matches!(m, ToStation::TaskQuery { .. })));
    }

    #[test]
    fn a_vehicle_that_hears_nothing_from_the_station_holds_and_goes_on_when_heard() {
        let timeout = 3.0;
        let (mut world, mut oracle, mut onboard, home) = ugv1_onboard(0.5, timeout);
        let agent = onboard.agent.clone();
        let at = |w: &World| w.vehicle_frame(&agent).unwrap_or_else(|e| panic!("{e}")).p_m;
        let mut out = Vec::new();
        assign_drive(&mut world, &mut onboard, home, 30.0, &mut out);
        // Under way while the station was heard lately; stopped once the silence runs out.
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout);
        let moved = at(&world).distance(home.extend(at(&world).z));
        assert!(moved > 0.2, "the drive got under way: {moved:.2} m");
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout + 4.0);
        let held = at(&world);
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, timeout + 6.0);
        assert!(
            at(&world).distance(held) < 0.02,
            "held: {held} then {}",
            at(&world)
        );
        assert!(onboard.task.is_some(), "it keeps its task while it holds");
        assert!(onboard.holding_for_link());
        // The station's heartbeat again: it goes on with the task.
        let now = world.time_secs();
        onboard
            .receive(now, &mut world, ToVehicle::Heartbeat, &mut Vec::new())
            .unwrap_or_else(|e| panic!("{e}"));
        run_to(&mut world, &mut onboard, &mut oracle, &mut out, now + 2.0);
        assert!(
            at(&world).distance(held) > 0.2,
            "went on: {held} to {}",
            at(&world)
        );
        assert!(!onboard.holding_for_link());
    }
}
