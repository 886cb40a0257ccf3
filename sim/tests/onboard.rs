//! Each onboard behaviour on its own, driven without the station: a UAV picks and places, the
//! UGV picks onto its deck and places from it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use mason_planner::colour::{Colour, WallKind};
use mason_planner::geometry::Pose3;
use mason_planner::layout::{Layout, SlotId};
use mason_planner::messages::{FailReason, PlaceReference, TaskKind, ToStation};
use mason_planner::mission::{AgentId, Mission, VehicleModel};
use mason_sim::onboard::{ControlSample, Ctx, StageResult, uav::UavMachine, ugv::UgvMachine};
use mason_sim::{
    BlobDetection, BrickState, CameraId, EdgeDetection, Oracle, Perception, PlaceTarget, SimError, World,
};

enum M {
    Uav(UavMachine),
    Ugv(UgvMachine),
}

fn run(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    kind: &TaskKind,
    limit: f64,
) -> (StageResult, f64) {
    let layout = world.layout().clone();
    run_with(world, oracle, m, agent, kind, limit, &layout)
}

/// As [`run`], with the vehicle given `layout` for the wall (the world keeps its own).
fn run_with(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    kind: &TaskKind,
    limit: f64,
    layout: &Layout,
) -> (StageResult, f64) {
    run_checking(world, oracle, m, agent, kind, limit, layout, |_| {})
}

/// As [`run_with`], with `check` called on the machine after every step.
#[allow(clippy::too_many_arguments)]
fn run_checking(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    kind: &TaskKind,
    limit: f64,
    layout: &Layout,
    mut check: impl FnMut(&M),
) -> (StageResult, f64) {
    match m {
        M::Uav(u) => u.start(world, agent, kind).unwrap(),
        M::Ugv(u) => u.start(world, agent, kind).unwrap(),
    }
    let start = world.time_secs();
    let mut control = ControlSample::default();
    loop {
        let now = world.time_secs();
        let r = step_machine(world, oracle, m, agent, kind, layout, &mut control);
        check(m);
        for e in world.drain_events() {
            if matches!(
                e.kind,
                mason_sim::WorldEventKind::TornOff { .. } | mason_sim::WorldEventKind::Released { .. }
            ) {
                eprintln!("{:.2} {:?}", e.time_secs, e.kind);
            }
        }
        if r != StageResult::Running || now - start > limit {
            return (r, now - start);
        }
        world.step(world.step_secs()).unwrap();
    }
}

/// One control step of the machine on `kind`, at the world's time (the world not stepped).
fn step_machine(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    kind: &TaskKind,
    layout: &Layout,
    control: &mut ControlSample,
) -> StageResult {
    let mut out: Vec<ToStation> = Vec::new();
    let mut ctx = Ctx {
        now: world.time_secs(),
        dt: world.step_secs(),
        world,
        perception: oracle,
        layout,
        out: &mut out,
    };
    match m {
        M::Uav(u) => u.step(&mut ctx, agent, kind, control).unwrap(),
        M::Ugv(u) => u.step(&mut ctx, agent, kind, control).unwrap(),
    }
}

/// Steps a machine already started on `kind`, and the world, while `on` holds, each step still
/// running.
fn step_while(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    kind: &TaskKind,
    mut on: impl FnMut(&World, &M) -> bool,
) {
    let layout = world.layout().clone();
    let mut control = ControlSample::default();
    while on(world, m) {
        let r = step_machine(world, oracle, m, agent, kind, &layout, &mut control);
        assert_eq!(r, StageResult::Running);
        world.step(world.step_secs()).unwrap();
    }
}

fn ugv(world: &World) -> UgvMachine {
    match world.mission().model(&AgentId::new("ugv1")) {
        Some(VehicleModel::Ugv(m)) => UgvMachine::new(m.clone()),
        _ => unreachable!(),
    }
}

