//! The 3D view: the scene renderer's image of an orbit camera. Drag to orbit, right- or
//! shift-drag to pan, scroll to zoom, click near an agent to select it; "Follow" keeps the
//! selected agent in the middle.

use glam::{DVec2, DVec3};
use mason_planner::mission::AgentId;

use super::MasonApp;
use crate::render::{DrawList, ViewCamera};

/// Where the operator looks from: about a target, at a distance, turned and raised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: DVec3,
    pub distance_m: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
}

/// A click selects the agent drawn within this many pixels of it.
pub const PICK_RADIUS_PX: f64 = 25.0;

impl Orbit {
    /// The whole arena from above its southern edge.
    pub fn overview(x_m: f64, y_m: f64) -> Orbit {
        Orbit {
            target: DVec3::new(x_m / 2.0, y_m / 2.0, 0.0),
            distance_m: x_m.max(y_m) * 1.1,
            yaw_deg: -90.0,
            pitch_deg: 45.0,
        }
    }

    pub fn view(&self, width_px: u32, height_px: u32) -> ViewCamera {
        ViewCamera::orbit(
            self.target,
            self.distance_m,
            self.yaw_deg,
            self.pitch_deg,
            width_px,
            height_px,
        )
    }

    /// Turns by a drag of `d` pixels.
    pub fn rotate(&mut self, d: DVec2) {
        self.yaw_deg -= d.x * 0.3;
        self.pitch_deg = (self.pitch_deg + d.y * 0.3).clamp(5.0, 89.0);
    }

    /// Moves the target by a drag of `d` pixels, in the ground plane, scaled by the distance.
    pub fn pan(&mut self, d: DVec2) {
        let yaw = self.yaw_deg.to_radians();
        // Right and forward of the view, on the ground.
        let right = DVec3::new(-yaw.sin(), yaw.cos(), 0.0);
        let forward = DVec3::new(-yaw.cos(), -yaw.sin(), 0.0);
        let scale = self.distance_m * 0.0015;
        self.target += (-right * d.x + forward * d.y) * scale;
    }

    /// Zooms by a scroll of `lines` (positive: closer).
    pub fn zoom(&mut self, lines: f64) {
        self.distance_m = (self.distance_m * (-lines * 0.1).exp()).clamp(2.0, 400.0);
    }
}

/// The agent drawn nearest `click` (pixels in the view), within [`PICK_RADIUS_PX`].
pub fn pick_agent(app: &MasonApp, view: &ViewCamera, click: DVec2) -> Option<AgentId> {
    let world = app.live.trial.world();
    let camera = mason_sim::camera::PinholeCamera {
        name: String::new(),
        width_px: view.width_px,
        height_px: view.height_px,
        fx_px: view.fx_px,
        fy_px: view.fy_px,
        cx_px: view.cx_px,
        cy_px: view.cy_px,
        mount: mason_sim::Frame::IDENTITY,
    };
    world
        .vehicles()
        .iter()
        .filter_map(|v| {
            let p = world.vehicle_frame(v.agent()).ok()?.p_m;
            let px = camera.project(&view.optical, p)?;
            Some((v.agent().clone(), px.distance(click)))
        })
        .filter(|(_, d)| *d <= PICK_RADIUS_PX)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(a, _)| a)
}

pub fn show(app: &mut MasonApp, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.checkbox(&mut app.overlays.corridors, "Corridors");
        ui.checkbox(&mut app.overlays.legs, "Planned legs");
        ui.checkbox(&mut app.overlays.ghost_slots, "Empty slots");
        ui.separator();
        ui.checkbox(&mut app.follow, "Follow selected");
        if ui.button("Focus selected").clicked() {
            focus(app);
        }
        if ui.button("Whole arena").clicked() {
            let a = app.live.mission.arena.size_m;
            app.orbit = Orbit::overview(a.x, a.y);
        }
    });
    if app.follow {
        focus(app);
    }
    let size = ui.available_size();
    let (w, h) = ((size.x.max(16.0)) as u32, (size.y.max(16.0)) as u32);
    let view = app.orbit.view(w, h);
    let world = app.live.trial.world();
    let list =
        DrawList::world(world, None).with_overlays(world, Some(app.live.trial.station()), app.overlays);
    let image = match app.renderer.render(&list, &view) {
        Ok(img) => img,
        Err(e) => {
            ui.colored_label(egui::Color32::RED, e.to_string());
            return;
        }
    };
    let colour = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], image.as_raw());
    let texture = match &mut app.scene {
        Some(t) => {
            t.set(colour, egui::TextureOptions::LINEAR);
            t.clone()
        }
        None => {
            let t = ui
                .ctx()
                .load_texture("scene", colour, egui::TextureOptions::LINEAR);
            app.scene = Some(t.clone());
            t
        }
    };
    let response = ui.add(
        egui::Image::new((texture.id(), egui::vec2(w as f32, h as f32))).sense(egui::Sense::click_and_drag()),
    );
    let delta = response.drag_delta();
    let d = DVec2::new(f64::from(delta.x), f64::from(delta.y));
    let shift = ui.input(|i| i.modifiers.shift);
    if response.dragged_by(egui::PointerButton::Secondary) || (shift && response.dragged()) {
        app.follow = false;
        app.orbit.pan(d);
    } else if response.dragged_by(egui::PointerButton::Primary) {
        app.orbit.rotate(d);
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            app.orbit.zoom(f64::from(scroll) / 50.0);
        }
    }
    if response.clicked()
        && let Some(pos) = response.interact_pointer_pos()
    {
        let click = pos - response.rect.min;
        let picked = pick_agent(app, &view, DVec2::new(f64::from(click.x), f64::from(click.y)));
        if picked.is_some() {
            app.select(picked);
        }
    }
}

fn focus(app: &mut MasonApp) {
    if let Some(agent) = &app.selected
        && let Ok(f) = app.live.trial.world().vehicle_frame(agent)
    {
        app.orbit.target = f.p_m;
        app.orbit.distance_m = app.orbit.distance_m.min(15.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_controls_turn_pan_and_zoom_within_limits() {
        let mut o = Orbit::overview(50.0, 40.0);
        let start = o;
        o.rotate(DVec2::new(100.0, 1000.0));
        assert!(o.yaw_deg < start.yaw_deg && o.pitch_deg == 89.0);
        o.zoom(1000.0);
        assert_eq!(o.distance_m, 2.0);
        let t = o.target;
        o.pan(DVec2::new(10.0, 0.0));
        assert!((o.target - t).length() > 0.0 && o.target.z == t.z);
    }
}
