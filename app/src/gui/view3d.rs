//! The 3D view: the scene renderer's image of an orbit camera. Drag to orbit, right- or
//! shift-drag to pan, scroll to zoom, click near an agent to select it; "Follow" keeps the
//! selected agent in the middle.

use glam::{DVec2, DVec3};
use mason_planner::Mission;
use mason_planner::edit::Edit;
use mason_planner::geometry::Rect;
use mason_planner::layout::Layout;
use mason_planner::mission::AgentId;
use mason_planner::validate::{self, Severity};

use super::MasonApp;
use super::editor::{Editor, Grab};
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

/// What a click in the 3D view can select.
#[derive(Debug, Clone, PartialEq)]
pub enum Picked {
    Agent(AgentId),
    Brick(mason_sim::BrickId),
    Slot(mason_planner::layout::SlotId),
}

/// What is drawn nearest `click` (pixels in the view), within [`PICK_RADIUS_PX`]: an agent
/// before a brick before an empty slot when several are that near.
pub fn pick(app: &MasonApp, view: &ViewCamera, click: DVec2) -> Option<Picked> {
    let world = app.live.trial.world();
    let camera = &view.camera;
    let near = |p: DVec3| {
        camera
            .project(&view.optical, p)
            .map(|px| px.distance(click))
            .filter(|d| *d <= PICK_RADIUS_PX)
    };
    let nearest = |c: Vec<(Picked, f64)>| c.into_iter().min_by(|a, b| a.1.total_cmp(&b.1)).map(|(p, _)| p);
    let agents = world
        .vehicles()
        .iter()
        .filter_map(|v| {
            let p = world.vehicle_frame(v.agent()).ok()?.p_m;
            Some((Picked::Agent(v.agent().clone()), near(p)?))
        })
        .collect();
    let bricks = world
        .bricks()
        .iter()
        .filter_map(|b| Some((Picked::Brick(b.id), near(world.brick_frame(b.id).p_m)?)))
        .collect();
    let filled: Vec<_> = mason_planner::colour::WallKind::ALL
        .into_iter()
        .flat_map(|w| world.placed(w).into_keys())
        .collect();
    let slots = world
        .layout()
        .slots
        .iter()
        .filter(|s| !filled.contains(&s.id))
        .filter_map(|s| Some((Picked::Slot(s.id), near(s.pose.p_m)?)))
        .collect();
    nearest(agents)
        .or_else(|| nearest(bricks))
        .or_else(|| nearest(slots))
}

