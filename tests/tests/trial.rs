//! Whole trials in the rigid-body world: the planner drives the onboard autonomy over the link.
//! What these assert is what the physical trial achieves today; see the README for the figures
//! of a full run.

#![allow(clippy::unwrap_used)]

use mason_planner::colour::Colour;
use mason_planner::messages::FailReason;
use mason_planner::mission::{AgentId, Mission};
use mason_planner::station::EventKind;
use mason_sim::scoring;
use mason_sim::{Fault, Frame, Trial, World};

fn run(mission: &Mission, faults: Vec<Fault>, secs: f64) -> (Trial, mason_sim::TrialReport) {
    let mut trial = Trial::new(mission, faults).unwrap();
    let report = trial.run(secs, |_| {}).unwrap();
    (trial, report)
}

#[test]
fn the_same_seed_twice_gives_the_identical_report_and_state_trace() {
    let trace = || {
        let mut trial = Trial::new(&Mission::default(), Vec::new()).unwrap();
        let mut hashes = Vec::new();
        let report = trial
            .run(90.0, |t| {
                if t.world().steps() % 200 == 0 {
                    hashes.push(t.world().state_hash());
                }
            })
            .unwrap();
        (hashes, serde_json::to_string(&report).unwrap())
    };
    let (a, ra) = trace();
    let (b, rb) = trace();
    assert_eq!(a.len(), b.len());
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    // And a different seed is a different run.
    let mut m = Mission::default();
    m.seed += 1;
    let mut trial = Trial::new(&m, Vec::new()).unwrap();
    let mut other = Vec::new();
    trial
        .run(90.0, |t| {
            if t.world().steps() % 200 == 0 {
                other.push(t.world().state_hash());
            }
        })
        .unwrap();
    assert_ne!(a, other);
}

#[test]
fn the_trial_explores_then_lays_bricks_with_the_ledger_balanced() {
    let (trial, report) = run(&Mission::default(), Vec::new(), 300.0);
    let events = trial.station().events();
    let discovered = events
        .iter()
        .filter(|e| matches!(e.kind, mason_planner::station::EventKind::Discovered { .. }))
        .count();
    assert_eq!(discovered, 4, "exploration finds both piles and both walls");
    assert!(report.placed_uav_wall >= 8, "{report:#?}");
    assert!(report.points > 0.0);
    assert_eq!(report.ledger.total(), 91);
    // The placements that count are within the scoring tolerance.
    assert!(
        report.placement_errors.max_position_m <= trial.world().mission().rules.scoring.position_tolerance_m
    );
    // Every UAV-wall brick the station saw completed is in the ledger as placed or dropped
    // near the wall; none is counted twice (the ledger check runs every step).
    assert!(report.ledger.placed as usize >= report.placed_uav_wall + report.placed_ugv_wall);
}

#[test]
fn faults_fire_and_the_station_handles_each() {
    let agent = AgentId::new;
    let faults = vec![
        Fault::CommLoss {
            agent: agent("uav3"),
            from_secs: 40.0,
            to_secs: 100.0,
        },
        Fault::AttachFail {
            agent: agent("uav1"),
            nth: 1,
        },
        Fault::Crash {
            agent: agent("uav2"),
            at_secs: 120.0,
            reboot_secs: 20.0,
        },
    ];
    let (_, report) = run(&Mission::default(), faults, 240.0);
    for f in &report.faults {
        assert!(f.fired_at_secs.is_some(), "{:?} never fired", f.fault);
        assert!(
            !f.handled.is_empty(),
            "the station did nothing about {:?}",
            f.fault
        );
    }
    let handled = |i: usize, kind: &str| report.faults[i].handled.iter().any(|h| h == kind);
    assert!(
        handled(0, "AgentLost") && handled(0, "AgentReinstated"),
        "{:?}",
        report.faults[0]
    );
    assert!(handled(1, "PickFailed"), "{:?}", report.faults[1]);
    assert!(handled(2, "AgentLost"), "{:?}", report.faults[2]);
    assert_eq!(report.ledger.total(), 91);
}

