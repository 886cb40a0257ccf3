//! Brick sequences: every layer of every channel and segment drawn to scale against its run,
//! bricks in their colours, laid with the gaps the layout spreads (a layer too long runs past
//! its run's end; the start a zig-zag corner keeps clear is shaded). Click a brick to select it; drag it along its layer to reorder; the palette
//! sets its colour; the buttons insert, delete, copy and draw layers at random.

use egui::{Color32, Pos2, Rect, RichText, Sense, Stroke, StrokeKind, Vec2};
use mason_planner::colour::{Colour, WallKind};
use mason_planner::edit::{Edit, LayerRef};
use mason_planner::{Mission, Pattern};

use super::{Editor, PathAction, Selection, inline_diagnostics};

const ROW_PX: f32 = 22.0;
const LABEL_PX: f32 = 70.0;

pub fn colour32(c: Colour) -> Color32 {
    let [r, g, b] = mason_sim::palette::brick(c);
    Color32::from_rgb(r, g, b)
}

pub fn show(ed: &mut Editor, ui: &mut egui::Ui) {
    tools(ed, ui);
    ui.separator();
    let m = ed.doc.mission().clone();
    let layout = mason_planner::layout::Layout::new(&m);
    let longest = run_lengths(&m, WallKind::Uav)
        .into_iter()
        .chain(run_lengths(&m, WallKind::Ugv))
        .fold(1.0, f64::max);
    // Room for a layer half as long again as the longest run, so an overflow shows.
    let px_per_m = ((ui.available_width() - LABEL_PX - 16.0) / (longest as f32 * 1.5)).clamp(15.0, 160.0);
    for wall in WallKind::ALL {
        ui.heading(match wall {
            WallKind::Uav => "UAV wall",
            WallKind::Ugv => "UGV wall",
        });
        let (runs, layers) = m.wall_shape(wall);
        for run in 1..=runs {
            let length = run_lengths(&m, wall)
                .get(run as usize - 1)
                .copied()
                .unwrap_or(0.0);
            let orange = if run == m.orange_run(wall) {
                ", reserved for orange"
            } else {
                ""
            };
            let clear = layout.run(wall, run).map_or(0.0, |r| r.corner_clear_m);
            let corner = if clear > 0.0 {
                format!(", the first {clear:.2} m kept clear at the corner")
            } else {
                String::new()
            };
            ui.label(
                RichText::new(format!(
                    "{} {run}: {length:.2} m{orange}{corner}",
                    wall.pattern_word()
                ))
                .strong(),
            );
            for layer in (1..=layers).rev() {
                let at = LayerRef { wall, run, layer };
                row(ed, ui, &m, at, (length, clear), px_per_m);
            }
        }
        // Lines the walls do not have (after the shape was changed).
        let stray: Vec<_> = m
            .pattern
            .lines
            .iter()
            .filter(|l| l.wall == wall && (l.run > runs || l.layer > layers))
            .map(|l| l.to_string())
            .collect();
        for line in stray {
            ui.label(RichText::new(format!("not on the wall: {line}")).color(Color32::LIGHT_RED));
        }
    }
}

fn run_lengths(m: &Mission, wall: WallKind) -> Vec<f64> {
    match wall {
        WallKind::Uav => m.uav_wall.channels.iter().map(|c| c.length_m).collect(),
        WallKind::Ugv => m.ugv_wall.segments.iter().map(|s| s.length_m).collect(),
    }
}

/// Where each brick of a layer lies along its run, in metres: the layout's even gaps, or the
/// rules' smallest gap when the layer does not fit.
/// Where each brick of a layer lies along its run, as the layout lays it: `clear_m` kept free
/// at the start, the rest spread in even gaps (never below the rules' minimum, so that a layer
/// too long shows running past the end).
fn spans(m: &Mission, bricks: &[Colour], run_m: f64, clear_m: f64) -> Vec<(f64, f64)> {
    let total: f64 = bricks.iter().map(|c| m.bricks.get(*c).length_m).sum();
    let gap = ((run_m - clear_m - total) / (bricks.len() as f64 + 1.0)).max(m.rules.min_gap_m);
    let mut along = clear_m + gap;
    bricks
        .iter()
        .map(|c| {
            let start = along;
            along += m.bricks.get(*c).length_m;
            let span = (start, along);
            along += gap;
            span
        })
        .collect()
}