pub fn show(app: &mut MasonApp, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.selectable_value(&mut app.view_edited, false, "Live trial");
        ui.selectable_value(&mut app.view_edited, true, "Edited mission")
            .on_hover_text("the mission in the editor at time zero: drag a pile, a wall or the take-off zone to move it, ctrl+scroll over it to turn it");
        ui.separator();
        ui.checkbox(&mut app.overlays.corridors, "Corridors");
        ui.checkbox(&mut app.overlays.legs, "Planned legs");
        ui.checkbox(&mut app.overlays.ghost_slots, "Empty slots");
        ui.checkbox(&mut app.overlays.blocked, "Blocked runs");
        ui.checkbox(&mut app.overlays.drop_zone, "Drop zone");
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
    let edited = app.view_edited && app.refresh_preview();
    let list = match (&app.preview, edited) {
        (Some((_, world)), true) => {
            let mut list = DrawList::world(world, None).with_overlays(world, None, app.overlays);
            outline_footprints(app, &mut list);
            list
        }
        _ => {
            let world = app.live.trial.world();
            DrawList::world(world, None).with_overlays(world, Some(app.live.trial.station()), app.overlays)
        }
    };
    if app.view_edited && !edited {
        ui.colored_label(
            egui::Color32::LIGHT_RED,
            "the edited mission has errors and no world yet: showing the live trial",
        );
    }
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
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, "3D view"));
    let delta = response.drag_delta();
    let d = DVec2::new(f64::from(delta.x), f64::from(delta.y));
    let shift = ui.input(|i| i.modifiers.shift);
    let ground = |pos: Option<egui::Pos2>| {
        pos.and_then(|p| {
            let p = p - response.rect.min;
            ground_point(&view, DVec2::new(f64::from(p.x), f64::from(p.y)))
        })
    };
    let pointer_ground = ground(response.interact_pointer_pos().or(response.hover_pos()));
    if edited && response.drag_started_by(egui::PointerButton::Primary) && !shift {
        app.editor.grab = pointer_ground.and_then(|g| grab_at(app.editor.doc.mission(), g));
    }
    if edited && response.hovered() && ui.input(|i| i.modifiers.command) {
        // egui turns ctrl+scroll into a zoom gesture.
        let zoom = ui.input(|i| i.zoom_delta());
        if zoom != 1.0
            && let Some(g) = pointer_ground
            && let Some(grab) = grab_at(app.editor.doc.mission(), g)
        {
            turn(
                &mut app.editor,
                &grab.field,
                f64::from((zoom - 1.0).signum()) * 5.0,
            );
        }
    }
    if response.drag_stopped() {
        app.editor.grab = None;
        app.editor.doc.end_gesture();
    }
    if let Some(grab) = app.editor.grab.clone() {
        if response.dragged()
            && let Some(g) = pointer_ground
        {
            move_to(&mut app.editor, &grab.field, g - grab.offset_m);
        }
    } else if response.dragged_by(egui::PointerButton::Secondary) || (shift && response.dragged()) {
        app.follow = false;
        app.orbit.pan(d);
    } else if response.dragged_by(egui::PointerButton::Primary) {
        app.orbit.rotate(d);
    }
    if response.hovered() && !(edited && ui.input(|i| i.modifiers.command)) {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            app.orbit.zoom(f64::from(scroll) / 50.0);
        }
    }
    if response.clicked()
        && !edited
        && let Some(pos) = response.interact_pointer_pos()
    {
        let click = pos - response.rect.min;
        match pick(app, &view, DVec2::new(f64::from(click.x), f64::from(click.y))) {
            Some(Picked::Agent(a)) => {
                app.select(Some(a));
                app.inspected = None;
            }
            Some(other) => app.inspected = Some(other),
            None => app.inspected = None,
        }
    }
}

/// Where the ray through a view pixel meets the ground.
pub fn ground_point(view: &ViewCamera, px: DVec2) -> Option<DVec2> {
    let d = view.optical.q * view.camera.ray(px);
    let o = view.optical.p_m;
    if d.z.abs() < 1e-9 {
        return None;
    }
    let t = -o.z / d.z;
    (t > 0.0).then(|| (o + d * t).truncate())
}

/// The footprints the editor can drag: the validator's, when the mission can be laid out.
fn footprints(m: &Mission) -> Vec<(String, Vec<Rect>)> {
    if !validate::layout_ready(m) {
        return Vec::new();
    }
    validate::footprints(m, &Layout::new(m))
}

/// The reference point a drag moves, for a footprint's field.
fn anchor(m: &Mission, field: &str) -> Option<DVec2> {
    Some(match field {
        "uav_pile" => m.uav_pile.centre_m,
        "ugv_pile" => m.ugv_pile.centre_m,
        "uav_wall" => m.uav_wall.base_centre_m,
        "ugv_wall" => m.ugv_wall.corner_m,
        "arena.takeoff_zone" => m.arena.takeoff_zone.centre_m,
        "strategy.drop_zone" => m.strategy.drop_zone.centre_m,
        _ => return None,
    })
}

/// What lies under a ground point, grabbed there.
pub fn grab_at(m: &Mission, g: DVec2) -> Option<Grab> {
    footprints(m)
        .into_iter()
        .find(|(_, rects)| rects.iter().any(|r| r.contains(g)))
        .and_then(|(field, _)| {
            Some(Grab {
                offset_m: g - anchor(m, &field)?,
                field,
            })
        })
}

