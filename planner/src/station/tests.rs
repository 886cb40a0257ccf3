//! Property tests: random sequences of agent reports never give a brick or slot to two agents,
//! never break precedence, and never let two agents share a blocked channel.

use std::collections::BTreeMap;

use glam::DVec3;
use proptest::prelude::{ProptestConfig, prop, prop_oneof, proptest};
use proptest::strategy::Strategy as _;

use super::*;
use crate::colour::WallKind;
use crate::dashboard::{BrickState, FALLS_BEFORE_GIVING_UP, SlotStatus};
use crate::layout::{PileBrickId, SlotId};
use crate::messages::{Command, FailReason, OperatorCommand, PlaceLook, ReportedStatus, TaskKind, Telemetry};
use crate::tasks::TaskState;

fn station() -> GroundStation {
    let mut m = Mission::default();
    m.planner.exploration.layout_known = true;
    GroundStation::new(&m).unwrap()
}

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

#[test]
fn a_free_agent_gets_the_cheapest_pick_and_the_kernel_steers_the_next() {
    let mut s = station();
    let out = s.handle(
        1.0,
        ToStation::TaskQuery {
            agent: AgentId::new("uav1"),
        },
    );
    let Some(ToVehicle::Assign {
        kind: TaskKind::Pick { spot, .. },
        ..
    }) = out.first().map(|e| e.message.clone())
    else {
        panic!("{out:?}");
    };
    let first = s.dashboard().spot(spot).clone();
    let (row, col) = (first.colour.seed_row(), first.spot.partition as usize);
    assert_eq!(s.scores().value(row, col), 5.0);
    let out = s.handle(
        1.0,
        ToStation::TaskQuery {
            agent: AgentId::new("uav2"),
        },
    );
    let Some(ToVehicle::Assign {
        kind: TaskKind::Pick { spot: second, .. },
        ..
    }) = out.first().map(|e| e.message.clone())
    else {
        panic!("{out:?}");
    };
    let second = s.dashboard().spot(second);
    assert_ne!(
        second.spot.partition, first.spot.partition,
        "the second UAV goes to another partition"
    );
}

#[test]
fn the_ugv_waits_until_exploration_finds_its_pile_and_wall() {
    let mut s = GroundStation::new(&Mission::default()).unwrap();
    let ugv = AgentId::new("ugv1");
    let out = s.handle(1.0, ToStation::TaskQuery { agent: ugv.clone() });
    assert!(matches!(out[0].message, ToVehicle::NoTask { .. }));
    let out = s.handle(
        1.0,
        ToStation::TaskQuery {
            agent: AgentId::new("uav1"),
        },
    );
    assert!(matches!(
        out[0].message,
        ToVehicle::Assign {
            kind: TaskKind::Explore { .. },
            ..
        }
    ));
    let nominal = SitePoses::nominal(&Mission::default());
    for (object, pose) in [
        (SiteObject::UgvPile, nominal.ugv_pile),
        (SiteObject::UgvWall, nominal.ugv_wall),
    ] {
        s.handle(
            2.0,
            ToStation::Discovery {
                agent: AgentId::new("uav1"),
                object,
                pose,
            },
        );
    }
    let out = s.handle(3.0, ToStation::TaskQuery { agent: ugv });
    assert!(
        matches!(
            out[0].message,
            ToVehicle::Assign {
                kind: TaskKind::Pick { .. },
                ..
            }
        ),
        "{out:?}"
    );
}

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

#[test]
fn a_uav_that_gives_way_waits_out_of_the_path_of_the_one_passing() {
    let mut s = station();
    let report = |name: &str, p: DVec3, v: DVec3| moving(&AgentId::new(name), p, v);
    // uav1 flies east at 3 m/s straight at uav2, hovering 4 m ahead at the same height.
    s.handle(
        1.0,
        report("uav1", DVec3::new(20.0, 20.0, 5.0), DVec3::new(3.0, 0.0, 0.0)),
    );
    s.handle(1.0, report("uav2", DVec3::new(24.0, 20.0, 5.0), DVec3::ZERO));
    let out = s.tick(1.0);
    let hold = out.iter().find_map(|e| match &e.message {
        ToVehicle::Command(Command::Yield { to, hold_at_m }) if e.to == AgentId::new("uav2") => {
            assert_eq!(to, &AgentId::new("uav1"));
            Some(*hold_at_m)
        }
        _ => None,
    });
    let Some(Some(at)) = hold else {
        panic!("uav2 should give way at a point out of the path: {out:?}")
    };
    let p = s.mission.planner.separation.clone();
    // Clear of the line uav1 flies along (y = 20, z = 5) over the horizon.
    assert!(
        (at.y - 20.0).abs() >= p.min_horizontal_m || (at.z - 5.0).abs() >= p.min_vertical_m,
        "{at:?}"
    );
    // A short step away: the nearest clear point, the box and its spare from the path.
    assert!(
        at.distance(DVec3::new(24.0, 20.0, 5.0)) < p.min_horizontal_m + 2.0,
        "a short step away: {at:?}"
    );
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

#[test]
fn a_brick_seen_to_miss_its_slot_is_laid_without_points() {
    let mut s = station();
    let a = AgentId::new("uav1");
    assert!(matches!(
        do_next_task(&mut s, 1.0, &a, None),
        TaskKind::Pick { .. }
    ));
    // Seen 0.05 m off: within the tolerance, laid with points.
    let TaskKind::Place { slot, .. } = do_next_task(&mut s, 5.0, &a, on_wall(0.05)) else {
        panic!("a place follows a pick")
    };
    assert!(matches!(
        s.dashboard().slot(slot).status,
        SlotStatus::Completed {
            missed_by_m: None,
            ..
        }
    ));
    let points = s.dashboard().points;
    assert!(points > 0.0);
    assert!(matches!(
        do_next_task(&mut s, 10.0, &a, None),
        TaskKind::Pick { .. }
    ));
    // Seen 0.4 m off: laid (the layer goes on), but no points, and the log says so.
    let TaskKind::Place { slot, .. } = do_next_task(&mut s, 15.0, &a, on_wall(0.4)) else {
        panic!("a place follows a pick")
    };
    assert!(matches!(
        s.dashboard().slot(slot).status,
        SlotStatus::Completed { missed_by_m: Some(m), .. } if (m - 0.4).abs() < 1e-9
    ));
    assert_eq!(s.dashboard().points, points);
    assert!(
        s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::PlaceMissed { slot: x, .. } if x == slot))
    );
}

