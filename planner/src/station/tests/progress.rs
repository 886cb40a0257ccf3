//! Task reports and the dashboard: bricks laid out of place, fallen or slipped, and slots given
//! up.

use super::*;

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
fn a_brick_propped_in_its_slot_gives_up_its_open_neighbours_and_what_rests_on_them() {
    // Propped, the brick rides on a neighbour or over one: nothing laid beside it or on what
    // it reaches lies in its slot (the regression: a brick laid over the propped one's
    // neighbour did not, and the station's picture differed from the wall).
    let (s, slot) = slip(false, true);
    let d = s.dashboard();
    let propped = &d.slot(slot).slot;
    let beside = |a: &crate::layout::Slot, b: &crate::layout::Slot| {
        a.wall == b.wall && a.run == b.run && a.layer == b.layer && a.index.abs_diff(b.index) <= 1
    };
    let reached: Vec<_> = d
        .slots
        .iter()
        .filter(|r| beside(&r.slot, propped))
        .map(|r| r.id)
        .collect();
    assert!(reached.len() >= 2, "a neighbour in the layer: {reached:?}");
    let mut resting = 0;
    for r in &d.slots {
        let on_reached = r.slot.supports.iter().any(|k| reached.contains(k));
        if reached.contains(&r.id) || on_reached {
            assert_eq!(r.status, SlotStatus::GivenUp, "{:?}", r.id);
            resting += usize::from(on_reached);
        }
    }
    assert!(resting > 0, "slots rest on the propped brick or its neighbours");
    // The rest of the wall stays open: only what the brick reaches, and what that leaves
    // with no support at all, is given up.
    for r in d.slots.iter().filter(|r| r.slot.wall == propped.wall) {
        let unsupported = !r.slot.supports.is_empty()
            && r.slot
                .supports
                .iter()
                .all(|k| d.slot(*k).status == SlotStatus::GivenUp);
        let on_reached = r.slot.supports.iter().any(|k| reached.contains(k));
        if !(reached.contains(&r.id) || on_reached || unsupported) {
            assert_eq!(r.status, SlotStatus::Open, "{:?}", r.id);
        }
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
