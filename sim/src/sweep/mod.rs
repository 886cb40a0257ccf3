//! Sweeps: many trials over seeds and variants, run in parallel, each as deterministic as a
//! single `mason run`, and summed up so that variants can be compared with standard errors.
//! `plan` says what runs, `summary` what came of it; `run_trials` runs a list of trials on a
//! number of threads. The command line (`mason sweep`) keeps the files.

mod plan;
mod summary;

pub use plan::{
    NamedMission, Shard, TrialKey, Variant, parse_seeds, parse_set_list, stable_id, trial_list, variants,
};
pub use summary::{
    MeanSe, PairedDifference, SweepSummary, TrialOutcome, VariantSummary, paired_difference, quantile,
    summarize, summarize_variant,
};

use std::sync::atomic::{AtomicUsize, Ordering};

use mason_planner::Mission;

use crate::{Fault, Trial, TrialReport};

/// One trial of a sweep: the variant's mission on the seed, under the faults, to the limit. A
/// trial that fails, or panics, gives its error as text; it never stops the others.
pub fn run_one(
    mission: &Mission,
    seed: u64,
    faults: &[Fault],
    limit_secs: f64,
) -> Result<TrialReport, String> {
    let mut mission = mission.clone();
    mission.seed = seed;
    let run = || -> Result<TrialReport, String> {
        let mut trial = Trial::new(&mission, faults.to_vec()).map_err(|e| e.to_string())?;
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
/// `limit_secs`, and hands each result to `done` on the calling thread as it comes, so that
/// the caller can write it and show progress. Results arrive in the order trials finish; each
/// is the same whatever the number of jobs.
pub fn run_trials(
    variants: &[Variant],
    trials: &[TrialKey],
    faults: &[Fault],
    limit_secs: f64,
    jobs: usize,
    mut done: impl FnMut(TrialKey, Result<TrialReport, String>),
) {
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(trials.len().max(1)) {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || {
                while let Some(key) = trials.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let result = run_one(&variants[key.variant].mission, key.seed, faults, limit_secs);
                    if tx.send((*key, result)).is_err() {
                        return;
                    }
                }
            });
        }
        drop(tx);
        for (key, result) in rx {
            done(key, result);
        }
    });
}

/// Runs every variant on every seed on `jobs` threads and gathers the outcomes by variant (each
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
    run_trials(variants, &trials, faults, limit_secs, jobs, |key, result| {
        outcomes[key.variant].push(TrialOutcome {
            seed: key.seed,
            result,
        });
    });
    variants
        .iter()
        .zip(outcomes)
        .map(|(v, mut o)| {
            o.sort_by_key(|t| t.seed);
            (v.label.clone(), o)
        })
        .collect()
}