#[test]
fn a_brick_not_seen_on_the_wall_after_its_place_leaves_its_slot_open_for_another() {
    let mut s = station();
    let a = AgentId::new("uav1");
    let place = |s: &mut GroundStation, t: f64, look: Option<PlaceLook>| {
        assert!(matches!(do_next_task(s, t, &a, None), TaskKind::Pick { .. }));
        let TaskKind::Place { slot, .. } = do_next_task(s, t + 4.0, &a, look) else {
            panic!("a place follows a pick")
        };
        slot
    };
    let dropped = |s: &GroundStation| {
        s.dashboard()
            .bricks
            .iter()
            .filter(|b| matches!(b.state, BrickState::Dropped { .. }))
            .count()
    };
    // Not seen at all: the brick is off the wall, and the slot is open again.
    let first = place(&mut s, 1.0, Some(PlaceLook::Fell { low_m: None }));
    assert_eq!(s.dashboard().slot(first).status, SlotStatus::Open);
    assert_eq!(s.dashboard().points, 0.0);
    assert_eq!(dropped(&s), 1);
    assert!(s.events().iter().any(|e| matches!(
        e.kind,
        EventKind::PlaceFell { slot, low_m: None, .. } if slot == first
    )));
    // The same slot is asked for again; seen a layer lower this time, the second fall gives it
    // up, and the wall goes on without it.
    let again = place(&mut s, 11.0, Some(PlaceLook::Fell { low_m: Some(0.2) }));
    assert_eq!(again, first);
    assert_eq!(s.dashboard().slot(first).status, SlotStatus::GivenUp);
    assert_eq!(s.dashboard().slot(first).falls, FALLS_BEFORE_GIVING_UP);
    assert_eq!(dropped(&s), 2);
    assert!(
        s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::SlotGivenUp { slot } if slot == first))
    );
    let next = place(&mut s, 21.0, on_wall(0.01));
    assert_ne!(next, first);
    assert!(s.dashboard().points > 0.0);
}

/// uav2 engages a pick, and uav1 works low in the column over a point 1 m from uav2's target
/// (reported at 2 s): the station, uav2, its target, its corridor and uav1's column's centre.
fn a_pick_beside_a_held_column() -> (GroundStation, AgentId, glam::DVec2, f64, glam::DVec2) {
    let mut s = station();
    let uav2 = AgentId::new("uav2");
    let (_, kind) = engage_next(&mut s, 1.0, &uav2);
    let TaskKind::Pick { pose, corridor_m, .. } = kind else {
        panic!("{kind:?}")
    };
    let target = pose.xy();
    let beside = target + glam::DVec2::new(1.0, 0.0);
    s.columns.push(Column {
        agent: AgentId::new("uav1"),
        centre_m: beside,
        top_m: 7.0,
        entered: true,
        idle_since: None,
        growing_to_m: None,
    });
    s.handle(
        2.0,
        moving(&AgentId::new("uav1"), beside.extend(1.5), DVec3::ZERO),
    );
    (s, uav2, target, corridor_m.unwrap_or(5.0), beside)
}

#[test]
fn a_uav_waits_before_a_column_another_holds_and_goes_down_once_it_is_given_back() {
    let (mut s, uav2, target, corridor, beside) = a_pick_beside_a_held_column();
    let report = |name: &str, p: DVec3| moving(&AgentId::new(name), p, DVec3::ZERO);
    // uav2 arrives in its corridor 3 m short of its target.
    let short = (target - glam::DVec2::new(3.0, 0.0)).extend(corridor);
    s.handle(2.0, report("uav2", short));
    let out = s.tick(2.0);
    let waits = out.iter().any(|e| {
        e.to == uav2 && matches!(&e.message, ToVehicle::Command(Command::Yield { to, .. }) if to.0 == "uav1")
    });
    assert!(waits, "uav2 must wait for uav1's column: {out:?}");
    assert!(
        !s.columns().iter().any(|c| c.agent == uav2),
        "no column is granted beside a held one"
    );
    // uav1 climbs out and away: its column is given back, and uav2 gets its own and goes on.
    s.handle(
        3.0,
        report("uav1", (beside + glam::DVec2::new(8.0, 0.0)).extend(7.0)),
    );
    s.handle(3.0, report("uav2", short));
    let out = s.tick(3.0);
    assert!(
        !s.columns().iter().any(|c| c.agent.0 == "uav1"),
        "{:?}",
        s.columns()
    );
    assert!(
        s.columns()
            .iter()
            .any(|c| c.agent == uav2 && c.centre_m == target)
    );
    let resumed = out
        .iter()
        .any(|e| e.to == uav2 && matches!(e.message, ToVehicle::Command(Command::Resume)));
    assert!(resumed, "{out:?}");
}

