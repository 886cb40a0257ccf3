//! The desktop app driven headless with egui_kittest: run controls, selection, fault injection.
//! The 3D view and camera panel render through the scene renderer (lavapipe in CI).

#![allow(clippy::unwrap_used)]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use mason::gui::MasonApp;
use mason::gui::live::SPEEDS;
use mason_planner::Mission;
use mason_planner::mission::AgentId;

fn harness() -> Harness<'static, MasonApp> {
    let app = MasonApp::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        // egui_dock's splitters carry no accessible name; Mason's own widgets all do.
        .with_accessibility_check(false)
        .build_ui_state(|ui, app: &mut MasonApp| app.show(ui), app)
}

#[test]
fn play_pause_and_step_change_sim_time() {
    let mut h = harness();
    h.run();
    assert_eq!(h.state().live.trial.time_secs(), 0.0, "starts paused");
    h.get_by_label("Step").click();
    h.run();
    let step = h.state().live.trial.world().step_secs();
    assert!((h.state().live.trial.time_secs() - step).abs() < 1e-9);
    h.get_by_label("Play").click();
    for _ in 0..5 {
        h.step();
    }
    let played = h.state().live.trial.time_secs();
    assert!(played > step, "playing advances sim time");
    h.get_by_label("Pause").click();
    h.run();
    let paused = h.state().live.trial.time_secs();
    for _ in 0..3 {
        h.step();
    }
    assert_eq!(h.state().live.trial.time_secs(), paused, "paused stays put");
}

#[test]
fn selecting_an_agent_fills_the_camera_panel_and_plots() {
    let mut h = harness();
    h.run();
    assert!(h.query_by_label("down").is_none());
    h.get_by_label("uav1").click();
    h.run();
    assert_eq!(h.state().selected, Some(AgentId::new("uav1")));
    // Its two cameras are offered, the first shown, and the plots are there once sampled.
    h.get_by_label("down");
    h.get_by_label("side").click();
    h.get_by_label("Step").click();
    h.run();
    assert_eq!(h.state().camera.as_deref(), Some("side"));
    h.get_by_label("image errors");
    h.get_by_label("commands");
}

#[test]
fn an_injected_comm_loss_shows_in_the_event_log_and_the_fleet() {
    let mut h = harness();
    h.state_mut().live.speed = SPEEDS.len() - 1; // as fast as the budget allows
    h.run();
    h.get_all_by_label("comm loss 10 s").next().unwrap().click();
    h.get_by_label("Play").click();
    let mut lost = false;
    for _ in 0..400 {
        h.step();
        if h.state().live.trial.time_secs() > 12.0 {
            break;
        }
        lost |= h.query_by_label_contains("link LOST").is_some();
    }
    assert!(lost, "the fleet card showed the lost link");
    let events: Vec<String> = h
        .state()
        .live
        .trial
        .station()
        .events()
        .iter()
        .map(|e| e.to_string())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e.contains("uav1") && e.contains("AgentLost")),
        "{events:#?}"
    );
    // The event log lists it.
    assert!(h.get_all_by_label_contains("uav1: AgentLost").next().is_some());
}

#[test]
fn a_recording_of_the_live_run_holds_poses_and_camera_images() {
    let mut h = harness();
    let path = std::env::temp_dir().join(format!("mason-gui-{}.rrd", std::process::id()));
    h.state_mut()
        .pinned
        .push(mason_sim::CameraId::new(&AgentId::new("uav1"), "down"));
    h.state_mut().start_recording(path.clone()).unwrap();
    h.get_by_label("Play").click();
    for _ in 0..20 {
        h.step();
    }
    h.get_by_label_contains("Stop recording").click();
    h.step();
    h.step();
    assert!(h.state().recording.is_none());
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(&bytes[..4], b"RRF2", "a rerun file");
    // Camera images (640x480 RGBA) make it far larger than poses alone would.
    assert!(bytes.len() > 100_000, "{} bytes", bytes.len());
}

/// Snapshots of the window on lavapipe (egui_kittest's wgpu renderer), paused after a few
/// steps so that the pixels do not depend on the machine's speed; goldens in
/// `app/tests/snapshots/`, refreshed with `UPDATE_SNAPSHOTS=1`.
#[test]
fn window_snapshots_in_two_layouts() {
    let app = MasonApp::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_accessibility_check(false)
        .wgpu()
        .build_ui_state(|ui, app: &mut MasonApp| app.show(ui), app);
    h.state_mut().show_timing = false;
    h.run();
    h.get_by_label("uav1").click();
    for _ in 0..3 {
        h.get_by_label("Step").click();
        h.run();
    }
    h.snapshot("app_operator");
    h.state_mut().set_preset(mason::gui::layout::Preset::Controller);
    h.run();
    h.snapshot("app_controller");
}

#[test]
fn a_sweep_opens_in_its_tab_and_a_trial_plays_in_the_live_view() {
    let dir = std::env::temp_dir().join(format!("mason-gui-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["sweep", "--seeds", "1..2", "--set", "planner.ugv_trip_load=2,4"])
        .args(["--time-limit", "20", "--jobs", "1", "--out"])
        .arg(&dir)
        .arg("--faults")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../assets/faults/issue.toml"
        ))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut h = harness();
    h.run();
    // The planning layout gives the tab the window's whole height.
    h.state_mut().dock = mason::gui::layout::Preset::Planning.dock();
    let tab = h.state().dock.find_tab(&mason::gui::layout::Tab::Sweep).unwrap();
    h.state_mut().dock.set_active_tab(tab).unwrap();
    h.state_mut().sweep.dir_input = dir.display().to_string();
    h.run();
    h.get_by_label("Open").click();
    h.run();
    let opened = h
        .state()
        .sweep
        .opened
        .clone()
        .unwrap_or_else(|| panic!("{:?}", h.state().sweep.message));
    assert_eq!(opened.summary.variants.len(), 2);
    assert_eq!(opened.trials.len(), 4, "two variants on two seeds");
    // The summary, and each trial's points and wall times plotted by variant; the directory's
    // name (the process id's) is left out of the picture.
    h.state_mut().sweep.dir_input = "sweep".to_string();
    h.state_mut().show_timing = false;
    h.run();
    h.snapshot("app_sweep");
    h.get_by_label("v1: planner.ugv_trip_load=4 trials").click();
    h.run();
    h.get_by_label("Play v1 seed 2").click();
    // A playing trial repaints every frame: step rather than run to a settled UI.
    h.step();
    assert_eq!(h.state().live.seed(), 2);
    assert_eq!(h.state().live.trial.world().mission().planner.ugv_trip_load, 4);
    assert!(h.state().live.playing);
    let scheduled = opened.dir.manifest().faults.clone();
    assert!(!scheduled.is_empty());
    assert_eq!(
        h.state().live.faults,
        scheduled,
        "the trial plays under the sweep's faults"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
