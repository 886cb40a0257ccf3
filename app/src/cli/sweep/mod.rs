//! `mason sweep`: the cross product of missions x patterns x `--set` variants x seeds, run in
//! parallel on `--jobs` threads, one JSON report per trial in `DIR/trials/`, and a summary
//! (`summary.json`, `summary.csv`, `summary.md`) with each variant's figures and each later
//! variant against the first over the same seeds. A rerun into the same directory by the same
//! build of mason skips the trials whose report is there (another build is refused);
//! `--shard I/N` (or a Slurm or Kubernetes array index) runs one deterministic slice.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use mason::sensors::PerceptionKind;
use mason::sweep_dir::{self, Manifest, SweepDir, markdown};
use mason_planner::validate::{Severity, validate};
use mason_sim::sweep::{self, NamedMission, Shard, TrialKey, Variant};

use super::{EXIT_INVALID, MissionSource, PatternSource};

/// `mason sweep ...` runs a sweep; `mason sweep merge` merges the directories of its slices.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Command {
    #[command(subcommand)]
    pub merge: Option<Merge>,
    #[command(flatten)]
    pub run: Args,
}

#[derive(Debug, clap::Subcommand)]
pub enum Merge {
    /// Merge the directories of a sweep's slices (`--shard I/N` runs) into one, with its
    /// summary; directories of different sweeps are refused, and missing trials listed.
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The slices' directories.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// The merged sweep's directory (new, empty, or the same sweep's).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The seeds: a list and inclusive ranges, e.g. 1..64 or 1..16,2020.
    #[arg(long, value_name = "LIST", required = true)]
    pub seeds: Option<String>,
    /// A mission file (repeatable: each is a variant); the embedded mission when left out.
    #[arg(long = "mission", value_name = "FILE")]
    pub missions: Vec<PathBuf>,
    /// An official pattern file that replaces each mission's pattern (repeatable).
    #[arg(long = "pattern", value_name = "FILE")]
    pub patterns: Vec<PathBuf>,
    /// A fault schedule every trial runs under (TOML `[[fault]]` tables).
    #[arg(long, value_name = "FILE")]
    pub faults: Option<PathBuf>,
    /// A mission field's values, KEY=V1,V2,... (repeatable): each value is a variant, and
    /// several lists give their cross product, e.g. `--set planner.ugv_trip_load=2,3,4`.
    #[arg(long = "set", value_name = "KEY=V1,V2,...")]
    pub sets: Vec<String>,
    /// The vehicles' sensors: the oracle's, or cameras rendered on the GPU (software Vulkan
    /// where there is none) and the vision that reads them; rendered trials are far slower.
    #[arg(long, value_enum, default_value = "oracle")]
    pub perception: PerceptionKind,
    /// Stop each trial after this much sim time (default: the mission's time limit).
    #[arg(long, value_name = "SECS")]
    pub time_limit: Option<f64>,
    /// The sweep's directory: reports, summary and the sweep's parameters.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Trials run at once (default: every core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only the I-th of N slices of the trial list, e.g. 2/4. Without it, a Slurm array
    /// task (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes indexed job
    /// (JOB_COMPLETION_INDEX with --shards N) takes its slice from its scheduler.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// With a Kubernetes indexed job: how many shards there are (the Job's completions).
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
}

/// Everything a sweep runs, resolved from the arguments.
struct Sweep {
    id: String,
    /// This build of `mason` ([`mason_build`]).
    build: String,
    seeds: Vec<u64>,
    variants: Vec<Variant>,
    faults: Vec<mason_sim::Fault>,
    limit_secs: f64,
    rule_m: f64,
    perception: PerceptionKind,
}

pub fn command(command: &Command) -> anyhow::Result<ExitCode> {
    match &command.merge {
        Some(Merge::Merge(args)) => merge(args),
        None => run(&command.run),
    }
}

/// Merges the slices' directories into `--out`.
fn merge(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    let manifests = args
        .dirs
        .iter()
        .map(|d| sweep_dir::read_manifest(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (first, rest) = manifests.split_first().context("no directory to merge")?;
    for (dir, m) in args.dirs.iter().zip(&manifests).skip(1) {
        if m.id != first.id {
            anyhow::bail!(
                "{} holds sweep {}, {} holds sweep {}: not slices of one sweep; nothing was merged",
                dir.display(),
                m.id,
                args.dirs[0].display(),
                first.id
            );
        }
        if m.build != first.build {
            anyhow::bail!(
                "{} was run by build {} of mason, {} by build {}: slices of one sweep run one build; \
                 nothing was merged",
                dir.display(),
                m.build,
                args.dirs[0].display(),
                first.build
            );
        }
    }
    let mut merged = first.clone();
    for seed in rest.iter().flat_map(|m| &m.seeds) {
        if !merged.seeds.contains(seed) {
            merged.seeds.push(*seed);
        }
    }
    let dir = SweepDir::open(&args.out, &merged)?;
    let mut copied = 0;
    for from in &args.dirs {
        copied += dir.take_trials_of(from)?;
    }
    let (summary, missing) = dir.write_summary()?;
    eprintln!(
        "merged {} directories of sweep {}: {copied} trials taken; summary in {}",
        args.dirs.len(),
        first.id,
        dir.path().join("summary.md").display()
    );
    if !missing.is_empty() {
        let names: Vec<String> = missing.iter().take(20).map(|k| k.stem()).collect();
        eprintln!(
            "{} trials missing (no report and no error): {}{}",
            missing.len(),
            names.join(", "),
            if missing.len() > names.len() { ", ..." } else { "" }
        );
    }
    print!("{}", markdown::variants_table(&summary));
    Ok(ExitCode::SUCCESS)
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let Some(sweep) = resolve(args)? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    let jobs = match args.jobs {
        Some(0) => anyhow::bail!("--jobs 0: expected at least one trial at a time"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
    };
    let shard = shard_from(args.shard, args.shards)?;
    let out = args.out.as_deref().context("--out DIR is required")?;
    let dir = SweepDir::open(out, &manifest(&sweep))?;
    dir.write_variants(&sweep.variants, &sweep.faults)?;
    let all = sweep::trial_list(sweep.variants.len(), &sweep.seeds);
    let mine = shard.map_or_else(|| all.clone(), |s| s.take(&all));
    let todo: Vec<TrialKey> = mine.iter().copied().filter(|k| !dir.has_report(*k)).collect();
    eprintln!(
        "sweep {}: {} variants x {} seeds = {} trials{}; {} to run on {jobs} threads",
        sweep.id,
        sweep.variants.len(),
        sweep.seeds.len(),
        all.len(),
        shard.map_or(String::new(), |s| format!(
            ", shard {}/{}: {}",
            s.index,
            s.count,
            mine.len()
        )),
        todo.len(),
    );
    let started = Instant::now();
    let failed = run_and_write(&sweep, &dir, &todo, jobs)?;
    let wall_secs = started.elapsed().as_secs_f64();
    let (summary, _) = dir.write_summary()?;
    eprintln!(
        "{} trials run in {wall_secs:.1} s ({failed} failed); summary in {}",
        todo.len(),
        dir.path().join("summary.md").display()
    );
    print!("{}", markdown::variants_table(&summary));
    Ok(ExitCode::SUCCESS)
}

/// Runs the trials, writing each report (or its failure) as it comes; the count that failed.
fn run_and_write(sweep: &Sweep, dir: &SweepDir, todo: &[TrialKey], jobs: usize) -> anyhow::Result<usize> {
    let bar = super::progress_bar(
        todo.len() as u64,
        "[{bar:30}] {pos}/{len} trials, {msg}, {elapsed} elapsed, ETA {eta}",
    );
    let running = jobs.min(todo.len());
    bar.set_message(format!("{running} running, 0 failed"));
    let mut failed = 0;
    let mut write_error = None;
    let make: &sweep::MakeTrial = match sweep.perception {
        PerceptionKind::Oracle => &sweep::oracle_trial,
        PerceptionKind::Rendered => &rendered_trial,
    };
    sweep::run_trials(
        &sweep.variants,
        todo,
        &sweep.faults,
        sweep.limit_secs,
        jobs,
        make,
        |key, result, wall_secs| {
            if result.is_err() {
                failed += 1;
            }
            let label = &sweep.variants[key.variant].label;
            if let Err(e) = dir.write_trial(key, label, &result, wall_secs)
                && write_error.is_none()
            {
                write_error = Some(e);
            }
            bar.inc(1);
            let left = todo.len() as u64 - bar.position();
            bar.set_message(format!("{} running, {failed} failed", (jobs as u64).min(left)));
        },
    );
    bar.finish_and_clear();
    match write_error {
        Some(e) => Err(e),
        None => Ok(failed),
    }
}

/// The sweep the arguments describe, or `None` after printing the validation errors of a
/// variant's mission.
fn resolve(args: &Args) -> anyhow::Result<Option<Sweep>> {
    let seeds = sweep::parse_seeds(args.seeds.as_deref().unwrap_or_default()).map_err(anyhow::Error::msg)?;
    let set_lists = args
        .sets
        .iter()
        .map(|s| sweep::parse_set_list(s))
        .collect::<Result<Vec<_>, _>>()?;
    let missions = named_missions(args)?;
    let variants = sweep::variants(&missions, &set_lists)?;
    for v in &variants {
        let errors: Vec<_> = validate(&v.mission)
            .into_iter()
            .filter(|d| d.severity == Severity::Error)
            .collect();
        if !errors.is_empty() {
            for d in &errors {
                eprintln!("variant {}: {} [{}] {}", v.label, d.field, d.code, d.message);
            }
            eprintln!("variant {} has {} errors; nothing was run", v.label, errors.len());
            return Ok(None);
        }
    }
    let faults = super::load_faults(args.faults.as_deref())?;
    let limit_secs = args
        .time_limit
        .unwrap_or(variants[0].mission.rules.time_limit_secs);
    if !(limit_secs.is_finite() && limit_secs > 0.0) {
        anyhow::bail!("--time-limit {limit_secs}: expected a positive number of seconds");
    }
    let rule_m = variants[0].mission.rules.min_uav_separation_m;
    let id = sweep_id(&variants, &faults, limit_secs, args.perception)?;
    Ok(Some(Sweep {
        id,
        build: mason_build()?,
        seeds,
        variants,
        faults,
        limit_secs,
        rule_m,
        perception: args.perception,
    }))
}

/// Each mission file (or the embedded mission) with each pattern file, named for the labels.
fn named_missions(args: &Args) -> anyhow::Result<Vec<NamedMission>> {
    let sources = if args.missions.is_empty() {
        vec![MissionSource::load(None)?]
    } else {
        args.missions
            .iter()
            .map(|p| MissionSource::load(Some(p)))
            .collect::<anyhow::Result<Vec<_>>>()?
    };
    let patterns = args
        .patterns
        .iter()
        .map(|p| PatternSource::load(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut out = Vec::new();
    for s in &sources {
        if patterns.is_empty() {
            out.push(NamedMission {
                name: format!("mission={}", s.name),
                mission: s.mission.clone(),
            });
        }
        for p in &patterns {
            let mut mission = s.mission.clone();
            mission.pattern = p.pattern.clone();
            let name = if sources.len() > 1 {
                format!("mission={} pattern={}", s.name, p.name)
            } else {
                format!("pattern={}", p.name)
            };
            out.push(NamedMission { name, mission });
        }
    }
    Ok(out)
}

/// The sweep's id: a stable hash of every variant's mission, the faults, the limit and the
/// sensors, so that a directory never mixes two sweeps and shards of one sweep agree. The seeds
/// are not part of it: a later run may add seeds to a sweep.
fn sweep_id(
    variants: &[Variant],
    faults: &[mason_sim::Fault],
    limit_secs: f64,
    perception: PerceptionKind,
) -> anyhow::Result<String> {
    // Oracle sweeps hash as they did before sweeps could render, so their directories resume.
    let mut text = match perception {
        PerceptionKind::Oracle => String::new(),
        PerceptionKind::Rendered => "perception=rendered\n".to_string(),
    };
    for v in variants {
        text.push_str(&v.label);
        text.push('\n');
        text.push_str(&v.mission.to_toml().context("cannot write a variant's mission")?);
    }
    text.push_str(&serde_json::to_string(&(faults, limit_secs))?);
    Ok(sweep::stable_id(&text))
}

/// This build of `mason`: the hash of the running executable. Two builds of different code
/// differ, and a sweep's slices run from one binary (one container image, one cluster
/// filesystem) agree.
fn mason_build() -> anyhow::Result<String> {
    let exe = std::env::current_exe().context("cannot find the running mason executable")?;
    let bytes =
        std::fs::read(&exe).with_context(|| format!("{}: cannot read this build of mason", exe.display()))?;
    Ok(sweep::stable_id_of_bytes(&bytes))
}

/// What `sweep.json` records of a sweep.
fn manifest(sweep: &Sweep) -> Manifest {
    Manifest {
        id: sweep.id.clone(),
        seeds: sweep.seeds.clone(),
        variants: sweep.variants.iter().map(|v| v.label.clone()).collect(),
        time_limit_secs: sweep.limit_secs,
        faults: sweep.faults.clone(),
        min_uav_separation_m: sweep.rule_m,
        perception: sweep.perception,
        build: sweep.build.clone(),
    }
}

/// A trial whose vehicles see through rendered cameras, with a renderer of its own.
fn rendered_trial(
    mission: &mason_planner::Mission,
    faults: &[mason_sim::Fault],
) -> Result<mason_sim::Trial, String> {
    let sensors =
        mason::sensors::RenderedPerception::headless().map_err(|e| format!("rendered perception: {e}"))?;
    let world = mason_sim::World::new(mission).map_err(|e| e.to_string())?;
    mason_sim::Trial::with_perception(world, Box::new(sensors), faults.to_vec()).map_err(|e| e.to_string())
}

/// The slice this process runs: `--shard I/N`, else a Slurm array task's, else a Kubernetes
/// indexed job's (with `--shards N`), else the whole list.
fn shard_from(flag: Option<Shard>, shards: Option<usize>) -> anyhow::Result<Option<Shard>> {
    if flag.is_some() {
        return Ok(flag);
    }
    let var = |name: &str| -> anyhow::Result<Option<usize>> {
        match std::env::var(name) {
            Ok(v) => v
                .trim()
                .parse()
                .map(Some)
                .with_context(|| format!("{name}={v:?}: expected a whole number")),
            Err(_) => Ok(None),
        }
    };
    if let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID")?, var("SLURM_ARRAY_TASK_COUNT")?) {
        let min = var("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let index = id.checked_sub(min).map(|i| i + 1);
        return index
            .and_then(|i| Shard::new(i, count))
            .map(Some)
            .with_context(|| {
                format!("SLURM_ARRAY_TASK_ID={id} is outside the array's {count} tasks from {min}")
            });
    }
    if let Some(index) = var("JOB_COMPLETION_INDEX")? {
        let count =
            shards.context("JOB_COMPLETION_INDEX is set: give the Job's completions as --shards N")?;
        return Shard::new(index + 1, count)
            .map(Some)
            .with_context(|| format!("JOB_COMPLETION_INDEX={index} is outside --shards {count}"));
    }
    match shards {
        Some(_) => {
            anyhow::bail!("--shards is for a Kubernetes indexed job (JOB_COMPLETION_INDEX); use --shard I/N")
        }
        None => Ok(None),
    }
}