/// The first two UAV slots laid by hand: the right colour in the first, a wrong one (wanted
/// elsewhere in the layer) in the second.
fn lay_two(kind: mason_planner::mission::ScoringKind) -> (World, Vec<mason_planner::layout::Slot>, Colour) {
    let mut m = Mission::default();
    m.rules.scoring.kind = kind;
    let mut world = World::new(&m).unwrap();
    let slots: Vec<_> = world.layout().slots.iter().take(7).cloned().collect();
    let pick =
        |w: &World, c: Colour, skip: usize| w.bricks().iter().filter(|b| b.colour == c).nth(skip).unwrap().id;
    let wrong = slots[2..]
        .iter()
        .map(|s| s.colour)
        .find(|c| *c != slots[1].colour)
        .unwrap();
    let (a, b) = (pick(&world, slots[0].colour, 0), pick(&world, wrong, 5));
    for (id, slot) in [(a, &slots[0]), (b, &slots[1])] {
        world
            .teleport_brick(
                id,
                Frame::yaw(slot.pose.p_m + glam::DVec3::Z * 0.002, slot.pose.yaw_rad),
            )
            .unwrap();
    }
    world.step(1.5).unwrap();
    (world, slots, wrong)
}

#[test]
fn scoring_follows_the_rule_and_measures_each_brick() {
    use mason_planner::mission::ScoringKind;
    let (world, slots, wrong) = lay_two(ScoringKind::SlotAndColour);
    let bricks = &world.mission().bricks;
    let s = scoring::score(&world);
    assert_eq!(
        s.points,
        bricks.get(slots[0].colour).points(slots[0].wall),
        "{:?}",
        &s.slots[..2]
    );
    assert_eq!(s.uav_wall.placed, 2);
    assert_eq!(s.errors.bricks, 2);
    assert!(s.errors.max_position_m < 0.02, "{:?}", s.errors);
    assert!(s.errors.max_yaw_deg < 2.0, "{:?}", s.errors);
    assert_eq!(s.max_points, 291.0);
    // Colour in layer: the misplaced brick fills a place of its colour in the same layer.
    let (world, slots, wrong2) = lay_two(ScoringKind::ColourInLayer);
    assert_eq!(wrong, wrong2);
    let s = scoring::score(&world);
    let expected =
        bricks.get(slots[0].colour).points(slots[0].wall) + bricks.get(wrong).points(slots[1].wall);
    assert_eq!(s.points, expected, "{:?}", &s.slots[..7]);
}