fn row(
    ed: &mut Editor,
    ui: &mut egui::Ui,
    m: &Mission,
    at: LayerRef,
    (run_m, clear_m): (f64, f64),
    px_per_m: f32,
) {
    let bricks = m.pattern.layer(at.wall, at.run, at.layer).map(<[Colour]>::to_vec);
    let width = ui.available_width().max(LABEL_PX + 40.0);
    let (rect, response) = ui.allocate_exact_size(Vec2::new(width, ROW_PX), Sense::click());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, format!("{at}")));
    let selected_layer = ed.selected.is_some_and(|s| s.at == at);
    if response.clicked() {
        ed.selected = Some(Selection { at, brick: None });
    }
    let painter = ui.painter_at(rect.expand(2.0));
    let diagnostics: Vec<_> = ed.doc.diagnostics_of_layer(at).cloned().collect();
    let worst = diagnostics.iter().map(|d| d.severity).max();
    painter.text(
        rect.left_center() + Vec2::new(4.0, 0.0),
        egui::Align2::LEFT_CENTER,
        format!("Layer {}", at.layer),
        egui::FontId::proportional(12.0),
        ui.visuals().text_color(),
    );
    let x0 = rect.left() + LABEL_PX;
    let run_rect = Rect::from_min_size(
        Pos2::new(x0, rect.top() + 2.0),
        Vec2::new(run_m as f32 * px_per_m, ROW_PX - 4.0),
    );
    let outline = match worst {
        Some(s) => Stroke::new(2.0, super::severity_colour(s)),
        None if selected_layer => Stroke::new(2.0, ui.visuals().selection.stroke.color),
        None => Stroke::new(1.0, Color32::from_gray(120)),
    };
    painter.rect_stroke(run_rect, 2.0, outline, StrokeKind::Outside);
    if clear_m > 0.0 {
        let clear = Rect::from_min_size(
            run_rect.min,
            Vec2::new(clear_m as f32 * px_per_m, run_rect.height()),
        );
        painter.rect_filled(clear, 2.0, Color32::from_gray(70));
    }
    let Some(bricks) = bricks else {
        painter.text(
            run_rect.center(),
            egui::Align2::CENTER_CENTER,
            "missing: select, then Insert or Random layer",
            egui::FontId::proportional(11.0),
            Color32::LIGHT_RED,
        );
        inline_diagnostics(ui, diagnostics.iter());
        return;
    };
    let spans = spans(m, &bricks, run_m, clear_m);
    let pointer_x = ui.input(|i| i.pointer.interact_pos()).map(|p| p.x);
    let mut drop = None;
    for (i, (colour, (start, end))) in bricks.iter().zip(&spans).enumerate() {
        let r = Rect::from_min_max(
            Pos2::new(x0 + *start as f32 * px_per_m, rect.top() + 4.0),
            Pos2::new(x0 + *end as f32 * px_per_m, rect.bottom() - 4.0),
        );
        let id = ui.scope_id().with(("brick", at, i));
        let resp = ui.interact(r, id, Sense::click_and_drag());
        resp.widget_info(|| {
            egui::WidgetInfo::labeled(
                egui::Role::Button,
                true,
                format!("{at}, brick {}: {}", i + 1, colour.pattern_word()),
            )
        });
        let selected = ed.selected == Some(Selection { at, brick: Some(i) });
        let mut drawn = r;
        if resp.dragged()
            && let Some(x) = pointer_x
        {
            drawn = r.translate(Vec2::new(x - r.center().x, 0.0));
        }
        painter.rect_filled(drawn, 2.0, colour32(*colour));
        if r.right() > run_rect.right() + 0.5 {
            // The part beyond the run's end.
            let over = Rect::from_min_max(Pos2::new(run_rect.right().max(r.left()), r.top()), r.max);
            painter.rect_stroke(over, 0.0, Stroke::new(1.5, Color32::RED), StrokeKind::Inside);
        }
        if selected {
            painter.rect_stroke(drawn, 2.0, Stroke::new(2.0, Color32::WHITE), StrokeKind::Outside);
        }
        if resp.clicked() || resp.drag_started() {
            ed.selected = Some(Selection { at, brick: Some(i) });
        }
        if resp.drag_stopped()
            && let Some(x) = pointer_x
        {
            // The new place: among the other bricks, by their centres.
            let to = spans
                .iter()
                .enumerate()
                .filter(|(k, (s, e))| *k != i && x0 + ((s + e) / 2.0) as f32 * px_per_m < x)
                .count();
            drop = Some((i, to));
        }
    }
    if let Some((from, to)) = drop
        && from != to
    {
        ed.apply(Edit::MoveBrick { at, from, to }, false);
        ed.selected = Some(Selection { at, brick: Some(to) });
    }
    inline_diagnostics(ui, diagnostics.iter());
}

