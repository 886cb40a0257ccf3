//! UAVs on the UGV wall, where the rules let them: only once their own wall has nothing open,
//! never in a UGV arm's space, and never for the run a UGV brought bricks for.

use super::*;

/// A station whose UAV wall is laid, with UAVs allowed on the UGV wall or not.
fn uav_wall_laid(uavs_may_lay_ugv_wall: bool) -> GroundStation {
    let mut m = Mission::default();
    m.rules.uavs_may_lay_ugv_wall = uavs_may_lay_ugv_wall;
    uav_wall_laid_in(m)
}

/// What `agent` is given when it asks at `now`.
fn asks(s: &mut GroundStation, now: f64, agent: &AgentId) -> ToVehicle {
    let out = s.handle(now, ToStation::TaskQuery { agent: agent.clone() });
    out.first().map(|e| e.message.clone()).unwrap()
}

#[test]
fn a_uav_helps_on_the_ugv_wall_only_where_the_rules_let_it_and_its_own_is_laid() {
    let uav = AgentId::new("uav1");
    let mut s = uav_wall_laid(false);
    let given = asks(&mut s, 2.0, &uav);
    assert!(
        !matches!(
            given,
            ToVehicle::Assign {
                kind: TaskKind::Pick { .. },
                ..
            }
        ),
        "the challenge's rule: nothing left on its wall, it picks nothing: {given:?}"
    );

    let mut s = uav_wall_laid(true);
    let ToVehicle::Assign {
        kind: TaskKind::Pick { spot, .. },
        ..
    } = asks(&mut s, 2.0, &uav)
    else {
        panic!("a pick for the UGV wall");
    };
    assert_eq!(s.dashboard().spot(spot).spot.pile, WallKind::Ugv);

    // While a slot of its own wall is open again, it works there.
    let mut s = uav_wall_laid(true);
    let first = s
        .dashboard
        .slots
        .iter()
        .position(|s| s.wall == WallKind::Uav)
        .unwrap();
    s.dashboard.slots[first].status = SlotStatus::Open;
    let ToVehicle::Assign {
        kind: TaskKind::Pick { spot, .. },
        ..
    } = asks(&mut s, 2.0, &uav)
    else {
        panic!("a pick for its own wall");
    };
    assert_eq!(s.dashboard().spot(spot).spot.pile, WallKind::Uav);
}

#[test]
fn a_helping_uav_picks_nowhere_in_the_space_a_working_ugvs_arm_may_sweep() {
    let (uav, ugv) = (AgentId::new("uav1"), AgentId::new("ugv1"));
    let mut s = uav_wall_laid(true);
    let (_, kind) = engage_next(&mut s, 2.0, &ugv);
    let TaskKind::Pick { pose, .. } = kind else {
        panic!("the UGV picks first: {kind:?}");
    };
    // The UGV stands at its stand-off, beside the brick.
    s.handle(
        2.5,
        moving(&ugv, pose.p_m - DVec3::new(0.0, 1.0, 0.0), DVec3::ZERO),
    );
    let space = s.arm_space;
    assert!(space.round_target_m > space.round_chassis_m && space.round_chassis_m > 2.0);
    match asks(&mut s, 3.0, &uav) {
        ToVehicle::Assign {
            kind: TaskKind::Pick { spot, .. },
            ..
        } => {
            let at = s.dashboard().spot(spot).pose.p_m.truncate();
            assert!(at.distance(pose.p_m.truncate()) >= space.round_target_m);
        }
        other => assert!(matches!(
            other,
            ToVehicle::NoTask { .. } | ToVehicle::Assign { .. }
        )),
    }
    // Without the UGV at work, the same UAV would have picked inside that space: the UGV pile
    // is compact.
    let mut alone = uav_wall_laid(true);
    let ToVehicle::Assign {
        kind: TaskKind::Pick { spot, .. },
        ..
    } = asks(&mut alone, 3.0, &uav)
    else {
        panic!("a pick at the UGV pile");
    };
    let at = alone.dashboard().spot(spot).pose.p_m.truncate();
    assert!(at.distance(pose.p_m.truncate()) < space.round_target_m);
}

#[test]
fn a_helping_uav_leaves_the_ugv_the_run_it_brought_bricks_for() {
    let (uav, ugv) = (AgentId::new("uav1"), AgentId::new("ugv1"));
    let mut s = uav_wall_laid(true);
    let kind = do_next_task(&mut s, 2.0, &ugv, None);
    let TaskKind::Pick { colour, .. } = kind else {
        panic!("the UGV picks first: {kind:?}");
    };
    // The UGV drives off to the wall with its brick, out of the pile's way.
    let wall = s
        .dashboard()
        .slots
        .iter()
        .find(|s| s.wall == WallKind::Ugv)
        .unwrap()
        .pose
        .p_m;
    s.handle(5.0, reporting(&ugv, wall, DVec3::ZERO, vec![colour]));
    let claimed = s
        .dashboard()
        .slots
        .iter()
        .filter(|sl| sl.wall == WallKind::Ugv && sl.colour == colour)
        .map(|sl| sl.run)
        .collect::<Vec<_>>();
    let ToVehicle::Assign {
        kind: TaskKind::Pick { colour: helping, .. },
        ..
    } = asks(&mut s, 6.0, &uav)
    else {
        panic!("the other run is free");
    };
    let runs_wanting = |c: Colour| {
        s.dashboard()
            .slots
            .iter()
            .filter(|sl| sl.wall == WallKind::Ugv && sl.colour == c)
            .map(|sl| sl.run)
            .collect::<Vec<_>>()
    };
    assert!(
        runs_wanting(helping).iter().all(|r| !claimed.contains(r)),
        "the UAV fetches {helping:?} for a run the UGV's {colour:?} is not for"
    );
}