fn uav(world: &World, name: &str) -> UavMachine {
    match world.mission().model(&AgentId::new(name)) {
        Some(VehicleModel::Uav(m)) => UavMachine::new(m.clone()),
        _ => unreachable!(),
    }
}

fn pick_task(world: &World, pile: WallKind, colour: Colour) -> TaskKind {
    let spot = world
        .layout()
        .spots
        .iter()
        .find(|s| s.pile == pile && s.colour == colour)
        .unwrap();
    let b = world.layout().pile_bricks[spot.bricks[0].0 as usize].clone();
    TaskKind::Pick {
        spot: spot.id,
        brick: b.id,
        colour,
        pose: b.pose,
        corridor_m: (pile == WallKind::Uav).then_some(5.0),
    }
}

fn place_task(world: &World, slot: SlotId, corridor: Option<f64>) -> TaskKind {
    let s = world.layout().slot(slot).clone();
    TaskKind::Place {
        slot,
        colour: s.colour,
        pose: Pose3 {
            p_m: s.pose.p_m,
            yaw_rad: s.pose.yaw_rad,
        },
        reference: match s.predecessor {
            Some(p) => PlaceReference::LastBrick { slot: p },
            None => PlaceReference::Channel,
        },
        corridor_m: corridor,
    }
}

fn uav_pick_and_place(colour: Colour) -> f64 {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("uav1");
    let mut m = M::Uav(uav(&world, "uav1"));
    let first = world
        .layout()
        .slots
        .iter()
        .find(|s| s.wall == WallKind::Uav && s.colour == colour && s.predecessor.is_none())
        .unwrap()
        .clone();
    let pick = pick_task(&world, WallKind::Uav, first.colour);
    let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &pick, 120.0);
    eprintln!("pick: {r:?} after {t:.1} s");
    assert_eq!(r, StageResult::Done);
    let held = world
        .bricks()
        .iter()
        .find(|b| b.state == BrickState::Gripped { agent: agent.clone() })
        .map(|b| b.id);
    let place = place_task(&world, first.id, Some(5.0));
    let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &place, 120.0);
    eprintln!("place: {r:?} after {t:.1} s");
    assert_eq!(r, StageResult::Done);
    world.step(2.0).unwrap();
    let id = held.unwrap();
    let f = world.brick_frame(id);
    let error = f.p_m.distance(first.pose.p_m);
    eprintln!(
        "brick at {} vs slot {}: {error:.3} m, {:?}",
        f.p_m,
        first.pose.p_m,
        world.bricks()[id.0 as usize].state
    );
    assert_eq!(
        world.bricks()[id.0 as usize].state,
        BrickState::Placed { slot: first.id }
    );
    error
}

#[test]
fn a_uav_picks_with_the_pd_laws_and_places_by_the_channel() {
    // Placed means within the scoring tolerance of its slot; the errors are in the README.
    for colour in [Colour::Red, Colour::Orange] {
        let error = uav_pick_and_place(colour);
        assert!(error < 0.1, "{colour}: {error} m from the slot");
    }
}

#[test]
fn a_uav_sent_home_to_discard_its_brick_lets_it_go() {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("uav1");
    let home = world.vehicle_frame(&agent).unwrap().p_m.truncate();
    let mut m = M::Uav(uav(&world, "uav1"));
    let pick = pick_task(&world, WallKind::Uav, Colour::Red);
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &pick, 120.0);
    assert_eq!(r, StageResult::Done);
    let held = |w: &World| {
        w.bricks()
            .iter()
            .any(|b| b.state == BrickState::Gripped { agent: agent.clone() })
    };
    assert!(held(&world));
    let home_task = TaskKind::ReturnHome {
        position_m: home,
        corridor_m: Some(5.0),
        discard: true,
    };
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &home_task, 120.0);
    assert_eq!(r, StageResult::Done);
    world.step(1.0).unwrap();
    assert!(!held(&world), "still holds its brick at home");
    assert!(matches!(&m, M::Uav(u) if u.carrying.is_none()));
}

