//! The ground station driven through whole default missions by the kinematic stand-ins: every
//! slot completed in precedence order, and each fault path recovered from.

use mason_planner::dashboard::{BrickState, SlotStatus};
use mason_planner::messages::OperatorCommand;
use mason_planner::mission::{AgentId, Mission};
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
        let SlotStatus::Completed { at_secs, .. } = s.status else { continue };
        for p in s.slot.precedence() {
            match d.slot(p).status {
                SlotStatus::Completed { at_secs: before, .. } => assert!(before <= at_secs, "{:?} before {:?}", s.id, p),
                ref other => panic!("{:?} completed while {:?} is {other:?}", s.id, p),
            }
        }
    }
}

/// Every brick is in exactly one known place and none is counted twice.
fn assert_ledger(r: &Rehearsal) {
    let d = r.station().dashboard();
    let placed: Vec<_> = d.bricks.iter().filter_map(|b| match b.state {
        BrickState::Placed { slot } => Some(slot),
        _ => None,
    }).collect();
    let mut unique = placed.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), placed.len(), "a slot holds two bricks");
    let completed = d.slots.iter().filter(|s| matches!(s.status, SlotStatus::Completed { .. })).count();
    assert_eq!(placed.len(), completed, "every completed slot has exactly one brick");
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
    assert!(report.sim_time_secs < mission.rules.time_limit_secs, "{report:#?}");
    assert!(report.min_uav_separation_m >= mission.rules.min_uav_separation_m, "{report:#?}");
}
