//! The ground station driven through whole default missions by the kinematic stand-ins: every
//! slot completed in precedence order, and each fault path recovered from.

#![allow(clippy::unwrap_used)]

use mason_planner::Colour;
use mason_planner::dashboard::{BrickState, SlotStatus};
use mason_planner::messages::OperatorCommand;
use mason_planner::mission::{AgentId, Mission};
use mason_planner::station::EventKind;
use mason_sim::{Fault, Rehearsal, RehearsalParams, RehearsalReport};

const LIMIT_SECS: f64 = 3600.0;

fn run(mission: &Mission, faults: Vec<Fault>) -> (Rehearsal, RehearsalReport) {
    let mut r = Rehearsal::new(mission, RehearsalParams::default(), faults).unwrap();
    let report = r.run(LIMIT_SECS);
    (r, report)
}

/// Every completed slot was completed after everything it rests on and follows.
fn assert_precedence(r: &Rehearsal) {
    let d = r.station().dashboard();
    for s in &d.slots {
        let SlotStatus::Completed { at_secs, .. } = s.status else {
            continue;
        };
        for p in s.slot.precedence() {
            match d.slot(p).status {
                SlotStatus::Completed { at_secs: before, .. } => {
                    assert!(before <= at_secs, "{:?} before {:?}", s.id, p)
                }
                ref other => panic!("{:?} completed while {:?} is {other:?}", s.id, p),
            }
        }
    }
}

/// Every brick is in exactly one known place and none is counted twice.
fn assert_ledger(r: &Rehearsal) {
    let d = r.station().dashboard();
    let placed: Vec<_> = d
        .bricks
        .iter()
        .filter_map(|b| match b.state {
            BrickState::Placed { slot } => Some(slot),
            _ => None,
        })
        .collect();
    let mut unique = placed.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), placed.len(), "a slot holds two bricks");
    let completed = d
        .slots
        .iter()
        .filter(|s| matches!(s.status, SlotStatus::Completed { .. }))
        .count();
    assert_eq!(
        placed.len(),
        completed,
        "every completed slot has exactly one brick"
    );
}

#[test]
fn the_default_mission_completes_in_precedence_order() {
    let mission = Mission::embedded_default().unwrap();
    let (r, report) = run(&mission, Vec::new());
    assert!(report.finished, "{report:#?}");
    assert_eq!(report.placed_uav_wall, 46);
    assert_eq!(report.placed_ugv_wall, 45);
    assert_eq!(report.points, report.max_points);
    assert_precedence(&r);
    assert_ledger(&r);
}

#[test]
fn the_same_mission_twice_gives_the_same_run() {
    let mission = Mission::embedded_default().unwrap();
    let (a, ra) = run(&mission, Vec::new());
    let (b, rb) = run(&mission, Vec::new());
    assert_eq!(ra, rb);
    assert_eq!(a.log, b.log, "every message the station sent is the same");
}

fn uav(n: u32) -> AgentId {
    AgentId::new(&format!("uav{n}"))
}

fn count(r: &Rehearsal, pred: impl Fn(&EventKind) -> bool) -> usize {
    r.station().events().iter().filter(|e| pred(&e.kind)).count()
}

#[test]
fn a_failed_pick_is_retried_and_the_mission_completes() {
    let mission = Mission::embedded_default().unwrap();
    let faults = vec![
        Fault::AttachFail {
            agent: uav(1),
            nth: 1,
        },
        Fault::AttachFail {
            agent: uav(1),
            nth: 2,
        },
    ];
    let (r, report) = run(&mission, faults);
    assert!(report.finished, "{report:#?}");
    assert_eq!(report.tasks_failed, 2);
    assert_eq!(count(&r, |k| matches!(k, EventKind::PickFailed { .. })), 2);
    // Two failures at one spot reach the retry limit and rest it.
    assert!(count(&r, |k| matches!(k, EventKind::SpotRested { .. })) <= 1);
    assert!(
        r.station().scores().values().iter().flatten().all(|v| *v == 1.0),
        "every selection released"
    );
    assert_precedence(&r);
    assert_ledger(&r);
}

#[test]
fn a_slipped_brick_frees_its_slot_and_is_recovered() {
    let mission = Mission::embedded_default().unwrap();
    let (r, report) = run(
        &mission,
        vec![Fault::PlaceSlip {
            agent: uav(2),
            nth: 1,
        }],
    );
    assert!(report.finished, "{report:#?}");
    assert_eq!(
        report.points, report.max_points,
        "the dropped brick was picked again from the ground"
    );
    assert_eq!(count(&r, |k| matches!(k, EventKind::PlaceFailed { .. })), 1);
    assert_eq!(count(&r, |k| matches!(k, EventKind::BrickRecovered { .. })), 1);
    assert_precedence(&r);
    assert_ledger(&r);
}

