//! A sweep's summary: per variant, the figures an operator compares (points with their standard
//! error, how often each wall and both were finished, when the UAV wall was done, the closest
//! UAV approach, bricks dropped, faults handled), and each variant against the first over the
//! seeds both ran (paired differences, so the seed-to-seed swing cancels out).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::TrialReport;

/// A mean and its standard error over `n` values (the error is `None` under two values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSe {
    pub n: usize,
    pub mean: f64,
    pub se: Option<f64>,
}

impl MeanSe {
    pub fn of(values: &[f64]) -> Option<MeanSe> {
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let se = (n >= 2).then(|| {
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        });
        Some(MeanSe { n, mean, se })
    }
}

impl std::fmt::Display for MeanSe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.se {
            Some(se) => write!(f, "{:.1} ± {se:.1}", self.mean),
            None => write!(f, "{:.1}", self.mean),
        }
    }
}

/// The `q`-quantile (0 to 1) of `values` by linear interpolation between order statistics.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let at = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (at - lo as f64))
}

/// One trial's outcome as the summary reads it: its seed and report, or why it failed.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    pub seed: u64,
    pub result: Result<TrialReport, String>,
    /// The wall time the trial took, where it was measured.
    pub wall_secs: Option<f64>,
}

/// What one variant did over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantSummary {
    pub variant: String,
    pub trials: usize,
    pub failed: usize,
    /// Trials the watchdog stopped: no brick moved for [`crate::trial::STALL_SECS`].
    #[serde(default)]
    pub stalled: usize,
    pub points: Option<MeanSe>,
    /// Shares of the trials (0 to 1) that laid the whole UAV wall, the UGV wall, and both.
    pub uav_wall_done: f64,
    pub ugv_wall_done: f64,
    pub both_done: f64,
    /// When the UAV wall, the UGV wall and both were done, over the trials that did it: the
    /// 10 %, 50 % and 90 % quantiles.
    pub uav_wall_done_secs: [Option<f64>; 3],
    pub ugv_wall_done_secs: [Option<f64>; 3],
    pub both_done_secs: [Option<f64>; 3],
    pub ugv_bricks: Option<MeanSe>,
    /// The closest two flying UAVs came, over all its trials, and in how many trials they came
    /// closer than the rules' separation.
    pub closest_uavs_m: Option<f64>,
    pub trials_under_rule: usize,
    pub dropped_bricks: Option<MeanSe>,
    pub faults_fired: usize,
    pub faults_handled: usize,
    /// Seconds each UAV, and the UGV, spent waiting (no task, giving way, or held): per trial,
    /// the mean over its vehicles of that kind.
    #[serde(default)]
    pub uav_waiting_secs: Option<MeanSe>,
    #[serde(default)]
    pub ugv_waiting_secs: Option<MeanSe>,
    /// Bricks laid on a wall by vehicles of the other kind (UAVs helping on the UGV wall).
    #[serde(default)]
    pub laid_by_helpers: Option<MeanSe>,
    /// Bricks UAVs laid in the drop zone for the UGV (the drop-zone strategy's ferries).
    #[serde(default)]
    pub bricks_staged: Option<MeanSe>,
}

/// The activities of a vehicle's time breakdown that are waiting rather than work.
const WAITING: [&str; 3] = [
    crate::onboard::IDLE,
    crate::onboard::GIVING_WAY,
    crate::onboard::HELD,
];

/// A trial's waiting seconds per vehicle of one kind, averaged over those vehicles.
fn waiting_secs(r: &TrialReport, uavs: bool) -> Option<f64> {
    let per_vehicle: Vec<f64> = r
        .per_agent
        .values()
        .filter(|a| a.is_uav == uavs)
        .map(|a| WAITING.iter().filter_map(|w| a.secs_by_activity.get(*w)).sum())
        .collect();
    (!per_vehicle.is_empty()).then(|| per_vehicle.iter().sum::<f64>() / per_vehicle.len() as f64)
}

/// A variant against the first, over the seeds both ran: the mean of the per-seed differences
/// in points and its standard error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedDifference {
    pub variant: String,
    pub against: String,
    pub points: Option<MeanSe>,
}

/// The whole summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSummary {
    pub variants: Vec<VariantSummary>,
    pub paired: Vec<PairedDifference>,
}

fn ok_reports(outcomes: &[TrialOutcome]) -> Vec<(u64, &TrialReport)> {
    outcomes
        .iter()
        .filter_map(|o| o.result.as_ref().ok().map(|r| (o.seed, r)))
        .collect()
}

