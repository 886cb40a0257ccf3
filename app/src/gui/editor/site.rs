//! The editor's forms: piles (with their partitions and counts), corridors, walls and zones, the
//! roster and presets, and the mission's name and seed. Each form edits a copy of its section;
//! a change is one [`Edit`], and the changes of one drag are one undo step.

use egui::{Color32, Pos2, Rect, RichText, Stroke, StrokeKind, Vec2};
use glam::DVec2;
use mason_planner::colour::{Colour, WallKind};
use mason_planner::edit::Edit;
use mason_planner::mission::{
    AgentId, PileBlock, PileRow, StrategyKind, UavWall, UgvWall, UnladenRule, Vehicle, VehicleModel,
};
use mason_planner::{Mission, Pattern};

use super::pattern::colour32;
use super::{Editor, inline_diagnostics};

/// Edits a copy of one section of the mission; when the form changed it, the copy becomes an
/// edit. While the pointer is held (a drag on a number) the changes merge into one undo step.
fn section<T: Clone + PartialEq>(
    ed: &mut Editor,
    ui: &mut egui::Ui,
    get: impl Fn(&Mission) -> &T,
    wrap: impl FnOnce(T) -> Edit,
    body: impl FnOnce(&mut egui::Ui, &mut T),
) {
    let mut value = get(ed.doc.mission()).clone();
    body(ui, &mut value);
    if value != *get(ed.doc.mission()) {
        let gesture = ui.input(|i| i.pointer.any_down());
        ed.apply(wrap(value), gesture);
    }
}

fn metres(ui: &mut egui::Ui, label: &str, v: &mut f64, range: std::ops::RangeInclusive<f64>) {
    ui.label(label);
    ui.add(egui::DragValue::new(v).speed(0.05).range(range).suffix(" m"));
}

fn degrees(ui: &mut egui::Ui, label: &str, v: &mut f64) {
    ui.label(label);
    ui.add(
        egui::DragValue::new(v)
            .speed(0.5)
            .range(-360.0..=360.0)
            .suffix(" deg"),
    );
}

fn point(ui: &mut egui::Ui, label: &str, p: &mut DVec2) {
    ui.label(label);
    ui.add(
        egui::DragValue::new(&mut p.x)
            .speed(0.05)
            .prefix("x ")
            .suffix(" m"),
    );
    ui.add(
        egui::DragValue::new(&mut p.y)
            .speed(0.05)
            .prefix("y ")
            .suffix(" m"),
    );
}

fn count(ui: &mut egui::Ui, label: &str, v: &mut u32, range: std::ops::RangeInclusive<u32>) {
    ui.label(label);
    ui.add(egui::DragValue::new(v).speed(0.1).range(range));
}

fn colour_box(ui: &mut egui::Ui, id: impl std::hash::Hash + std::fmt::Debug, c: &mut Colour) {
    egui::ComboBox::from_id_salt(id)
        .selected_text(RichText::new(c.pattern_word()).color(colour32(*c)))
        .show_ui(ui, |ui| {
            for k in Colour::ALL {
                ui.selectable_value(c, k, RichText::new(k.pattern_word()).color(colour32(k)));
            }
        });
}