#[test]
fn a_brick_seen_to_miss_its_slot_is_not_counted_as_laid() {
    use mason_planner::dashboard::SlotStatus;
    let mut mission = Mission::embedded_default().unwrap();
    // A tolerance tighter than the UAVs' placement error (about 2 cm on average), so that some
    // places in the first five minutes miss, and the vehicles see it.
    mission.rules.scoring.position_tolerance_m = 0.015;
    let (trial, report) = run(&mission, Vec::new(), 300.0);
    assert!(report.places_seen_missed >= 1, "{report:#?}");
    let d = trial.station().dashboard();
    let booked = |missed: bool| {
        d.slots
            .iter()
            .filter(|s| matches!(s.status, SlotStatus::Completed { missed_by_m, .. } if missed_by_m.is_some() == missed))
            .map(|s| s.id)
            .collect::<Vec<_>>()
    };
    // A place seen to miss is not booked laid too, nor counted in its vehicle's bricks laid.
    let events = trial.station().events();
    let task_of = |laid: bool| {
        events
            .iter()
            .filter_map(move |e| match e.kind {
                EventKind::Placed { task, .. } if laid => Some(task),
                EventKind::PlaceMissed { task, .. } if !laid => Some(task),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let (laid, missed) = (task_of(true), task_of(false));
    assert_eq!(missed.len(), booked(true).len(), "{events:?}");
    assert!(!missed.iter().any(|t| laid.contains(t)), "{events:?}");
    let laid_by_agents: usize = report.per_agent.values().map(|c| c.placed as usize).sum();
    assert_eq!(laid_by_agents, laid.len(), "{report:#?}");
    // The station's points are those of the bricks laid and not seen to miss.
    let counted: f64 = d
        .slots
        .iter()
        .filter(|s| {
            matches!(
                s.status,
                SlotStatus::Completed {
                    missed_by_m: None,
                    ..
                }
            )
        })
        .map(|s| mission.bricks.get(s.colour).points(s.wall))
        .sum();
    assert!(
        (d.points - counted).abs() < 1e-9,
        "{} against {counted}",
        d.points
    );
    // And the look sees real misses: a slot it saw missed is empty on the wall as scored. It
    // cannot judge every place at this tolerance: it measures the brick from where the vehicle
    // let it go, and misses the ~2 cm by which the vehicle's alignment on its neighbour can be
    // off, so near the tolerance it can judge either way (at the mission's 10 cm the station's
    // picture and the wall agree, held by the fault schedule's trial below).
    let score = scoring::score(trial.world());
    let empty_on_wall = |slot| score.slots.iter().any(|s| s.slot == slot && s.brick.is_none());
    assert!(
        booked(true).into_iter().any(empty_on_wall),
        "seen missed: {:?}; {report:#?}",
        booked(true)
    );
}

/// A whole default trial on `seed`: the closest two flying UAVs come anywhere (true positions),
/// and the closest two come while both are low at a pile or a wall, below the lowest corridor,
/// where each works in the column of air the station reserved for it.
fn whole_trial(seed: u64, faults: Vec<Fault>) -> (Trial, mason_sim::TrialReport, f64) {
    use mason_sim::Vehicle;
    let mut mission = Mission::embedded_default().unwrap();
    mission.seed = seed;
    let low = mission
        .corridors
        .altitudes_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mut trial = Trial::new(&mission, faults).unwrap();
    let mut closest_low = f64::INFINITY;
    let report = trial
        .run(mission.rules.time_limit_secs, |t| {
            let w = t.world();
            let at: Vec<_> = w
                .vehicles()
                .iter()
                .filter_map(|v| match v {
                    Vehicle::Uav(u) => Some(u.frame(w.bodies()).p_m),
                    Vehicle::Ugv(_) => None,
                })
                .filter(|p| p.z > 0.3 && p.z < low)
                .collect();
            for (i, a) in at.iter().enumerate() {
                for b in &at[i + 1..] {
                    closest_low = closest_low.min(a.distance(*b));
                }
            }
        })
        .unwrap();
    (trial, report, closest_low)
}

/// Each vehicle's time breakdown covers the whole trial, and the UGV's shows where its seconds go:
/// driving and the arm's moves.
fn assert_time_accounted(report: &mason_sim::TrialReport) {
    for (agent, counts) in &report.per_agent {
        let total: f64 = counts.secs_by_activity.values().sum();
        assert!(
            (total - report.sim_time_secs).abs() < 0.1,
            "{agent}: {total} s accounted of {} s: {:?}",
            report.sim_time_secs,
            counts.secs_by_activity
        );
    }
    let ugv = &report.per_agent[&AgentId::new("ugv1")].secs_by_activity;
    for stage in ["drive", "arm move", "look at the wall", "look at the pile"] {
        assert!(ugv.get(stage).is_some_and(|s| *s > 10.0), "{stage}: {ugv:?}");
    }
}

/// Keeping apart is not bought by standing still: the UAVs lay their whole wall, every brick in
/// its slot in the pattern's colour, with all its points, inside the 30 minutes, and the
/// station counts it as it stands.
fn assert_whole_uav_wall(seed: u64, trial: &Trial, report: &mason_sim::TrialReport) {
    let mission = trial.world().mission();
    // Keeping apart is not bought by standing still: the UAVs lay their whole wall, every
    // brick in its slot in the pattern's colour, with all its points, inside the 30 minutes.
    let uav = trial.score().uav_wall;
    assert_eq!(
        (uav.placed, uav.points),
        (uav.expected, uav.max_points),
        "seed {seed}: {report:#?}"
    );
    assert!(
        report
            .uav_wall_done_secs
            .is_some_and(|t| t <= mission.rules.time_limit_secs),
        "seed {seed}: the station never saw the UAV wall done: {report:#?}"
    );
    // And the station counts it as it stands: every UAV slot laid in place, none missed or
    // open (its looks after each place agree with the wall).
    let d = trial.station().dashboard();
    let uav_slots: Vec<_> = d
        .slots
        .iter()
        .filter(|s| s.wall == mason_planner::WallKind::Uav)
        .collect();
    assert!(
        uav_slots.iter().all(|s| matches!(
            s.status,
            mason_planner::dashboard::SlotStatus::Completed {
                missed_by_m: None,
                ..
            }
        )),
        "seed {seed}: the station's UAV wall differs from the one standing"
    );
    assert_eq!(trial.world().balance().total(), 91);
}

/// On `seed` the UAVs lay their whole wall in the 30 minutes, and no two flying UAVs come closer
/// than the rule: low at the piles and walls, where each works in the column of air the station
/// reserved for it, nor anywhere else (`docs/figures.md` has the closest approach over a sweep).
fn whole_wall_and_the_rule(seed: u64) {
    let rule = Mission::embedded_default().unwrap().rules.min_uav_separation_m;
    let (trial, report, closest_low) = whole_trial(seed, Vec::new());
    assert_whole_uav_wall(seed, &trial, &report);
    assert_time_accounted(&report);
    assert!(
        closest_low >= rule,
        "seed {seed}: two UAVs low at a pile or wall came {closest_low:.2} m apart: {:?}",
        report.closest_approach
    );
    // The closest approach anywhere is measured and reported.
    assert!(report.min_uav_separation_m.is_finite() && report.closest_approach.is_some());
    assert!(
        report.min_uav_separation_m >= rule,
        "seed {seed}: two flying UAVs came {:.2} m apart: {:?}",
        report.min_uav_separation_m,
        report.closest_approach
    );
}

#[test]
fn uavs_lay_their_whole_wall_and_keep_the_rule_default_seed() {
    whole_wall_and_the_rule(Mission::embedded_default().unwrap().seed);
}

#[test]
fn uavs_lay_their_whole_wall_and_keep_the_rule_seed_2() {
    whole_wall_and_the_rule(2);
}

/// Seed 4 lost the rule at 1.61 m when a UAV sent to a new waiting point flew past another at
/// rest on the way; with only that fixed, at 1.31 m when a UAV told to wait elsewhere was sent
/// on toward the traffic (its new point chosen from the track it would resume).
#[test]
fn uavs_lay_their_whole_wall_and_keep_the_rule_seed_4() {
    whole_wall_and_the_rule(4);
}

/// Seed 36 once stalled the UAVs from 358 s to the end (13 of 46 laid): two UAVs giving way,
/// each beside the other's column, each just inside the wider margin a stopped UAV keeps.
#[test]
fn uavs_lay_their_whole_wall_and_keep_the_rule_seed_36() {
    whole_wall_and_the_rule(36);
}

/// The issue's fault schedule (`assets/faults/issue.toml`) over a whole default trial: a 60 s
/// comm loss of uav3 from 300 s, uav1's second pick failing, uav2's second place slipping and
/// uav1 crashing at 500 s. Each fires and the station handles it; the lost UAV holds where
/// it is (its lost-link failsafe) and the others keep the rule clear of it; and the trial goes
/// on to the end with the ledger balanced and no brick counted twice. The UAV wall is laid
/// but for the slots seen missed, those unfillable for want of bricks of their colour, and
/// those given up where the slipped brick came to rest propped (and those above it); and the
/// station's picture of the walls is right at every slot.
/// The schedule `mason run --faults` reads from `assets/faults/issue.toml` (`[[fault]]` tables).
fn issue_faults() -> Vec<Fault> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/faults/issue.toml");
    let script: std::collections::BTreeMap<String, Vec<Fault>> =
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    script["fault"].clone()
}

/// The issue's fault schedule on seeds where, before the station kept clear of wherever a lost
/// UAV may be, UAVs came within 0.51 to 1.11 m of each other: of uav3, lost and holding where
/// it had flown on after a turn (seed 27) or gone down into its column (seed 20), or where
/// another set off towards it, judged by its velocity while still slow (seed 4); or just after
/// uav3 was heard again and set off across another's way (seed 8). The rule holds now, and the
/// trial goes on to the end with the ledger whole.
#[test]
fn under_the_issue_s_fault_schedule_nobody_flies_into_a_lost_uav_on_other_seeds_either() {
    let rule = Mission::embedded_default().unwrap().rules.min_uav_separation_m;
    for seed in [4, 8, 20, 27] {
        let (_, report, _) = whole_trial(seed, issue_faults());
        assert!(
            report.min_uav_separation_m >= rule,
            "seed {seed}: {:.2} m: {:?}",
            report.min_uav_separation_m,
            report.closest_approach
        );
        assert_eq!(report.ledger.total(), 91, "seed {seed}");
        assert!(
            report.faults.iter().all(|f| f.fired_at_secs.is_some()),
            "seed {seed}"
        );
    }
}

#[test]
fn a_comm_loss_a_failed_pick_and_place_and_a_crash_are_handled_and_the_trial_goes_on() {
    let agent = AgentId::new;
    let faults = issue_faults();
    assert!(matches!(
        faults.as_slice(),
        [
            Fault::CommLoss { .. },
            Fault::AttachFail { .. },
            Fault::PlaceSlip { .. },
            Fault::Crash { .. }
        ]
    ));
    let mission = Mission::embedded_default().unwrap();
    let rule = mission.rules.min_uav_separation_m;
    // The closest any UAV comes to uav3 from its loss until it is heard again and told what
    // to do (its task taken back, 5 s after the link is back).
    let uav3 = agent("uav3");
    let mut closest_to_lost = f64::INFINITY;
    let mut trial = Trial::new(&mission, faults).unwrap();
    let report = trial
        .run(mission.rules.time_limit_secs, |t| {
            let w = t.world();
            if !(300.0..=365.0).contains(&w.time_secs()) {
                return;
            }
            let at = |a: &AgentId| w.vehicle_frame(a).unwrap().p_m;
            let lost = at(&uav3);
            for other in ["uav1", "uav2"].map(AgentId::new) {
                let p = at(&other);
                if p.z > 0.3 {
                    closest_to_lost = closest_to_lost.min(p.distance(lost));
                }
            }
        })
        .unwrap();
    for f in &report.faults {
        assert!(f.fired_at_secs.is_some(), "{:?} never fired", f.fault);
    }
    let handled = |i: usize, kind: &str| report.faults[i].handled.iter().any(|h| h == kind);
    assert!(
        handled(0, "AgentLost") && handled(0, "AgentReinstated"),
        "{:?}",
        report.faults[0]
    );
    assert!(handled(1, "PickFailed"), "{:?}", report.faults[1]);
    assert!(
        handled(2, "PlaceFailed") && handled(2, "BrickDropped"),
        "{:?}",
        report.faults[2]
    );
    assert!(
        handled(3, "AgentLost") && handled(3, "AgentReinstated"),
        "{:?}",
        report.faults[3]
    );
    // Nobody flew into the UAV the station lost: it held where it was, and the others kept
    // the rule's distance from there; nor did any two UAVs lose it later. (Before the station
    // sent the lost task's cancel again, uav3 went on with it once heard, and later, with no
    // task, dodged uav1 over the UAV wall until they came 0.48 m apart.)
    assert!(
        closest_to_lost >= rule,
        "{closest_to_lost:.2} m from the lost uav3"
    );
    assert!(
        report.min_uav_separation_m >= rule,
        "{:.2} m: {:?}",
        report.min_uav_separation_m,
        report.closest_approach
    );
    // Every brick in one place in the ledger, and none counted twice on the walls.
    assert_eq!(report.ledger.total(), 91);
    assert!(report.ledger.placed as usize >= report.placed_uav_wall + report.placed_ugv_wall);
    // Every UAV slot is laid, or given up as unfillable once the bricks its colour needs are
    // used up, or given up because the slipped brick came to rest propped askew in it (and
    // with it the slots that rest on it, and those left with no support). None is left open
    // or assigned at the end.
    use mason_planner::dashboard::SlotStatus;
    let station = trial.station();
    let dashboard = station.dashboard();
    let propped: Vec<_> = station
        .events()
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::PlaceFailed {
                slot,
                reason: FailReason::BrickSlipped { in_slot: true, .. },
                ..
            } => Some(slot),
            _ => None,
        })
        .collect();
    let (mut unfillable, mut given_up, mut missed) = (0, 0, 0);
    for s in dashboard
        .slots
        .iter()
        .filter(|s| s.wall == mason_planner::WallKind::Uav)
    {
        match s.status {
            SlotStatus::Completed { missed_by_m, .. } => missed += usize::from(missed_by_m.is_some()),
            SlotStatus::Unfillable => unfillable += 1,
            SlotStatus::GivenUp => {
                given_up += 1;
                let on_given_up = !s.slot.supports.is_empty()
                    && s.slot
                        .supports
                        .iter()
                        .all(|k| dashboard.slot(*k).status == SlotStatus::GivenUp);
                // Beside a propped brick in its layer, or resting on one or on its neighbours.
                let beside = |a: &mason_planner::layout::Slot, b: mason_planner::layout::SlotId| {
                    let b = &dashboard.slot(b).slot;
                    a.wall == b.wall && a.run == b.run && a.layer == b.layer && a.index.abs_diff(b.index) <= 1
                };
                let on_propped = propped.iter().any(|p| {
                    beside(&s.slot, *p)
                        || s.slot
                            .supports
                            .iter()
                            .any(|k| beside(&dashboard.slot(*k).slot, *p))
                });
                assert!(
                    propped.contains(&s.id) || on_given_up || on_propped,
                    "UAV slot {:?} given up with no brick propped in it or under it: {report:#?}",
                    s.id
                );
            }
            ref other => panic!("UAV slot {:?} left {other:?}: {report:#?}", s.id),
        }
    }
    // And the bricks lost to the faults are all that is missing from the wall.
    let lost = report.ledger.dropped as usize + report.places_seen_missed;
    assert!(
        unfillable + propped.len() <= lost,
        "{unfillable} slots unfillable and {} propped for {lost} bricks lost",
        propped.len()
    );
    // What the station believes laid on the UAV wall stands there, and each slot is laid, seen
    // to miss (laid without points) or given up. The UGV wall's picture is not asserted here: on
    // this course the UGV lays a red brick turned 90 degrees (taken off the pile so, its arm
    // camera's heading trusted) and the next one beside it out of its slot, and its look after a
    // place judges the position only; the report counts such slots in `station_view_errors`
    // (docs/design/ugv-deck.md, "Open").
    let uav_view_errors: Vec<_> = trial
        .station_view_errors(&trial.score())
        .into_iter()
        .filter(|slot| dashboard.slot(*slot).wall == mason_planner::WallKind::Uav)
        .collect();
    assert!(uav_view_errors.is_empty(), "{uav_view_errors:?}: {report:#?}");
    assert_eq!(
        report.placed_uav_wall + missed + unfillable + given_up,
        report.expected_uav_wall,
        "{report:#?}"
    );
}

