//! The mission editor driven headless with egui_kittest: edits are diagnosed and undone, pattern
//! files go in and out unchanged, saves load back, and unsaved edits are guarded on close.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use mason::gui::MasonApp;
use mason::gui::layout::Preset;
use mason_planner::{Mission, Pattern};

fn harness() -> Harness<'static, MasonApp> {
    let mut app = MasonApp::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    app.preset = Preset::Planning;
    app.dock = Preset::Planning.dock();
    Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        // egui_dock's splitters carry no accessible name; Mason's own widgets all do.
        .with_accessibility_check(false)
        .build_ui_state(|ui, app: &mut MasonApp| app.show(ui), app)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mason-editor-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn labels_containing(h: &Harness<'_, MasonApp>, text: &str) -> usize {
    h.query_all_by_label_contains(text).count()
}

/// Types `path` into the open path dialog and presses OK.
fn answer_dialog(h: &mut Harness<'_, MasonApp>, path: &std::path::Path) {
    h.run();
    h.state_mut().editor.dialog.as_mut().expect("a path dialog").path = path.display().to_string();
    h.run();
    h.get_by_label("OK").click();
    h.run();
}

#[test]
fn an_invalid_layer_is_diagnosed_at_once_and_undo_takes_it_away() {
    let mut h = harness();
    h.run();
    assert_eq!(labels_containing(&h, "layer-colours"), 0);
    assert!(h.query_by_label("no problems: ready to run").is_some());
    // Channel 1's bottom layer: make its first brick orange, which belongs only in channel 4.
    h.get_by_label_contains("Channel 1, Layer 1, brick 1:").click();
    h.run();
    h.get_by_label("ORANGE").click();
    h.run();
    assert!(h.state().editor.doc.has_errors());
    // In the list and at the layer itself.
    assert!(
        labels_containing(&h, "layer-colours") >= 2,
        "listed and shown at the layer"
    );
    assert!(
        h.query_by_label_contains("Channel 1, Layer 1, brick 1: ORANGE")
            .is_some()
    );
    assert!(h.state().editor.doc.dirty());
    assert!(h.state().editor.title().ends_with(" *"), "the dirty marker");
    h.get_by_label("Undo").click();
    h.run();
    assert_eq!(labels_containing(&h, "layer-colours"), 0);
    assert!(!h.state().editor.doc.dirty());
    h.get_by_label("Redo").click();
    h.run();
    assert!(labels_containing(&h, "layer-colours") >= 1, "redo brings it back");
}

#[test]
fn errors_block_run_and_a_valid_edit_runs_as_edited() {
    let mut h = harness();
    h.run();
    h.get_by_label_contains("Channel 1, Layer 1, brick 1:").click();
    h.run();
    h.get_by_label("ORANGE").click();
    h.run();
    h.get_by_label("Run this mission").click();
    h.run();
    assert_eq!(h.state().live.trial.time_secs(), 0.0, "errors block the run");
    assert!(!h.state().live.playing);
    h.get_by_label("Undo").click();
    h.run();
    // A valid edit: move channel 1's first brick to the end of its layer.
    h.get_by_label_contains("Channel 1, Layer 1, brick 1:").click();
    h.run();
    for _ in 0..6 {
        h.get_by_label("Move right").click();
        h.run();
    }
    let edited = h.state().editor.doc.mission().clone();
    assert_ne!(edited.pattern, Mission::default().pattern);
    assert!(!h.state().editor.doc.has_errors());
    h.get_by_label("Run this mission").click();
    h.step();
    assert!(h.state().live.playing);
    assert_eq!(h.state().live.mission, edited, "the edited mission is what runs");
    h.state_mut().live.playing = false;
    h.get_by_label("Reset").click();
    h.run();
    assert_eq!(h.state().live.mission, edited, "reset goes back to it");
}

