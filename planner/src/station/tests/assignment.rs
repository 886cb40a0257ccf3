//! Assignment: the scheduler's picks and places, exploration first, and a UGV's trip loads.

use super::*;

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
