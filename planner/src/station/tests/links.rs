//! Lost links: commands and reports lost on the link, agents lost and heard again, and picks and
//! places that finished while the link was down.

use super::*;

#[test]
fn a_silent_agent_is_lost_and_its_slot_and_channel_return() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let out = s.handle(1.0, ToStation::TaskQuery { agent: a.clone() });
    let Some(ToVehicle::Assign { task, .. }) = out.first().map(|e| e.message.clone()) else {
        panic!()
    };
    s.handle(
        1.0,
        ToStation::TaskStatus {
            agent: a.clone(),
            task,
            status: ReportedStatus::Engaged,
        },
    );
    s.handle(
        2.0,
        ToStation::TaskStatus {
            agent: a.clone(),
            task,
            status: ReportedStatus::Completed,
        },
    );
    let out = s.handle(2.0, ToStation::TaskQuery { agent: a.clone() });
    let ToVehicle::Assign {
        task: place,
        kind: TaskKind::Place { .. },
    } = out[0].message
    else {
        panic!("{out:?}")
    };
    assert_eq!(s.dashboard().blocked.len(), 1);
    s.tick(2.0 + s.mission.planner.heartbeat_timeout_secs + 0.5);
    // Lost with the place taken back, and the leg it was flying kept: it may fly on along it.
    assert!(
        matches!(
            s.agents()[&a].link,
            Link::Lost {
                since_secs: 5.5,
                took_back: Some(t),
                waiting_at_m: None,
                leg: Some(_),
            } if t == place
        ),
        "{:?}",
        s.agents()[&a].link
    );
    assert!(s.dashboard().blocked.is_empty(), "the channel is free again");
    assert!(
        s.dashboard()
            .slots
            .iter()
            .all(|sl| !matches!(sl.status, SlotStatus::Reserved { .. }))
    );
    // Heard again: the cancel that went out while the link was down goes again.
    let out = s.handle(6.0, ToStation::Heartbeat { agent: a.clone() });
    assert_eq!(s.agents()[&a].link, Link::Up);
    assert!(
        out.iter()
            .any(|e| e.to == a && e.message == ToVehicle::Command(Command::Cancel { task: place })),
        "{out:?}"
    );
}

#[test]
fn a_lost_resume_or_yield_is_sent_again_when_telemetry_disagrees() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let report = |stopped: bool| ToStation::Telemetry {
        agent: a.clone(),
        telemetry: Telemetry {
            position_m: DVec3::new(20.0, 4.0, 5.0),
            velocity_mps: DVec3::ZERO,
            yaw_rad: 0.0,
            carrying: Vec::new(),
            stopped,
        },
    };
    // Active, and the vehicle moves: nothing to say.
    assert!(s.handle(1.0, report(false)).is_empty());
    // Active, but the vehicle still holds (it never heard the Resume): resume it.
    let out = s.handle(1.5, report(true));
    assert!(
        matches!(
            out.as_slice(),
            [Envelope {
                message: ToVehicle::Command(Command::Resume),
                ..
            }]
        ),
        "{out:?}"
    );
    // Yielding, but the vehicle moves (it never heard the Yield): tell it again.
    let other = AgentId::new("uav2");
    s.agents.get_mut(&a).unwrap().mode = Mode::Yielding { to: other.clone() };
    let out = s.handle(2.0, report(false));
    assert!(
        matches!(out.as_slice(), [Envelope { message: ToVehicle::Command(Command::Yield { to, .. }), .. }] if *to == other),
        "{out:?}"
    );
    assert!(s.handle(2.5, report(true)).is_empty());
}

#[test]
fn a_completion_whose_engaged_was_lost_still_counts() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let out = s.handle(1.0, ToStation::TaskQuery { agent: a.clone() });
    let Some(ToVehicle::Assign { task, .. }) = out.first().map(|e| e.message.clone()) else {
        panic!("{out:?}")
    };
    // No Engaged arrives; the completion does.
    s.handle(
        5.0,
        ToStation::TaskStatus {
            agent: a.clone(),
            task,
            status: ReportedStatus::Completed,
        },
    );
    assert_eq!(s.tasks().get(task).map(|t| t.state), Some(TaskState::Completed));
    assert!(
        !s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::Rejected { .. }))
    );
}

/// `agent` picks, is given a place and engages it, then falls silent until the link is lost and
/// the place taken back. Returns the place's slot and where it goes.
fn lose_link_while_placing(s: &mut GroundStation, agent: &AgentId) -> (SlotId, DVec3) {
    let (slot, pose) = pick_and_engage_a_place(s, 5.0, agent);
    let silent = 5.0 + s.mission.planner.heartbeat_timeout_secs + 1.0;
    s.tick(silent);
    assert!(
        s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::AgentLost { .. }))
    );
    assert_eq!(s.dashboard().slot(slot).status, SlotStatus::Open);
    (slot, pose.p_m)
}

fn empty_handed(agent: &AgentId, at: DVec3) -> ToStation {
    moving(agent, at, DVec3::ZERO)
}

#[test]
fn a_place_finished_while_the_link_was_down_is_laid_when_the_vehicle_comes_back_by_its_slot() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let (slot, at) = lose_link_while_placing(&mut s, &a);
    // Back over the slot, without the brick: it laid it.
    s.handle(60.0, empty_handed(&a, at + DVec3::Z * 1.0));
    assert!(matches!(
        s.dashboard().slot(slot).status,
        SlotStatus::Completed { ref by, missed_by_m: None, .. } if *by == a
    ));
    assert!(s.dashboard().points > 0.0);
    assert!(
        !s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::BrickDropped { .. }))
    );
}

#[test]
fn a_brick_gone_while_the_link_was_down_far_from_its_slot_was_dropped() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let (slot, at) = lose_link_while_placing(&mut s, &a);
    s.handle(60.0, empty_handed(&a, at + DVec3::new(10.0, 0.0, 3.0)));
    assert_eq!(s.dashboard().slot(slot).status, SlotStatus::Open);
    assert!(
        s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::BrickDropped { .. }))
    );
}

#[test]
fn a_place_reported_after_its_task_was_taken_back_is_judged_by_its_look() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let (slot, at) = lose_link_while_placing(&mut s, &a);
    let task = s
        .tasks()
        .all()
        .find(|t| t.state == TaskState::Cancelled && matches!(t.kind, TaskKind::Place { .. }))
        .map(|t| t.id)
        .unwrap();
    let status = |status| ToStation::TaskStatus {
        agent: a.clone(),
        task,
        status,
    };
    // Heard again: its engagement repeated into the silence, then its report, the look after
    // the place seeing the brick far off its slot, then telemetry by the slot without it.
    let off_m = 3.0 * s.mission.rules.scoring.position_tolerance_m;
    s.handle(60.0, status(ReportedStatus::Engaged));
    let laid = ReportedStatus::Laid {
        look: PlaceLook::OnWall { offset_m: off_m },
    };
    s.handle(60.0, status(laid));
    s.handle(60.0, empty_handed(&a, at + DVec3::Z * 1.0));
    s.handle(60.5, status(laid));
    assert!(
        matches!(
            s.dashboard().slot(slot).status,
            SlotStatus::Completed { ref by, missed_by_m: Some(m), .. } if *by == a && m == off_m
        ),
        "{:?}",
        s.dashboard().slot(slot).status
    );
    assert_eq!(s.dashboard().points, 0.0);
    assert!(
        !s.events().iter().any(|e| matches!(
            e.kind,
            EventKind::BrickDropped { .. } | EventKind::Rejected { .. }
        )),
        "{:?}",
        s.events()
    );
}
