//! Separation: who gives way to whom, where a UAV waits, ways flown as UAVs fly them, and where
//! a lost UAV may be.

use super::*;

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
