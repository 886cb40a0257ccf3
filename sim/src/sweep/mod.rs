//! Sweeps: many trials over seeds and variants, run in parallel, each as deterministic as a
//! single `mason run`, and summed up so that variants can be compared with standard errors.
//! `plan` says what runs, `summary` what came of it; `run_trials` runs a list of trials on a
//! number of threads. The command line (`mason sweep`) keeps the files.

mod plan;
mod summary;

pub use plan::{
    NamedMission, Shard, TrialKey, Variant, parse_seeds, parse_set_list, stable_id, stable_id_of_bytes,
    trial_list, variants,
};
pub use summary::{
    MeanSe, PairedDifference, SweepSummary, TrialOutcome, VariantSummary, paired_difference, quantile,
    summarize, summarize_variant,
};

use std::sync::atomic::{AtomicUsize, Ordering};

use mason_planner::Mission;

use crate::{Fault, Trial, TrialReport};

/// How a sweep makes each trial from its mission (seed set) and faults, on the thread that runs
/// it: the oracle's sensors ([`oracle_trial`]), or others such as the app's rendered cameras.
pub type MakeTrial = dyn Fn(&Mission, &[Fault]) -> Result<Trial, String> + Sync;

/// A trial with the oracle's sensors.
pub fn oracle_trial(mission: &Mission, faults: &[Fault]) -> Result<Trial, String> {
    Trial::new(mission, faults.to_vec()).map_err(|e| e.to_string())
}

/// One trial of a sweep: the variant's mission on the seed, under the faults, to the limit. A
/// trial that fails, or panics, gives its error as text; it never stops the others.
pub fn run_one(
    mission: &Mission,
    seed: u64,
    faults: &[Fault],
    limit_secs: f64,
    make: &MakeTrial,
) -> Result<TrialReport, String> {
    let mut mission = mission.clone();
    mission.seed = seed;
    let run = || -> Result<TrialReport, String> {
        let mut trial = make(&mission, faults)?;
        trial.run(limit_secs, |_| {}).map_err(|e| e.to_string())
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(result) => result,
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            Err(format!("the trial panicked: {what}"))
        }
    }
}

/// Runs `trials` on `jobs` threads (at least one), the variants' missions under `faults` to
/// `limit_secs`, each trial made by `make`, and hands each result to `done` on the calling thread as it comes, so that
/// the caller can write it and show progress, with the wall time the trial took. Results arrive
/// in the order trials finish; each is the same whatever the number of jobs.
pub fn run_trials(
    variants: &[Variant],
    trials: &[TrialKey],
    faults: &[Fault],
    limit_secs: f64,
    jobs: usize,
    make: &MakeTrial,
    mut done: impl FnMut(TrialKey, Result<TrialReport, String>, f64),
) {
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(trials.len().max(1)) {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || {
                while let Some(key) = trials.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let started = std::time::Instant::now();
                    let result = run_one(&variants[key.variant].mission, key.seed, faults, limit_secs, make);
                    let wall_secs = started.elapsed().as_secs_f64();
                    if tx.send((*key, result, wall_secs)).is_err() {
                        return;
                    }
                }
            });
        }
        drop(tx);
        for (key, result, wall_secs) in rx {
            done(key, result, wall_secs);
        }
    });
}

/// Runs every variant on every seed on `jobs` threads, with the oracle's sensors, and gathers the outcomes by variant (each
/// labelled, in seed order): what `summarize` takes, for callers that keep no files.
pub fn run_by_variant(
    variants: &[Variant],
    seeds: &[u64],
    faults: &[Fault],
    limit_secs: f64,
    jobs: usize,
) -> Vec<(String, Vec<TrialOutcome>)> {
    let trials = trial_list(variants.len(), seeds);
    let mut outcomes: Vec<Vec<TrialOutcome>> = vec![Vec::new(); variants.len()];
    run_trials(
        variants,
        &trials,
        faults,
        limit_secs,
        jobs,
        &oracle_trial,
        |key, result, wall_secs| {
            outcomes[key.variant].push(TrialOutcome {
                seed: key.seed,
                result,
                wall_secs: Some(wall_secs),
            });
        },
    );
    variants
        .iter()
        .zip(outcomes)
        .map(|(v, mut o)| {
            o.sort_by_key(|t| t.seed);
            (v.label.clone(), o)
        })
        .collect()
}
