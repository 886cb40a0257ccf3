//! The panels around the 3D view: run controls, the fleet (with fault injection) and tasks,
//! the event log, and the selected agent's camera with the detector's overlay beside its
//! controller plots.

use egui::{Color32, Pos2, Stroke};
use egui_plot::{Legend, Line, Plot};
use glam::DVec2;
use mason_planner::colour::Colour;
use mason_planner::messages::{OperatorCommand, TaskKind};
use mason_planner::mission::{AgentId, VehicleModel};
use mason_planner::station::{Link, Mode};
use mason_sim::onboard::Machine;
use mason_sim::vision::blob::Blob;
use mason_sim::vision::front::detect_front;
use mason_sim::vision::pick::detect_pick;
use mason_sim::{CameraId, Fault};

use super::MasonApp;
use super::live::SPEEDS;
use crate::render::{DrawList, ViewCamera};

pub fn controls(app: &mut MasonApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        let live = &mut app.live;
        let label = if live.playing { "Pause" } else { "Play" };
        if ui.button(label).clicked() {
            live.playing = !live.playing;
        }
        if ui.button("Step").on_hover_text("One physics step").clicked() {
            live.playing = false;
            live.step_once();
        }
        egui::ComboBox::from_label("speed")
            .selected_text(SPEEDS[live.speed].1)
            .show_ui(ui, |ui| {
                for (i, (_, name)) in SPEEDS.iter().enumerate() {
                    ui.selectable_value(&mut live.speed, i, *name);
                }
            });
        ui.separator();
        if ui
            .button("Reset")
            .on_hover_text("Start this seed again")
            .clicked()
        {
            let seed = live.seed();
            restart(app, seed);
        }
        ui.add(egui::DragValue::new(&mut app.seed_input).prefix("seed "));
        if ui.button("Restart with seed").clicked() {
            restart(app, app.seed_input);
        }
        ui.separator();
        match &app.recording {
            None => {
                if ui
                    .button("Record")
                    .on_hover_text("Start a rerun recording (.rrd) in the current directory")
                    .clicked()
                {
                    let path = std::path::PathBuf::from(format!(
                        "mason-seed{}-t{:.0}.rrd",
                        app.live.seed(),
                        app.live.trial.time_secs()
                    ));
                    app.status = app.start_recording(path).err().map(|e| format!("{e:#}"));
                }
            }
            Some(r) => {
                let label = format!("Stop recording {}", r.path.display());
                if ui.button(label).clicked() {
                    app.status = match app.stop_recording() {
                        Ok(Some(p)) => Some(format!("wrote {}", p.display())),
                        Ok(None) => None,
                        Err(e) => Some(format!("{e:#}")),
                    };
                }
            }
        }
        ui.separator();
        let t = app.live.trial.time_secs();
        let score = app.live.trial.score();
        let timing = if app.show_timing {
            format!(
                "x{:5.1} real time   frame {:5.1} ms   ",
                app.live.real_time_factor, app.frame_ms
            )
        } else {
            String::new()
        };
        ui.monospace(format!(
            "t {t:7.2} s   {timing}points {}/{}",
            score.points, score.max_points
        ));
        ui.separator();
        let mut preset = app.preset;
        egui::ComboBox::from_label("layout")
            .selected_text(preset.name())
            .show_ui(ui, |ui| {
                for p in super::layout::Preset::ALL {
                    ui.selectable_value(&mut preset, p, p.name());
                }
            });
        app.set_preset(preset);
        if let Some(e) = &app.live.error {
            ui.colored_label(Color32::RED, e);
        }
        if let Some(s) = &app.status {
            ui.colored_label(Color32::YELLOW, s);
        }
    });
}

fn restart(app: &mut MasonApp, seed: u64) {
    app.status = app.live.restart(seed).err().map(|e| e.to_string());
}

fn link_text(link: &Link) -> String {
    match link {
        Link::Up => "link up".into(),
        Link::Lost { since_secs, .. } => format!("link LOST since {since_secs:.1} s"),
    }
}

fn mode_text(mode: &Mode) -> String {
    match mode {
        Mode::Active => "active".into(),
        Mode::Held { until_secs: Some(t) } => format!("held until {t:.1} s"),
        Mode::Held { until_secs: None } => "held (release needed)".into(),
        Mode::Yielding { to } => format!("yielding to {to}"),
    }
}

