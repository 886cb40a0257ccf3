//! Property tests: random sequences of agent reports never give a brick or slot to two agents,
//! never break precedence, and never let two agents share a blocked channel.

use std::collections::BTreeMap;

use proptest::prelude::{ProptestConfig, prop, prop_oneof, proptest};
use proptest::strategy::Strategy as _;

use super::*;

#[derive(Debug, Clone)]
enum Step {
    Query(usize),
    Complete(usize),
    Fail(usize, u8),
    Silence(f64),
    Collide(usize, usize),
    Operator(u8),
}

fn step() -> impl proptest::strategy::Strategy<Value = Step> {
    prop_oneof![
        4 => (0usize..4).prop_map(Step::Query),
        4 => (0usize..4).prop_map(Step::Complete),
        1 => (0usize..4, 0u8..4).prop_map(|(a, r)| Step::Fail(a, r)),
        1 => (0.5f64..6.0).prop_map(Step::Silence),
        1 => (0usize..4, 0usize..4).prop_map(|(a, b)| Step::Collide(a, b)),
        1 => (0u8..4).prop_map(Step::Operator),
    ]
}

fn check_invariants(s: &GroundStation) {
    let d = s.dashboard();
    // A slot is reserved by the live place task of exactly the agent it names.
    let mut reserved: BTreeMap<SlotId, &AgentId> = BTreeMap::new();
    for t in s.tasks().live_tasks() {
        if let TaskKind::Place { slot, .. } = t.kind {
            assert!(
                reserved.insert(slot, &t.agent).is_none(),
                "{slot} given to two agents"
            );
        }
    }
    for slot in &d.slots {
        match &slot.status {
            SlotStatus::Reserved { agent, .. } => assert_eq!(reserved.get(&slot.id), Some(&agent)),
            SlotStatus::Completed { .. } => {
                for p in slot.slot.precedence() {
                    assert!(
                        matches!(d.slot(p).status, SlotStatus::Completed { .. }),
                        "precedence broken at {}",
                        slot.id
                    );
                }
            }
            _ => assert!(!reserved.contains_key(&slot.id)),
        }
    }
    // A blocked run has one user: the agent placing in it.
    for ((wall, run), agent) in &d.blocked {
        let users: Vec<&AgentId> = reserved
            .iter()
            .filter(|(slot, _)| d.slot(**slot).wall == *wall && d.slot(**slot).run == *run)
            .map(|(_, a)| *a)
            .collect();
        assert!(
            users.iter().all(|a| *a == agent),
            "run {run} blocked by {agent} but used by {users:?}"
        );
    }
    // A brick is held by at most one agent, and each agent's bricks say so.
    let mut held: BTreeMap<PileBrickId, &AgentId> = BTreeMap::new();
    for a in s.agents().values() {
        for b in &a.carrying {
            assert!(held.insert(*b, &a.id).is_none(), "brick {b:?} carried twice");
            assert_eq!(d.brick(*b).state, BrickState::Carried { agent: a.id.clone() });
        }
    }
    // Score matrix selections match the live picks at the UAV pile.
    let picks = s
        .tasks()
        .live_tasks()
        .filter(|t| matches!(t.kind, TaskKind::Pick { spot, .. } if !d.spot(spot).recovered && d.spot(spot).spot.pile == WallKind::Uav))
        .count() as u32;
    let selections: u32 = (0..s.scores().rows())
        .flat_map(|r| (0..s.scores().cols()).map(move |c| (r, c)))
        .map(|(r, c)| s.scores().selected(r, c))
        .sum();
    assert_eq!(selections, picks);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_reports_keep_the_books_straight(steps in prop::collection::vec(step(), 1..120)) {
        let mut s = station();
        let ids: Vec<AgentId> = s.agents().keys().cloned().collect();
        let mut now = 0.0;
        for step in steps {
            now += 0.5;
            for id in &ids {
                s.handle(now, ToStation::Heartbeat { agent: id.clone() });
            }
            match step {
                Step::Query(a) => {
                    s.handle(now, ToStation::TaskQuery { agent: ids[a].clone() });
                }
                Step::Complete(a) => {
                    if let Some(task) = s.tasks().live(&ids[a]).map(|t| t.id) {
                        s.handle(now, ToStation::TaskStatus { agent: ids[a].clone(), task, status: ReportedStatus::Engaged });
                        s.handle(now, ToStation::TaskStatus { agent: ids[a].clone(), task, status: ReportedStatus::Completed });
                    }
                }
                Step::Fail(a, r) => {
                    if let Some(task) = s.tasks().live(&ids[a]).map(|t| t.id) {
                        let reason = match r {
                            0 => FailReason::AttachFailed,
                            1 => FailReason::BrickSlipped { dropped_at_m: DVec3::new(30.0, 30.0, 0.1), intact: true, in_slot: false },
                            2 => FailReason::PlaceAborted,
                            _ => FailReason::NotFound,
                        };
                        s.handle(now, ToStation::TaskStatus { agent: ids[a].clone(), task, status: ReportedStatus::Failed(reason) });
                    }
                }
                Step::Silence(secs) => {
                    now += secs;
                }
                Step::Collide(a, b) => {
                    let other = (a != b).then(|| ids[b].clone());
                    s.handle(now, ToStation::Collision { agent: ids[a].clone(), other, position_m: DVec3::ZERO });
                }
                Step::Operator(k) => {
                    let cmd = match k {
                        0 => OperatorCommand::Pause,
                        1 => OperatorCommand::Resume,
                        2 => OperatorCommand::Reset,
                        _ => OperatorCommand::Release { agent: ids[0].clone() },
                    };
                    s.operator(now, cmd);
                }
            }
            s.tick(now);
            check_invariants(&s);
        }
    }
}
