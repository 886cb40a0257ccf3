//! The desktop app: a live trial to watch, steer and debug. The 3D view is the scene renderer's
//! offscreen image of an orbit camera, shown as a texture; camera panels render an agent's
//! onboard cameras with the detector's overlay; plots show that agent's controller; the fleet
//! panel and event log show the planner. The sim runs on the UI thread in slices bounded by a
//! wall-time budget per frame, so the window answers at any speed.

pub mod editor;
pub mod layout;
pub mod live;
mod panels;
pub mod sweep;
pub mod view3d;

use std::time::{Duration, Instant};

use mason_planner::Mission;
use mason_planner::mission::AgentId;

use crate::render::{Overlays, Renderer};
use live::Live;
use view3d::Orbit;

/// Wall time the sim may take per UI frame.
pub const SLICE_BUDGET: Duration = Duration::from_millis(12);

/// The whole window's state.
pub struct MasonApp {
    pub live: Live,
    renderer: Renderer,
    pub orbit: Orbit,
    pub overlays: Overlays,
    pub selected: Option<AgentId>,
    /// A brick or slot clicked in the 3D view, shown in the fleet panel.
    pub inspected: Option<view3d::Picked>,
    pub follow: bool,
    /// The selected agent's camera shown in the camera panel.
    pub camera: Option<String>,
    /// Cameras pinned to the camera panel, shown whatever is selected.
    pub pinned: Vec<mason_sim::CameraId>,
    /// Wall time of every UI frame so far, for the frame-time figure.
    pub frame_stats: FrameStats,
    pub seed_input: u64,
    scene: Option<egui::TextureHandle>,
    camera_textures: std::collections::HashMap<String, egui::TextureHandle>,
    last_frame: Option<Instant>,
    /// Wall time of the last UI frame, for the status bar.
    pub frame_ms: f64,
    pub status: Option<String>,
    /// A screenshot to take of the window, then close it (for CI and documentation).
    pub screenshot: Option<Screenshot>,
    /// The rerun recording being written, if one is.
    pub recording: Option<Recording>,
    pub preset: layout::Preset,
    /// The panels' arrangement (tabs that can be dragged, split and stacked).
    pub dock: egui_dock::DockState<layout::Tab>,
    /// Show wall-clock figures (frame time, real-time factor) in the status bar; snapshot tests
    /// turn them off so the pixels do not depend on the machine's speed.
    pub show_timing: bool,
    /// Where the chosen preset is saved, if anywhere.
    pub layout_file: Option<std::path::PathBuf>,
    /// The mission editor, on its own copy of the mission until it is run.
    pub editor: editor::Editor,
    /// The 3D view shows the edited mission (at time zero) rather than the live trial.
    pub view_edited: bool,
    /// The Sweep tab: a sweep directory opened, its trials to play.
    pub sweep: sweep::SweepView,
    /// The edited mission's world, for the 3D view, and the document revision it was built from.
    preview: Option<(u64, mason_sim::World)>,
    /// The window title last sent.
    title: String,
}

/// Camera images go into a recording at most this often, in sim time.
pub const RECORD_IMAGE_PERIOD_SECS: f64 = 0.5;

/// A rerun recording of the live run: poses, states, controller and events through
/// [`crate::record::Recorder`], and the camera panels' images at a bounded rate.
#[derive(Debug)]
pub struct Recording {
    pub path: std::path::PathBuf,
    recorder: crate::record::Recorder,
    next_image_secs: f64,
    /// This frame's camera images are to be recorded.
    images_due: bool,
}

impl MasonApp {
    /// Starts recording to `path`.
    pub fn start_recording(&mut self, path: std::path::PathBuf) -> anyhow::Result<()> {
        let recorder = crate::record::Recorder::create(&path, &self.live.mission)?;
        self.recording = Some(Recording {
            path,
            recorder,
            next_image_secs: 0.0,
            images_due: false,
        });
        Ok(())
    }

    /// Stops recording and writes the file out; returns its path.
    pub fn stop_recording(&mut self) -> anyhow::Result<Option<std::path::PathBuf>> {
        let Some(r) = self.recording.take() else {
            return Ok(None);
        };
        r.recorder.finish()?;
        Ok(Some(r.path))
    }