/// The UGV wall's first slot of `colour` on the ground layer.
fn first_ugv_slot(world: &World, colour: Colour) -> mason_planner::layout::Slot {
    world
        .layout()
        .slots
        .iter()
        .find(|s| s.wall == WallKind::Ugv && s.colour == colour && s.layer == 1)
        .unwrap()
        .clone()
}

fn ugv_pick_and_place(colour: Colour) {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let first = first_ugv_slot(&world, colour);
    let pick = pick_task(&world, WallKind::Ugv, first.colour);
    let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &pick, 200.0);
    eprintln!("pick: {r:?} after {t:.1} s; balance {:?}", world.balance());
    assert_eq!(r, StageResult::Done);
    let held = world
        .bricks()
        .iter()
        .find(|b| matches!(&b.state, BrickState::OnDeck { agent: a, .. } if *a == agent))
        .unwrap()
        .id;
    let place = place_task(&world, first.id, None);
    let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
    eprintln!("place: {r:?} after {t:.1} s");
    assert_eq!(r, StageResult::Done);
    world.step(2.0).unwrap();
    let f = world.brick_frame(held);
    eprintln!(
        "brick at {} vs slot {}: {:?}",
        f.p_m,
        first.pose.p_m,
        world.bricks()[held.0 as usize].state
    );
    assert_eq!(
        world.bricks()[held.0 as usize].state,
        BrickState::Placed { slot: first.id }
    );
    assert_eq!(world.balance().dropped, 0, "{:?}", world.balance());
}

#[test]
fn the_approach_closes_on_the_stand_off_without_crawling() {
    // The area law asks to stop where the brick fills the front camera's view, short of the
    // stand-off; the rest is closed at the creep speed, not at 5 cm/s (7 s an approach).
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let pick = pick_task(&world, WallKind::Ugv, Colour::Red);
    let layout = world.layout().clone();
    let step = world.step_secs();
    let mut approach_secs = 0.0;
    let (r, _) = run_checking(
        &mut world,
        &mut oracle,
        &mut m,
        &agent,
        &pick,
        200.0,
        &layout,
        |m| {
            if let M::Ugv(u) = m
                && u.stage_name() == Some("approach")
            {
                approach_secs += step;
            }
        },
    );
    assert_eq!(r, StageResult::Done);
    assert!(
        approach_secs > 1.0 && approach_secs < 4.5,
        "the approach took {approach_secs:.2} s"
    );
    assert_eq!(world.balance().dropped, 0, "{:?}", world.balance());
}

#[test]
fn the_ugv_picks_onto_its_deck_and_places_from_it() {
    ugv_pick_and_place(Colour::Red);
}

#[test]
fn the_ugv_places_an_orange_brick_held_by_its_end_plate_from_alongside() {
    ugv_pick_and_place(Colour::Orange);
}

/// The oracle, but the UGV's arm camera sees every plate at a quarter of its area, as when the
/// frame's edge cuts it: ranged from its size, the plate reads twice as far as it is.
struct CutPlates(Oracle);

impl Perception for CutPlates {
    fn pick(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Option<Colour>,
    ) -> Result<Option<BlobDetection>, SimError> {
        let cut = camera.camera == "arm";
        Ok(self.0.pick(world, camera, colour)?.map(|mut d| {
            if cut {
                d.area_px *= 0.25;
            }
            d
        }))
    }

    fn place(
        &mut self,
        world: &World,
        camera: &CameraId,
        target: PlaceTarget,
    ) -> Result<Option<EdgeDetection>, SimError> {
        self.0.place(world, camera, target)
    }

    fn front(
        &mut self,
        world: &World,
        camera: &CameraId,
        colour: Colour,
    ) -> Result<Option<BlobDetection>, SimError> {
        self.0.front(world, camera, colour)
    }
}