pub fn piles(ed: &mut Editor, ui: &mut egui::Ui) {
    counts_table(ed.doc.mission(), ui);
    ui.separator();
    ui.heading("UAV pile");
    section(
        ed,
        ui,
        |m| &m.uav_pile,
        Edit::UavPile,
        |ui, p| {
            egui::Grid::new("uav-pile").num_columns(3).show(ui, |ui| {
                point(ui, "centre", &mut p.centre_m);
                ui.end_row();
                degrees(ui, "yaw", &mut p.yaw_deg);
                ui.end_row();
                metres(ui, "base length", &mut p.base_length_m, 0.5..=50.0);
                ui.end_row();
                metres(ui, "channel spacing", &mut p.channel_spacing_m, 0.05..=5.0);
                ui.end_row();
                count(ui, "partitions", &mut p.partitions, 1..=10);
                ui.end_row();
            });
            ui.label("Rows, from the back:");
            let mut remove = None;
            egui::Grid::new("uav-pile-rows").show(ui, |ui| {
                for (i, row) in p.rows.iter_mut().enumerate() {
                    ui.label(format!("row {}", i + 1));
                    colour_box(ui, ("uav-row", i), &mut row.colour);
                    ui.add(
                        egui::DragValue::new(&mut row.count)
                            .range(0..=100)
                            .suffix(" bricks"),
                    );
                    if ui.small_button("remove").clicked() {
                        remove = Some(i);
                    }
                    ui.end_row();
                }
            });
            if let Some(i) = remove {
                p.rows.remove(i);
            }
            if ui.button("Add row").clicked() {
                p.rows.push(PileRow {
                    colour: Colour::Red,
                    count: 6,
                });
            }
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("uav_pile"));
    uav_pile_sketch(ed.doc.mission(), ui);
    ui.separator();
    ui.heading("UGV pile");
    section(
        ed,
        ui,
        |m| &m.ugv_pile,
        Edit::UgvPile,
        |ui, p| {
            egui::Grid::new("ugv-pile").num_columns(3).show(ui, |ui| {
                point(ui, "centre", &mut p.centre_m);
                ui.end_row();
                degrees(ui, "yaw", &mut p.yaw_deg);
                ui.end_row();
                metres(ui, "gap between blocks", &mut p.block_gap_m, 0.0..=5.0);
                ui.end_row();
                metres(ui, "gap between bricks", &mut p.brick_gap_m, 0.0..=1.0);
                ui.end_row();
            });
            ui.label("Blocks, left to right:");
            let mut remove = None;
            egui::Grid::new("ugv-pile-blocks").show(ui, |ui| {
                for (i, block) in p.blocks.iter_mut().enumerate() {
                    ui.label(format!("block {}", i + 1));
                    colour_box(ui, ("ugv-block", i), &mut block.colour);
                    ui.add(
                        egui::DragValue::new(&mut block.count)
                            .range(0..=100)
                            .suffix(" bricks"),
                    );
                    ui.add(
                        egui::DragValue::new(&mut block.per_level)
                            .range(1..=20)
                            .suffix(" per level"),
                    );
                    if ui.small_button("remove").clicked() {
                        remove = Some(i);
                    }
                    ui.end_row();
                }
            });
            if let Some(i) = remove {
                p.blocks.remove(i);
            }
            if ui.button("Add block").clicked() {
                p.blocks.push(PileBlock {
                    colour: Colour::Red,
                    count: 5,
                    per_level: 5,
                });
            }
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("ugv_pile"));
    ugv_pile_sketch(ed.doc.mission(), ui);
}

/// The UGV pile from above, to scale: its blocks side by side, each with its bricks per level
/// and the number of levels they stack to.
fn ugv_pile_sketch(m: &Mission, ui: &mut egui::Ui) {
    let p = &m.ugv_pile;
    let widths: Vec<f64> = p
        .blocks
        .iter()
        .map(|b| b.width_m(m.bricks.get(b.colour).width_m, p.brick_gap_m))
        .collect();
    let total = widths.iter().sum::<f64>() + p.block_gap_m * widths.len().saturating_sub(1) as f64;
    let depth = p
        .blocks
        .iter()
        .map(|b| m.bricks.get(b.colour).length_m)
        .fold(0.1, f64::max);
    let width = ui.available_width().clamp(120.0, 520.0);
    let scale = width / (total.max(0.1) * 1.02) as f32;
    let height = (depth as f32 * scale).clamp(20.0, 200.0) + 16.0;
    let (rect, _) = ui.allocate_exact_size(Vec2::new(width, height), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_gray(40));
    let mut left = 0.0;
    for (b, w) in p.blocks.iter().zip(&widths) {
        let t = m.bricks.get(b.colour);
        let per = b.per_level.max(1);
        for k in 0..per {
            let x0 = left + f64::from(k) * (t.width_m + p.brick_gap_m);
            let r = Rect::from_min_size(
                Pos2::new(rect.left() + x0 as f32 * scale, rect.top() + 2.0),
                Vec2::new(t.width_m as f32 * scale, t.length_m as f32 * scale),
            );
            painter.rect_filled(r, 1.0, colour32(b.colour));
        }
        let levels = b.count.div_ceil(per);
        painter.text(
            Pos2::new(rect.left() + (left + w / 2.0) as f32 * scale, rect.bottom() - 2.0),
            egui::Align2::CENTER_BOTTOM,
            format!("{} bricks, {levels} levels", b.count),
            egui::FontId::proportional(11.0),
            Color32::WHITE,
        );
        left += w + p.block_gap_m;
    }
    painter.rect_stroke(rect, 0.0, Stroke::new(1.0, Color32::GRAY), StrokeKind::Inside);
}

/// Bricks in each pile against what each wall's pattern needs.
fn counts_table(m: &Mission, ui: &mut egui::Ui) {
    egui::Grid::new("pile-counts").striped(true).show(ui, |ui| {
        for h in ["", "UAV pile", "UAV wall needs", "UGV pile", "UGV wall needs"] {
            ui.strong(h);
        }
        ui.end_row();
        for c in Colour::ALL {
            ui.label(RichText::new(c.pattern_word()).color(colour32(c)));
            for (have, need) in [
                (m.uav_pile.count(c), m.pattern.count(WallKind::Uav, c) as u32),
                (m.ugv_pile.count(c), m.pattern.count(WallKind::Ugv, c) as u32),
            ] {
                ui.label(have.to_string());
                let text = RichText::new(need.to_string());
                ui.label(if have < need {
                    text.color(Color32::RED)
                } else {
                    text
                });
            }
            ui.end_row();
        }
    });
}

/// The UAV pile from above, to scale: rows of bricks and the partitions along the base.
fn uav_pile_sketch(m: &Mission, ui: &mut egui::Ui) {
    let p = &m.uav_pile;
    let rows = p.rows.len().max(1);
    let width = ui.available_width().clamp(120.0, 520.0);
    let scale = width / p.base_length_m.max(0.1) as f32;
    let height = (rows as f32 * p.channel_spacing_m as f32 * scale).clamp(20.0, 220.0) + 16.0;
    let (rect, _) = ui.allocate_exact_size(Vec2::new(width, height), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_gray(40));
    let row_h = (height - 16.0) / rows as f32;
    for (i, row) in p.rows.iter().enumerate() {
        let brick = m.bricks.get(row.colour);
        let n = f64::from(row.count);
        let gap = (p.base_length_m - n * brick.length_m) / (n + 1.0);
        let y = rect.top() + row_h * (i as f32 + 0.5);
        for k in 0..row.count {
            let x0 = gap + f64::from(k) * (brick.length_m + gap);
            let r = Rect::from_min_max(
                Pos2::new(rect.left() + x0 as f32 * scale, y - row_h * 0.3),
                Pos2::new(
                    rect.left() + (x0 + brick.length_m) as f32 * scale,
                    y + row_h * 0.3,
                ),
            );
            painter.rect_filled(r, 1.0, colour32(row.colour));
        }
    }
    let parts = p.partitions.max(1);
    for k in 1..parts {
        let x = rect.left() + width * k as f32 / parts as f32;
        painter.line_segment(
            [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
            Stroke::new(1.5, Color32::WHITE),
        );
    }
    for k in 0..parts {
        let x = rect.left() + width * (k as f32 + 0.5) / parts as f32;
        painter.text(
            Pos2::new(x, rect.bottom() - 2.0),
            egui::Align2::CENTER_BOTTOM,
            format!("partition {}", k + 1),
            egui::FontId::proportional(11.0),
            Color32::WHITE,
        );
    }
    painter.rect_stroke(rect, 0.0, Stroke::new(1.0, Color32::GRAY), StrokeKind::Inside);
}

pub fn corridors(ed: &mut Editor, ui: &mut egui::Ui) {
    ui.label("UAV transit legs fly in these corridors; the 3D view shows them as planes.");
    let bricks = ed.doc.mission().bricks.clone();
    section(
        ed,
        ui,
        |m| &m.corridors,
        Edit::Corridors,
        |ui, c| {
            let mut remove = None;
            egui::Grid::new("corridors").num_columns(3).show(ui, |ui| {
                for (i, alt) in c.altitudes_m.iter_mut().enumerate() {
                    ui.label(format!("corridor {}", i + 1));
                    ui.add(
                        egui::DragValue::new(alt)
                            .speed(0.05)
                            .range(0.0..=100.0)
                            .suffix(" m"),
                    );
                    if ui.small_button("remove").clicked() {
                        remove = Some(i);
                    }
                    ui.end_row();
                }
            });
            if let Some(i) = remove {
                let gone = c.altitudes_m.remove(i);
                c.by_colour.retain(|_, a| (*a - gone).abs() > 1e-9);
            }
            if ui.button("Add corridor").clicked() {
                let top = c.altitudes_m.iter().copied().fold(0.0, f64::max);
                c.altitudes_m.push(top + c.min_vertical_separation_m.max(1.0));
            }
            egui::Grid::new("corridor-rules").num_columns(2).show(ui, |ui| {
                metres(
                    ui,
                    "vertical separation",
                    &mut c.min_vertical_separation_m,
                    0.0..=20.0,
                );
                ui.end_row();
                metres(ui, "crossing clearance", &mut c.crossing_clearance_m, 0.0..=50.0);
                ui.end_row();
                ui.label("unladen flights");
                egui::ComboBox::from_id_salt("unladen")
                    .selected_text(match c.unladen {
                        UnladenRule::Highest => "highest corridor",
                        UnladenRule::Lowest => "lowest corridor",
                    })
                    .show_ui(ui, |ui| {
                        ui.selectable_value(&mut c.unladen, UnladenRule::Highest, "highest corridor");
                        ui.selectable_value(&mut c.unladen, UnladenRule::Lowest, "lowest corridor");
                    });
                ui.end_row();
            });
            ui.label("Which corridor each brick type flies in:");
            egui::Grid::new("corridor-by-colour")
                .num_columns(2)
                .show(ui, |ui| {
                    let alts = c.altitudes_m.clone();
                    for colour in Colour::ALL {
                        ui.label(RichText::new(colour.pattern_word()).color(colour32(colour)));
                        let mut chosen = c.by_colour.get(&colour).copied();
                        let weight = {
                            let mut plain = c.clone();
                            plain.by_colour.remove(&colour);
                            mason_planner::corridor::preferred(&plain, &bricks, Some(colour))
                        };
                        let text = |a: Option<f64>| match a {
                            None => format!("by weight ({weight} m)"),
                            Some(a) => format!("{a} m"),
                        };
                        egui::ComboBox::from_id_salt(("by-colour", colour))
                            .selected_text(text(chosen))
                            .show_ui(ui, |ui| {
                                ui.selectable_value(&mut chosen, None, text(None));
                                for a in &alts {
                                    ui.selectable_value(&mut chosen, Some(*a), text(Some(*a)));
                                }
                            });
                        match chosen {
                            Some(a) => c.by_colour.insert(colour, a),
                            None => c.by_colour.remove(&colour),
                        };
                        ui.end_row();
                    }
                });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("corridors"));
}

pub fn walls(ed: &mut Editor, ui: &mut egui::Ui) {
    ui.heading("UAV wall");
    section(
        ed,
        ui,
        |m| &m.uav_wall,
        Edit::UavWall,
        |ui, w| {
            egui::Grid::new("uav-wall").num_columns(3).show(ui, |ui| {
                point(ui, "base centre", &mut w.base_centre_m);
                ui.end_row();
                degrees(ui, "yaw", &mut w.yaw_deg);
                ui.end_row();
                metres(ui, "facade height", &mut w.facade_height_m, 0.1..=10.0);
                ui.end_row();
                degrees(ui, "zig-zag", &mut w.zigzag_deg);
                ui.end_row();
                let mut n = w.channels.len() as u32;
                count(ui, "channels", &mut n, 1..=8);
                resize(
                    &mut w.channels,
                    n as usize,
                    UavWall::default().channels[0].clone(),
                );
                ui.end_row();
                if let Some(first) = w.channels.first().map(|c| c.length_m) {
                    let mut length = first;
                    metres(ui, "channel length", &mut length, 0.5..=20.0);
                    if length != first {
                        w.channels.iter_mut().for_each(|c| c.length_m = length);
                    }
                    ui.end_row();
                }
                count(ui, "layers", &mut w.layers, 1..=10);
                ui.end_row();
                count(ui, "orange channel", &mut w.orange_channel, 1..=8);
                ui.end_row();
            });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("uav_wall"));
    ui.separator();
    ui.heading("UGV wall (the L)");
    section(
        ed,
        ui,
        |m| &m.ugv_wall,
        Edit::UgvWall,
        |ui, w| {
            egui::Grid::new("ugv-wall").num_columns(3).show(ui, |ui| {
                point(ui, "corner", &mut w.corner_m);
                ui.end_row();
                degrees(ui, "yaw", &mut w.yaw_deg);
                ui.end_row();
                let mut n = w.segments.len() as u32;
                count(ui, "segments", &mut n, 1..=2);
                resize(
                    &mut w.segments,
                    n as usize,
                    UgvWall::default().segments[0].clone(),
                );
                ui.end_row();
                for (i, s) in w.segments.iter_mut().enumerate() {
                    metres(
                        ui,
                        &format!("segment {} length", i + 1),
                        &mut s.length_m,
                        0.5..=20.0,
                    );
                    ui.end_row();
                }
                count(ui, "layers", &mut w.layers, 1..=10);
                ui.end_row();
                count(ui, "orange segment", &mut w.orange_segment, 1..=2);
                ui.end_row();
            });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("ugv_wall"));
    ui.separator();
    ui.heading("Take-off zone");
    section(
        ed,
        ui,
        |m| &m.arena.takeoff_zone,
        Edit::TakeoffZone,
        |ui, z| {
            egui::Grid::new("takeoff").num_columns(3).show(ui, |ui| {
                point(ui, "centre", &mut z.centre_m);
                ui.end_row();
                point(ui, "size", &mut z.size_m);
                ui.end_row();
                degrees(ui, "yaw", &mut z.yaw_deg);
                ui.end_row();
            });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("arena"));
    let missing = ed
        .doc
        .diagnostics()
        .iter()
        .any(|d| d.code == "pattern-missing-line" || d.code == "pattern-no-such-run");
    if missing
        && ui
            .button("Fit the pattern to the walls")
            .on_hover_text("draw the missing layers at random and drop the lines the walls no longer have")
            .clicked()
    {
        let fitted = fit_pattern(ed.doc.mission(), ed.seed);
        ed.apply(Edit::Pattern(fitted), false);
    }
}

/// Grows a list by copies of its last element (or of `fresh` when it is empty), or shrinks it.
fn resize<T: Clone>(v: &mut Vec<T>, n: usize, fresh: T) {
    let last = v.last().cloned().unwrap_or(fresh);
    v.resize(n, last);
}

/// The pattern with every line the walls have: existing lines kept, missing ones drawn with the
/// organisers' generator, lines beyond the walls dropped.
pub fn fit_pattern(m: &Mission, seed: u64) -> Pattern {
    let spec = m.pattern_spec();
    let mut lines = Vec::new();
    for wall in &spec.walls {
        for layer in 1..=wall.layers {
            for run in 1..=wall.runs {
                let bricks = m
                    .pattern
                    .layer(wall.wall, run, layer)
                    .map_or_else(|| wall.random_layer(seed, run, layer), <[Colour]>::to_vec);
                lines.push(mason_planner::pattern::PatternLine {
                    wall: wall.wall,
                    run,
                    layer,
                    bricks,
                });
            }
        }
    }
    Pattern { lines }
}

pub fn vehicles(ed: &mut Editor, ui: &mut egui::Ui) {
    ui.heading("Roster");
    let presets: Vec<String> = ed.doc.mission().presets.keys().cloned().collect();
    section(
        ed,
        ui,
        |m| &m.vehicles,
        Edit::Vehicles,
        |ui, roster| {
            let mut remove = None;
            egui::Grid::new("roster").striped(true).show(ui, |ui| {
                for (agent, v) in roster.iter_mut() {
                    ui.strong(agent.to_string());
                    egui::ComboBox::from_id_salt(("preset", agent.to_string()))
                        .selected_text(v.preset.clone())
                        .show_ui(ui, |ui| {
                            for p in &presets {
                                ui.selectable_value(&mut v.preset, p.clone(), p);
                            }
                        });
                    point(ui, "start", &mut v.start_m);
                    ui.add(
                        egui::DragValue::new(&mut v.start_yaw_deg)
                            .speed(0.5)
                            .suffix(" deg"),
                    );
                    if ui.small_button("remove").clicked() {
                        remove = Some(agent.clone());
                    }
                    ui.end_row();
                }
            });
            if let Some(a) = remove {
                roster.remove(&a);
            }
            ui.horizontal(|ui| {
                for p in &presets {
                    if ui.button(format!("Add {p}")).clicked() {
                        let stem = if p.contains("ur5") || p.contains("husky") {
                            "ugv"
                        } else {
                            "uav"
                        };
                        let id = (1..)
                            .map(|k| AgentId::new(&format!("{stem}{k}")))
                            .find(|id| !roster.contains_key(id))
                            .unwrap_or_else(|| AgentId::new(stem));
                        roster.insert(
                            id,
                            Vehicle {
                                preset: p.clone(),
                                start_m: DVec2::new(25.0, 3.0),
                                start_yaw_deg: 90.0,
                            },
                        );
                    }
                }
            });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("vehicles"));
    ui.separator();
    ui.heading("Brick types");
    section(
        ed,
        ui,
        |m| &m.bricks,
        Edit::Bricks,
        |ui, b| {
            egui::Grid::new("bricks").striped(true).show(ui, |ui| {
                for h in ["", "length", "mass", "points, UAV wall", "points, UGV wall"] {
                    ui.strong(h);
                }
                ui.end_row();
                for (c, t) in [
                    (Colour::Red, &mut b.red),
                    (Colour::Green, &mut b.green),
                    (Colour::Blue, &mut b.blue),
                    (Colour::Orange, &mut b.orange),
                ] {
                    ui.label(RichText::new(c.pattern_word()).color(colour32(c)));
                    ui.add(
                        egui::DragValue::new(&mut t.length_m)
                            .speed(0.01)
                            .range(0.05..=5.0)
                            .suffix(" m"),
                    );
                    ui.add(
                        egui::DragValue::new(&mut t.mass_kg)
                            .speed(0.05)
                            .range(0.0..=50.0)
                            .suffix(" kg"),
                    );
                    ui.add(
                        egui::DragValue::new(&mut t.points_uav_wall)
                            .speed(0.1)
                            .range(0.0..=100.0),
                    );
                    ui.add(
                        egui::DragValue::new(&mut t.points_ugv_wall)
                            .speed(0.1)
                            .range(0.0..=100.0),
                    );
                    ui.end_row();
                }
            });
        },
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("bricks"));
    ui.separator();
    ui.heading("Presets");
    let m = ed.doc.mission();
    egui::Grid::new("presets").striped(true).show(ui, |ui| {
        ui.strong("preset");
        ui.strong("kind");
        for c in Colour::ALL {
            ui.label(RichText::new(format!("{} margin", c.pattern_word())).color(colour32(c)));
        }
        ui.end_row();
        for (name, model) in &m.presets {
            ui.label(name);
            ui.label(match model {
                VehicleModel::Uav(u) => format!("UAV, {:.1} kg, {:.0} N", u.mass_kg, u.max_thrust_n()),
                VehicleModel::Ugv(u) => format!("UGV, arm payload {:.1} kg", u.arm.payload_kg),
            });
            for c in Colour::ALL {
                let margin = model.lift_margin(m.bricks.get(c).mass_kg);
                let text = RichText::new(format!("{margin:.2}"));
                ui.label(if margin < m.rules.min_lift_margin {
                    text.color(Color32::RED)
                } else {
                    text
                });
            }
            ui.end_row();
        }
    });
    ui.label(
        RichText::new(format!(
            "A vehicle lifts a brick with a margin of at least {:.2} (thrust to weight, or arm payload over mass).",
            m.rules.min_lift_margin
        ))
        .small(),
    );
    inline_diagnostics(ui, ed.doc.diagnostics_at("presets"));
}

pub fn general(ed: &mut Editor, ui: &mut egui::Ui) {
    section(
        ed,
        ui,
        |m| &m.name,
        Edit::Name,
        |ui, name| {
            ui.horizontal(|ui| {
                ui.label("name");
                ui.text_edit_singleline(name);
            });
        },
    );
    section(
        ed,
        ui,
        |m| &m.seed,
        Edit::Seed,
        |ui, seed| {
            ui.horizontal(|ui| {
                ui.label("run seed");
                ui.add(egui::DragValue::new(seed));
            });
        },
    );
    section(
        ed,
        ui,
        |m| &m.rules,
        Edit::Rules,
        |ui, rules| {
            ui.checkbox(
                &mut rules.uavs_may_lay_ugv_wall,
                "UAVs may lay the UGV wall once theirs is laid (not in the challenge)",
            );
        },
    );
    ui.separator();
    ui.heading("Strategy");
    section(
        ed,
        ui,
        |m| &m.strategy,
        Edit::Strategy,
        |ui, s| {
            egui::Grid::new("strategy").num_columns(3).show(ui, |ui| {
                ui.label("collaboration");
                egui::ComboBox::from_id_salt("strategy-kind")
                    .selected_text(s.kind.name())
                    .show_ui(ui, |ui| {
                        for kind in [StrategyKind::None, StrategyKind::DropZone] {
                            ui.selectable_value(&mut s.kind, kind, kind.name());
                        }
                    });
                ui.end_row();
                if s.kind == StrategyKind::DropZone {
                    point(ui, "drop zone centre", &mut s.drop_zone.centre_m);
                    ui.end_row();
                    point(ui, "drop zone size", &mut s.drop_zone.size_m);
                    ui.end_row();
                    degrees(ui, "drop zone yaw", &mut s.drop_zone.yaw_deg);
                    ui.end_row();
                    metres(ui, "gap between staged bricks", &mut s.spot_gap_m, 0.05..=2.0);
                    ui.end_row();
                }
            });
        },
    );
    let other = ed
        .doc
        .diagnostics()
        .iter()
        .filter(|d| super::Section::of_field(&d.field) == super::Section::General);
    inline_diagnostics(ui, other);
}