/// With the rule that lets UAVs lay on the UGV wall, they help there once their own wall has
/// nothing open, and never come low into the space the UGV's arm may sweep while it moves (its
/// mount, its reach and the longest brick round the chassis).
#[test]
fn uavs_allowed_on_the_ugv_wall_help_there_and_keep_out_of_the_arms_space() {
    let mut mission = Mission::embedded_default().unwrap();
    mission.rules.uavs_may_lay_ugv_wall = true;
    let (trial, report, space) = watch_arm_space(&mission, mission.rules.time_limit_secs);
    let by_uavs: u32 = trial
        .station()
        .events()
        .iter()
        .filter(|e| e.agent.as_ref().is_some_and(|a| a.to_string().starts_with("uav")))
        .filter_map(|e| match e.kind {
            EventKind::Placed { slot, .. } => Some(slot),
            _ => None,
        })
        .filter(|slot| trial.station().dashboard().slot(*slot).wall == mason_planner::WallKind::Ugv)
        .count() as u32;
    assert!(by_uavs >= 3, "UAVs laid {by_uavs} UGV-wall bricks: {report:#?}");
    assert_eq!(
        report.placed_uav_wall, report.expected_uav_wall,
        "their own wall first"
    );
    space.assert_kept();
}

/// The closest a UAV came, low, to the UGV while its arm moved, against the space the arm may
/// sweep round its chassis.
struct ArmSpaceWatch {
    arm_space_m: f64,
    closest_low_m: f64,
    closest_at: (f64, glam::DVec3, glam::DVec3),
}

