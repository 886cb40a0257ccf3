//! The trial with rendered perception: every camera image the behaviours use is drawn by wgpu
//! (lavapipe in CI) and measured by the vision code, not projected from the truth.

use mason::sensors::{RenderedPerception, SharedPerception};
use mason_planner::Mission;
use mason_sim::{Trial, World};

#[test]
fn rendered_cameras_close_the_loop_and_bricks_are_laid() {
    let mission = Mission::default();
    let sensors = SharedPerception::new(RenderedPerception::headless().unwrap_or_else(|e| panic!("{e}")));
    let world = World::new(&mission).unwrap();
    let mut trial = Trial::with_perception(world, Box::new(sensors.clone()), Vec::new()).unwrap();
    let report = trial.run(300.0, |_| {}).unwrap();
    let stats = sensors.stats();
    println!(
        "{} frames; UAV wall {}/{}, UGV wall {}/{}, {} points; placement error mean {:.3} max {:.3} m",
        stats.frames,
        report.placed_uav_wall,
        report.expected_uav_wall,
        report.placed_ugv_wall,
        report.expected_ugv_wall,
        report.points,
        report.placement_errors.mean_position_m,
        report.placement_errors.max_position_m
    );
    // Thousands of frames: the down cameras during alignment, the side cameras at the wall.
    assert!(stats.frames > 1000, "{} frames", stats.frames);
    // The oracle trial lays at least 8 UAV bricks in these 300 s; rendered cameras must too.
    assert!(report.placed_uav_wall >= 8, "{report:#?}");
    assert!(report.points > 0.0);
    assert_eq!(report.ledger.total(), 91);
    assert!(report.placement_errors.max_position_m <= mission.rules.scoring.position_tolerance_m);
}