#[test]
fn a_pattern_file_imports_and_exports_unchanged() {
    let dir = temp_dir("pattern");
    let input = dir.join("in.txt");
    let spec = Mission::default().pattern_spec();
    let text = Pattern::generate(77, &spec).to_text();
    std::fs::write(&input, &text).unwrap();
    let mut h = harness();
    h.run();
    h.get_by_label("Import pattern...").click();
    answer_dialog(&mut h, &input);
    assert!(h.state().editor.dialog.is_none(), "{:?}", h.state().editor.dialog);
    assert_eq!(h.state().editor.doc.mission().pattern.to_text(), text);
    assert!(!h.state().editor.doc.has_errors());
    let output = dir.join("out.txt");
    h.get_by_label("Export pattern...").click();
    answer_dialog(&mut h, &output);
    assert_eq!(std::fs::read_to_string(&output).unwrap(), text);
    // A broken file is refused where it is broken, and the pattern stays.
    let broken = dir.join("broken.txt");
    std::fs::write(&broken, "Channel 1, Layer 1: RED PURPLE\n").unwrap();
    h.get_by_label("Import pattern...").click();
    answer_dialog(&mut h, &broken);
    let error = h
        .state()
        .editor
        .dialog
        .as_ref()
        .and_then(|d| d.error.clone())
        .unwrap();
    assert!(error.contains("broken.txt:1:25"), "{error}");
    assert!(h.query_by_label_contains("unknown colour \"PURPLE\"").is_some());
    assert_eq!(h.state().editor.doc.mission().pattern.to_text(), text);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_saved_mission_loads_back_the_same() {
    let dir = temp_dir("save");
    let path = dir.join("edited.toml");
    let mut h = harness();
    h.run();
    // Swap two neighbours of different colours in channel 2's top layer.
    let layer = Mission::default()
        .pattern
        .layer(mason_planner::WallKind::Uav, 2, 2)
        .unwrap()
        .to_vec();
    let i = (1..layer.len()).find(|i| layer[*i] != layer[i - 1]).unwrap();
    h.get_by_label_contains(&format!("Channel 2, Layer 2, brick {}:", i + 1))
        .click();
    h.run();
    h.get_by_label("Move left").click();
    h.run();
    let edited = h.state().editor.doc.mission().clone();
    assert_ne!(&edited, &Mission::default());
    h.get_by_label("Save").click();
    // No file yet: Save asks where.
    answer_dialog(&mut h, &path);
    assert!(!h.state().editor.doc.dirty());
    assert_eq!(Mission::load(&path).unwrap(), edited);
    assert_eq!(h.state().editor.path.as_deref(), Some(path.as_path()));
    assert!(h.state().editor.recent.files[0].ends_with("edited.toml"));
    // Start again from the defaults, then open the saved file.
    h.get_by_label("New").click();
    h.run();
    assert_eq!(h.state().editor.doc.mission(), &Mission::default());
    h.get_by_label("Open...").click();
    answer_dialog(&mut h, &path);
    assert_eq!(h.state().editor.doc.mission(), &edited);
    assert!(!h.state().editor.doc.dirty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Presses at `from`, moves to `to` in `steps` frames, and lets go there.
fn pointer_drag(h: &mut Harness<'_, MasonApp>, from: egui::Pos2, to: egui::Pos2, steps: u32) {
    h.hover_at(from);
    h.run();
    h.drag_at(from);
    h.run();
    for k in 1..=steps {
        h.hover_at(from + (to - from) * (k as f32 / steps as f32));
        h.run();
    }
    h.drop_at(to);
    h.run();
}

fn request_close(h: &mut Harness<'_, MasonApp>) {
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.step();
}

fn commands(h: &Harness<'_, MasonApp>) -> Vec<egui::ViewportCommand> {
    h.output()
        .viewport_output
        .get(&egui::ViewportId::ROOT)
        .map(|v| v.commands.clone())
        .unwrap_or_default()
}

#[test]
fn closing_with_unsaved_edits_asks_first() {
    let mut h = harness();
    h.run();
    request_close(&mut h);
    assert!(
        !commands(&h).contains(&egui::ViewportCommand::CancelClose),
        "nothing to lose: it closes"
    );
    h.get_by_label_contains("Channel 1, Layer 2, brick 1:").click();
    h.run();
    h.get_by_label("Delete").click();
    h.run();
    assert!(h.state().editor.doc.dirty());
    request_close(&mut h);
    assert!(
        commands(&h).contains(&egui::ViewportCommand::CancelClose),
        "{:?}",
        commands(&h)
    );
    h.run();
    assert!(h.query_by_label("Unsaved edits").is_some(), "the guard is shown");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.query_by_label("Unsaved edits").is_none());
    assert!(h.state().editor.doc.dirty(), "the edits are still there");
    request_close(&mut h);
    h.run();
    h.get_by_label("Discard edits").click();
    h.step();
    assert!(commands(&h).contains(&egui::ViewportCommand::Close));
    assert!(h.state().editor.close_confirmed);
}

#[test]
fn a_drag_in_the_3d_view_moves_the_pile_as_one_undo_step() {
    let app = MasonApp::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    let m = app.editor.doc.mission().clone();
    let mut ed = app.editor;
    let grab = mason::gui::view3d::grab_at(&m, m.uav_pile.centre_m + glam::DVec2::new(1.0, 0.0)).unwrap();
    assert_eq!(grab.field, "uav_pile");
    for k in 1..=5 {
        let to = m.uav_pile.centre_m + glam::DVec2::new(0.0, -f64::from(k));
        mason::gui::view3d::move_to(&mut ed, &grab.field, to);
    }
    ed.doc.end_gesture();
    assert_eq!(
        ed.doc.mission().uav_pile.centre_m,
        m.uav_pile.centre_m - glam::DVec2::new(0.0, 5.0)
    );
    ed.undo();
    assert_eq!(ed.doc.mission(), &m, "one step undoes the whole drag");
    assert!(mason::gui::view3d::grab_at(&m, glam::DVec2::new(1.0, 1.0)).is_none());
}

/// The planning layout on lavapipe: the editor with an invalid layer beside the edited mission
/// in the 3D view (golden in `app/tests/snapshots/`, refreshed with `UPDATE_SNAPSHOTS=1`).
#[test]
fn planning_layout_snapshot() {
    let mut app = MasonApp::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
    app.preset = Preset::Planning;
    app.dock = Preset::Planning.dock();
    app.view_edited = true;
    app.show_timing = false;
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .with_accessibility_check(false)
        .wgpu()
        .build_ui_state(|ui, app: &mut MasonApp| app.show(ui), app);
    h.run();
    h.get_by_label_contains("Channel 3, Layer 2, brick 2:").click();
    h.run();
    h.get_by_label("BLUE").click();
    h.run();
    h.snapshot("app_planning");
}

#[test]
fn keyboard_undo_and_redo() {
    let mut h = harness();
    h.run();
    h.get_by_label_contains("Channel 1, Layer 1, brick 1:").click();
    h.run();
    h.get_by_label("Delete").click();
    h.run();
    assert!(h.state().editor.doc.dirty());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!(!h.state().editor.doc.dirty(), "ctrl+z undid the delete");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run();
    assert!(h.state().editor.doc.dirty(), "ctrl+shift+z redid it");
}

#[test]
fn dragging_a_brick_along_its_layer_reorders_it() {
    let mut h = harness();
    h.run();
    let before = Mission::default()
        .pattern
        .layer(mason_planner::WallKind::Uav, 1, 1)
        .unwrap()
        .to_vec();
    let first = h.get_by_label_contains("Channel 1, Layer 1, brick 1:").rect();
    let last = h.get_by_label_contains("Channel 1, Layer 1, brick 7:").rect();
    let (from, to) = (first.center(), last.right_center() + egui::vec2(4.0, 0.0));
    pointer_drag(&mut h, from, to, 10);
    let after = h
        .state()
        .editor
        .doc
        .mission()
        .pattern
        .layer(mason_planner::WallKind::Uav, 1, 1)
        .unwrap()
        .to_vec();
    // The first brick is now the last; the others moved up one.
    assert_eq!(after[6], before[0]);
    assert_eq!(&after[..6], &before[1..]);
    assert_eq!(
        h.state().editor.doc.undo_label().map(str::to_owned),
        Some("move Channel 1, Layer 1, brick 1 to position 7".into())
    );
}

#[test]
fn dragging_the_uav_pile_in_the_3d_view_moves_it_in_one_undo_step() {
    let mut h = harness();
    h.state_mut().view_edited = true;
    h.run();
    let view_rect = h
        .get_by_role_and_label(egui::accesskit::Role::Image, "3D view")
        .rect();
    let start = h.state().editor.doc.mission().uav_pile.centre_m;
    let view = h
        .state()
        .orbit
        .view(view_rect.width() as u32, view_rect.height() as u32);
    let px = view.camera.project(&view.optical, start.extend(0.3)).unwrap();
    let from = view_rect.min + egui::vec2(px.x as f32, px.y as f32);
    let to = from + egui::vec2(60.0, 0.0);
    pointer_drag(&mut h, from, to, 6);
    let moved = h.state().editor.doc.mission().uav_pile.centre_m;
    assert!(
        moved.distance(start) > 1.0,
        "the pile followed the pointer: {start} -> {moved}"
    );
    assert_eq!(h.state().editor.doc.undo_label(), Some("edit the UAV pile"));
    h.get_by_label("Undo").click();
    h.run();
    assert_eq!(
        h.state().editor.doc.mission().uav_pile.centre_m,
        start,
        "one step undoes the drag"
    );
}