    fn record_frame(&mut self) {
        let now = self.live.trial.time_secs();
        let Some(r) = &mut self.recording else {
            return;
        };
        r.images_due = now >= r.next_image_secs;
        if r.images_due {
            r.next_image_secs = now + RECORD_IMAGE_PERIOD_SECS;
        }
        if let Err(e) = r.recorder.record(&self.live.trial) {
            self.status = Some(format!("recording stopped: {e:#}"));
            self.recording = None;
        }
    }

    /// Records a camera panel's image when this frame is due.
    fn record_image(&mut self, id: &mason_sim::CameraId, img: &image::RgbaImage) {
        let now = self.live.trial.time_secs();
        if let Some(r) = &mut self.recording
            && r.images_due
            && let Err(e) = r.recorder.record_image(now, id, img)
        {
            self.status = Some(format!("recording stopped: {e:#}"));
            self.recording = None;
        }
    }
}

/// Frame times of the window.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameStats {
    pub frames: u64,
    pub total_ms: f64,
    pub max_ms: f64,
}

impl FrameStats {
    fn add(&mut self, ms: f64) {
        self.frames += 1;
        self.total_ms += ms;
        self.max_ms = self.max_ms.max(ms);
    }

    pub fn mean_ms(&self) -> f64 {
        self.total_ms / self.frames.max(1) as f64
    }
}

/// Take a picture of the whole window after some wall time, write it as PNG, and close.
#[derive(Debug)]
pub struct Screenshot {
    pub path: std::path::PathBuf,
    pub after: Duration,
    started: Instant,
    requested: bool,
    /// Set by egui's callback: what writing the file gave.
    done: std::sync::Arc<std::sync::Mutex<Option<Result<(), String>>>>,
}

impl Screenshot {
    pub fn new(path: std::path::PathBuf, after: Duration) -> Self {
        Self {
            path,
            after,
            started: Instant::now(),
            requested: false,
            done: Default::default(),
        }
    }

    /// What writing the file gave, once it has been written.
    pub fn outcome(&self) -> Option<Result<(), String>> {
        self.done.lock().ok().and_then(|d| d.clone())
    }
}

fn save_png(path: &std::path::Path, img: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = img.size;
    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let rgba = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
        .ok_or_else(|| "the screenshot's size does not match its pixels".to_string())?;
    let png = crate::render::capture::encode_png(&rgba).map_err(|e| e.to_string())?;
    mason_planner::mission::write_atomic(path, &png).map_err(|e| format!("{}: {e}", path.display()))
}

impl std::fmt::Debug for MasonApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MasonApp")
            .field("live", &self.live)
            .field("selected", &self.selected)
            .finish_non_exhaustive()
    }
}

impl MasonApp {
    /// The app on `mission`, paused at time zero; fails when there is no GPU adapter.
    pub fn new(mission: &Mission) -> anyhow::Result<MasonApp> {
        Self::editing(mission, mission.clone(), None)
    }

    /// The app with the live trial on `live_mission` and the editor on `edited`, saved at
    /// `path` (the edited mission may have errors; the live one may not).
    pub fn editing(
        live_mission: &Mission,
        edited: Mission,
        path: Option<std::path::PathBuf>,
    ) -> anyhow::Result<MasonApp> {
        let mission = live_mission;
        let live = Live::new(mission)?;
        let a = mission.arena.size_m;
        Ok(MasonApp {
            seed_input: live.seed(),
            live,
            renderer: Renderer::headless()?,
            orbit: Orbit::overview(a.x, a.y),
            overlays: Overlays::ALL,
            selected: None,
            inspected: None,
            follow: false,
            camera: None,
            pinned: Vec::new(),
            frame_stats: FrameStats::default(),
            scene: None,
            camera_textures: Default::default(),
            last_frame: None,
            frame_ms: 0.0,
            status: None,
            screenshot: None,
            recording: None,
            preset: layout::Preset::default(),
            dock: layout::Preset::default().dock(),
            show_timing: true,
            layout_file: None,
            editor: editor::Editor::new(edited, path),
            view_edited: false,
            sweep: sweep::SweepView::default(),
            preview: None,
            title: String::new(),
        })
    }

