//! Missions drawn from the valid ranges of their fields run: whatever `validate` accepts, a
//! trial plays without a panic, and its sim time advances to the end asked; and a trial that
//! cannot make progress ends, stopped by its watchdog, rather than idling out its time limit.

use mason_planner::mission::{Mission, Override};
use mason_planner::validate::{has_errors, validate};
use mason_sim::trial::Trial;
use proptest::prelude::*;

/// Fields drawn at once, each from within its checked range (`validate`'s): the vehicles'
/// limits, the simulation's rate, noise and link, the planner's gains, timeouts and the
/// separation supervisor's step, the exploration's overlap, and the trial's length.
const DRAWN: &[(&str, f64, f64)] = &[
    ("presets.husky-ur5.limits.max_speed_mps", 0.1, 3.0),
    ("presets.husky-ur5.limits.max_accel_mps2", 0.3, 10.0),
    ("presets.husky-ur5.limits.max_yaw_rate_rad_s", 0.3, 4.0),
    ("presets.husky-ur5.arm.loaded_cruise_factor", 1.0, 4.0),
    ("presets.iris.limits.max_horizontal_speed_mps", 0.3, 10.0),
    ("presets.iris.limits.max_up_mps", 0.3, 5.0),
    ("presets.iris.limits.max_tilt_deg", 5.0, 80.0),
    ("simulation.step_hz", 50.0, 400.0),
    ("simulation.gps_sigma_xy_m", 0.0, 0.3),
    ("simulation.link_latency_secs", 0.0, 1.0),
    ("simulation.link_loss_prob", 0.0, 0.5),
    ("simulation.telemetry_period_secs", 0.02, 2.0),
    ("simulation.magnet_attach_fail_prob", 0.0, 1.0),
    ("simulation.camera_noise.dropout_prob", 0.0, 1.0),
    ("planner.k_tr", 0.0, 10.0),
    ("planner.heartbeat_timeout_secs", 0.1, 10.0),
    ("planner.engage_timeout_secs", 0.1, 30.0),
    ("planner.separation.step_secs", 0.01, 2.0),
    ("planner.exploration.overlap", 0.0, 0.9),
    ("rules.time_limit_secs", 1.0, 3600.0),
];

/// Sim time each drawn mission plays (or its own time limit, if shorter).
const PLAY_SECS: f64 = 20.0;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn a_mission_drawn_from_the_valid_ranges_plays_without_a_panic(
        draws in proptest::collection::vec(0.0f64..=1.0, DRAWN.len()),
        seed in any::<u64>(),
    ) {
        let overrides: Vec<Override> = DRAWN
            .iter()
            .zip(&draws)
            .map(|((field, lo, hi), t)| format!("{field}={:?}", lo + (hi - lo) * t).parse().unwrap())
            .collect();
        let mut mission = Mission::default().with_overrides(&overrides).unwrap();
        mission.seed = seed;
        let d = validate(&mission);
        // Relations between fields (a slow rate for a fast vehicle, say) may still refuse a draw.
        prop_assume!(!has_errors(&d));
        let mut trial = Trial::new(&mission, Vec::new()).unwrap();
        let limit = PLAY_SECS.min(mission.rules.time_limit_secs);
        let report = trial.run(limit, |_| {}).unwrap();
        let step = 1.0 / mission.simulation.step_hz;
        prop_assert!(
            report.sim_time_secs >= limit - step - 1e-9,
            "stopped at {} s of {limit} s",
            report.sim_time_secs
        );
    }
}

#[test]
fn a_trial_in_which_no_brick_can_move_is_stopped_by_its_watchdog() {
    // Every attach fails: nothing is ever picked, and the vehicles would try until the time
    // limit, here an hour.
    let set: Override = "simulation.magnet_attach_fail_prob=1.0".parse().unwrap();
    let mut mission = Mission::default().with_overrides(&[set]).unwrap();
    mission.rules.time_limit_secs = 3600.0;
    assert!(!has_errors(&validate(&mission)));
    let mut trial = Trial::new(&mission, Vec::new()).unwrap();
    let report = trial.run(mission.rules.time_limit_secs, |_| {}).unwrap();
    // Stopped STALL_SECS after the last brick came to rest: none ever changed hands, but a pile
    // brick knocked by the UGV's arm as an attach fails comes to rest too, and starts the count
    // again (two did at 573 s on a course the station's airspace work led to).
    let since = report.stalled_since_secs.expect("stopped by the watchdog");
    let stall = mason_sim::trial::STALL_SECS;
    assert!(
        since < mission.rules.time_limit_secs - 2.0 * stall,
        "stalled only from {since} s"
    );
    assert!(
        report.sim_time_secs > since + stall && report.sim_time_secs < since + stall + 2.0,
        "stopped at {} s, stalled from {since} s",
        report.sim_time_secs
    );
    assert_eq!(report.placed_uav_wall + report.placed_ugv_wall, 0);
    assert_eq!(report.points, 0.0);
    // A sweep counts it as stalled.
    let outcome = mason_sim::sweep::TrialOutcome {
        seed: mission.seed,
        result: Ok(report),
        wall_secs: None,
    };
    let summary = mason_sim::sweep::summarize_variant("v0", &[outcome], 2.0);
    assert_eq!((summary.trials, summary.failed, summary.stalled), (1, 0, 1));
}