/// Moves a footprint's reference point to `to`; the moves of one drag are one undo step.
pub fn move_to(ed: &mut Editor, field: &str, to: DVec2) {
    edit_pose(ed, field, true, |p, _| *p = to);
}

/// Turns a footprint by `deg`, as one undo step.
fn turn(ed: &mut Editor, field: &str, deg: f64) {
    edit_pose(ed, field, false, |_, yaw| *yaw += deg);
}

/// Changes the position and yaw (degrees) of the footprint of `field` as one edit of its section.
fn edit_pose(ed: &mut Editor, field: &str, gesture: bool, change: impl FnOnce(&mut DVec2, &mut f64)) {
    let mut m = ed.doc.mission().clone();
    let edit = match field {
        "uav_pile" => {
            change(&mut m.uav_pile.centre_m, &mut m.uav_pile.yaw_deg);
            Edit::UavPile(m.uav_pile)
        }
        "ugv_pile" => {
            change(&mut m.ugv_pile.centre_m, &mut m.ugv_pile.yaw_deg);
            Edit::UgvPile(m.ugv_pile)
        }
        "uav_wall" => {
            change(&mut m.uav_wall.base_centre_m, &mut m.uav_wall.yaw_deg);
            Edit::UavWall(m.uav_wall)
        }
        "ugv_wall" => {
            change(&mut m.ugv_wall.corner_m, &mut m.ugv_wall.yaw_deg);
            Edit::UgvWall(m.ugv_wall)
        }
        "arena.takeoff_zone" => {
            let z = &mut m.arena.takeoff_zone;
            change(&mut z.centre_m, &mut z.yaw_deg);
            Edit::TakeoffZone(m.arena.takeoff_zone)
        }
        "strategy.drop_zone" => {
            let z = &mut m.strategy.drop_zone;
            change(&mut z.centre_m, &mut z.yaw_deg);
            Edit::Strategy(m.strategy)
        }
        _ => return,
    };
    ed.apply(edit, gesture);
}

/// Outlines each footprint of the edited mission on the ground: red where it has an error,
/// yellow for a warning, white while held, grey otherwise.
fn outline_footprints(app: &MasonApp, list: &mut DrawList) {
    let doc = &app.editor.doc;
    let held = app.editor.grab.as_ref().map(|g| g.field.as_str());
    for (field, rects) in footprints(doc.mission()) {
        let worst = doc.diagnostics_at(&field).map(|d| d.severity).max();
        let colour = match worst {
            Some(Severity::Error) => [1.0, 0.2, 0.15, 1.0],
            Some(Severity::Warning) => [1.0, 0.8, 0.2, 1.0],
            None if held == Some(field.as_str()) => [1.0, 1.0, 1.0, 1.0],
            None => [0.75, 0.75, 0.8, 1.0],
        };
        for r in rects {
            list.outline(&r, 0.06, colour);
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

    fn pixel_of(view: &ViewCamera, p: DVec3) -> DVec2 {
        view.camera.project(&view.optical, p).unwrap()
    }

    #[test]
    fn a_click_picks_the_agent_or_brick_drawn_there() {
        let app = MasonApp::new(&mason_planner::Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let world = app.live.trial.world();
        let mut orbit = app.orbit;
        orbit.distance_m = 20.0;
        let uav = AgentId::new("uav1");
        orbit.target = world.vehicle_frame(&uav).unwrap().p_m;
        let view = orbit.view(800, 600);
        let at = pixel_of(&view, orbit.target);
        assert_eq!(
            pick(&app, &view, at + DVec2::new(3.0, -2.0)),
            Some(Picked::Agent(uav))
        );
        let brick = world.bricks()[0].id;
        let mut orbit = app.orbit;
        orbit.target = world.brick_frame(brick).p_m;
        orbit.distance_m = 3.0;
        let view = orbit.view(800, 600);
        let at = pixel_of(&view, orbit.target);
        assert_eq!(pick(&app, &view, at), Some(Picked::Brick(brick)));
        assert_eq!(pick(&app, &view, DVec2::new(-500.0, -500.0)), None);
    }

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