#[test]
fn an_agent_with_work_has_the_right_of_way_over_a_parked_one_whatever_it_carries() {
    let mut s = station();
    let (worker, parked) = (AgentId::new("uav2"), AgentId::new("uav1"));
    let query =
        |s: &mut GroundStation, agent: &AgentId| s.handle(1.0, ToStation::TaskQuery { agent: agent.clone() });
    let out = query(&mut s, &worker);
    assert!(
        out.iter().any(|e| matches!(e.message, ToVehicle::Assign { .. })),
        "{out:?}"
    );
    // The parked UAV holds the heaviest brick there is and has no task.
    give_a_blue_brick(&mut s, &parked);
    assert!(s.tasks.live(&parked).is_none());
    let track = |s: &GroundStation, a: &AgentId| s.track(&s.agents[a]);
    assert!(
        track(&s, &worker).priority > track(&s, &parked).priority,
        "{:?} vs {:?}",
        track(&s, &worker),
        track(&s, &parked)
    );
    // A UAV waiting with a brick for its slot to open is told so: it is parked.
    let out = query(&mut s, &parked);
    assert!(
        out.iter().any(|e| matches!(e.message, ToVehicle::NoTask { .. })),
        "{out:?}"
    );
    assert!(track(&s, &worker).priority > track(&s, &parked).priority);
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

/// uav1 picks, engages a place and reports at 10 s that its brick slipped, seen on the ground
/// (`intact`) or propped in its slot (`in_slot`) or neither: the station then, and the slot.
fn slip(intact: bool, in_slot: bool) -> (GroundStation, SlotId) {
    let mut s = station();
    let a = AgentId::new("uav1");
    let (slot, _) = pick_and_engage_a_place(&mut s, 5.0, &a);
    let task = s.tasks().live(&a).map(|t| t.id).unwrap();
    let reason = FailReason::BrickSlipped {
        dropped_at_m: DVec3::new(30.0, 27.0, 0.1),
        intact,
        in_slot,
    };
    s.handle(
        10.0,
        ToStation::TaskStatus {
            agent: a,
            task,
            status: ReportedStatus::Failed(reason),
        },
    );
    (s, slot)
}

fn count(s: &GroundStation, f: impl Fn(&EventKind) -> bool) -> usize {
    s.events().iter().filter(|e| f(&e.kind)).count()
}

#[test]
fn a_brick_that_slipped_is_recovered_from_the_ground_and_one_propped_in_its_slot_gives_it_up() {
    // Seen lying on the ground: the slot is open for another, the brick a pickup spot. Not
    // seen: nothing to pick up again. Propped askew where the slot is: no brick can be laid
    // there any more.
    for (intact, in_slot, status, recovered) in [
        (true, false, SlotStatus::Open, 1),
        (false, false, SlotStatus::Open, 0),
        (false, true, SlotStatus::GivenUp, 0),
    ] {
        let (s, slot) = slip(intact, in_slot);
        assert_eq!(s.dashboard().slot(slot).status, status, "{intact} {in_slot}");
        assert_eq!(
            count(&s, |k| matches!(k, EventKind::BrickRecovered { .. })),
            recovered
        );
        assert_eq!(count(&s, |k| matches!(k, EventKind::BrickDropped { .. })), 1);
        let given_up = count(
            &s,
            |k| matches!(k, EventKind::SlotGivenUp { slot: x } if *x == slot),
        );
        assert_eq!(given_up, usize::from(in_slot));
    }
}

#[test]
fn a_slot_given_up_takes_with_it_the_open_slots_it_leaves_without_support() {
    let mut s = station();
    // The UGV wall's orange run: each brick lies wholly on the one below it.
    let mut run: Vec<_> = s
        .dashboard()
        .slots
        .iter()
        .filter(|r| r.wall == WallKind::Ugv && r.colour == Colour::Orange)
        .map(|r| (r.layer, r.slot.index, r.id))
        .collect();
    run.sort();
    let first = run[0].2;
    let over: Vec<SlotId> = run
        .iter()
        .map(|r| r.2)
        .filter(|id| s.dashboard().slot(*id).slot.supports == vec![first])
        .collect();
    assert_eq!(over.len(), 1, "one slot lies on the first: {run:?}");
    s.give_up(10.0, first);
    // The whole stack on the first goes, the one on the second stays.
    let given_up: Vec<SlotId> = run
        .iter()
        .map(|r| r.2)
        .filter(|id| s.dashboard().slot(*id).status == SlotStatus::GivenUp)
        .collect();
    let layers = run.iter().map(|r| r.0).max().unwrap_or(0) as usize;
    assert_eq!(given_up.len(), layers, "{given_up:?}");
    assert!(given_up.contains(&over[0]));
    assert!(
        run.iter()
            .filter(|r| !given_up.contains(&r.2))
            .all(|r| s.dashboard().slot(r.2).status == SlotStatus::Open)
    );
    let logged = s
        .events()
        .iter()
        .filter(|e| matches!(e.kind, EventKind::SlotGivenUp { .. }))
        .count();
    assert_eq!(logged, layers);
}

#[test]
fn a_slot_out_of_reach_twice_is_given_up_and_the_brick_kept_goes_elsewhere() {
    let mut s = station();
    let a = AgentId::new("uav1");
    assert!(matches!(
        do_next_task(&mut s, 1.0, &a, None),
        TaskKind::Pick { .. }
    ));
    let abort = |s: &mut GroundStation, now: f64| {
        let out = s.handle(now, ToStation::TaskQuery { agent: a.clone() });
        let Some(ToVehicle::Assign {
            task,
            kind: TaskKind::Place { slot, .. },
        }) = out.first().map(|e| e.message.clone())
        else {
            panic!("a place follows a pick: {out:?}")
        };
        for status in [
            ReportedStatus::Engaged,
            ReportedStatus::Failed(FailReason::PlaceAborted),
        ] {
            s.handle(
                now + 1.0,
                ToStation::TaskStatus {
                    agent: a.clone(),
                    task,
                    status,
                },
            );
        }
        slot
    };
    let first = abort(&mut s, 5.0);
    // Once: the slot is open again, and the brick still carried goes back to it.
    assert_eq!(s.dashboard().slot(first).status, SlotStatus::Open);
    assert_eq!(s.dashboard().slot(first).aborts, 1);
    let again = abort(&mut s, 10.0);
    assert_eq!(again, first);
    assert_eq!(s.dashboard().slot(first).status, SlotStatus::GivenUp);
    assert!(
        s.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::SlotGivenUp { slot } if slot == first))
    );
    // Its run still wants bricks: the look-ahead passes a given-up slot as precedence does.
    let (wall, run) = (s.dashboard().slot(first).wall, s.dashboard().slot(first).run);
    let wanted = s.demand().wanted;
    assert!(
        wanted.iter().any(|w| {
            let w = s.dashboard().slot(*w);
            w.wall == wall && w.run == run
        }),
        "run {run} wants nothing after its slot was given up: {wanted:?}"
    );
    // The wall goes on without it, with the same brick.
    let TaskKind::Place { slot: next, .. } = do_next_task(&mut s, 15.0, &a, on_wall(0.01)) else {
        panic!("the brick kept is placed")
    };
    assert_ne!(next, first);
}