/// The brick or slot clicked in the 3D view.
fn inspected(app: &MasonApp, ui: &mut egui::Ui) {
    use super::view3d::Picked;
    let world = app.live.trial.world();
    let text = match &app.inspected {
        None => return,
        Some(Picked::Agent(a)) => format!("{a}"),
        Some(Picked::Brick(id)) => {
            let b = &world.bricks()[id.0 as usize];
            let p = world.brick_frame(*id).p_m;
            format!(
                "brick {} ({}, {:.1} kg) from the {} pile: {:?}, at ({:.2}, {:.2}, {:.2}) m",
                id.0, b.colour, b.mass_kg, b.pile, b.state, p.x, p.y, p.z
            )
        }
        Some(Picked::Slot(id)) => {
            let s = world.layout().slot(*id);
            format!(
                "slot {} of the {}: run {}, layer {}, place {}, {} wanted, empty",
                id.0,
                s.wall,
                s.run,
                s.layer,
                s.index + 1,
                s.colour
            )
        }
    };
    ui.group(|ui| {
        ui.strong("Selected in the view");
        ui.label(text);
    });
}

pub fn fleet(app: &mut MasonApp, ui: &mut egui::Ui) {
    inspected(app, ui);
    let now = app.live.trial.time_secs();
    let mut select = None;
    let mut inject = Vec::new();
    egui::ScrollArea::vertical().show(ui, |ui| {
        let station = app.live.trial.station();
        for o in app.live.trial.onboard() {
            let agent = &o.agent;
            let chosen = app.selected.as_ref() == Some(agent);
            let record = station.agents().get(agent);
            egui::Frame::group(ui.style()).show(ui, |ui| {
                if ui
                    .selectable_label(chosen, egui::RichText::new(agent.to_string()).strong())
                    .clicked()
                {
                    select = Some(agent.clone());
                }
                let state = if o.is_down() {
                    "DOWN"
                } else if o.holding_for_link() {
                    "holding: no word from the station"
                } else if o.frozen {
                    "frozen"
                } else {
                    "running"
                };
                let task = o
                    .task
                    .as_ref()
                    .map_or("idle".to_string(), |t| format!("{}: {}", t.id, t.kind.name()));
                let carrying = match &o.machine {
                    Machine::Uav(m) => m.carrying.map(|c| c.to_string()).unwrap_or("nothing".into()),
                    Machine::Ugv(m) => {
                        let c = m.carrying();
                        if c.is_empty() {
                            "nothing".into()
                        } else {
                            c.iter().map(Colour::to_string).collect::<Vec<_>>().join(" ")
                        }
                    }
                };
                ui.label(format!("{state}; {task}"));
                ui.label(format!(
                    "carrying {carrying}; picks {} places {}",
                    o.picks, o.places
                ));
                if let Some(r) = record {
                    let corridor = r
                        .leg
                        .as_ref()
                        .map_or("-".into(), |l| format!("{:.1} m", l.altitude_m));
                    ui.label(format!(
                        "{}; {}; corridor {corridor}",
                        link_text(&r.link),
                        mode_text(&r.mode)
                    ));
                }
                ui.horizontal_wrapped(|ui| {
                    let a = agent.clone();
                    if ui.small_button("comm loss 10 s").clicked() {
                        inject.push(Fault::CommLoss {
                            agent: a.clone(),
                            from_secs: now,
                            to_secs: now + 10.0,
                        });
                    }
                    if ui.small_button("magnet fail").clicked() {
                        inject.push(Fault::AttachFail {
                            agent: a.clone(),
                            nth: o.picks + 1,
                        });
                    }
                    if ui.small_button("slip").clicked() {
                        inject.push(Fault::PlaceSlip {
                            agent: a.clone(),
                            nth: o.places + 1,
                        });
                    }
                    if ui.small_button("crash").clicked() {
                        inject.push(Fault::Crash {
                            agent: a.clone(),
                            at_secs: now,
                            reboot_secs: 20.0,
                        });
                    }
                });
            });
        }
        ui.separator();
        ui.horizontal(|ui| {
            for (label, command) in [
                ("Pause all", OperatorCommand::Pause),
                ("Resume all", OperatorCommand::Resume),
                ("Trial reset", OperatorCommand::Reset),
            ] {
                if ui.button(label).clicked() {
                    inject.push(Fault::Operator {
                        at_secs: now,
                        command,
                    });
                }
            }
        });
        ui.separator();
        ui.heading("Tasks");
        for t in station.tasks().live_tasks() {
            let waits = station
                .agents()
                .get(&t.agent)
                .map_or(String::new(), |r| match (&r.link, &r.mode) {
                    (Link::Lost { .. }, _) => "; waits for the link".into(),
                    (_, Mode::Yielding { to }) => format!("; waits for {to} to pass"),
                    (_, Mode::Held { .. }) => "; held".into(),
                    _ if t.state == mason_planner::tasks::TaskState::Assigned => {
                        "; waits for the agent to engage".into()
                    }
                    _ => String::new(),
                });
            ui.label(format!(
                "{} {}: {} ({:?}{waits})",
                t.id,
                t.agent,
                t.kind.name(),
                t.state
            ));
        }
        let score = app.live.trial.score();
        ui.separator();
        ui.label(format!(
            "UAV wall {}/{}   UGV wall {}/{}",
            score.uav_wall.placed, score.uav_wall.expected, score.ugv_wall.placed, score.ugv_wall.expected
        ));
        slots(app, ui);
        ui.separator();
        ui.label("Pickup scores (rows of the UAV pile)");
        heat_map(ui, &station.scores().values());
    });
    for f in inject {
        app.live.inject(f);
    }
    if select.is_some() {
        app.select(select);
    }
}