#[test]
fn a_pile_plate_ranged_too_far_is_gripped_where_the_layout_puts_it_not_pressed_into_the_ground() {
    // Seed 20: a plate read 7 cm low; the arm went on down to it with the magnet holding, the
    // brick was pressed into the ground and flung out of it, and the ledger stopped the trial.
    let mut world = World::new(&Mission::default()).unwrap();
    let mut perception = CutPlates(Oracle::new(&world));
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let pick = pick_task(&world, WallKind::Ugv, Colour::Red);
    let TaskKind::Pick { brick, .. } = &pick else {
        unreachable!()
    };
    let id = mason_sim::BrickId(brick.0);
    let (r, t) = run(&mut world, &mut perception, &mut m, &agent, &pick, 200.0);
    eprintln!("pick: {r:?} after {t:.1} s; {:?}", world.balance());
    assert_eq!(r, StageResult::Done);
    assert!(
        matches!(&world.bricks()[id.0 as usize].state, BrickState::OnDeck { agent: a, .. } if *a == agent),
        "{:?}",
        world.bricks()[id.0 as usize].state
    );
    assert_eq!(world.balance().dropped, 0, "{:?}", world.balance());
}

#[test]
fn every_pickup_spot_can_be_picked_from() {
    let mut failures = Vec::new();
    let spots: Vec<_> = World::new(&Mission::default()).unwrap().layout().spots.clone();
    for spot in spots {
        let mut world = World::new(&Mission::default()).unwrap();
        let mut oracle = Oracle::new(&world);
        let (agent, mut m) = if spot.pile == WallKind::Uav {
            (AgentId::new("uav1"), M::Uav(uav(&world, "uav1")))
        } else {
            (AgentId::new("ugv1"), M::Ugv(ugv(&world)))
        };
        let b = world.layout().pile_bricks[spot.bricks[0].0 as usize].clone();
        let task = TaskKind::Pick {
            spot: spot.id,
            brick: b.id,
            colour: spot.colour,
            pose: b.pose,
            corridor_m: (spot.pile == WallKind::Uav).then_some(5.0),
        };
        let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &task, 200.0);
        let b = world.balance();
        eprintln!(
            "{:?} {:?} partition {}: {r:?} after {t:.1} s, {b:?}",
            spot.pile, spot.colour, spot.partition
        );
        if r != StageResult::Done || b.dropped > 0 {
            failures.push((spot.id, r));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn the_ugv_fills_its_deck_with_mixed_bricks_and_picks_and_lays_neighbours_from_one_pose() {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let chassis = |world: &World| world.mount_frames(&agent).unwrap().body.p_m;
    let mut picked_from_here = 0;
    for (k, colour) in [Colour::Red, Colour::Red, Colour::Red, Colour::Blue]
        .into_iter()
        .enumerate()
    {
        let spot = world
            .layout()
            .spots
            .iter()
            .find(|s| s.pile == WallKind::Ugv && s.colour == colour)
            .unwrap()
            .clone();
        let skip = if colour == Colour::Red { k } else { 0 };
        let b = world.layout().pile_bricks[spot.bricks[skip].0 as usize].clone();
        let task = TaskKind::Pick {
            spot: spot.id,
            brick: b.id,
            colour,
            pose: b.pose,
            corridor_m: None,
        };
        let before = chassis(&world);
        let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &task, 200.0);
        let moved = chassis(&world).distance(before);
        eprintln!(
            "{colour} #{k}: {r:?} after {t:.1} s, the chassis moved {moved:.2} m; {:?}",
            world.balance()
        );
        assert_eq!(r, StageResult::Done, "{colour} #{k}");
        picked_from_here += usize::from(k > 0 && moved < 0.05);
    }
    // The second red brick lies beside the first, in the arm's reach from where that pick
    // left the chassis: it is picked from there, without backing out and approaching again.
    assert!(picked_from_here >= 1, "every pick approached its brick");
    assert_eq!(world.balance().on_deck, 4);
    assert_eq!(world.balance().dropped, 0);
    // And lays them all in one visit to the wall, in the order of segment 1's first layer.
    let slots: Vec<_> = world
        .layout()
        .slots
        .iter()
        .filter(|s| s.wall == WallKind::Ugv && s.run == 1 && s.layer == 1)
        .cloned()
        .collect();
    let mut deck = vec![Colour::Red, Colour::Red, Colour::Red, Colour::Blue];
    let mut stayed = 0;
    for slot in &slots {
        let Some(k) = deck.iter().position(|c| *c == slot.colour) else {
            continue;
        };
        deck.remove(k);
        let place = place_task(&world, slot.id, None);
        let before = chassis(&world);
        let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
        let moved = chassis(&world).distance(before);
        eprintln!(
            "place {:?} {}: {r:?} after {t:.1} s, the chassis moved {moved:.2} m; {:?}",
            slot.id,
            slot.colour,
            world.balance()
        );
        assert_eq!(r, StageResult::Done, "{:?}", slot.id);
        stayed += usize::from(moved < 0.05);
    }
    world.step(2.0).unwrap();
    assert_eq!(world.balance().placed, 4, "{:?}", world.balance());
    // A slot beside the last one, in the arm's reach from where the chassis stands, is laid
    // from there.
    assert!(stayed >= 1, "every place drove to a base pose of its own");
}

#[test]
fn the_ugv_picks_every_column_of_a_block() {
    for colour in [Colour::Blue, Colour::Orange, Colour::Green] {
        let bricks = {
            let world = World::new(&Mission::default()).unwrap();
            let spot = world
                .layout()
                .spots
                .iter()
                .find(|s| s.pile == WallKind::Ugv && s.colour == colour)
                .unwrap()
                .clone();
            spot.bricks
                .iter()
                .take(5)
                .map(|b| world.layout().pile_bricks[b.0 as usize].clone())
                .collect::<Vec<_>>()
        };
        for b in bricks {
            let mut world = World::new(&Mission::default()).unwrap();
            let mut oracle = Oracle::new(&world);
            let agent = AgentId::new("ugv1");
            let mut m = M::Ugv(ugv(&world));
            let task = TaskKind::Pick {
                spot: b.spot,
                brick: b.id,
                colour,
                pose: b.pose,
                corridor_m: None,
            };
            let (r, t) = run(&mut world, &mut oracle, &mut m, &agent, &task, 200.0);
            eprintln!(
                "{colour} {:?} at {:.2}: {r:?} after {t:.1} s; {:?}",
                b.id,
                b.pose.p_m,
                world.balance()
            );
            assert_eq!(r, StageResult::Done, "{colour} {:?}", b.id);
        }
    }
}

#[test]
fn every_ugv_base_pose_keeps_the_chassis_off_the_walls_other_runs() {
    let world = World::new(&Mission::default()).unwrap();
    let model = ugv(&world).model;
    let layout = world.layout();
    let mut checked = 0;
    for slot in layout.slots.iter().filter(|s| s.wall == WallKind::Ugv) {
        // Held by the centre plate (placed facing the wall) and by an end plate (alongside).
        for grip in [0.0, 0.805] {
            let Some(mason_sim::onboard::ugv::BasePose { chassis: base, .. }) =
                mason_sim::onboard::ugv::base_pose(&world, &model, slot.id, grip, [0.0; 2])
            else {
                continue;
            };
            // The base clearance to spare all round, as from the run it serves: the chassis
            // stops a few centimetres from its pose, and bricks stand a little proud of a run.
            let clear = mason_planner::reach::BASE_CLEARANCE_M;
            let size = model.size_m.truncate() + glam::DVec2::splat(2.0 * clear - 1e-6);
            let body = mason_planner::geometry::Rect::new(base.p_m, size, base.yaw_rad);
            for run in layout
                .runs
                .iter()
                .filter(|r| r.wall == WallKind::Ugv && r.number != slot.run)
            {
                assert!(
                    !body.overlaps(&run.footprint()),
                    "{} (grip {grip}): the chassis at {:?} stands on run {}",
                    slot.id,
                    base,
                    run.number
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 45, "{checked}");
}

/// The default world with the UGV's first red brick picked onto its deck, and the first red
/// slot of the UGV wall.
fn ugv_with_a_red_brick() -> (World, Oracle, AgentId, M, mason_planner::layout::Slot) {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let first = first_ugv_slot(&world, Colour::Red);
    let pick = pick_task(&world, WallKind::Ugv, Colour::Red);
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &pick, 200.0);
    assert_eq!(r, StageResult::Done);
    (world, oracle, agent, m, first)
}

#[test]
fn a_deck_brick_the_magnet_cannot_take_twice_is_written_off() {
    let (mut world, mut oracle, agent, mut m, first) = ugv_with_a_red_brick();
    let carrying = |m: &M| match m {
        M::Ugv(u) => u.carrying(),
        M::Uav(_) => unreachable!(),
    };
    assert_eq!(carrying(&m), vec![Colour::Red]);
    let place = place_task(&world, first.id, None);
    // The first miss: tried again later, the brick still counted as carried.
    world.fail_next_attach(&agent).unwrap();
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
    assert_eq!(r, StageResult::Failed(FailReason::AttachFailed));
    assert_eq!(carrying(&m), vec![Colour::Red]);
    // The second in a row: written off, though it stays clamped on the deck.
    world.fail_next_attach(&agent).unwrap();
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
    assert_eq!(r, StageResult::Failed(FailReason::AttachFailed));
    assert!(carrying(&m).is_empty());
    assert!(
        world
            .bricks()
            .iter()
            .any(|b| matches!(&b.state, BrickState::OnDeck { agent: a, .. } if *a == agent))
    );
    // A place of that colour now has nothing to take.
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
    assert_eq!(r, StageResult::Failed(FailReason::PlaceAborted));
}

#[test]
fn a_place_given_up_with_the_brick_in_the_gripper_puts_it_back_on_the_deck() {
    let (mut world, mut oracle, agent, mut m, first) = ugv_with_a_red_brick();
    // The vehicle believes the slot a metre higher than it is: it drives to the base pose and
    // takes the brick off its deck, but the arm cannot reach the drop.
    let mut layout = world.layout().clone();
    layout.slots[first.id.0 as usize].pose.p_m.z += 1.0;
    let place = place_task(&world, first.id, None);
    let (r, _) = run_with(&mut world, &mut oracle, &mut m, &agent, &place, 200.0, &layout);
    assert_eq!(r, StageResult::Failed(FailReason::PlaceAborted));
    let M::Ugv(u) = &m else { unreachable!() };
    assert_eq!(u.carrying(), vec![Colour::Red]);
    let states: Vec<_> = world.bricks().iter().map(|b| b.state.clone()).collect();
    assert_eq!(
        states
            .iter()
            .filter(|s| matches!(s, BrickState::OnDeck { agent: a, .. } if *a == agent))
            .count(),
        1,
        "{states:?}"
    );
    assert!(
        !states
            .iter()
            .any(|s| matches!(s, BrickState::Dropped { .. } | BrickState::Gripped { .. })),
        "{states:?}"
    );
    // The slot as it is: the brick kept is laid.
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &place, 200.0);
    assert_eq!(r, StageResult::Done);
}

#[test]
fn a_place_taken_back_with_the_brick_in_the_gripper_puts_it_back_before_the_next_task() {
    let (mut world, mut oracle, agent, mut m, first) = ugv_with_a_red_brick();
    let layout = world.layout().clone();
    let place = place_task(&world, first.id, None);
    let M::Ugv(u) = &mut m else { unreachable!() };
    u.start(&mut world, &agent, &place).unwrap();
    // On until the brick is off the deck and on its way to the wall.
    let on_deck = |w: &World| {
        w.bricks()
            .iter()
            .filter(|b| matches!(&b.state, BrickState::OnDeck { agent: a, .. } if *a == agent))
            .count()
    };
    step_while(&mut world, &mut oracle, &mut m, &agent, &place, |w, m| {
        let M::Ugv(u) = m else { unreachable!() };
        assert!(w.time_secs() < 400.0, "never took the brick: {}", u.stage());
        on_deck(w) > 0 || !u.stage().starts_with("Arm { to: Drop")
    });
    let M::Ugv(u) = &m else { unreachable!() };
    // Still carried, in the gripper.
    assert_eq!(u.carrying(), vec![Colour::Red]);
    // The station takes the place back and gives a place of a colour it does not carry: the
    // red brick goes back to its fixture, and the place then fails for want of a brick.
    let green = place_task(&world, first_ugv_slot(&world, Colour::Green).id, None);
    let (r, _) = run_checking(
        &mut world,
        &mut oracle,
        &mut m,
        &agent,
        &green,
        200.0,
        &layout,
        |m| {
            let M::Ugv(u) = m else { unreachable!() };
            assert_eq!(u.carrying(), vec![Colour::Red], "at {}", u.stage());
        },
    );
    assert_eq!(r, StageResult::Failed(FailReason::PlaceAborted));
    assert_eq!(on_deck(&world), 1, "the red brick is back on the deck");
    assert!(
        !world
            .bricks()
            .iter()
            .any(|b| matches!(b.state, BrickState::Dropped { .. } | BrickState::Gripped { .. }))
    );
    // And the red place, given again, lays it.
    let (r, _) = run(&mut world, &mut oracle, &mut m, &agent, &place, 300.0);
    assert_eq!(r, StageResult::Done);
    let M::Ugv(u) = &m else { unreachable!() };
    assert!(u.carrying().is_empty());
}

#[test]
fn a_uav_resumed_on_its_climb_climbs_where_it_waited_not_where_it_set_off() {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("uav1");
    let mut u = uav(&world, "uav1");
    let pick = pick_task(&world, WallKind::Uav, Colour::Red);
    u.start(&mut world, &agent, &pick).unwrap();
    // Moved 3 m aside before it climbed (to a waiting point, giving way), then resumed.
    let start = world.vehicle_frame(&agent).unwrap().p_m;
    let aside = start + glam::DVec3::new(0.0, 3.0, 0.0);
    world
        .teleport_vehicle(&agent, mason_sim::Frame::yaw(aside, 0.0))
        .unwrap();
    u.resume(&world, &agent).unwrap();
    let mut m = M::Uav(u);
    step_while(&mut world, &mut oracle, &mut m, &agent, &pick, |w, _| {
        w.time_secs() < 3.0
    });
    let p = world.vehicle_frame(&agent).unwrap().p_m;
    assert!(
        p.truncate().distance(aside.truncate()) < 0.5,
        "it went back toward {start}: at {p}"
    );
    assert!(p.z > aside.z + 1.0, "it climbs: {p}");
}

/// The slots of the UGV wall's run 2 (the orange run), in laying order.
fn orange_run(world: &World) -> Vec<mason_planner::layout::Slot> {
    let mut run: Vec<_> = world
        .layout()
        .slots
        .iter()
        .filter(|s| s.wall == WallKind::Ugv && s.colour == Colour::Orange)
        .cloned()
        .collect();
    run.sort_by_key(|s| (s.layer, s.index));
    run
}

#[test]
fn a_place_whose_reference_is_out_of_the_arms_reach_to_look_at_is_driven_to() {
    let mut world = World::new(&Mission::default()).unwrap();
    let mut oracle = Oracle::new(&world);
    let agent = AgentId::new("ugv1");
    let mut m = M::Ugv(ugv(&world));
    let run = orange_run(&world);
    let (first, second, above_first) = (&run[0], &run[1], &run[2]);
    assert_eq!((first.layer, second.layer, above_first.layer), (1, 1, 2));
    // The first orange brick of layer 1 stands in its slot already.
    let spot = world
        .layout()
        .spots
        .iter()
        .find(|s| s.pile == WallKind::Ugv && s.colour == Colour::Orange)
        .unwrap()
        .clone();
    let pile_brick = *spot.bricks.last().unwrap();
    let laid = world
        .bricks()
        .iter()
        .find(|b| b.pile_brick == pile_brick)
        .unwrap()
        .id;
    world
        .teleport_brick(laid, mason_sim::Frame::yaw(first.pose.p_m, first.pose.yaw_rad))
        .unwrap();
    world.step(1.0).unwrap();
    assert_eq!(
        world.bricks()[laid.0 as usize].state,
        BrickState::Placed { slot: first.id }
    );
    // Two oranges on the deck.
    for k in 0..2 {
        let b = world.layout().pile_bricks[spot.bricks[k].0 as usize].clone();
        let task = TaskKind::Pick {
            spot: spot.id,
            brick: b.id,
            colour: Colour::Orange,
            pose: b.pose,
            corridor_m: None,
        };
        let (r, t) = run_ugv(&mut world, &mut oracle, &mut m, &agent, &task);
        eprintln!("pick #{k}: {r:?} after {t:.1} s");
        assert_eq!(r, StageResult::Done);
    }
    let chassis = |world: &World| world.mount_frames(&agent).unwrap().body.p_m;
    let place = place_task(&world, second.id, None);
    let (r, _) = run_ugv(&mut world, &mut oracle, &mut m, &agent, &place);
    assert_eq!(r, StageResult::Done);
    // The slot over the first starts at the run's start, where the arm looks for the channel:
    // from beside the second slot that is out of its reach, though the drop is not.
    let before = chassis(&world);
    let place = place_task(&world, above_first.id, None);
    let (r, t) = run_ugv(&mut world, &mut oracle, &mut m, &agent, &place);
    let moved = chassis(&world).distance(before);
    eprintln!("place over the first: {r:?} after {t:.1} s, the chassis moved {moved:.2} m");
    assert_eq!(r, StageResult::Done);
    assert!(
        moved > 0.5,
        "placed from beside the second slot, {moved:.2} m from it"
    );
    world.step(2.0).unwrap();
    let on_wall = world
        .bricks()
        .iter()
        .filter(|b| matches!(b.state, BrickState::Placed { .. }))
        .count();
    assert_eq!(on_wall, 3, "{:?}", world.balance());
}

fn run_ugv(
    world: &mut World,
    oracle: &mut dyn Perception,
    m: &mut M,
    agent: &AgentId,
    task: &TaskKind,
) -> (StageResult, f64) {
    run(world, oracle, m, agent, task, 300.0)
}

#[test]
fn an_alongside_base_pose_stands_off_the_run_by_what_overhangs_the_chassis_on_its_side() {
    let world = World::new(&Mission::default()).unwrap();
    let model = ugv(&world).model;
    let run = orange_run(&world);
    let slot = &run[2];
    let line = world
        .layout()
        .runs
        .iter()
        .find(|r| r.wall == WallKind::Ugv && r.number == slot.run)
        .unwrap()
        .clone();
    let off_line = |overhang: [f64; 2]| {
        let base = mason_sim::onboard::ugv::base_pose(&world, &model, slot.id, 0.805, overhang)
            .unwrap()
            .chassis;
        (base.p_m - line.start_m.truncate()).perp_dot(line.dir).abs()
    };
    let bare = off_line([0.0; 2]);
    // Beside run 2, heading back to its start at the L's corner, the chassis has the run on its
    // left: an outer fixture loaded there puts it that much further out; one on its right, no
    // further.
    let left = off_line([0.2, 0.0]);
    let right = off_line([0.0, 0.2]);
    assert!((left - bare - 0.2).abs() < 1e-9, "{bare:.3} -> {left:.3}");
    assert!((right - bare).abs() < 1e-9, "{bare:.3} -> {right:.3}");
}
