//! The Sweep tab: a sweep directory (`mason sweep --out DIR`) opened in the window, its summary
//! per variant and each trial's points, and a trial played in the live view from the variant's
//! mission the sweep kept (`variants/vN.toml`) on its seed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use egui::{Color32, RichText};
use mason_planner::Mission;
use mason_sim::sweep::{self, SweepSummary};

use super::MasonApp;
use crate::sweep_dir::SweepDir;

/// A sweep as the tab shows it.
#[derive(Debug, Clone)]
pub struct OpenedSweep {
    pub dir: SweepDir,
    pub summary: SweepSummary,
    /// Each trial's points, or its error, by variant and seed; a trial not run is absent.
    pub trials: BTreeMap<(usize, u64), Result<f64, String>>,
}

/// The tab's state: the directory typed, the sweep opened, and what went wrong.
#[derive(Debug, Clone, Default)]
pub struct SweepView {
    pub dir_input: String,
    pub opened: Option<OpenedSweep>,
    pub message: Option<String>,
}

/// Reads a sweep directory through the same reader `mason sweep` writes with: its
/// parameters, each trial's outcome, and the summary those give.
pub fn open(dir: &Path) -> anyhow::Result<OpenedSweep> {
    let swept = SweepDir::existing(dir)?;
    let (outcomes, _missing) = swept.outcomes();
    let summary = sweep::summarize(&outcomes, swept.manifest().min_uav_separation_m);
    let trials = outcomes
        .iter()
        .enumerate()
        .flat_map(|(variant, (_, trials))| {
            trials.iter().map(move |t| {
                let points = t.result.as_ref().map(|r| r.points).map_err(Clone::clone);
                ((variant, t.seed), points)
            })
        })
        .collect();
    Ok(OpenedSweep {
        dir: swept,
        summary,
        trials,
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
        let path = opened.dir.variant_mission_path(variant);
        // The live view takes no fault schedule yet, so a sweep's faults are not replayed.
        let has_faults = !opened.dir.manifest().faults.is_empty();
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
                for &seed in &opened.dir.manifest().seeds {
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