    /// Starts the live trial on the edited mission and plays it; reset and restart go back to
    /// it. Refused while the mission has errors.
    pub fn run_edited(&mut self) {
        if self.editor.doc.has_errors() {
            self.status = Some("the edited mission has errors; fix them to run it".into());
            return;
        }
        match Live::new(self.editor.doc.mission()) {
            Ok(live) => {
                let speed = self.live.speed;
                self.live = live;
                self.live.speed = speed;
                self.live.playing = true;
                self.seed_input = self.live.seed();
                self.inspected = None;
                self.select(None);
                self.pinned.clear();
                self.camera_textures.clear();
                self.view_edited = false;
                let a = self.live.mission.arena.size_m;
                self.orbit = Orbit::overview(a.x, a.y);
                self.status = Some(format!("running {}", self.editor.name()));
            }
            Err(e) => self.status = Some(format!("cannot run the edited mission: {e:#}")),
        }
    }

    /// Rebuilds the edited mission's world at time zero after edits. While the mission has
    /// errors the last world that could be built stands in; true when there is one.
    fn refresh_preview(&mut self) -> bool {
        let revision = self.editor.doc.revision();
        let stale = self.preview.as_ref().is_none_or(|(r, _)| *r != revision);
        if stale
            && !self.editor.doc.has_errors()
            && let Ok(world) = mason_sim::World::new(self.editor.doc.mission())
        {
            self.preview = Some((revision, world));
        }
        self.preview.is_some()
    }

    /// Switches to a layout preset's arrangement and saves it.
    pub fn set_preset(&mut self, preset: layout::Preset) {
        if self.preset == preset {
            return;
        }
        self.preset = preset;
        self.dock = preset.dock();
        self.save_layout();
    }

    /// Writes the preset and the panels as they are now to the layout file, if there is one.
    pub fn save_layout(&mut self) {
        let saved = layout::Saved {
            preset: self.preset,
            dock: Some(self.dock.clone()),
        };
        if let Some(path) = &self.layout_file
            && let Err(e) = layout::save(path, &saved)
        {
            self.status = Some(format!("cannot save the layout: {e:#}"));
        }
    }

    /// Selects an agent (or none): the camera panel and plots follow it.
    pub fn select(&mut self, agent: Option<AgentId>) {
        if self.selected != agent {
            self.camera = None;
        }
        self.selected = agent;
    }

    /// One frame of the whole window.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let now = Instant::now();
        let wall_dt = self
            .last_frame
            .map_or(0.0, |t| now.duration_since(t).as_secs_f64())
            .min(0.25);
        self.last_frame = Some(now);
        self.live.advance(wall_dt, SLICE_BUDGET);
        self.record_frame();
        if self.live.playing {
            ui.ctx().request_repaint();
        }
        self.guard_close(ui.ctx());
        egui::Panel::top("controls").show(ui, |ui| panels::controls(self, ui));
        let mut dock = std::mem::replace(&mut self.dock, egui_dock::DockState::new(Vec::new()));
        egui_dock::DockArea::new(&mut dock)
            .style(egui_dock::Style::from_egui(ui.style()))
            .show_close_buttons(false)
            .show_leaf_close_all_buttons(false)
            .show_inside(ui, &mut Tabs { app: self });
        self.dock = dock;
        editor::modals(self, ui.ctx());
        self.frame_ms = now.elapsed().as_secs_f64() * 1e3;
        self.frame_stats.add(self.frame_ms);
        self.screenshot_step(ui.ctx());
    }

    /// Keeps the window open while the editor has unsaved edits, and asks what to do with them.
    fn guard_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested())
            && self.editor.doc.dirty()
            && !self.editor.close_confirmed
            && self.screenshot.is_none()
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.editor.guard = Some(editor::Pending::Close);
        }
        let title = format!("Mason - {} - {}", self.live.mission.name, self.editor.title());
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    fn screenshot_step(&mut self, ctx: &egui::Context) {
        let Some(shot) = &mut self.screenshot else {
            return;
        };
        if let Some(outcome) = shot.outcome() {
            let f = self.frame_stats;
            eprintln!(
                "{} frames, frame time mean {:.1} ms, max {:.1} ms (the sim's slice included)",
                f.frames,
                f.mean_ms(),
                f.max_ms
            );
            match outcome {
                Ok(()) => eprintln!("{}: window screenshot written", shot.path.display()),
                Err(e) => eprintln!("error: window screenshot: {e}"),
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            self.screenshot = None;
            return;
        }
        ctx.request_repaint();
        if !shot.requested && shot.started.elapsed() >= shot.after {
            shot.requested = true;
            let (path, done) = (shot.path.clone(), shot.done.clone());
            ctx.request_screenshot(move |img| {
                let r = save_png(&path, &img);
                if let Ok(mut d) = done.lock() {
                    *d = Some(r);
                }
            });
        }
    }
}

