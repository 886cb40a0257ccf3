//! The drop zone: UAVs with nothing to lay ferry UGV-pile bricks to its staging spots in the
//! order the UGV wall wants them, the UGV picks them there, and a UAV never stages where the
//! UGV's arm may sweep.

use super::*;
use crate::dashboard::StagingStatus;
use crate::mission::StrategyKind;

/// A station under the drop-zone strategy whose UAV wall is laid.
fn drop_zone_station() -> GroundStation {
    let mut m = Mission::default();
    m.strategy.kind = StrategyKind::DropZone;
    uav_wall_laid_in(m)
}

/// The colours of the UGV wall's open slots in laying order.
fn ugv_wall_order(s: &GroundStation) -> Vec<Colour> {
    let mut open: Vec<_> = s
        .dashboard
        .slots
        .iter()
        .filter(|s| s.wall == WallKind::Ugv && s.status == SlotStatus::Open)
        .collect();
    open.sort_by_key(|s| (s.layer, s.slot.index, s.run));
    open.iter().map(|s| s.colour).collect()
}

#[test]
fn uavs_with_nothing_to_lay_stage_the_bricks_the_ugv_wall_wants_next_and_the_ugv_picks_them_there() {
    let (uav1, uav2, ugv) = (AgentId::new("uav1"), AgentId::new("uav2"), AgentId::new("ugv1"));
    let mut s = drop_zone_station();
    let order = ugv_wall_order(&s);
    let TaskKind::Pick { spot, colour, .. } = do_next_task(&mut s, 2.0, &uav1, None) else {
        panic!("a ferry pick");
    };
    assert_eq!(
        s.dashboard().spot(spot).spot.pile,
        WallKind::Ugv,
        "from the UGV pile"
    );
    assert_eq!(colour, order[0], "the colour the UGV wall wants first");
    let TaskKind::Stage {
        staging,
        colour: staged,
        pose,
        ..
    } = do_next_task(&mut s, 10.0, &uav1, None)
    else {
        panic!("the ferried brick goes to a staging spot");
    };
    assert_eq!(staged, colour);
    let zone = crate::staging::zone_rect(&s.mission.strategy.drop_zone);
    assert!(zone.contains(pose.xy()), "{pose:?} inside the drop zone");
    let StagingStatus::Holding { spot: staged_spot } = s.dashboard().staging_spot(staging).status else {
        panic!("the staging spot holds the brick");
    };
    let record = s.dashboard().spot(staged_spot);
    assert_eq!(
        (record.spot.pile, record.colour, record.staging),
        (WallKind::Ugv, colour, Some(staging))
    );

    // The next UAV ferries the next colour wanted: the first is staged already.
    let TaskKind::Pick { colour: second, .. } = do_next_task(&mut s, 12.0, &uav2, None) else {
        panic!("a second ferry pick");
    };
    assert_eq!(second, order[1]);

    // The UGV picks the staged brick, by far nearer its wall than its pile, and the staging
    // spot is free again once it holds it.
    let TaskKind::Pick { spot, .. } = do_next_task(&mut s, 14.0, &ugv, None) else {
        panic!("the UGV picks");
    };
    assert_eq!(spot, staged_spot, "from the staging spot");
    assert_eq!(s.dashboard().staging_spot(staging).status, StagingStatus::Free);
}

#[test]
fn without_the_drop_zone_a_uav_with_nothing_to_lay_ferries_nothing() {
    let mut s = drop_zone_station();
    s.mission.strategy.kind = StrategyKind::None;
    s.dashboard.staging.clear();
    let given = s.handle(
        2.0,
        ToStation::TaskQuery {
            agent: AgentId::new("uav1"),
        },
    );
    assert!(
        !matches!(
            given.first().map(|e| &e.message),
            Some(ToVehicle::Assign {
                kind: TaskKind::Pick { .. } | TaskKind::Stage { .. },
                ..
            })
        ),
        "{given:?}"
    );
}

#[test]
fn a_uav_stages_nothing_while_the_ugv_picks_in_the_drop_zone() {
    let (uav, ugv) = (AgentId::new("uav1"), AgentId::new("ugv1"));
    let mut s = drop_zone_station();
    do_next_task(&mut s, 2.0, &uav, None);
    do_next_task(&mut s, 10.0, &uav, None);
    // The UGV goes for the staged brick; the UAV comes back with another.
    let (_, kind) = engage_next(&mut s, 14.0, &ugv);
    assert!(matches!(kind, TaskKind::Pick { .. }), "{kind:?}");
    do_next_task(&mut s, 16.0, &uav, None);
    let given = s.handle(30.0, ToStation::TaskQuery { agent: uav.clone() });
    assert!(
        matches!(given.first().map(|e| &e.message), Some(ToVehicle::NoTask { .. })),
        "the whole zone lies in the arm's space round the UGV's target: {given:?}"
    );
}
