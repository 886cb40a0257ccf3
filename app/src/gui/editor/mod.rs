//! The mission editor: brick sequences, piles, corridors, walls and zones, and the roster, over a
//! [`Document`] that validates on every edit, undoes and redoes every edit, and knows when it
//! has unsaved changes. Files are chosen by typing a path or from the recent list (no native
//! file dialog: it would pull in a desktop portal the CI machine does not have).

pub mod files;
mod pattern;
mod site;

use std::path::{Path, PathBuf};

use egui::{Color32, RichText};
use mason_planner::Mission;
use mason_planner::colour::Colour;
use mason_planner::edit::{Document, Edit, LayerRef};
use mason_planner::validate::{Diagnostic, Severity};

use super::MasonApp;
use files::Recent;

/// The editor's pages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    Pattern,
    Piles,
    Corridors,
    Walls,
    Vehicles,
    General,
}

impl Section {
    pub const ALL: [Section; 6] = [
        Section::Pattern,
        Section::Piles,
        Section::Corridors,
        Section::Walls,
        Section::Vehicles,
        Section::General,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Section::Pattern => "Brick sequences",
            Section::Piles => "Piles",
            Section::Corridors => "Corridors",
            Section::Walls => "Walls and zones",
            Section::Vehicles => "Vehicles",
            Section::General => "Mission",
        }
    }

    /// The page that edits a diagnostic's field.
    pub fn of_field(field: &str) -> Section {
        let head = field.split(['.', '[']).next().unwrap_or_default();
        match head {
            "pattern" => Section::Pattern,
            "uav_pile" | "ugv_pile" => Section::Piles,
            "corridors" => Section::Corridors,
            "uav_wall" | "ugv_wall" | "arena" => Section::Walls,
            "vehicles" | "presets" | "bricks" => Section::Vehicles,
            _ => Section::General,
        }
    }
}

/// A file chooser that is a path to type, with the recent files to pick from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathAction {
    Open,
    SaveAs,
    ImportPattern,
    ExportPattern,
}

impl PathAction {
    fn title(self) -> &'static str {
        match self {
            PathAction::Open => "Open mission",
            PathAction::SaveAs => "Save mission as",
            PathAction::ImportPattern => "Import pattern file",
            PathAction::ExportPattern => "Export pattern file",
        }
    }
}

#[derive(Debug, Clone)]
pub struct PathDialog {
    pub action: PathAction,
    pub path: String,
    pub error: Option<String>,
}

/// What waits for the unsaved-edits guard.
#[derive(Debug, Clone, PartialEq)]
pub enum Pending {
    Close,
    New,
    Open(PathBuf),
}

/// What is selected in the brick sequences: a layer, and perhaps one of its bricks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Selection {
    pub at: LayerRef,
    pub brick: Option<usize>,
}

/// The editor's state.
#[derive(Debug)]
pub struct Editor {
    pub doc: Document,
    /// Where the mission is saved; `None` for the embedded default or a new mission.
    pub path: Option<PathBuf>,
    pub section: Section,
    pub selected: Option<Selection>,
    /// The colour inserted bricks get.
    pub brush: Colour,
    /// Seed for a random layer or a generated pattern.
    pub seed: u64,
    pub copy_to: Option<LayerRef>,
    pub dialog: Option<PathDialog>,
    pub guard: Option<Pending>,
    pub recent: Recent,
    /// Where the recent list is kept, if anywhere.
    pub recent_file: Option<PathBuf>,
    /// The last thing the editor has to say (an error, or what was saved).
    pub message: Option<String>,
    /// The user chose to close despite unsaved edits.
    pub close_confirmed: bool,
    /// A footprint being dragged in the 3D view.
    pub grab: Option<Grab>,
}

/// A footprint held by the pointer in the 3D view: which one, and where it was grabbed from its
/// reference point.
#[derive(Debug, Clone, PartialEq)]
pub struct Grab {
    pub field: String,
    pub offset_m: glam::DVec2,
}

impl Editor {
    pub fn new(mission: Mission, path: Option<PathBuf>) -> Editor {
        Editor {
            seed: mission.seed,
            doc: Document::new(mission),
            path,
            section: Section::Pattern,
            selected: None,
            brush: Colour::Red,
            copy_to: None,
            dialog: None,
            guard: None,
            recent: Recent::default(),
            recent_file: None,
            message: None,
            close_confirmed: false,
            grab: None,
        }
    }

    /// Applies an edit (see [`Document::apply`]); one that does not fit is reported.
    pub fn apply(&mut self, edit: Edit, gesture: bool) {
        if let Err(e) = self.doc.apply(edit, gesture) {
            self.message = Some(e.to_string());
        }
    }