/// The dock's view of the app: each tab is one of the panels.
struct Tabs<'a> {
    app: &'a mut MasonApp,
}

impl egui_dock::TabViewer for Tabs<'_> {
    type Tab = layout::Tab;

    fn id(&mut self, tab: &mut layout::Tab) -> egui::Id {
        egui::Id::unique(tab.title())
    }

    fn title(&mut self, tab: &mut layout::Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut layout::Tab) {
        match tab {
            layout::Tab::View3d => view3d::show(self.app, ui),
            layout::Tab::Fleet => panels::fleet(self.app, ui),
            layout::Tab::Events => panels::events(self.app, ui),
            layout::Tab::Cameras => panels::camera(self.app, ui),
            layout::Tab::Editor => editor::show(self.app, ui),
            layout::Tab::Sweep => sweep::show(self.app, ui),
        }
    }

    fn is_closeable(&self, _tab: &layout::Tab) -> bool {
        // A closed panel could not be brought back but by a preset; move it instead.
        false
    }
}

impl eframe::App for MasonApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }

    fn on_exit(&mut self) {
        self.save_layout();
        if let Err(e) = self.stop_recording() {
            eprintln!("error: the recording: {e:#}");
        }
    }
}

/// How the window starts.
#[derive(Debug, Default)]
pub struct Start {
    /// Play from the start.
    pub play: bool,
    /// Cameras pinned to the camera panel from the start.
    pub cameras: Vec<mason_sim::CameraId>,
    pub screenshot: Option<Screenshot>,
    /// The mission's file, for the editor to save to (`None`: the embedded default).
    pub mission_path: Option<std::path::PathBuf>,
    /// Open on the planning layout, with this mission in the editor. It may have errors; the
    /// live trial then starts on the embedded default until the edited mission is run.
    pub edit: Option<Mission>,
    /// `mission_path` does not exist yet: the edited mission starts unsaved.
    pub edit_new_file: bool,
}

/// Opens the window on `mission` and runs until it is closed.
pub fn run(mission: &Mission, title: &str, mut start: Start) -> anyhow::Result<()> {
    let planning = start.edit.is_some();
    let edited = start.edit.take().unwrap_or_else(|| mission.clone());
    let mut app = MasonApp::editing(mission, edited, start.mission_path.clone())?;
    app.layout_file = layout::default_file();
    if let Some(path) = &app.layout_file {
        let (saved, warning) = layout::load(path);
        app.preset = saved.preset;
        app.dock = match saved.dock {
            Some(d) if layout::Preset::tabs_complete(&d) => d,
            _ => saved.preset.dock(),
        };
        let recent_file = editor::files::recent_file(path);
        let (recent, recent_warning) = editor::files::Recent::load(&recent_file);
        app.editor.recent = recent;
        app.editor.recent_file = Some(recent_file);
        app.status = warning.or(recent_warning);
    }
    if start.edit_new_file {
        app.editor.doc = mason_planner::edit::Document::unsaved(app.editor.doc.mission().clone());
    }
    if planning {
        app.preset = layout::Preset::Planning;
        app.dock = layout::Preset::Planning.dock();
        app.view_edited = true;
    }
    app.live.playing = start.play;
    for id in &start.cameras {
        app.live.trial.world().camera(id)?;
    }
    app.pinned = start.cameras;
    app.screenshot = start.screenshot;
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(format!("Mason - {title}"))
            .with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    eframe::run_native("Mason", options, Box::new(|_cc| Ok(Box::new(app))))
        .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