#[test]
fn a_uav_climbing_out_low_waits_while_another_is_on_its_way_there_however_slowly() {
    let mut s = station();
    let (low, flier) = (AgentId::new("uav2"), AgentId::new("uav1"));
    let assign = |s: &mut GroundStation, agent: &AgentId| engage_next(s, 1.0, agent).1;
    let report = moving;
    let TaskKind::Pick { pose, .. } = assign(&mut s, &flier) else {
        panic!("a pick first")
    };
    assign(&mut s, &low);
    // The flier 15.5 m short of its pick, in the 3 m corridor, just setting off again
    // (0.5 m/s: in 2 s at that speed it would still be clear); the other low, 6 m along the
    // flier's way, with work elsewhere, and far enough from the flier's pick for a column.
    let dir = glam::DVec2::new(1.0, 0.0);
    let from = pose.xy() - dir * 15.5;
    let there = from + dir * 6.0;
    let gated = |out: &[Envelope]| {
        out.iter().any(|e| {
            e.to == low && matches!(&e.message, ToVehicle::Command(Command::Yield { to, .. }) if *to == flier)
        })
    };
    s.handle(2.0, report(&flier, from.extend(3.0), (dir * 0.5).extend(0.0)));
    s.handle(2.0, report(&low, there.extend(0.5), DVec3::ZERO));
    let out = s.tick(2.0);
    assert!(gated(&out), "the low UAV waits for the flier: {out:?}");
    assert!(s.columns().iter().any(|c| c.agent == low), "{:?}", s.columns());
    // A moment later, inside the column it was granted, it still waits: the flier is nearer.
    s.handle(
        2.5,
        report(&flier, (from + dir * 0.5).extend(3.0), (dir * 1.0).extend(0.0)),
    );
    s.handle(2.5, report(&low, there.extend(0.5), DVec3::ZERO));
    let out = s.tick(2.5);
    assert!(
        !out.iter()
            .any(|e| e.to == low && matches!(e.message, ToVehicle::Command(Command::Resume))),
        "{out:?}"
    );
    // The flier gone by, beyond: the low UAV climbs out.
    s.handle(3.0, report(&flier, (there + dir * 5.0).extend(3.0), DVec3::ZERO));
    s.handle(3.0, report(&low, there.extend(0.5), DVec3::ZERO));
    let out = s.tick(3.0);
    assert!(
        out.iter()
            .any(|e| e.to == low && matches!(e.message, ToVehicle::Command(Command::Resume))),
        "{out:?}"
    );
}

#[test]
fn a_ugv_loads_its_trip_at_the_pile_and_lays_it_at_the_wall() {
    for trip in [2, 4] {
        let mut m = Mission::default();
        m.planner.exploration.layout_known = true;
        m.planner.ugv_trip_load = trip;
        let mut s = GroundStation::new(&m).unwrap();
        let g = AgentId::new("ugv1");
        let load = (trip as usize).min(s.agents[&g].capacity);
        let mut carrying: Vec<Colour> = Vec::new();
        let mut kinds = Vec::new();
        for k in 0..(8 * load + 8) {
            let kind = do_next_task(&mut s, 1.0 + 10.0 * k as f64, &g, on_wall(0.0));
            // The vehicle now stands where it did the task, with what it holds.
            let at = match &kind {
                TaskKind::Pick { pose, colour, .. } => {
                    carrying.push(*colour);
                    pose.p_m
                }
                TaskKind::Place { pose, colour, .. } => {
                    let i = carrying
                        .iter()
                        .position(|c| c == colour)
                        .expect("places what it holds");
                    carrying.remove(i);
                    pose.p_m
                }
                other => panic!("a pick or a place: {other:?}"),
            };
            s.handle(
                2.0 + 10.0 * k as f64,
                reporting(&g, at, DVec3::ZERO, carrying.clone()),
            );
            kinds.push(matches!(kind, TaskKind::Pick { .. }));
        }
        // Picks and places alternate in runs of a whole load: one round trip per load. (The
        // first trip loads on until a brick it holds may be laid, the wall starting with one
        // colour, and lays all it loaded.)
        let mut runs: Vec<(bool, usize)> = Vec::new();
        for pick in kinds {
            match runs.last_mut() {
                Some((p, n)) if *p == pick => *n += 1,
                _ => runs.push((pick, 1)),
            }
        }
        assert!(runs.len() >= 5, "{runs:?}");
        assert!(runs[0].1 >= load, "{runs:?}");
        // The last run may be cut short by the count of tasks.
        assert!(
            runs[2..runs.len() - 1].iter().all(|(_, n)| *n == load),
            "loads of {load}, not {runs:?}"
        );
    }
}

#[test]
fn a_uav_done_low_climbs_to_a_higher_corridor_only_once_nobody_cruises_over_it() {
    let mut s = station();
    let (worker, cruiser) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let report = moving;
    // Low over its slot, inside the column there, its next leg to be flown 3 m above the
    // column's top (as one done at the wall goes back empty in the highest corridor).
    let (pose, low) = low_in_a_place_column(&mut s, &worker, &cruiser);
    let top = |s: &GroundStation| {
        s.columns()
            .iter()
            .find(|c| c.agent == worker && c.entered)
            .map(|c| c.top_m)
    };
    let before = top(&s).expect("the worker is inside its column");
    s.agents.get_mut(&worker).expect("on the roster").leg = Some(crate::corridor::Leg {
        from_m: pose.xy(),
        to_m: pose.xy() + glam::DVec2::new(20.0, 0.0),
        altitude_m: before + 3.0,
    });
    // The other cruises at that height, 4 m off, straight over the column.
    let dir = glam::DVec2::new(0.0, 1.0);
    s.handle(3.0, report(&worker, low, DVec3::ZERO));
    s.handle(
        3.0,
        report(
            &cruiser,
            (pose.xy() - dir * 4.0).extend(before + 3.0),
            (dir * 3.0).extend(0.0),
        ),
    );
    let out = s.tick(3.0);
    assert!(
        out.iter().any(|e| e.to == worker
            && matches!(&e.message, ToVehicle::Command(Command::Yield { to, .. }) if *to == cruiser)),
        "the worker waits low: {out:?}"
    );
    assert_eq!(
        top(&s),
        Some(before),
        "the column has not grown into the cruiser's way"
    );
    // Gone by: the column grows and the worker climbs.
    s.handle(3.5, report(&worker, low, DVec3::ZERO));
    s.handle(
        3.5,
        report(
            &cruiser,
            (pose.xy() + dir * 12.0).extend(before + 3.0),
            (dir * 3.0).extend(0.0),
        ),
    );
    let out = s.tick(3.5);
    assert!(
        out.iter()
            .any(|e| e.to == worker && matches!(e.message, ToVehicle::Command(Command::Resume))),
        "{out:?}"
    );
    assert_eq!(top(&s), Some(before + 3.0));
}

/// `worker` picks and engages a place, and reports itself 1 m over the slot (inside the column
/// it is granted there) while `other` stays far off: the slot's pose, and that low point.
fn low_in_a_place_column(
    s: &mut GroundStation,
    worker: &AgentId,
    other: &AgentId,
) -> (crate::geometry::Pose3, DVec3) {
    let (_, pose) = pick_and_engage_a_place(s, 1.5, worker);
    let low = pose.p_m + DVec3::Z * 1.0;
    let far = DVec3::new(pose.p_m.x, pose.p_m.y + 30.0, 8.0);
    for now in [2.0, 2.5] {
        s.handle(now, moving(worker, low, DVec3::ZERO));
        s.handle(now, moving(other, far, DVec3::ZERO));
        s.tick(now);
    }
    (pose, low)
}