impl ArmSpaceWatch {
    fn assert_kept(&self) {
        assert!(
            self.closest_low_m >= self.arm_space_m,
            "a UAV came {:.2} m from the UGV low (its arm's space {:.2} m): at {:.1} s, UAV at {:.2?}, UGV at {:.2?}",
            self.closest_low_m,
            self.arm_space_m,
            self.closest_at.0,
            self.closest_at.1,
            self.closest_at.2
        );
    }
}

/// Runs `mission` for `secs`, watching how close a UAV comes, low enough to meet a brick the
/// arm holds at its highest, to the UGV while its arm moves (not while it drives with the arm
/// folded, nor at the take-off, where the UAVs rise beside the UGV).
fn watch_arm_space(mission: &Mission, secs: f64) -> (Trial, mason_sim::TrialReport, ArmSpaceWatch) {
    use mason_sim::Vehicle;
    let ugv = mission.presets.values().find_map(|m| match m {
        mason_planner::mission::VehicleModel::Ugv(u) => Some(u.clone()),
        mason_planner::mission::VehicleModel::Uav(_) => None,
    });
    let ugv = ugv.unwrap();
    let longest_m = Colour::ALL
        .iter()
        .map(|c| mission.bricks.get(*c).length_m)
        .fold(0.0, f64::max);
    let mut watch = ArmSpaceWatch {
        arm_space_m: ugv.arm.mount_xyz_m.truncate().length() + ugv.arm.reach_m + longest_m,
        closest_low_m: f64::INFINITY,
        closest_at: (0.0, glam::DVec3::ZERO, glam::DVec3::ZERO),
    };
    let low_m = ugv.arm.mount_xyz_m.z + ugv.arm.reach_m + 0.5;
    let mut trial = Trial::new(mission, Vec::new()).unwrap();
    let report = trial
        .run(secs, |t| {
            let w = t.world();
            let ugv1 = AgentId::new("ugv1");
            if !w.arm_moving(&ugv1).unwrap() {
                return;
            }
            let ugv_at = w.vehicle_frame(&ugv1).unwrap().p_m;
            for v in w.vehicles() {
                if let Vehicle::Uav(u) = v {
                    let p = u.frame(w.bodies()).p_m;
                    if p.z > 0.3 && p.z < low_m {
                        let d = p.truncate().distance(ugv_at.truncate());
                        if d < watch.closest_low_m {
                            watch.closest_low_m = d;
                            watch.closest_at = (w.time_secs(), p, ugv_at);
                        }
                    }
                }
            }
        })
        .unwrap();
    (trial, report, watch)
}