/// The summary of one variant's outcomes; `rule_m` is the rules' separation.
pub fn summarize_variant(variant: &str, outcomes: &[TrialOutcome], rule_m: f64) -> VariantSummary {
    let ok = ok_reports(outcomes);
    let share = |f: &dyn Fn(&TrialReport) -> bool| {
        if ok.is_empty() {
            0.0
        } else {
            ok.iter().filter(|(_, r)| f(r)).count() as f64 / ok.len() as f64
        }
    };
    let uav_done = |r: &TrialReport| r.placed_uav_wall == r.expected_uav_wall;
    let ugv_done = |r: &TrialReport| r.placed_ugv_wall == r.expected_ugv_wall;
    let values = |f: &dyn Fn(&TrialReport) -> f64| ok.iter().map(|(_, r)| f(r)).collect::<Vec<_>>();
    let quantiles = |done: &dyn Fn(&TrialReport) -> Option<f64>| {
        let secs: Vec<f64> = ok.iter().filter_map(|(_, r)| done(r)).collect();
        [0.1, 0.5, 0.9].map(|q| quantile(&secs, q))
    };
    VariantSummary {
        variant: variant.to_string(),
        trials: outcomes.len(),
        failed: outcomes.len() - ok.len(),
        stalled: ok.iter().filter(|(_, r)| r.stalled_since_secs.is_some()).count(),
        points: MeanSe::of(&values(&|r| r.points)),
        uav_wall_done: share(&uav_done),
        ugv_wall_done: share(&ugv_done),
        both_done: share(&|r| uav_done(r) && ugv_done(r)),
        uav_wall_done_secs: quantiles(&|r| r.uav_wall_done_secs),
        ugv_wall_done_secs: quantiles(&|r| r.ugv_wall_done_secs),
        both_done_secs: quantiles(&|r| Some(r.uav_wall_done_secs?.max(r.ugv_wall_done_secs?))),
        ugv_bricks: MeanSe::of(&values(&|r| r.placed_ugv_wall as f64)),
        closest_uavs_m: ok
            .iter()
            .map(|(_, r)| r.min_uav_separation_m)
            .min_by(f64::total_cmp),
        trials_under_rule: ok.iter().filter(|(_, r)| r.min_uav_separation_m < rule_m).count(),
        dropped_bricks: MeanSe::of(&values(&|r| f64::from(r.ledger.dropped))),
        faults_fired: ok
            .iter()
            .map(|(_, r)| r.faults.iter().filter(|f| f.fired_at_secs.is_some()).count())
            .sum(),
        faults_handled: ok
            .iter()
            .map(|(_, r)| r.faults.iter().filter(|f| !f.handled.is_empty()).count())
            .sum(),
        uav_waiting_secs: MeanSe::of(
            &ok.iter()
                .filter_map(|(_, r)| waiting_secs(r, true))
                .collect::<Vec<_>>(),
        ),
        ugv_waiting_secs: MeanSe::of(
            &ok.iter()
                .filter_map(|(_, r)| waiting_secs(r, false))
                .collect::<Vec<_>>(),
        ),
        laid_by_helpers: MeanSe::of(&values(&|r| {
            f64::from(r.per_agent.values().map(|a| a.placed_on_other_wall).sum::<u32>())
        })),
        bricks_staged: MeanSe::of(&values(&|r| {
            f64::from(r.per_agent.values().map(|a| a.staged).sum::<u32>())
        })),
    }
}

/// `variant`'s points minus `against`'s, seed by seed, over the seeds both ran without failing.
pub fn paired_difference(
    variant: (&str, &[TrialOutcome]),
    against: (&str, &[TrialOutcome]),
) -> PairedDifference {
    let base: BTreeMap<u64, f64> = ok_reports(against.1)
        .into_iter()
        .map(|(s, r)| (s, r.points))
        .collect();
    let differences: Vec<f64> = ok_reports(variant.1)
        .into_iter()
        .filter_map(|(s, r)| base.get(&s).map(|b| r.points - b))
        .collect();
    PairedDifference {
        variant: variant.0.to_string(),
        against: against.0.to_string(),
        points: MeanSe::of(&differences),
    }
}

/// The summary of every variant (in the order given) and each later one against the first.
pub fn summarize(variants: &[(String, Vec<TrialOutcome>)], rule_m: f64) -> SweepSummary {
    let summaries = variants
        .iter()
        .map(|(name, outcomes)| summarize_variant(name, outcomes, rule_m))
        .collect();
    let paired = match variants.split_first() {
        Some((first, rest)) => rest
            .iter()
            .map(|(name, outcomes)| paired_difference((name, outcomes), (&first.0, &first.1)))
            .collect(),
        None => Vec::new(),
    };
    SweepSummary {
        variants: summaries,
        paired,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standard_error_is_of_the_mean() {
        let m = MeanSe::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(m.mean, 2.5);
        // Sample variance 5/3 over n = 4.
        assert!((m.se.unwrap() - (5.0_f64 / 3.0 / 4.0).sqrt()).abs() < 1e-12);
        assert_eq!(MeanSe::of(&[7.0]).unwrap().se, None);
        assert!(MeanSe::of(&[]).is_none());
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        assert_eq!(quantile(&v, 0.25), Some(2.0));
        assert_eq!(quantile(&[1.0, 2.0], 0.5), Some(1.5));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