/// A transit leg in the 8 m corridor.
fn leg_at_8_m(from: glam::DVec2, to: glam::DVec2) -> Option<crate::corridor::Leg> {
    Some(crate::corridor::Leg {
        from_m: from,
        to_m: to,
        altitude_m: 8.0,
    })
}

/// Asserts that of `a` and `b` exactly one gives way: neither waits for the other for ever.
fn one_of_two_gives_way(s: &GroundStation, a: &AgentId, b: &AgentId) {
    let yielding = [a, b].map(|x| matches!(s.agents[x].mode, Mode::Yielding { .. }));
    assert_eq!(
        yielding.iter().filter(|y| **y).count(),
        1,
        "one goes first, the other waits for it: {yielding:?}"
    );
}

#[test]
fn a_uav_waiting_low_goes_on_only_once_its_climb_is_clear_of_one_about_to_cruise_over_it() {
    let mut s = station();
    let (waiter, mover) = (AgentId::new("uav1"), AgentId::new("uav2"));
    // The waiter gives way 3.4 m up, its leg north in the 8 m corridor: it will climb where
    // it is. The other is finishing its climb out of a column 4.7 m east, its leg west in
    // the same corridor, 1.3 m off the waiter in plan: it is about to cruise over it.
    let at = DVec3::new(0.0, 0.0, 3.4);
    let record = s.agents.get_mut(&waiter).expect("on the roster");
    record.mode = Mode::Yielding { to: mover.clone() };
    record.leg = leg_at_8_m(at.truncate(), glam::DVec2::new(0.0, 30.0));
    s.agents.get_mut(&mover).expect("on the roster").leg =
        leg_at_8_m(glam::DVec2::new(4.7, -1.3), glam::DVec2::new(-30.0, -1.3));
    let resumed = |out: &[Envelope]| {
        out.iter()
            .any(|e| e.to == waiter && matches!(e.message, ToVehicle::Command(Command::Resume)))
    };
    s.handle(1.0, moving(&waiter, at, DVec3::ZERO));
    s.handle(1.0, moving(&mover, DVec3::new(4.7, -1.3, 7.5), DVec3::Z));
    let out = s.tick(1.0);
    assert!(!resumed(&out), "the climb meets the cruise: {out:?}");
    assert!(matches!(s.agents[&waiter].mode, Mode::Yielding { .. }));
    // Gone by, westward: the way is clear.
    s.handle(2.0, moving(&waiter, at, DVec3::ZERO));
    s.handle(2.0, moving(&mover, DVec3::new(-8.0, -1.3, 8.0), DVec3::X * -4.0));
    let out = s.tick(2.0);
    assert!(resumed(&out), "{out:?}");
}

#[test]
fn a_uav_setting_off_towards_another_s_column_gives_way_before_it_speeds_up() {
    let mut s = station();
    let (worker, leaver) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let (pose, low) = low_in_a_place_column(&mut s, &worker, &leaver);
    assert!(s.columns().iter().any(|c| c.agent == worker && c.entered));
    // The other, done 4.4 m off the column and below its top, sets off along its leg
    // straight through it: at 0.1 m/s so far, at cruise speed a second later.
    let from = pose.xy() + glam::DVec2::new(4.4, 0.0);
    s.agents.get_mut(&leaver).expect("on the roster").leg = Some(crate::corridor::Leg {
        from_m: from,
        to_m: pose.xy() - glam::DVec2::new(20.0, 0.0),
        altitude_m: 3.0,
    });
    s.handle(3.0, moving(&worker, low, DVec3::ZERO));
    s.handle(3.0, moving(&leaver, from.extend(3.2), DVec3::X * -0.1));
    let out = s.tick(3.0);
    assert!(
        out.iter().any(|e| e.to == leaver
            && matches!(&e.message, ToVehicle::Command(Command::Yield { to, .. }) if *to == worker)),
        "the leaver waits before it speeds up: {out:?}"
    );
}

#[test]
fn two_uavs_each_on_the_way_to_a_column_past_the_other_s_do_not_wait_for_each_other() {
    let mut s = station();
    let (a, b) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let centre = |kind: &TaskKind| match kind {
        TaskKind::Pick { pose, .. } => pose.xy(),
        other => panic!("a pick: {other:?}"),
    };
    // One on its way to a pick, the other to a place.
    let pb = pick_and_engage_a_place(&mut s, 1.5, &b).1.xy();
    let pa = centre(&engage_next(&mut s, 1.5, &a).1);
    assert!(
        pa.distance(pb)
            > 2.0 * airspace::columns::COLUMN_RADIUS_M + s.mission.planner.separation.min_horizontal_m,
        "both columns can be granted: {pa} {pb}"
    );
    let along = (pb - pa).normalize();
    // Both low enough to pass through the other's column: the one bound for the pick flies
    // under the corridor its task gives, as a UAV sent round another does.
    let (za, zb) = (5.0, 3.0);
    for (agent, z) in [(&a, za), (&b, zb)] {
        let leg = s
            .agents
            .get_mut(agent)
            .and_then(|r| r.leg.as_mut())
            .expect("a leg");
        leg.altitude_m = z;
    }
    // Each is granted its column from 5 m off, on the far side from the other's; then each is
    // found waiting 6 m beyond the other's column, on the line through both (sent aside, say):
    // its way to its own column passes straight through the other's.
    let report = |s: &mut GroundStation, now: f64, at_a: glam::DVec2, at_b: glam::DVec2| {
        s.handle(now, moving(&a, at_a.extend(za), DVec3::ZERO));
        s.handle(now, moving(&b, at_b.extend(zb), DVec3::ZERO));
        s.tick(now);
    };
    report(&mut s, 2.0, pa - along * 5.0, pb + along * 5.0);
    for k in 0..8 {
        report(
            &mut s,
            2.5 + 0.5 * f64::from(k),
            pb + along * 6.0,
            pa - along * 6.0,
        );
    }
    let granted = |agent: &AgentId| s.columns().iter().any(|c| c.agent == *agent && !c.entered);
    assert!(granted(&a) && granted(&b), "{:?}", s.columns());
    one_of_two_gives_way(&s, &a, &b);
}

