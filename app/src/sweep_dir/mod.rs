//! A sweep's directory: `sweep.json` (its id and parameters, so that a directory never mixes
//! two sweeps), `variants/v0.toml` (each variant's mission, and `faults.toml`, so that any trial
//! can be replayed with `mason run`), `trials/v0-seed17.json` (one report per trial) or
//! `trials/v0-seed17.failed.json` (a trial's error), and the summary files. Every file is
//! written atomically.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use mason_planner::mission::write_atomic;
use mason_sim::TrialReport;

use crate::sensors::PerceptionKind;
use mason_sim::sweep::{self, SweepSummary, TrialKey, TrialOutcome, Variant};
use serde::{Deserialize, Serialize};

pub mod markdown;
pub mod plots;

/// What `sweep.json` holds: the sweep's id and parameters, and every seed any run of it has
/// asked for.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    pub id: String,
    pub seeds: Vec<u64>,
    pub variants: Vec<String>,
    pub time_limit_secs: f64,
    pub faults: Vec<mason_sim::Fault>,
    /// The rules' separation the summary counts close approaches against.
    pub min_uav_separation_m: f64,
    /// The vehicles' sensors in every trial.
    #[serde(default = "oracle")]
    pub perception: PerceptionKind,
    /// The build of `mason` that ran its trials (`mason_build`): another build may lay other
    /// bricks on the same seed, and its reports must not be mixed with this one's. Empty in a
    /// directory written before builds were recorded.
    #[serde(default)]
    pub build: String,
}

fn oracle() -> PerceptionKind {
    PerceptionKind::Oracle
}

/// One trial's report as a sweep keeps it: which variant and seed, and the trial's report.
#[derive(Debug, Serialize, Deserialize)]
struct TrialFile {
    variant: usize,
    label: String,
    seed: u64,
    /// The wall time the trial took (as `mason run --report` gives it).
    #[serde(default)]
    wall_time_secs: Option<f64>,
    #[serde(flatten)]
    report: TrialReport,
}

/// A trial that failed, and why.
#[derive(Debug, Serialize, Deserialize)]
struct FailedFile {
    variant: usize,
    label: String,
    seed: u64,
    #[serde(default)]
    wall_time_secs: Option<f64>,
    error: String,
}

/// Whether a directory without `sweep.json` is empty, or holds only what another slice of a
/// sweep starting at the same moment writes first (`trials/`, the manifest's temporary file),
/// so that array tasks started together do not refuse each other's directory.
fn holds_only_a_starting_sweep(path: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(path) else {
        return false;
    };
    entries.flatten().all(|e| {
        let name = e.file_name();
        let name = name.to_string_lossy();
        name == "trials" || name == "variants" || name.starts_with(".sweep.json.") || name == ".summary.lock"
    })
}

/// An open sweep directory.
#[derive(Debug, Clone)]
pub struct SweepDir {
    path: PathBuf,
    /// The sweep's parameters, with every seed it has asked for, in this run and before.
    manifest: Manifest,
}

fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    write_atomic(path, text.as_bytes()).with_context(|| format!("{}: cannot write the file", path.display()))
}

impl SweepDir {
    /// Opens `path` for the sweep `manifest` describes, creating it, and adds its seeds to
    /// those the directory holds; a directory that holds another sweep, or anything that is
    /// not a sweep, is refused and left as it is.
    pub fn open(path: &Path, manifest: &Manifest) -> anyhow::Result<SweepDir> {
        let shown = path.display();
        let file = path.join("sweep.json");
        let id = &manifest.id;
        let mut seeds = manifest.seeds.clone();
        if file.exists() {
            let text =
                std::fs::read_to_string(&file).with_context(|| format!("{shown}/sweep.json: cannot read"))?;
            let held: Manifest = serde_json::from_str(&text)
                .with_context(|| format!("{shown}/sweep.json: not a sweep's parameters"))?;
            if held.id != *id {
                anyhow::bail!(
                    "{shown} holds another sweep (id {}, this one is {id}): choose another --out; nothing was \
                     overwritten",
                    held.id
                );
            }
            if held.build != manifest.build {
                anyhow::bail!(
                    "{shown} holds the trials of another build of mason (build {}, this one is {}): a rerun \
                     would sum up their reports with this build's; choose another --out; nothing was \
                     overwritten",
                    if held.build.is_empty() {
                        "not recorded"
                    } else {
                        &held.build
                    },
                    manifest.build
                );
            }
            seeds = held.seeds.clone();
            seeds.extend(manifest.seeds.iter().filter(|s| !held.seeds.contains(s)));
        } else if path.exists() && !holds_only_a_starting_sweep(path) {
            anyhow::bail!(
                "{shown} is not empty and holds no sweep: choose another --out; nothing was overwritten"
            );
        }
        std::fs::create_dir_all(path.join("trials")).with_context(|| format!("{shown}: cannot create"))?;
        let manifest = Manifest {
            seeds,
            ..manifest.clone()
        };
        write_json(&file, &manifest)?;
        Ok(SweepDir {
            path: path.to_path_buf(),
            manifest,
        })
    }

