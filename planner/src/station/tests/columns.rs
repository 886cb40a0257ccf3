//! Columns of air over UAV work points: granted, waited for, grown, given back, and circles of
//! UAVs waiting on each other's columns broken.

use super::*;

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