#[test]
fn of_two_uavs_giving_way_only_one_goes_on_when_their_ways_would_meet() {
    let mut s = station();
    // Both give way. uav1 (first by right of way: no loads, so by name) waits on the 8 m
    // corridor, its leg west; uav2 waits 3.4 m up, 4.7 m along and 1.3 m aside of that leg, to
    // climb to the same corridor where it is.
    let (first, second) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let at_first = DVec3::new(4.7, -1.3, 8.0);
    let at_second = DVec3::new(0.0, 0.0, 3.4);
    for (agent, other, at, to) in [
        (&first, &second, at_first, glam::DVec2::new(-30.0, -1.3)),
        (&second, &first, at_second, glam::DVec2::new(0.0, 30.0)),
    ] {
        let record = s.agents.get_mut(agent).expect("on the roster");
        record.mode = Mode::Yielding { to: other.clone() };
        record.leg = leg_at_8_m(at.truncate(), to);
    }
    s.handle(1.0, moving(&first, at_first, DVec3::ZERO));
    s.handle(1.0, moving(&second, at_second, DVec3::ZERO));
    let out = s.tick(1.0);
    let resumed = |agent: &AgentId| {
        out.iter()
            .any(|e| e.to == *agent && matches!(e.message, ToVehicle::Command(Command::Resume)))
    };
    assert!(resumed(&first), "{out:?}");
    assert!(!resumed(&second), "its climb meets the other's cruise: {out:?}");
}

#[test]
fn two_uavs_each_inside_its_column_on_the_way_through_the_other_s_do_not_wait_for_each_other() {
    let mut s = station();
    // A horizon long enough that each, at cruise, reaches the other's column 30 m off.
    s.mission.planner.separation.horizon_secs = 10.0;
    let (a, b) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let pb = pick_and_engage_a_place(&mut s, 1.5, &b).1.xy();
    let TaskKind::Pick { pose, .. } = engage_next(&mut s, 1.5, &a).1 else {
        panic!("a pick")
    };
    let pa = pose.xy();
    let along = (pb - pa).normalize();
    // Low inside its column each, then given its next leg straight through the other's.
    for now in [2.0, 2.5] {
        s.handle(now, moving(&a, pa.extend(1.0), DVec3::ZERO));
        s.handle(now, moving(&b, pb.extend(1.5), DVec3::ZERO));
        s.tick(now);
    }
    for (agent, to, z) in [(&a, pb + along * 10.0, 5.0), (&b, pa - along * 10.0, 3.0)] {
        let leg = s
            .agents
            .get_mut(agent)
            .and_then(|r| r.leg.as_mut())
            .expect("a leg");
        (leg.to_m, leg.altitude_m) = (to, z);
    }
    for k in 0..8 {
        let now = 3.0 + 0.5 * f64::from(k);
        s.handle(now, moving(&a, pa.extend(1.0), DVec3::ZERO));
        s.handle(now, moving(&b, pb.extend(1.5), DVec3::ZERO));
        s.tick(now);
    }
    let inside = |agent: &AgentId| s.columns().iter().any(|c| c.agent == *agent && c.entered);
    assert!(inside(&a) && inside(&b), "{:?}", s.columns());
    one_of_two_gives_way(&s, &a, &b);
}

