//! A sweep's summary as a person reads it (`summary.md`: a table per variant and the paired
//! differences) and as a spreadsheet takes it (`summary.csv`, one row per variant).

use std::fmt::Write as _;

use mason_sim::sweep::{MeanSe, SweepSummary, VariantSummary};

fn mean_se(m: Option<MeanSe>) -> String {
    m.map_or("-".to_string(), |m| m.to_string())
}

/// A completion time's median with its 10 % and 90 % quantiles.
fn quantiles(q: [Option<f64>; 3]) -> String {
    match q {
        [Some(q10), Some(q50), Some(q90)] => format!("{q50:.0} ({q10:.0}-{q90:.0})"),
        _ => "-".to_string(),
    }
}

fn percent(share: f64) -> String {
    format!("{:.0} %", share * 100.0)
}

/// One line per variant: the figures an operator compares.
pub fn variants_table(summary: &SweepSummary) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| variant | trials (failed, stalled) | points | UAV wall done | UGV wall done | both | UAV wall done at \
         (s) | UGV wall done at (s) | both done at (s) | UGV bricks | closest UAVs | trials under the rule | \
         bricks dropped | faults handled |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for v in &summary.variants {
        let _ = writeln!(
            md,
            "| {} | {} ({}, {}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {}/{} |",
            v.variant,
            v.trials,
            v.failed,
            v.stalled,
            mean_se(v.points),
            percent(v.uav_wall_done),
            percent(v.ugv_wall_done),
            percent(v.both_done),
            quantiles(v.uav_wall_done_secs),
            quantiles(v.ugv_wall_done_secs),
            quantiles(v.both_done_secs),
            mean_se(v.ugv_bricks),
            v.closest_uavs_m.map_or("-".to_string(), |d| format!("{d:.2} m")),
            v.trials_under_rule,
            mean_se(v.dropped_bricks),
            v.faults_handled,
            v.faults_fired,
        );
    }
    md
}

/// One line per variant: where the vehicles' time went, and the bricks UAVs laid for the UGV.
pub fn time_table(summary: &SweepSummary) -> String {
    let mut md = String::from(
        "| variant | UAV waiting (s per UAV) | UGV waiting (s) | bricks laid on the other kind's wall | bricks staged in the drop zone |\n|---|---|---|---|---|\n",
    );
    for v in &summary.variants {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            v.variant,
            mean_se(v.uav_waiting_secs),
            mean_se(v.ugv_waiting_secs),
            mean_se(v.laid_by_helpers),
            mean_se(v.bricks_staged)
        );
    }
    md
}

/// `summary.md`: what was run, the variants' table and the paired differences.
pub fn summary(
    summary: &SweepSummary,
    seeds: &[u64],
    missing: usize,
    rule_m: f64,
    limit_secs: f64,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Sweep summary\n\n{} variants over {} seeds. Points are the mean with its standard error; \
         \"under the rule\" counts trials in which two flying UAVs came closer than {rule_m} m.{}\n",
        summary.variants.len(),
        seeds.len(),
        if missing > 0 {
            format!(
                " {missing} trials have no report yet (another shard, or not run): the figures are of the rest."
            )
        } else {
            String::new()
        }
    );
    md.push_str(&variants_table(summary));
    let _ = writeln!(
        md,
        "\nWaiting is time with no task, giving way to another UAV, or held, per vehicle:\n"
    );
    md.push_str(&time_table(summary));
    let _ = writeln!(
        md,
        "\nDone-at times are the median (10 % to 90 % quantiles) over the trials that did it.\n\nReplay any trial: `mason run --mission variants/vN.toml --seed S --faults variants/faults.toml \
         --time-limit {limit_secs}` in this directory, with N the variant's place below (from 0).\n"
    );
    for (i, v) in summary.variants.iter().enumerate() {
        let _ = writeln!(md, "- v{i}: {}", v.variant);
    }
    let _ = writeln!(
        md,
        "\n![Points per trial, by variant]({})\n\n![When each wall was done, by variant]({})",
        super::plots::POINTS_PNG,
        super::plots::COMPLETION_PNG
    );
    if !summary.paired.is_empty() {
        let _ = writeln!(
            md,
            "\n## Against the first variant, seed by seed\n\nThe mean of the per-seed differences in points \
             over the seeds both ran, with its standard error: a difference within about two standard \
             errors of zero is no difference these seeds can tell.\n"
        );
        md.push_str(&paired_table(summary));
    }
    md
}

/// Each later variant against the first: the mean per-seed difference in points.
pub fn paired_table(summary: &SweepSummary) -> String {
    let mut md = String::from("| variant | against | points difference | seeds |\n|---|---|---|---|\n");
    for p in &summary.paired {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            p.variant,
            p.against,
            mean_se(p.points),
            p.points.map_or(0, |m| m.n)
        );
    }
    md
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v}"))
}

fn csv_row(v: &VariantSummary) -> String {
    let times = [v.uav_wall_done_secs, v.ugv_wall_done_secs, v.both_done_secs].map(|q| q.map(opt).join(","));
    [
        csv_field(&v.variant),
        v.trials.to_string(),
        v.failed.to_string(),
        opt(v.points.map(|m| m.mean)),
        opt(v.points.and_then(|m| m.se)),
        v.uav_wall_done.to_string(),
        v.ugv_wall_done.to_string(),
        v.both_done.to_string(),
        times.join(","),
        opt(v.ugv_bricks.map(|m| m.mean)),
        opt(v.closest_uavs_m),
        v.trials_under_rule.to_string(),
        opt(v.dropped_bricks.map(|m| m.mean)),
        v.faults_fired.to_string(),
        v.faults_handled.to_string(),
        opt(v.uav_waiting_secs.map(|m| m.mean)),
        opt(v.ugv_waiting_secs.map(|m| m.mean)),
        opt(v.laid_by_helpers.map(|m| m.mean)),
        opt(v.bricks_staged.map(|m| m.mean)),
    ]
    .join(",")
}

/// `summary.csv`: a header and one row per variant.
pub fn csv(summary: &SweepSummary) -> String {
    let mut out = String::from(
        "variant,trials,failed,points_mean,points_se,uav_wall_done,ugv_wall_done,both_done,\
         uav_wall_done_secs_p10,uav_wall_done_secs_p50,uav_wall_done_secs_p90,ugv_wall_done_secs_p10,\
         ugv_wall_done_secs_p50,ugv_wall_done_secs_p90,both_done_secs_p10,both_done_secs_p50,\
         both_done_secs_p90,ugv_bricks_mean,\
         closest_uavs_m,trials_under_rule,dropped_bricks_mean,faults_fired,faults_handled,\
         uav_waiting_secs_mean,ugv_waiting_secs_mean,laid_by_helpers_mean,bricks_staged_mean\n",
    );
    for v in &summary.variants {
        out.push_str(&csv_row(v));
        out.push('\n');
    }
    out
}