#[test]
fn a_lost_link_returns_the_task_and_the_agent_is_reinstated() {
    let mission = Mission::embedded_default().unwrap();
    let faults = vec![Fault::CommLoss {
        agent: uav(3),
        from_secs: 120.0,
        to_secs: 180.0,
    }];
    let (r, report) = run(&mission, faults);
    assert!(report.finished, "{report:#?}");
    assert_eq!(count(&r, |k| matches!(k, EventKind::AgentLost { .. })), 1);
    assert_eq!(count(&r, |k| matches!(k, EventKind::AgentReinstated)), 1);
    assert_eq!(report.placed_uav_wall, 46);
    assert_precedence(&r);
    assert_ledger(&r);
}

/// A moment when uav1 carries a brick, from a fault-free run of the same mission.
fn while_uav1_carries(mission: &Mission) -> f64 {
    let (r, _) = run(mission, Vec::new());
    let picked = r
        .station()
        .events()
        .iter()
        .find(|e| e.agent == Some(uav(1)) && matches!(e.kind, EventKind::Picked { .. }))
        .map(|e| e.t_secs)
        .unwrap();
    picked + 2.0
}

#[test]
fn a_crash_loses_the_brick_and_the_rebooted_agent_goes_on() {
    let mut mission = Mission::embedded_default().unwrap();
    // A spare of every colour, so the brick lost in the crash can be replaced.
    for colour in Colour::ALL {
        mission
            .uav_pile
            .rows
            .push(mason_planner::mission::PileRow { colour, count: 1 });
    }
    let at_secs = while_uav1_carries(&mission);
    let faults = vec![Fault::Crash {
        agent: uav(1),
        at_secs,
        reboot_secs: 20.0,
    }];
    let (r, report) = run(&mission, faults);
    assert!(report.finished, "{report:#?}");
    assert_eq!(report.placed_uav_wall, 46);
    let lost = r
        .station()
        .dashboard()
        .bricks
        .iter()
        .filter(|b| matches!(b.state, BrickState::Dropped { .. }))
        .count();
    assert_eq!(lost, 1, "the brick in hand fell with the UAV");
    assert_eq!(count(&r, |k| matches!(k, EventKind::AgentLost { .. })), 1);
    assert_precedence(&r);
    assert_ledger(&r);
}

#[test]
fn a_crash_without_spares_leaves_the_unfillable_slots_and_ends() {
    let mission = Mission::embedded_default().unwrap();
    let at_secs = while_uav1_carries(&mission);
    let faults = vec![Fault::Crash {
        agent: uav(1),
        at_secs,
        reboot_secs: 20.0,
    }];
    let (r, report) = run(&mission, faults);
    assert!(report.finished, "{report:#?}");
    let unfillable = r
        .station()
        .dashboard()
        .slots
        .iter()
        .filter(|s| s.status == SlotStatus::Unfillable)
        .count();
    let lost = r
        .station()
        .dashboard()
        .bricks
        .iter()
        .filter(|b| matches!(b.state, BrickState::Dropped { .. }))
        .count();
    assert!(
        unfillable >= 1 && lost == 1,
        "{unfillable} unfillable, {lost} lost"
    );
    assert_eq!(report.placed_uav_wall + unfillable, 46);
    assert_ledger(&r);
}

#[test]
fn a_collision_holds_both_agents_then_they_go_on() {
    let mission = Mission::embedded_default().unwrap();
    let faults = vec![Fault::Collision {
        agent: uav(1),
        other: uav(2),
        at_secs: 100.0,
    }];
    let (r, report) = run(&mission, faults);
    assert!(report.finished, "{report:#?}");
    assert_eq!(count(&r, |k| matches!(k, EventKind::Collision { .. })), 1);
    assert_eq!(count(&r, |k| matches!(k, EventKind::Released)), 2);
    assert_precedence(&r);
    assert_ledger(&r);
}

#[test]
fn pause_resume_and_reset_keep_the_points_and_mark_manual_mode() {
    let mission = Mission::embedded_default().unwrap();
    let faults = vec![
        Fault::Operator {
            at_secs: 200.0,
            command: OperatorCommand::Pause,
        },
        Fault::Operator {
            at_secs: 230.0,
            command: OperatorCommand::Resume,
        },
        Fault::Operator {
            at_secs: 400.0,
            command: OperatorCommand::Reset,
        },
    ];
    let mut r = Rehearsal::new(&mission, RehearsalParams::default(), faults).unwrap();
    while r.now_secs() < 399.95 {
        r.step();
    }
    let before = r.station().dashboard().points;
    assert!(before > 0.0);
    r.step();
    assert_eq!(r.station().dashboard().points, before, "a reset keeps the points");
    let report = r.run(LIMIT_SECS);
    assert!(report.manual_mode);
    assert_eq!(count(&r, |k| matches!(k, EventKind::Paused)), 1);
    assert_eq!(count(&r, |k| matches!(k, EventKind::Reset)), 1);
    assert!(report.finished, "{report:#?}");
    assert_ledger(&r);
    assert_precedence(&r);
}