#[test]
fn a_uav_waiting_low_with_no_slot_for_its_brick_is_moved_out_of_the_column_of_one_with_work() {
    // Seed 39: uav3 picked a brick whose slots wait for other layers and stayed low beside the
    // pile with no task; uav2, sent to pick 3.3 m away, waited before its column for uav3 to
    // leave, and uav3, let through the column to break the circle, had nowhere to go.
    let mut s = station();
    let (worker, idle) = (AgentId::new("uav2"), AgentId::new("uav3"));
    let (_, kind) = engage_next(&mut s, 1.0, &worker);
    let TaskKind::Pick { pose, corridor_m, .. } = kind else {
        panic!("{kind:?}")
    };
    let target = pose.xy();
    give_a_blue_brick(&mut s, &idle);
    assert!(s.tasks.live(&idle).is_none());
    let low = (target + glam::DVec2::new(2.8, 1.6)).extend(0.5);
    let short = (target - glam::DVec2::new(2.0, 0.0)).extend(corridor_m.unwrap_or(8.0));
    let laden = |p: DVec3| reporting(&idle, p, DVec3::ZERO, vec![Colour::Blue]);
    let mut hold = None;
    for k in 0..10 {
        let now = 2.0 + 0.1 * f64::from(k);
        s.handle(now, laden(low));
        s.handle(now, moving(&worker, short, DVec3::ZERO));
        for e in s.tick(now) {
            if let (true, ToVehicle::Command(Command::Yield { hold_at_m, .. })) = (e.to == idle, &e.message) {
                hold = hold.or(*hold_at_m);
            }
        }
    }
    assert!(
        matches!(s.agents[&worker].mode, Mode::Yielding { .. }),
        "uav2 may not go down with uav3 beside its target"
    );
    let hold = hold.expect("the idle UAV is told to give way, with a point to wait at");
    let column = s.columns().iter().find(|c| c.agent == worker).cloned().unwrap();
    let params = s.mission.planner.separation.clone();
    assert!(
        column.clear_of(hold, &params, 0.0),
        "{hold} is in uav2's column {column:?}"
    );
    assert!(
        hold.z >= airspace::waiting::ESCAPE_MIN_Z_M,
        "laden, it waits above the piles: {hold}"
    );
    // Once there, both go on: uav3 waits on without a task, uav2 goes down.
    let resumed = resumed_within(&mut s, &worker, 3.0, 20, |s, now| {
        s.handle(now, laden(hold));
        s.handle(now, moving(&worker, short, DVec3::ZERO));
    });
    assert!(resumed, "uav2 goes on once uav3 is out of its column");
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

#[test]
fn a_uav_low_under_one_passing_in_a_corridor_is_not_sent_up_into_it_to_give_way() {
    // Seed 1: uav2 waited 0.57 m up with a brick and no slot ready for it; uav3 set off in the
    // 3 m corridor over it, 2.4 m higher, just inside the box. uav2 had to give way, and was sent to
    // wait at 3 m (a laden UAV waits no lower), climbing into uav3's way: 1.13 m.
    let mut s = station();
    let (low, mover) = (AgentId::new("uav2"), AgentId::new("uav3"));
    let (_, kind) = engage_next(&mut s, 1.0, &mover);
    assert!(matches!(kind, TaskKind::Pick { .. }), "{kind:?}");
    s.agents.get_mut(&mover).unwrap().leg = Some(crate::corridor::Leg {
        from_m: glam::DVec2::new(3.0, 31.4),
        to_m: glam::DVec2::new(35.0, 31.0),
        altitude_m: 3.0,
    });
    let params = s.mission.planner.separation.clone();
    let mut hold = None;
    for k in 0..5 {
        let now = 2.0 + 0.1 * f64::from(k);
        s.handle(
            now,
            reporting(
                &low,
                DVec3::new(8.1, 30.8, 0.57),
                DVec3::ZERO,
                vec![Colour::Green],
            ),
        );
        s.handle(
            now,
            moving(&mover, DVec3::new(3.2, 31.4, 2.95), DVec3::new(2.0, 0.0, 0.0)),
        );
        for e in s.tick(now) {
            if let (true, ToVehicle::Command(Command::Yield { hold_at_m, .. })) = (e.to == low, &e.message) {
                hold = Some(*hold_at_m);
            }
        }
    }
    let hold = hold.expect("uav2 is in uav3's box and gives way");
    // It waits where it is, or somewhere that keeps it below the corridor's box.
    if let Some(at) = hold {
        assert!(
            at.z <= 3.0 - params.min_vertical_m,
            "sent up into the corridor: {at}"
        );
    }
}

#[test]
fn a_uav_waiting_in_the_air_with_no_task_gives_way_to_one_climbing_out_before_it_cruises() {
    // Seed 51: uav3, waiting 3 m up with a brick and no slot for it, stood on the way uav1 set
    // off along at that height. uav1's velocity, straight up as it climbed to its corridor,
    // showed it coming only once it cruised, 2.7 m away; uav3 found nowhere to go that late,
    // and they came within 0.82 m.
    let mut s = station();
    let (worker, idle) = (AgentId::new("uav1"), AgentId::new("uav3"));
    let (slot, _) = pick_and_engage_a_place(&mut s, 2.0, &worker);
    let colour = s.dashboard().slot(slot).colour;
    let leg = s.agents[&worker].leg.unwrap();
    let along = (leg.to_m - leg.from_m).normalize();
    give_a_blue_brick(&mut s, &idle);
    assert!(s.tasks.live(&idle).is_none());
    let report = |agent: &AgentId, p: DVec3, v: DVec3, colour: Colour| reporting(agent, p, v, vec![colour]);
    // uav1 climbs at 1.5 m/s from 1 m up where its leg starts; uav3 hovers 4.5 m along the
    // leg at its corridor's height.
    let climbing = leg.from_m.extend(1.0);
    let waiting = (leg.from_m + along * 4.5).extend(leg.altitude_m);
    let (mut hold, mut worker_stopped) = (None, false);
    for k in 0..5 {
        let now = 3.0 + 0.1 * f64::from(k);
        s.handle(now, report(&worker, climbing, DVec3::Z * 1.5, colour));
        s.handle(now, report(&idle, waiting, DVec3::ZERO, Colour::Blue));
        for e in s.tick(now) {
            match (&e.message, e.to == idle) {
                (ToVehicle::Command(Command::Yield { to, hold_at_m }), true) => {
                    assert_eq!(to, &worker);
                    hold = hold.or(*hold_at_m);
                }
                (ToVehicle::Command(Command::Yield { .. }), false) => worker_stopped = true,
                _ => {}
            }
        }
    }
    let hold = hold.expect("uav3 gives way, with a point to wait at, while uav1 still climbs");
    assert!(!worker_stopped, "uav1, with work, keeps its right of way");
    // Out of the way uav1 will fly: off its leg at the corridor, by the box and its spare.
    let p = s.mission.planner.separation.clone();
    let off = hold.truncate() - leg.from_m;
    let across = (off - along * off.dot(along)).length();
    assert!(
        across >= p.min_horizontal_m || (hold.z - leg.altitude_m).abs() >= p.min_vertical_m,
        "{hold} is {across:.2} m off the leg"
    );
    // There, it waits on without a task: nothing stops it any longer.
    let resumed = resumed_within(&mut s, &idle, 4.0, 10, |s, now| {
        s.handle(now, report(&worker, climbing, DVec3::Z * 1.5, colour));
        s.handle(now, report(&idle, hold, DVec3::ZERO, Colour::Blue));
    });
    assert!(resumed, "uav3 is let go once out of uav1's way");
}

#[test]
fn a_uav_arriving_at_speed_is_stopped_far_enough_out_to_brake_before_a_column_another_holds() {
    // Seed 3: uav3, arriving at the UAV pile at 4 m/s, was gated from its target beside uav2's
    // column 4.25 m from uav2, braked 3.4 m on, and came within 1.84 m of uav2 climbing out.
    let (mut s, uav2, target, corridor, _) = a_pick_beside_a_held_column();
    // 6 m short of its target, in its corridor: at rest there it may still come on to the
    // gate, 4 m out; at 4 m/s it could not stop before it, and is gated now.
    let short = (target - glam::DVec2::new(6.0, 0.0)).extend(corridor);
    let gated = |s: &mut GroundStation, now: f64, v: DVec3| {
        s.handle(now, moving(&uav2, short, v));
        s.update_columns(now)
            .iter()
            .any(|gate| gate.agent == uav2 && gate.blocker.0 == "uav1")
    };
    assert!(!gated(&mut s, 2.0, DVec3::ZERO), "6 m out, at rest: not yet");
    assert!(
        gated(&mut s, 2.1, DVec3::new(4.0, 0.0, 0.0)),
        "6 m out at 4 m/s: it brakes 3.2 m, inside the 4 m gate"
    );
}

#[test]
fn a_lost_uav_holds_where_it_was_last_heard_and_nobody_flies_into_it() {
    // uav2 last heard hovering 4 m ahead of where uav1, heard later, flies east at 3 m/s.
    let (s, out) = lost_with_another_near(
        None,
        DVec3::new(24.0, 20.0, 5.0),
        DVec3::ZERO,
        DVec3::new(20.0, 20.0, 5.0),
        DVec3::new(3.0, 0.0, 0.0),
    );
    let uav2 = AgentId::new("uav2");
    assert!(
        s.events()
            .iter()
            .any(|e| e.agent.as_ref() == Some(&uav2) && matches!(e.kind, EventKind::AgentLost { .. }))
    );
    // The lost UAV cannot give way, and holds where it is: the other gives way to it.
    assert!(told_to_give_way_to(&out, "uav1", "uav2"), "{out:?}");
    // Every vehicle on the roster hears the station's heartbeat, the lost one too.
    let beats = s.heartbeats();
    assert!(beats.iter().all(|e| e.message == ToVehicle::Heartbeat));
    assert!(beats.iter().any(|e| e.to == uav2) && beats.len() == s.mission.vehicles.len());
}

/// uav2 heard at 1 s at `at`, moving at `v`, flying `leg` if any; then, heard later, uav1 at
/// `other` moving at `w`, by when uav2 is lost. What the station sends on that tick.
fn lost_with_another_near(
    leg: Option<crate::corridor::Leg>,
    at: DVec3,
    v: DVec3,
    other: DVec3,
    w: DVec3,
) -> (GroundStation, Vec<Envelope>) {
    let mut s = station();
    let (uav1, uav2) = (AgentId::new("uav1"), AgentId::new("uav2"));
    s.agents.get_mut(&uav2).expect("on the roster").leg = leg;
    s.handle(1.0, moving(&uav2, at, v));
    let now = 1.0 + s.mission.planner.heartbeat_timeout_secs + 1.0;
    s.handle(now, moving(&uav1, other, w));
    let out = s.tick(now);
    assert!(
        matches!(s.agents()[&uav2].link, Link::Lost { .. }),
        "{:?}",
        s.agents()[&uav2].link
    );
    (s, out)
}

fn told_to_give_way_to(out: &[Envelope], agent: &str, to: &str) -> bool {
    out.iter().any(|e| {
        e.to.0 == agent && matches!(&e.message, ToVehicle::Command(Command::Yield { to: t, .. }) if t.0 == to)
    })
}

#[test]
fn a_lost_uav_may_have_flown_on_along_its_leg_and_nobody_flies_where_it_may_be() {
    // uav2 last heard at 8 m at the start of its leg east, turning onto it: its velocity still
    // points north. uav1 flies south across the leg 10 m further on, at that height, where the
    // lost UAV may be by now.
    let leg = leg_at_8_m(glam::DVec2::new(12.0, 20.0), glam::DVec2::new(40.0, 20.0));
    let (at, v) = (DVec3::new(12.0, 20.0, 8.0), DVec3::new(0.0, 3.0, 0.0));
    let (other, w) = (DVec3::new(22.0, 24.0, 8.0), DVec3::new(0.0, -2.0, 0.0));
    let (s, out) = lost_with_another_near(leg, at, v, other, w);
    assert!(
        told_to_give_way_to(&out, "uav1", "uav2"),
        "{out:?} {:?}",
        s.agents()[&AgentId::new("uav2")].link
    );
    // Judged by its velocity alone, the way there would have been clear.
    let (_, out) = lost_with_another_near(None, at, v, other, w);
    assert!(!told_to_give_way_to(&out, "uav1", "uav2"), "{out:?}");
}

#[test]
fn a_lost_uav_keeps_its_column_until_it_is_heard_again() {
    let (mut s, _) = lost_with_another_near(
        None,
        DVec3::new(11.0, 31.0, 8.0),
        DVec3::ZERO,
        DVec3::new(30.0, 10.0, 8.0),
        DVec3::ZERO,
    );
    let uav2 = AgentId::new("uav2");
    // Granted over its pick just before it fell silent, and not yet entered as far as the
    // station knows: it may have gone down into it since.
    s.columns.push(Column {
        agent: uav2.clone(),
        centre_m: glam::DVec2::new(11.0, 31.0),
        top_m: 8.0,
        entered: false,
        idle_since: None,
        growing_to_m: None,
    });
    let held = |s: &GroundStation| s.columns().iter().any(|c| c.agent == uav2);
    for t in [6.0, 20.0, 60.0] {
        s.tick(t);
        assert!(held(&s), "at {t} s");
    }
    // Heard again, away from it and with no work there: given back.
    s.handle(61.0, moving(&uav2, DVec3::new(20.0, 20.0, 8.0), DVec3::ZERO));
    s.tick(61.5);
    assert!(!held(&s));
}

/// uav2 hovers at 8 m at (20, 30), given a task with a leg south, while uav1 cruises west at
/// that height at 4 m/s from `cruiser_at`: what the station sends on that tick.
fn setting_off_with_a_cruiser_at(cruiser_at: DVec3) -> Vec<Envelope> {
    let mut s = station();
    let (cruiser, starter) = (AgentId::new("uav1"), AgentId::new("uav2"));
    let (task, _) = engage_next(&mut s, 1.0, &starter);
    assert!(s.tasks().live(&starter).is_some_and(|t| t.id == task));
    s.agents.get_mut(&starter).expect("on the roster").leg =
        leg_at_8_m(glam::DVec2::new(20.0, 30.0), glam::DVec2::new(20.0, 10.0));
    s.handle(2.0, moving(&starter, DVec3::new(20.0, 30.0, 8.0), DVec3::ZERO));
    s.handle(2.0, moving(&cruiser, cruiser_at, DVec3::new(-4.0, 0.0, 0.0)));
    s.tick(2.0)
}

#[test]
fn a_uav_setting_off_on_a_new_leg_gives_way_before_it_speeds_up_across_a_cruising_one() {
    // uav1 8 m south and 8 m east: flown as it will fly, uav2's way meets uav1's in about 2 s.
    // Judged by its velocity (none yet), uav2 stays where it is, 8 m off uav1's way.
    let out = setting_off_with_a_cruiser_at(DVec3::new(28.0, 22.0, 8.0));
    assert!(told_to_give_way_to(&out, "uav2", "uav1"), "{out:?}");
    // One further off, whose way its own does not meet within the horizon, does not stop it.
    let out = setting_off_with_a_cruiser_at(DVec3::new(48.0, 22.0, 8.0));
    assert!(!told_to_give_way_to(&out, "uav2", "uav1"), "{out:?}");
}

#[test]
fn a_uav_setting_off_gives_way_to_where_a_lost_one_may_be_before_it_speeds_up() {
    // uav2 last heard hovering at 5.5 m; uav1, given work with a leg east at that height from
    // 7 m short of it and 2 m aside, has not set off yet. (Seed 4 of the fault schedule:
    // judged by its velocity, uav1 was told to give way only once it flew at 3 m/s, and came
    // within 1.04 m of uav3, lost and holding.)
    let mut s = station();
    let (uav1, uav2) = (AgentId::new("uav1"), AgentId::new("uav2"));
    s.handle(1.0, moving(&uav2, DVec3::new(20.0, 31.0, 5.5), DVec3::ZERO));
    let now = 1.0 + s.mission.planner.heartbeat_timeout_secs + 1.0;
    engage_next(&mut s, now, &uav1);
    s.agents.get_mut(&uav1).expect("on the roster").leg = Some(crate::corridor::Leg {
        from_m: glam::DVec2::new(13.0, 29.0),
        to_m: glam::DVec2::new(40.0, 29.0),
        altitude_m: 5.5,
    });
    s.handle(now, moving(&uav1, DVec3::new(13.0, 29.0, 5.5), DVec3::ZERO));
    let out = s.tick(now);
    assert!(matches!(s.agents()[&uav2].link, Link::Lost { .. }));
    assert!(told_to_give_way_to(&out, "uav1", "uav2"), "{out:?}");
}