/// The placement slots of each wall by run and layer: filled squares are laid, outlines empty.
fn slots(app: &MasonApp, ui: &mut egui::Ui) {
    let world = app.live.trial.world();
    let layout = world.layout();
    for wall in mason_planner::colour::WallKind::ALL {
        let placed = world.placed(wall);
        ui.label(format!("{wall} slots, top layer first"));
        let (runs, layers) = app.live.mission.wall_shape(wall);
        for layer in (1..=layers).rev() {
            ui.horizontal(|ui| {
                ui.spacing_mut().item_spacing.x = 1.0;
                for run in 1..=runs {
                    for s in layout
                        .slots
                        .iter()
                        .filter(|s| s.wall == wall && s.run == run && s.layer == layer)
                    {
                        let [r, g, b] = mason_sim::palette::brick(s.colour);
                        let c = Color32::from_rgb(r, g, b);
                        let (rect, response) =
                            ui.allocate_exact_size(egui::vec2(7.0, 10.0), egui::Sense::hover());
                        if placed.contains_key(&s.id) {
                            ui.painter().rect_filled(rect, 0.0, c);
                        } else {
                            ui.painter().rect_stroke(
                                rect,
                                0.0,
                                Stroke::new(1.0, c),
                                egui::StrokeKind::Inside,
                            );
                        }
                        response.on_hover_text(format!(
                            "run {run}, layer {layer}, slot {}: {}",
                            s.index + 1,
                            s.colour
                        ));
                    }
                    ui.add_space(4.0);
                }
            });
        }
    }
}

/// A grid of values as shades, brighter for higher.
fn heat_map(ui: &mut egui::Ui, values: &[Vec<f64>]) {
    let max = values.iter().flatten().copied().fold(f64::MIN, f64::max);
    let min = values.iter().flatten().copied().fold(f64::MAX, f64::min);
    for row in values {
        ui.horizontal(|ui| {
            ui.spacing_mut().item_spacing.x = 2.0;
            for v in row {
                let t = if max > min { (v - min) / (max - min) } else { 0.5 };
                let shade = (40.0 + 200.0 * t) as u8;
                let (rect, response) = ui.allocate_exact_size(egui::vec2(28.0, 16.0), egui::Sense::hover());
                ui.painter()
                    .rect_filled(rect, 2.0, Color32::from_rgb(shade, shade / 2, 255 - shade));
                response.on_hover_text(format!("{v:.3}"));
            }
        });
    }
}

pub fn events(app: &mut MasonApp, ui: &mut egui::Ui) {
    let mut select = None;
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .stick_to_bottom(true)
        .show(ui, |ui| {
            let events = app.live.trial.station().events();
            let from = events.len().saturating_sub(300);
            for e in &events[from..] {
                let text = e.to_string();
                let r = ui.selectable_label(e.agent.is_some() && e.agent == app.selected, text);
                if r.clicked() {
                    select = e.agent.clone();
                }
            }
        });
    if select.is_some() {
        app.select(select);
    }
}