    /// The file's name, or what stands for it.
    pub fn name(&self) -> String {
        self.path
            .as_ref()
            .map_or_else(|| "unsaved mission".into(), |p| p.display().to_string())
    }

    /// The window title's part for the mission: its file and a dirty marker.
    pub fn title(&self) -> String {
        let marker = if self.doc.dirty() { " *" } else { "" };
        format!("{}{marker}", self.name())
    }

    /// Saves to the mission's file, or asks for one. True when it was written.
    pub fn save(&mut self) -> bool {
        match self.path.clone() {
            Some(p) => self.save_as(&p),
            None => {
                self.ask_path(PathAction::SaveAs);
                false
            }
        }
    }

    /// Saves atomically to `path` and makes it the mission's file.
    pub fn save_as(&mut self, path: &Path) -> bool {
        match self.doc.mission().save(path) {
            Ok(()) => {
                self.doc.mark_saved();
                self.path = Some(path.to_path_buf());
                self.remember(path);
                self.message = Some(format!("saved {}", path.display()));
                true
            }
            Err(e) => {
                self.message = Some(e.to_string());
                false
            }
        }
    }

    /// Opens `path`, after the guard if there are unsaved edits.
    pub fn open(&mut self, path: &Path) {
        if self.doc.dirty() {
            self.guard = Some(Pending::Open(path.to_path_buf()));
        } else {
            self.load(path);
        }
    }

    /// Starts a new mission from the MBZIRC defaults, after the guard if there are unsaved edits.
    pub fn new_mission(&mut self) {
        if self.doc.dirty() {
            self.guard = Some(Pending::New);
        } else {
            self.replace(Mission::default(), None);
        }
    }

    fn load(&mut self, path: &Path) -> bool {
        match files::open_mission(path) {
            Ok(m) => {
                self.replace(m, Some(path.to_path_buf()));
                self.remember(path);
                self.message = Some(format!("opened {}", path.display()));
                true
            }
            Err(e) => {
                self.message = Some(format!("{e:#}"));
                false
            }
        }
    }

    fn replace(&mut self, mission: Mission, path: Option<PathBuf>) {
        let (recent, recent_file) = (std::mem::take(&mut self.recent), self.recent_file.take());
        *self = Editor {
            recent,
            recent_file,
            section: self.section,
            ..Editor::new(mission, path)
        };
    }

    fn remember(&mut self, path: &Path) {
        self.recent.add(path);
        if let Some(file) = &self.recent_file
            && let Err(e) = self.recent.save(file)
        {
            self.message = Some(format!("{e:#}"));
        }
    }

    /// Replaces the pattern by an official pattern file's.
    pub fn import_pattern(&mut self, path: &Path) -> anyhow::Result<()> {
        let pattern = files::import_pattern(path)?;
        self.apply(Edit::Pattern(pattern), false);
        self.message = Some(format!("imported {}", path.display()));
        Ok(())
    }

    pub fn export_pattern(&mut self, path: &Path) -> anyhow::Result<()> {
        files::export_pattern(&self.doc.mission().pattern, path)?;
        self.message = Some(format!("exported the pattern to {}", path.display()));
        Ok(())
    }

    pub fn ask_path(&mut self, action: PathAction) {
        let path = match action {
            PathAction::Open | PathAction::SaveAs => self
                .path
                .as_ref()
                .map_or_else(|| "mission.toml".into(), |p| p.display().to_string()),
            PathAction::ImportPattern | PathAction::ExportPattern => "pattern.txt".into(),
        };
        self.dialog = Some(PathDialog {
            action,
            path,
            error: None,
        });
    }

    /// Undo, if there is something to undo.
    pub fn undo(&mut self) {
        self.doc.undo();
        self.fix_selection();
    }

    pub fn redo(&mut self) {
        self.doc.redo();
        self.fix_selection();
    }

    /// Drops a brick selection the pattern no longer has.
    fn fix_selection(&mut self) {
        if let Some(s) = &mut self.selected {
            let len = self
                .doc
                .mission()
                .pattern
                .layer(s.at.wall, s.at.run, s.at.layer)
                .map_or(0, <[Colour]>::len);
            if s.brick.is_some_and(|b| b >= len) {
                s.brick = None;
            }
        }
    }

    /// Goes to what a diagnostic concerns.
    pub fn go_to(&mut self, d: &Diagnostic) {
        self.section = Section::of_field(&d.field);
        if let Some(line) = d
            .pattern_line
            .and_then(|i| self.doc.mission().pattern.lines.get(i))
        {
            self.selected = Some(Selection {
                at: LayerRef {
                    wall: line.wall,
                    run: line.run,
                    layer: line.layer,
                },
                brick: None,
            });
        }
    }
}

pub fn severity_colour(s: Severity) -> Color32 {
    match s {
        Severity::Error => Color32::from_rgb(235, 80, 70),
        Severity::Warning => Color32::from_rgb(230, 190, 60),
    }
}