#[test]
fn under_the_drop_zone_uavs_stage_ugv_bricks_that_the_ugv_picks_and_lays_on_two_layouts() {
    use mason_planner::mission::StrategyKind;
    let mut default = Mission::embedded_default().unwrap();
    default.strategy.kind = StrategyKind::DropZone;
    // The UGV's pile, wall and drop zone 4 m further into the arena.
    let mut shifted = default.clone();
    let by = glam::DVec2::new(0.0, 4.0);
    shifted.ugv_pile.centre_m += by;
    shifted.ugv_wall.corner_m += by;
    shifted.strategy.drop_zone.centre_m += by;
    for mission in [default, shifted] {
        let d = mason_planner::validate::validate(&mission);
        assert!(!mason_planner::validate::has_errors(&d), "{d:#?}");
        // The UAVs ferry once their wall is laid, some 20 minutes in: the whole trial.
        let (trial, report, space) = watch_arm_space(&mission, mission.rules.time_limit_secs);
        let staged: u32 = report.per_agent.values().map(|a| a.staged).sum();
        let station = trial.station();
        let from_staging = station
            .events()
            .iter()
            .filter(|e| e.agent == Some(AgentId::new("ugv1")))
            .filter_map(|e| match &e.kind {
                EventKind::Picked { task, .. } => station.tasks().get(*task),
                _ => None,
            })
            .filter(|t| match t.kind {
                mason_planner::messages::TaskKind::Pick { spot, .. } => {
                    station.dashboard().spot(spot).staging.is_some()
                }
                _ => false,
            })
            .count();
        assert!(staged >= 3, "UAVs staged {staged} bricks: {report:#?}");
        assert!(
            from_staging >= 2,
            "the UGV picked {from_staging} from the drop zone: {report:#?}"
        );
        assert!(report.placed_ugv_wall >= 15, "{report:#?}");
        assert_eq!(report.placed_uav_wall, report.expected_uav_wall, "{report:#?}");
        // Not asserted yet: on the default layout the station's picture of the UGV wall ends 2
        // slots off the wall (bricks it believes laid are not), which `none` does not show
        // (docs/design/collaboration.md, "Open").
        space.assert_kept();
    }
}