fn tools(ed: &mut Editor, ui: &mut egui::Ui) {
    let sel = ed.selected;
    ui.horizontal_wrapped(|ui| {
        ui.label(match sel {
            Some(Selection { at, brick: Some(b) }) => format!("{at}, brick {}", b + 1),
            Some(Selection { at, brick: None }) => format!("{at}"),
            None => "select a layer or a brick".into(),
        });
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("colour:");
        for c in Colour::ALL {
            let text = RichText::new(c.pattern_word()).color(Color32::WHITE).strong();
            let button = egui::Button::new(text)
                .fill(colour32(c))
                .stroke(if ed.brush == c {
                    Stroke::new(2.0, Color32::WHITE)
                } else {
                    Stroke::NONE
                });
            if ui
                .add(button)
                .on_hover_text("the selected brick's colour, and the colour Insert uses")
                .clicked()
            {
                ed.brush = c;
                if let Some(Selection {
                    at,
                    brick: Some(index),
                }) = sel
                {
                    ed.apply(Edit::SetBrick { at, index, colour: c }, false);
                }
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        let len = sel.map_or(0, |s| {
            ed.doc
                .mission()
                .pattern
                .layer(s.at.wall, s.at.run, s.at.layer)
                .map_or(0, <[Colour]>::len)
        });
        let brick = sel.and_then(|s| s.brick);
        if let Some(s) = sel {
            let before = brick.unwrap_or(0);
            if ui.button("Insert before").clicked() {
                insert(ed, s.at, before);
            }
            let after = brick.map_or(len, |b| b + 1);
            if ui.button("Insert after").clicked() {
                insert(ed, s.at, after);
            }
        }
        if let (Some(s), Some(b)) = (sel, brick) {
            if ui.button("Delete").clicked() {
                ed.apply(Edit::DeleteBrick { at: s.at, index: b }, false);
                ed.selected = Some(Selection {
                    at: s.at,
                    brick: None,
                });
            }
            if ui.add_enabled(b > 0, egui::Button::new("Move left")).clicked() {
                ed.apply(
                    Edit::MoveBrick {
                        at: s.at,
                        from: b,
                        to: b - 1,
                    },
                    false,
                );
                ed.selected = Some(Selection {
                    at: s.at,
                    brick: Some(b - 1),
                });
            }
            if ui
                .add_enabled(b + 1 < len, egui::Button::new("Move right"))
                .clicked()
            {
                ed.apply(
                    Edit::MoveBrick {
                        at: s.at,
                        from: b,
                        to: b + 1,
                    },
                    false,
                );
                ed.selected = Some(Selection {
                    at: s.at,
                    brick: Some(b + 1),
                });
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.add(egui::DragValue::new(&mut ed.seed).prefix("seed "));
        if let Some(s) = sel
            && ui
                .button("Random layer")
                .on_hover_text("draw the selected layer with the organisers' generator")
                .clicked()
        {
            ed.apply(
                Edit::RandomLayer {
                    at: s.at,
                    seed: ed.seed,
                },
                false,
            );
        }
        if ui
            .button("Generate pattern")
            .on_hover_text("draw every layer with the organisers' generator")
            .clicked()
        {
            let p = Pattern::generate(ed.seed, &ed.doc.mission().pattern_spec());
            ed.apply(Edit::Pattern(p), false);
        }
        if let Some(s) = sel {
            copy_layer(ed, ui, s.at);
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button("Import pattern...").clicked() {
            ed.ask_path(PathAction::ImportPattern);
        }
        if ui.button("Export pattern...").clicked() {
            ed.ask_path(PathAction::ExportPattern);
        }
    });
}

fn insert(ed: &mut Editor, at: LayerRef, index: usize) {
    ed.apply(
        Edit::InsertBrick {
            at,
            index,
            colour: ed.brush,
        },
        false,
    );
    ed.selected = Some(Selection {
        at,
        brick: Some(index),
    });
}

fn copy_layer(ed: &mut Editor, ui: &mut egui::Ui, from: LayerRef) {
    let m = ed.doc.mission();
    let targets: Vec<LayerRef> = WallKind::ALL
        .into_iter()
        .flat_map(|wall| {
            let (runs, layers) = m.wall_shape(wall);
            (1..=layers).flat_map(move |layer| (1..=runs).map(move |run| LayerRef { wall, run, layer }))
        })
        .filter(|t| *t != from)
        .collect();
    let mut to = ed.copy_to.filter(|t| targets.contains(t));
    egui::ComboBox::from_id_salt("copy-to")
        .selected_text(to.map_or("copy to...".into(), |t| t.to_string()))
        .show_ui(ui, |ui| {
            for t in &targets {
                ui.selectable_value(&mut to, Some(*t), t.to_string());
            }
        });
    ed.copy_to = to;
    if let Some(to) = to
        && ui.button("Copy layer").clicked()
    {
        ed.apply(Edit::CopyLayer { from, to }, false);
        ed.selected = Some(Selection { at: to, brick: None });
    }
}