/// Lists `diagnostics` where they concern something, in their colours.
pub fn inline_diagnostics<'a>(ui: &mut egui::Ui, diagnostics: impl Iterator<Item = &'a Diagnostic>) {
    for d in diagnostics {
        ui.label(
            RichText::new(format!("{} [{}] {}", d.severity, d.code, d.message))
                .color(severity_colour(d.severity))
                .small(),
        );
    }
}

/// The editor panel.
pub fn show(app: &mut MasonApp, ui: &mut egui::Ui) {
    toolbar(app, ui);
    ui.separator();
    diagnostics(app, ui);
    ui.separator();
    ui.horizontal_wrapped(|ui| {
        for s in Section::ALL {
            let n = app
                .editor
                .doc
                .diagnostics()
                .iter()
                .filter(|d| Section::of_field(&d.field) == s)
                .count();
            let text = if n > 0 {
                format!("{} ({n})", s.title())
            } else {
                s.title().to_string()
            };
            ui.selectable_value(&mut app.editor.section, s, text);
        }
    });
    ui.separator();
    egui::ScrollArea::vertical()
        .id_salt("editor-page")
        .auto_shrink([false, false])
        .show(ui, |ui| match app.editor.section {
            Section::Pattern => pattern::show(&mut app.editor, ui),
            Section::Piles => site::piles(&mut app.editor, ui),
            Section::Corridors => site::corridors(&mut app.editor, ui),
            Section::Walls => site::walls(&mut app.editor, ui),
            Section::Vehicles => site::vehicles(&mut app.editor, ui),
            Section::General => site::general(&mut app.editor, ui),
        });
    // A gesture ends when the pointer lets go; the next drag is an undo step of its own.
    if !ui.input(|i| i.pointer.any_down()) {
        app.editor.doc.end_gesture();
    }
}

fn toolbar(app: &mut MasonApp, ui: &mut egui::Ui) {
    let ed = &mut app.editor;
    ui.horizontal_wrapped(|ui| {
        ui.strong(ed.title());
        if ed.doc.dirty() {
            ui.label(RichText::new("unsaved edits").color(severity_colour(Severity::Warning)));
        }
    });
    let mut run = false;
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("New")
            .on_hover_text("A new mission with the MBZIRC defaults")
            .clicked()
        {
            ed.new_mission();
        }
        if ui.button("Open...").clicked() {
            ed.ask_path(PathAction::Open);
        }
        ui.menu_button("Recent", |ui| {
            if ed.recent.files.is_empty() {
                ui.label("no recent files");
            }
            for f in ed.recent.files.clone() {
                if ui.button(f.display().to_string()).clicked() {
                    ed.open(&f);
                    ui.close();
                }
            }
        });
        if ui.button("Save").clicked() {
            ed.save();
        }
        if ui.button("Save as...").clicked() {
            ed.ask_path(PathAction::SaveAs);
        }
        ui.separator();
        let undo = ed.doc.undo_label().map(|l| format!("Undo {l}"));
        if ui
            .add_enabled(undo.is_some(), egui::Button::new("Undo"))
            .on_hover_text(undo.unwrap_or_else(|| "nothing to undo".into()))
            .clicked()
        {
            ed.undo();
        }
        let redo = ed.doc.redo_label().map(|l| format!("Redo {l}"));
        if ui
            .add_enabled(redo.is_some(), egui::Button::new("Redo"))
            .on_hover_text(redo.unwrap_or_else(|| "nothing to redo".into()))
            .clicked()
        {
            ed.redo();
        }
        ui.separator();
        let blocked = ed.doc.has_errors();
        let hint = if blocked {
            "the mission has errors; fix them to run it"
        } else {
            "start the live trial on this mission (reset goes back to it)"
        };
        run = ui
            .add_enabled(!blocked, egui::Button::new("Run this mission"))
            .on_hover_text(hint)
            .on_disabled_hover_text(hint)
            .clicked();
    });
    if let Some(m) = &ed.message {
        ui.label(RichText::new(m).small());
    }
    shortcuts(ed, ui);
    if run {
        app.run_edited();
    }
}

fn shortcuts(ed: &mut Editor, ui: &mut egui::Ui) {
    use egui::{Key, KeyboardShortcut, Modifiers};
    // A focused text field keeps its own undo.
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let (redo, undo, redo_y, save) = ui.input_mut(|i| {
        // Ctrl+Shift+Z first: egui's logical match would take it for Ctrl+Z otherwise.
        (
            i.consume_shortcut(&KeyboardShortcut::new(
                Modifiers::COMMAND | Modifiers::SHIFT,
                Key::Z,
            )),
            i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Z)),
            i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Y)),
            i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::S)),
        )
    });
    if redo || redo_y {
        ed.redo();
    } else if undo {
        ed.undo();
    }
    if save {
        ed.save();
    }
}