    /// Opens a sweep directory to read it, changing nothing.
    pub fn existing(path: &Path) -> anyhow::Result<SweepDir> {
        Ok(SweepDir {
            path: path.to_path_buf(),
            manifest: read_manifest(path)?,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The sweep's parameters, with every seed it has asked for.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Where the sweep keeps variant `index`'s mission.
    pub fn variant_mission_path(&self, index: usize) -> PathBuf {
        self.path.join("variants").join(format!("v{index}.toml"))
    }

    /// Writes each variant's mission as `variants/vN.toml`, and the faults as
    /// `variants/faults.toml`, so that `mason run --mission ... --seed N` replays any trial.
    pub fn write_variants(&self, variants: &[Variant], faults: &[mason_sim::Fault]) -> anyhow::Result<()> {
        let dir = self.path.join("variants");
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
        for (i, v) in variants.iter().enumerate() {
            let text = v.mission.to_toml().context("cannot write a variant's mission")?;
            let path = self.variant_mission_path(i);
            write_atomic(&path, text.as_bytes())
                .with_context(|| format!("{}: cannot write", path.display()))?;
        }
        #[derive(Serialize)]
        struct FaultScript<'a> {
            fault: &'a [mason_sim::Fault],
        }
        let text = toml::to_string(&FaultScript { fault: faults }).context("cannot write the faults")?;
        let path = dir.join("faults.toml");
        write_atomic(&path, text.as_bytes()).with_context(|| format!("{}: cannot write", path.display()))
    }

    fn report_path(&self, key: TrialKey) -> PathBuf {
        self.path.join("trials").join(format!("{}.json", key.stem()))
    }

    fn failed_path(&self, key: TrialKey) -> PathBuf {
        self.path
            .join("trials")
            .join(format!("{}.failed.json", key.stem()))
    }

    fn read_report(&self, key: TrialKey) -> Option<TrialFile> {
        let text = std::fs::read_to_string(self.report_path(key)).ok()?;
        let file: TrialFile = serde_json::from_str(&text).ok()?;
        (file.variant == key.variant && file.seed == key.seed).then_some(file)
    }

    /// Whether the trial's report is there and reads as one (a damaged one is run again).
    pub fn has_report(&self, key: TrialKey) -> bool {
        self.read_report(key).is_some()
    }

    /// Writes a trial's report, or its error, with the wall time it took.
    pub fn write_trial(
        &self,
        key: TrialKey,
        label: &str,
        result: &Result<TrialReport, String>,
        wall_secs: f64,
    ) -> anyhow::Result<()> {
        match result {
            Ok(report) => {
                write_json(
                    &self.report_path(key),
                    &TrialFile {
                        variant: key.variant,
                        label: label.to_string(),
                        seed: key.seed,
                        wall_time_secs: Some(wall_secs),
                        report: report.clone(),
                    },
                )?;
                let _ = std::fs::remove_file(self.failed_path(key));
                Ok(())
            }
            Err(error) => write_json(
                &self.failed_path(key),
                &FailedFile {
                    variant: key.variant,
                    label: label.to_string(),
                    seed: key.seed,
                    wall_time_secs: Some(wall_secs),
                    error: error.clone(),
                },
            ),
        }
    }

    /// Each variant's outcomes as they stand in the directory, and the trials missing.
    pub fn outcomes(&self) -> (Vec<(String, Vec<TrialOutcome>)>, Vec<TrialKey>) {
        let mut missing = Vec::new();
        let mut out = Vec::new();
        for (index, label) in self.manifest.variants.iter().enumerate() {
            let mut outcomes = Vec::new();
            for &seed in &self.manifest.seeds {
                let key = TrialKey { variant: index, seed };
                let (result, wall_secs) = match self.read_report(key) {
                    Some(file) => (Ok(file.report), file.wall_time_secs),
                    None => match std::fs::read_to_string(self.failed_path(key))
                        .ok()
                        .and_then(|t| serde_json::from_str::<FailedFile>(&t).ok())
                    {
                        Some(f) => (Err(f.error), f.wall_time_secs),
                        None => {
                            missing.push(key);
                            continue;
                        }
                    },
                };
                outcomes.push(TrialOutcome {
                    seed,
                    result,
                    wall_secs,
                });
            }
            out.push((label.clone(), outcomes));
        }
        (out, missing)
    }

    /// Writes `summary.json`, `summary.csv` and `summary.md` from the reports in the directory,
    /// over every seed the sweep has asked for; the trials with neither a report nor an error.
    ///
    /// Slices that share the directory take turns under a lock on `.summary.lock`, so that the
    /// summary written last has read every report written before the slices ended.
    pub fn write_summary(&self) -> anyhow::Result<(SweepSummary, Vec<TrialKey>)> {
        let lock_path = self.path.join(".summary.lock");
        let lock = std::fs::File::create(&lock_path)
            .with_context(|| format!("{}: cannot create", lock_path.display()))?;
        lock.lock()
            .with_context(|| format!("{}: cannot lock", lock_path.display()))?;
        let (outcomes, missing) = self.outcomes();
        let rule_m = self.manifest.min_uav_separation_m;
        let seeds = &self.manifest.seeds;
        let summary = sweep::summarize(&outcomes, rule_m);
        write_json(&self.path.join("summary.json"), &summary)?;
        let csv = markdown::csv(&summary);
        write_atomic(&self.path.join("summary.csv"), csv.as_bytes()).context("cannot write summary.csv")?;
        let limit_secs = self.manifest.time_limit_secs;
        plots::write(&self.path, &outcomes, limit_secs)?;
        let md = markdown::summary(&summary, seeds, missing.len(), rule_m, limit_secs);
        write_atomic(&self.path.join("summary.md"), md.as_bytes()).context("cannot write summary.md")?;
        drop(lock);
        Ok((summary, missing))
    }
}

/// The parameters a sweep directory holds, read and checked.
pub fn read_manifest(dir: &Path) -> anyhow::Result<Manifest> {
    let file = dir.join("sweep.json");
    let text = std::fs::read_to_string(&file)
        .with_context(|| format!("{}: cannot read: not a sweep directory", file.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a sweep's parameters", file.display()))
}

impl SweepDir {
    /// Copies the reports and errors of `from` (a directory of the same sweep) that this one
    /// lacks, a report taking the place of an error; the count copied.
    pub fn take_trials_of(&self, from: &Path) -> anyhow::Result<usize> {
        self.take_variants_of(from)?;
        let mut copied = 0;
        let trials = from.join("trials");
        let entries =
            std::fs::read_dir(&trials).with_context(|| format!("{}: cannot read", trials.display()))?;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let (is_report, is_failure) = (
                name.ends_with(".json") && !name.ends_with(".failed.json") && !name.starts_with('.'),
                name.ends_with(".failed.json") && !name.starts_with('.'),
            );
            let target = self.path.join("trials").join(&name);
            let report_here = self
                .path
                .join("trials")
                .join(name.replace(".failed.json", ".json"));
            if (is_report && !target.exists()) || (is_failure && !target.exists() && !report_here.exists()) {
                let text = std::fs::read(entry.path())
                    .with_context(|| format!("{}: cannot read", entry.path().display()))?;
                write_atomic(&target, &text)
                    .with_context(|| format!("{}: cannot write", target.display()))?;
                copied += 1;
            }
        }
        Ok(copied)
    }
}

impl SweepDir {
    /// Copies `from`'s `variants/` files this directory lacks (they are the same in every slice
    /// of one sweep).
    fn take_variants_of(&self, from: &Path) -> anyhow::Result<()> {
        let Ok(entries) = std::fs::read_dir(from.join("variants")) else {
            return Ok(());
        };
        let dir = self.path.join("variants");
        std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
        for entry in entries.flatten() {
            let target = dir.join(entry.file_name());
            if !target.exists() && !entry.file_name().to_string_lossy().starts_with('.') {
                let text = std::fs::read(entry.path())
                    .with_context(|| format!("{}: cannot read", entry.path().display()))?;
                write_atomic(&target, &text)
                    .with_context(|| format!("{}: cannot write", target.display()))?;
            }
        }
        Ok(())
    }
}
