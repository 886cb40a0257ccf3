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

/// What the tab shows of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweptTrial {
    pub points: f64,
    pub uav_wall_done_secs: Option<f64>,
    pub ugv_wall_done_secs: Option<f64>,
}

/// A sweep as the tab shows it.
#[derive(Debug, Clone)]
pub struct OpenedSweep {
    pub dir: SweepDir,
    pub summary: SweepSummary,
    /// Each trial's outcome, or its error, by variant and seed; a trial not run is absent.
    pub trials: BTreeMap<(usize, u64), Result<SweptTrial, String>>,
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
                let trial = t.result.as_ref().map_err(Clone::clone).map(|r| SweptTrial {
                    points: r.points,
                    uav_wall_done_secs: r.uav_wall_done_secs,
                    ugv_wall_done_secs: r.ugv_wall_done_secs,
                });
                ((variant, t.seed), trial)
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
        let faults = opened.dir.manifest().faults.clone();
        let fault_count = faults.len();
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
        match super::live::Live::with_faults(&mission, faults) {
            Ok(live) => {
                let speed = self.live.speed;
                self.live = live;
                self.live.speed = speed;
                self.live.playing = true;
                self.seed_input = seed;
                self.inspected = None;
                self.sweep.message = Some(format!(
                    "playing v{variant} on seed {seed}{}",
                    if fault_count > 0 {
                        format!(" under the sweep's {fault_count} scheduled faults")
                    } else {
                        String::new()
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
        ui.label(RichText::new("Click a trial to play it.").small());
        let points = Series {
            name: "points",
            value: |t| Some(t.points),
        };
        if let Some(clicked) = trial_plot(ui, &opened, "points", &[points]) {
            play = Some(clicked);
        }
        let walls = [
            Series {
                name: "UAV wall done (s)",
                value: |t| t.uav_wall_done_secs,
            },
            Series {
                name: "UGV wall done (s)",
                value: |t| t.ugv_wall_done_secs,
            },
        ];
        let any_done = opened
            .trials
            .values()
            .flatten()
            .any(|t| walls.iter().any(|w| (w.value)(t).is_some()));
        if !any_done {
            ui.label("No trial finished a wall inside the time limit.");
        } else if let Some(clicked) = trial_plot(ui, &opened, "sim time (s)", &walls) {
            play = Some(clicked);
        }
        for (variant, v) in opened.summary.variants.iter().enumerate() {
            ui.collapsing(format!("v{variant}: {} trials", v.variant), |ui| {
                for &seed in &opened.dir.manifest().seeds {
                    match opened.trials.get(&(variant, seed)) {
                        Some(Ok(t)) => ui.label(format!("seed {seed}: {:.0} points", t.points)),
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

/// One series of a trial plot: its name, and the value it plots of a trial (none: not plotted).
struct Series {
    name: &'static str,
    value: fn(&SweptTrial) -> Option<f64>,
}

/// One row per variant (the first on top), a marker per trial at each value `series` gives it;
/// the variant and seed of a trial clicked.
fn trial_plot(ui: &mut egui::Ui, opened: &OpenedSweep, id: &str, series: &[Series]) -> Option<(usize, u64)> {
    let rows = opened.summary.variants.len();
    let labels: Vec<String> = (0..rows).map(|i| format!("v{i}")).collect();
    let row_y = move |variant: usize| (rows - 1 - variant) as f64;
    let mut markers: Vec<((usize, u64), egui_plot::PlotPoint)> = Vec::new();
    let response = egui_plot::Plot::new(format!("sweep {id}"))
        .height(60.0 + 28.0 * rows as f32)
        .legend(egui_plot::Legend::default())
        .allow_scroll(false)
        .x_axis_label(id)
        .y_axis_formatter(move |mark, _| {
            let row = mark.value.round();
            if (mark.value - row).abs() < 1e-6 && row >= 0.0 && (row as usize) < rows {
                labels[rows - 1 - row as usize].clone()
            } else {
                String::new()
            }
        })
        .show(ui, |p| {
            for Series { name, value } in series {
                let at: Vec<[f64; 2]> = opened
                    .trials
                    .iter()
                    .filter_map(|(&(variant, seed), t)| {
                        let x = value(t.as_ref().ok()?)?;
                        let y = row_y(variant) + crate::sweep_dir::plots::offset_in_row(seed);
                        markers.push(((variant, seed), egui_plot::PlotPoint::new(x, y)));
                        Some([x, y])
                    })
                    .collect();
                p.points(egui_plot::Points::new(*name, at).radius(3.5).filled(true));
            }
        });
    if !response.response.clicked() {
        return None;
    }
    let pointer = response.response.interact_pointer_pos()?;
    markers
        .iter()
        .map(|(key, at)| (key, response.transform.position_from_point(at).distance(pointer)))
        .filter(|(_, px)| *px < 12.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(key, _)| *key)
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
            ui.label(format!(
                "{} ({} failed, {} stalled)",
                v.trials, v.failed, v.stalled
            ));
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