/// The cameras of an agent's vehicle, by name.
fn cameras_of(app: &MasonApp, agent: &AgentId) -> Vec<String> {
    match app.live.mission.model(agent) {
        Some(VehicleModel::Uav(m)) => m.cameras.iter().map(|c| c.name.clone()).collect(),
        Some(VehicleModel::Ugv(m)) => m.cameras.iter().map(|c| c.name.clone()).collect(),
        None => Vec::new(),
    }
}

/// The run and layer the agent is about to place in, if its task is a place.
fn place_target(app: &MasonApp, agent: &AgentId) -> Option<mason_sim::PlaceTarget> {
    let o = app.live.trial.onboard().iter().find(|o| &o.agent == agent)?;
    let TaskKind::Place { slot, .. } = &o.task.as_ref()?.kind else {
        return None;
    };
    let s = app.live.trial.world().layout().slot(*slot);
    Some(mason_sim::PlaceTarget {
        wall: s.wall,
        run: s.run,
        layer: s.layer,
    })
}

/// The colour the agent's task is after, for the detector overlay.
fn task_colour(app: &MasonApp, agent: &AgentId) -> Option<Colour> {
    let o = app.live.trial.onboard().iter().find(|o| &o.agent == agent)?;
    match &o.task.as_ref()?.kind {
        TaskKind::Pick { colour, .. } | TaskKind::Place { colour, .. } => Some(*colour),
        _ => None,
    }
}

pub fn camera(app: &mut MasonApp, ui: &mut egui::Ui) {
    let mut unpin = None;
    for (i, id) in app.pinned.clone().iter().enumerate() {
        ui.horizontal(|ui| {
            ui.strong(format!("{}/{}", id.agent, id.camera));
            if ui.small_button("unpin").clicked() {
                unpin = Some(i);
            }
        });
        camera_image(app, ui, id);
    }
    if let Some(i) = unpin {
        app.pinned.remove(i);
    }
    let Some(agent) = app.selected.clone() else {
        ui.label("Select an agent (in the fleet list, the event log or the 3D view) to see its cameras and controller.");
        return;
    };
    let names = cameras_of(app, &agent);
    let mut camera = app.camera.clone().or_else(|| names.first().cloned());
    ui.horizontal(|ui| {
        ui.strong(agent.to_string());
        for n in &names {
            if ui.selectable_label(camera.as_ref() == Some(n), n).clicked() {
                camera = Some(n.clone());
            }
        }
        if let Some(n) = &camera
            && ui
                .small_button("pin")
                .on_hover_text("Keep this camera in the panel")
                .clicked()
        {
            let id = CameraId::new(&agent, n);
            if !app.pinned.contains(&id) {
                app.pinned.push(id);
            }
        }
    });
    app.camera = camera.clone();
    if let Some(name) = camera {
        let id = CameraId::new(&agent, &name);
        if !app.pinned.contains(&id) {
            camera_image(app, ui, &id);
        }
    }
    plots(app, ui, &agent);
}

