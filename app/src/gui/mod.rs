//! The desktop app: a live trial to watch, steer and debug. The 3D view is the scene renderer's
//! offscreen image of an orbit camera, shown as a texture; camera panels render an agent's
//! onboard cameras with the detector's overlay; plots show that agent's controller; the fleet
//! panel and event log show the planner. The sim runs on the UI thread in slices bounded by a
//! wall-time budget per frame, so the window answers at any speed.

pub mod live;
mod panels;
mod view3d;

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
    pub follow: bool,
    /// The selected agent's camera shown in the camera panel.
    pub camera: Option<String>,
    pub seed_input: u64,
    scene: Option<egui::TextureHandle>,
    camera_texture: Option<egui::TextureHandle>,
    last_frame: Option<Instant>,
    /// Wall time of the last UI frame, for the status bar.
    pub frame_ms: f64,
    pub status: Option<String>,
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
        let live = Live::new(mission)?;
        let a = mission.arena.size_m;
        Ok(MasonApp {
            seed_input: live.seed(),
            live,
            renderer: Renderer::headless()?,
            orbit: Orbit::overview(a.x, a.y),
            overlays: Overlays::ALL,
            selected: None,
            follow: false,
            camera: None,
            scene: None,
            camera_texture: None,
            last_frame: None,
            frame_ms: 0.0,
            status: None,
        })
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
        if self.live.playing {
            ui.ctx().request_repaint();
        }
        egui::Panel::top("controls").show(ui, |ui| panels::controls(self, ui));
        egui::Panel::left("fleet")
            .resizable(true)
            .default_size(280.0)
            .show(ui, |ui| panels::fleet(self, ui));
        egui::Panel::bottom("events")
            .resizable(true)
            .default_size(150.0)
            .show(ui, |ui| panels::events(self, ui));
        egui::Panel::right("camera")
            .resizable(true)
            .default_size(420.0)
            .show(ui, |ui| panels::camera(self, ui));
        egui::CentralPanel::default().show(ui, |ui| view3d::show(self, ui));
        self.frame_ms = now.elapsed().as_secs_f64() * 1e3;
    }
}

impl eframe::App for MasonApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

/// Opens the window on `mission` and runs until it is closed.
pub fn run(mission: &Mission, title: &str) -> anyhow::Result<()> {
    let app = MasonApp::new(mission)?;
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(format!("Mason - {title}"))
            .with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    eframe::run_native("Mason", options, Box::new(|_cc| Ok(Box::new(app))))
        .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