#[test]
fn a_uav_that_loses_its_link_on_its_way_down_to_a_drop_holds_clear_of_the_wall() {
    use mason_sim::onboard::{Machine, Onboard, TaskInHand};
    // The comm loss begins as uav3 goes down to a drop on the UAV wall (its first after two
    // minutes; seed 13, where the issue's comm loss once caught it so). Held where it was, 2.2 m
    // up, its brick came down on the wall and it fell; it climbs to the observe height over the
    // drop and holds there.
    let mission = Mission {
        seed: 13,
        ..Mission::embedded_default().unwrap()
    };
    let uav3 = AgentId::new("uav3");
    let stage = |o: &Onboard| match (&o.machine, &o.task) {
        (
            Machine::Uav(m),
            Some(TaskInHand {
                kind: mason_planner::messages::TaskKind::Place { .. },
                ..
            }),
        ) => m.stage_name(),
        _ => None,
    };
    let mut trial = Trial::new(&mission, Vec::new()).unwrap();
    // After the look at the reference, the settle over the drop itself.
    let mut looked = false;
    loop {
        let now = trial.time_secs();
        assert!(now < 900.0, "uav3 never went down to a drop");
        let at = trial.onboard().iter().find(|o| o.agent == uav3).and_then(stage);
        looked = (looked || at == Some("look at the reference")) && at.is_some();
        if now > 120.0 && looked && at == Some("settle") {
            break;
        }
        trial.step().unwrap();
    }
    let from = trial.time_secs();
    trial.inject(Fault::CommLoss {
        agent: uav3.clone(),
        from_secs: from,
        to_secs: from + 60.0,
    });
    let mut lowest_in_silence = f64::INFINITY;
    while trial.time_secs() < from + 120.0 {
        trial.step().unwrap();
        let w = trial.world();
        if (from + 10.0..=from + 60.0).contains(&w.time_secs()) {
            lowest_in_silence = lowest_in_silence.min(w.vehicle_frame(&uav3).unwrap().p_m.z);
        }
    }
    assert!(
        lowest_in_silence > 2.8,
        "uav3 came down to {lowest_in_silence:.2} m while its link was lost from {from:.1} s"
    );
    assert!(trial.report().per_agent[&uav3].placed > 0);
}
