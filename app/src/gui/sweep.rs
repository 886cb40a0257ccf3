//! The Sweep tab: a sweep directory (`mason sweep --out DIR`) opened in the window, its summary
//! per variant and each trial's points, and a trial played in the live view from the variant's
//! mission the sweep kept (`variants/vN.toml`) on its seed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use egui::{Color32, RichText};
use mason_planner::Mission;
use mason_sim::sweep::SweepSummary;

use super::MasonApp;

/// A sweep as the tab shows it.
#[derive(Debug, Clone)]
pub struct OpenedSweep {
    pub dir: PathBuf,
    pub summary: SweepSummary,
    pub seeds: Vec<u64>,
    /// Each trial's points, or its error, by variant and seed; a trial not run is absent.
    pub trials: BTreeMap<(usize, u64), Result<f64, String>>,
    /// Whether the sweep ran under a fault schedule (the live view does not replay it).
    pub has_faults: bool,
}

/// The tab's state: the directory typed, the sweep opened, and what went wrong.
#[derive(Debug, Clone, Default)]
pub struct SweepView {
    pub dir_input: String,
    pub opened: Option<OpenedSweep>,
    pub message: Option<String>,
}

fn read_json(path: &Path) -> anyhow::Result<serde_json::Value> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))
}

/// Reads a sweep directory: its parameters, summary and trials.
pub fn open(dir: &Path) -> anyhow::Result<OpenedSweep> {
    let manifest = read_json(&dir.join("sweep.json")).context("not a sweep directory (no sweep.json)")?;
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .with_context(|| format!("{}/summary.json: cannot read", dir.display()))?;
    let summary: SweepSummary = serde_json::from_str(&text)
        .with_context(|| format!("{}/summary.json: not a sweep summary", dir.display()))?;
    let seeds: Vec<u64> = manifest["seeds"]
        .as_array()
        .map(|a| a.iter().filter_map(serde_json::Value::as_u64).collect())
        .unwrap_or_default();
    let has_faults = manifest["faults"].as_array().is_some_and(|f| !f.is_empty());
    let mut trials = BTreeMap::new();
    for variant in 0..summary.variants.len() {
        for &seed in &seeds {
            let stem = dir.join("trials").join(format!("v{variant}-seed{seed}"));
            if let Ok(report) = read_json(&stem.with_extension("json")) {
                trials.insert((variant, seed), Ok(report["points"].as_f64().unwrap_or(f64::NAN)));
            } else if let Ok(failed) = read_json(&stem.with_extension("failed.json")) {
                let error = failed["error"].as_str().unwrap_or("failed").to_string();
                trials.insert((variant, seed), Err(error));
            }
        }
    }
    Ok(OpenedSweep {
        dir: dir.to_path_buf(),
        summary,
        seeds,
        trials,
        has_faults,
    })
}

impl MasonApp {
    /// Opens the sweep in `dir` in the Sweep tab.
    pub fn open_sweep(&mut self, dir: &Path) {
        match open(dir) {
            Ok(s) => {
                self.sweep.opened = Some(s);
                self.sweep.message = None;
            }
            Err(e) => self.sweep.message = Some(format!("{e:#}")),
        }
    }

    /// Plays one trial of the opened sweep in the live view: its variant's mission on its seed.
    pub fn play_sweep_trial(&mut self, variant: usize, seed: u64) {
        let Some(opened) = &self.sweep.opened else { return };
        let path = opened.dir.join("variants").join(format!("v{variant}.toml"));
        let has_faults = opened.has_faults;
        let loaded = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))
            .and_then(|text| Mission::from_toml(&text, &path.display().to_string()).map_err(Into::into));
        let mut mission = match loaded {
            Ok(m) => m,
            Err(e) => {
                self.sweep.message = Some(format!("{e:#}"));
                return;
            }
        };
        mission.seed = seed;
        match super::live::Live::new(&mission) {
            Ok(live) => {
                let speed = self.live.speed;
                self.live = live;
                self.live.speed = speed;
                self.live.playing = true;
                self.seed_input = seed;
                self.inspected = None;
                self.sweep.message = Some(format!(
                    "playing v{variant} on seed {seed}{}",
                    if has_faults {
                        " (without the sweep's fault schedule: inject faults from the fleet panel)"
                    } else {
                        ""
                    }
                ));
            }
            Err(e) => self.sweep.message = Some(format!("{e:#}")),
        }
    }
}

/// The tab.
pub fn show(app: &mut MasonApp, ui: &mut egui::Ui) {
    // One widget a row: the tab is often a narrow column beside the 3D view.
    ui.label("Sweep directory (`mason sweep --out DIR`)");
    ui.add(egui::TextEdit::singleline(&mut app.sweep.dir_input).desired_width(f32::INFINITY));
    if ui.button("Open").clicked() {
        let dir = PathBuf::from(app.sweep.dir_input.trim());
        app.open_sweep(&dir);
    }
    if let Some(m) = &app.sweep.message {
        ui.colored_label(Color32::YELLOW, m);
    }
    let Some(opened) = app.sweep.opened.clone() else {
        ui.label(RichText::new("Open a directory `mason sweep --out DIR` wrote.").small());
        return;
    };
    let mut play = None;
    egui::ScrollArea::vertical().show(ui, |ui| {
        summary_grid(ui, &opened.summary);
        for (variant, v) in opened.summary.variants.iter().enumerate() {
            ui.collapsing(format!("v{variant}: {} trials", v.variant), |ui| {
                for &seed in &opened.seeds {
                    match opened.trials.get(&(variant, seed)) {
                        Some(Ok(points)) => ui.label(format!("seed {seed}: {points:.0} points")),
                        Some(Err(e)) => ui.colored_label(Color32::RED, format!("seed {seed}: failed: {e}")),
                        None => ui.label(format!("seed {seed}: not run")),
                    };
                    if ui.button(format!("Play v{variant} seed {seed}")).clicked() {
                        play = Some((variant, seed));
                    }
                }
            });
        }
    });
    if let Some((variant, seed)) = play {
        app.play_sweep_trial(variant, seed);
    }
}

fn summary_grid(ui: &mut egui::Ui, summary: &SweepSummary) {
    egui::Grid::new("sweep summary").striped(true).show(ui, |ui| {
        for h in [
            "variant",
            "trials",
            "points",
            "UAV wall",
            "UGV bricks",
            "closest UAVs",
        ] {
            ui.label(RichText::new(h).strong());
        }
        ui.end_row();
        for (i, v) in summary.variants.iter().enumerate() {
            ui.label(format!("v{i}: {}", v.variant));
            ui.label(format!("{} ({} failed)", v.trials, v.failed));
            ui.label(v.points.map_or("-".to_string(), |m| m.to_string()));
            ui.label(format!("{:.0} % done", v.uav_wall_done * 100.0));
            ui.label(v.ugv_bricks.map_or("-".to_string(), |m| m.to_string()));
            ui.label(v.closest_uavs_m.map_or("-".to_string(), |d| format!("{d:.2} m")));
            ui.end_row();
        }
    });
    for p in &summary.paired {
        ui.label(format!(
            "{} against {}: {} points over the same seeds",
            p.variant,
            p.against,
            p.points.map_or("-".to_string(), |m| m.to_string())
        ));
    }
}