fn camera_image(app: &mut MasonApp, ui: &mut egui::Ui, id: &CameraId) {
    let world = app.live.trial.world();
    let (cam, optical) = match world.camera(id) {
        Ok(c) => c,
        Err(e) => {
            ui.colored_label(Color32::RED, e.to_string());
            return;
        }
    };
    let view = ViewCamera::pinhole(&cam, optical);
    let list = DrawList::world(world, Some(&id.agent));
    let img = match app.renderer.render(&list, &view) {
        Ok(i) => i,
        Err(e) => {
            ui.colored_label(Color32::RED, e.to_string());
            return;
        }
    };
    app.record_image(id, &img);
    let colour = task_colour(app, &id.agent);
    // A place camera with a place in hand looks for the channel or the last brick's edge.
    let edge = place_target(app, &id.agent)
        .filter(|_| id.camera == "side" || id.camera == "arm")
        .and_then(|t| crate::sensors::find_edge(app.live.trial.world(), &cam, &optical, &img, t));
    let blob = match (id.camera.as_str(), colour, &edge) {
        (_, _, Some(e)) => Some(e.blob.clone()),
        ("front", Some(c), _) => detect_front(&img, c),
        ("front", None, _) => None,
        _ => detect_pick(&img, colour),
    };
    let (w, h) = (img.width() as usize, img.height() as usize);
    let tex = egui::ColorImage::from_rgba_unmultiplied([w, h], img.as_raw());
    let key = format!("{}/{}", id.agent, id.camera);
    let texture = match app.camera_textures.get_mut(&key) {
        Some(t) => {
            t.set(tex, egui::TextureOptions::LINEAR);
            t.clone()
        }
        None => {
            let t = ui.ctx().load_texture(&key, tex, egui::TextureOptions::LINEAR);
            app.camera_textures.insert(key, t.clone());
            t
        }
    };
    let width = ui.available_width().min(w as f32);
    let scale = width / w as f32;
    let response = ui.add(egui::Image::new((
        texture.id(),
        egui::vec2(width, h as f32 * scale),
    )));
    let rect = response.rect;
    let to_screen = |p: DVec2| Pos2::new(rect.min.x + p.x as f32 * scale, rect.min.y + p.y as f32 * scale);
    let painter = ui.painter_at(rect);
    let centre = DVec2::new(cam.cx_px, cam.cy_px);
    let c = to_screen(centre);
    let grey = Stroke::new(1.0, Color32::from_gray(220));
    painter.line_segment([c - egui::vec2(8.0, 0.0), c + egui::vec2(8.0, 0.0)], grey);
    painter.line_segment([c - egui::vec2(0.0, 8.0), c + egui::vec2(0.0, 8.0)], grey);
    match &blob {
        Some(b) => overlay(&painter, b, centre, &to_screen),
        None => {
            painter.text(
                rect.left_top() + egui::vec2(6.0, 6.0),
                egui::Align2::LEFT_TOP,
                "nothing detected",
                egui::FontId::monospace(12.0),
                Color32::YELLOW,
            );
        }
    }
    if let Some(e) = &edge {
        let p = to_screen(e.point_px);
        let d = DVec2::from_angle(e.angle_deg.to_radians()) * 40.0;
        painter.circle_stroke(p, 5.0, Stroke::new(2.0, Color32::YELLOW));
        painter.arrow(
            p,
            to_screen(e.point_px + d) - p,
            Stroke::new(2.0, Color32::YELLOW),
        );
        ui.monospace(format!(
            "edge at ({:.1}, {:.1}) px, run heading {:+.1} deg in the image",
            e.point_px.x, e.point_px.y, e.angle_deg
        ));
    } else if let Some(b) = &blob {
        let e = b.centre_px - centre;
        ui.monospace(format!(
            "centre ({:.1}, {:.1}) px  error ({:+.1}, {:+.1}) px  yaw {:+.1} deg  area {:.0} px",
            b.centre_px.x, b.centre_px.y, e.x, e.y, b.yaw_deg, b.area_px
        ));
    }
}

/// The detector's overlay: contour, centre, yaw axis and the error vector from the image centre.
fn overlay(painter: &egui::Painter, b: &Blob, centre: DVec2, to_screen: &dyn Fn(DVec2) -> Pos2) {
    let contour: Vec<Pos2> = b
        .contour
        .iter()
        .map(|p| to_screen(DVec2::new(f64::from(p[0]), f64::from(p[1]))))
        .collect();
    if contour.len() > 2 {
        painter.add(egui::Shape::closed_line(
            contour,
            Stroke::new(1.5, Color32::GREEN),
        ));
    }
    let c = to_screen(b.centre_px);
    painter.circle_filled(c, 3.0, Color32::GREEN);
    let axis = DVec2::from_angle(b.yaw_deg.to_radians()) * b.area_px.sqrt() * 0.6;
    painter.line_segment(
        [to_screen(b.centre_px - axis), to_screen(b.centre_px + axis)],
        Stroke::new(1.5, Color32::LIGHT_BLUE),
    );
    painter.arrow(
        to_screen(centre),
        c - to_screen(centre),
        Stroke::new(1.5, Color32::RED),
    );
}

fn plots(app: &MasonApp, ui: &mut egui::Ui, agent: &AgentId) {
    let Some(h) = app.live.history.get(agent) else {
        return;
    };
    let series = h.series();
    let link = egui::Id::unique("controller plots");
    let height = ((ui.available_height() - 20.0) / 2.0).max(80.0);
    for (title, range) in [("image errors", 0..4), ("commands", 4..8)] {
        ui.label(title);
        Plot::new(title)
            .height(height)
            .legend(Legend::default())
            .link_axis(link, [true, false])
            .show(ui, |p| {
                for (name, pts) in &series[range] {
                    p.line(Line::new(*name, pts.clone()));
                }
            });
    }
}