fn diagnostics(app: &mut MasonApp, ui: &mut egui::Ui) {
    let ed = &mut app.editor;
    let all = ed.doc.diagnostics();
    let errors = all.iter().filter(|d| d.severity == Severity::Error).count();
    let head = if all.is_empty() {
        "no problems: ready to run".to_string()
    } else {
        format!("{errors} errors, {} warnings", all.len() - errors)
    };
    let mut go = None;
    egui::CollapsingHeader::new(RichText::new(head).strong())
        .id_salt("diagnostics")
        .default_open(true)
        .show(ui, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("diagnostics-list")
                .max_height(120.0)
                .show(ui, |ui| {
                    for d in ed.doc.diagnostics() {
                        let text = RichText::new(d.to_string()).color(severity_colour(d.severity));
                        if ui
                            .selectable_label(false, text)
                            .on_hover_text("go to it")
                            .clicked()
                        {
                            go = Some(d.clone());
                        }
                    }
                });
        });
    if let Some(d) = go {
        ed.go_to(&d);
    }
}

/// The guard before losing unsaved edits, and the path dialogs.
pub fn modals(app: &mut MasonApp, ctx: &egui::Context) {
    guard(app, ctx);
    path_dialog(&mut app.editor, ctx);
}

fn guard(app: &mut MasonApp, ctx: &egui::Context) {
    let Some(pending) = app.editor.guard.clone() else {
        return;
    };
    let ed = &mut app.editor;
    let mut choice = None;
    egui::Modal::new(egui::Id::unique("unsaved-guard")).show(ctx, |ui| {
        ui.heading("Unsaved edits");
        ui.label(format!(
            "{} has edits that are not saved. Save them first?",
            ed.name()
        ));
        ui.horizontal(|ui| {
            if ui.button("Save").clicked() {
                choice = Some(true);
            }
            if ui.button("Discard edits").clicked() {
                choice = Some(false);
            }
            if ui.button("Cancel").clicked() {
                ed.guard = None;
            }
        });
    });
    let Some(save) = choice else {
        return;
    };
    if save && !ed.save() {
        // No file yet (the path dialog is open) or the save failed: keep the edits and stay.
        ed.guard = None;
        return;
    }
    ed.guard = None;
    match pending {
        Pending::Close => {
            ed.close_confirmed = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        Pending::New => ed.replace(Mission::default(), None),
        Pending::Open(p) => {
            ed.load(&p);
        }
    }
}

fn path_dialog(ed: &mut Editor, ctx: &egui::Context) {
    let Some(dialog) = &mut ed.dialog else {
        return;
    };
    let mut go = false;
    let mut cancel = false;
    let mut picked = None;
    egui::Modal::new(egui::Id::unique("path-dialog")).show(ctx, |ui| {
        ui.heading(dialog.action.title());
        let field = ui.add(
            egui::TextEdit::singleline(&mut dialog.path)
                .desired_width(420.0)
                .hint_text("path to the file"),
        );
        field.widget_info(|| egui::WidgetInfo::labeled(egui::Role::TextInput, true, "file path"));
        if field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
            go = true;
        }
        if dialog.action == PathAction::Open && !ed.recent.files.is_empty() {
            ui.label("Recent:");
            for f in &ed.recent.files {
                if ui.link(f.display().to_string()).clicked() {
                    picked = Some(f.clone());
                }
            }
        }
        if let Some(e) = &dialog.error {
            ui.label(RichText::new(e).color(severity_colour(Severity::Error)));
        }
        ui.horizontal(|ui| {
            go |= ui.button("OK").clicked();
            cancel = ui.button("Cancel").clicked();
        });
    });
    if cancel {
        ed.dialog = None;
        return;
    }
    if let Some(p) = picked {
        dialog.path = p.display().to_string();
        go = true;
    }
    if !go {
        return;
    }
    let action = dialog.action;
    let path = PathBuf::from(dialog.path.trim());
    let result = match action {
        PathAction::Open => {
            ed.dialog = None;
            ed.open(&path);
            Ok(())
        }
        PathAction::SaveAs => {
            if ed.save_as(&path) {
                Ok(())
            } else {
                Err(ed.message.clone().unwrap_or_default())
            }
        }
        PathAction::ImportPattern => ed.import_pattern(&path).map_err(|e| format!("{e:#}")),
        PathAction::ExportPattern => ed.export_pattern(&path).map_err(|e| format!("{e:#}")),
    };
    match result {
        Ok(()) => ed.dialog = None,
        Err(e) => {
            if let Some(d) = &mut ed.dialog {
                d.error = Some(e);
            }
        }
    }
}
