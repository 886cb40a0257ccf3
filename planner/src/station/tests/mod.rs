//! The station's tests, by topic, and the helpers they share: a station on the default mission
//! with the layout known, vehicles' reports, and tasks done or engaged.

use glam::DVec3;

use super::*;
use crate::colour::WallKind;
use crate::dashboard::{BrickState, FALLS_BEFORE_GIVING_UP, SlotStatus};
use crate::layout::{PileBrickId, SlotId};
use crate::messages::{Command, FailReason, OperatorCommand, PlaceLook, ReportedStatus, TaskKind, Telemetry};
use crate::tasks::TaskState;

mod assignment;
mod books;
mod collaboration;
mod columns;
mod links;
mod progress;
mod separation;
mod staging;

/// A station for `m`, its layout known, whose UAV wall is laid.
fn uav_wall_laid_in(mut m: Mission) -> GroundStation {
    m.planner.exploration.layout_known = true;
    let mut s = GroundStation::new(&m).unwrap();
    for slot in s.dashboard.slots.iter_mut().filter(|s| s.wall == WallKind::Uav) {
        slot.status = SlotStatus::Completed {
            at_secs: 1.0,
            by: AgentId::new("uav1"),
            missed_by_m: None,
        };
    }
    s
}

fn station() -> GroundStation {
    let mut m = Mission::default();
    m.planner.exploration.layout_known = true;
    GroundStation::new(&m).unwrap()
}

/// Query, engage and complete whatever `agent` is given, a place with what its look found if
/// `look` says; returns the task's kind.
fn do_next_task(s: &mut GroundStation, now: f64, agent: &AgentId, look: Option<PlaceLook>) -> TaskKind {
    let (task, kind) = engage_next(s, now, agent);
    let status = match (look, &kind) {
        (Some(look), TaskKind::Place { .. }) => ReportedStatus::Laid { look },
        _ => ReportedStatus::Completed,
    };
    s.handle(
        now + 2.0,
        ToStation::TaskStatus {
            agent: agent.clone(),
            task,
            status,
        },
    );
    kind
}

/// `agent` asks for work at `now` and engages what it is given.
fn engage_next(s: &mut GroundStation, now: f64, agent: &AgentId) -> (TaskId, TaskKind) {
    let out = s.handle(now, ToStation::TaskQuery { agent: agent.clone() });
    let Some(ToVehicle::Assign { task, kind }) = out.first().map(|e| e.message.clone()) else {
        panic!("{out:?}")
    };
    s.handle(
        now,
        ToStation::TaskStatus {
            agent: agent.clone(),
            task,
            status: ReportedStatus::Engaged,
        },
    );
    (task, kind)
}

/// What a UAV carrying nothing reports of itself: at `p`, moving at `v`.
fn moving(agent: &AgentId, p: DVec3, v: DVec3) -> ToStation {
    reporting(agent, p, v, Vec::new())
}

/// What a vehicle reports of itself: at `p`, moving at `v`, carrying bricks of `carrying`.
fn reporting(agent: &AgentId, p: DVec3, v: DVec3, carrying: Vec<Colour>) -> ToStation {
    ToStation::Telemetry {
        agent: agent.clone(),
        telemetry: Telemetry {
            position_m: p,
            velocity_mps: v,
            yaw_rad: 0.0,
            carrying,
            stopped: false,
        },
    }
}

fn on_wall(offset_m: f64) -> Option<PlaceLook> {
    Some(PlaceLook::OnWall { offset_m })
}

/// `agent` holds a blue brick, the heaviest there is, as far as the station knows.
fn give_a_blue_brick(s: &mut GroundStation, agent: &AgentId) {
    let blue = s
        .dashboard
        .bricks
        .iter()
        .position(|b| b.colour == Colour::Blue)
        .map(|i| PileBrickId(i as u32))
        .unwrap();
    s.agents.get_mut(agent).unwrap().carrying.push(blue);
}

/// `agent` picks (at 1 s), then is given a place at `now` and engages it: its slot and pose.
fn pick_and_engage_a_place(
    s: &mut GroundStation,
    now: f64,
    agent: &AgentId,
) -> (SlotId, crate::geometry::Pose3) {
    assert!(matches!(do_next_task(s, 1.0, agent, None), TaskKind::Pick { .. }));
    let (_, kind) = engage_next(s, now, agent);
    let TaskKind::Place { slot, pose, .. } = kind else {
        panic!("a place follows a pick: {kind:?}")
    };
    (slot, pose)
}

fn count(s: &GroundStation, f: impl Fn(&EventKind) -> bool) -> usize {
    s.events().iter().filter(|e| f(&e.kind)).count()
}

/// A transit leg in the 8 m corridor.
fn leg_at_8_m(from: glam::DVec2, to: glam::DVec2) -> Option<crate::corridor::Leg> {
    Some(crate::corridor::Leg {
        from_m: from,
        to_m: to,
        altitude_m: 8.0,
    })
}

/// Whether `agent` is told to resume within `ticks` ticks 0.1 s apart from `from`, each after
/// `report` has sent the station that moment's telemetry.
fn resumed_within(
    s: &mut GroundStation,
    agent: &AgentId,
    from: f64,
    ticks: u32,
    mut report: impl FnMut(&mut GroundStation, f64),
) -> bool {
    let mut resumed = false;
    for k in 0..ticks {
        let now = from + 0.1 * f64::from(k);
        report(s, now);
        resumed |= s
            .tick(now)
            .iter()
            .any(|e| e.to == *agent && matches!(e.message, ToVehicle::Command(Command::Resume)));
    }
    resumed
}
