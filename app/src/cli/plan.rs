//! `mason plan`: the ground station's planner driven through a whole trial by kinematic
//! stand-in vehicles (no physics), with an optional fault script; prints the outcome and the
//! planner's decisions.

use std::path::PathBuf;
use std::process::ExitCode;

use mason_sim::{Rehearsal, RehearsalParams};

use super::{EXIT_INVALID, MissionArgs, write_output};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: MissionArgs,
    /// A fault script (TOML, `[[fault]]` tables).
    #[arg(long, value_name = "FILE")]
    pub faults: Option<PathBuf>,
    /// Stop after this much sim time (default: twice the trial's time limit).
    #[arg(long, value_name = "SECS")]
    pub time_limit: Option<f64>,
    /// Write the outcome as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Print every planner event.
    #[arg(long)]
    pub events: bool,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let Some(source) = super::load_valid(&args.input)? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    let faults = super::load_faults(args.faults.as_deref())?;
    let limit = args
        .time_limit
        .unwrap_or(2.0 * source.mission.rules.time_limit_secs);
    let mut rehearsal = Rehearsal::new(&source.mission, RehearsalParams::default(), faults)?;
    let started = std::time::Instant::now();
    let report = rehearsal.run(limit);
    let wall_secs = started.elapsed().as_secs_f64();
    if args.events {
        use std::io::Write as _;
        let mut stdout = std::io::stdout().lock();
        for event in rehearsal.station().events() {
            // A reader that stops early (`| head`) ends the listing, not the program.
            if writeln!(stdout, "{event}").is_err() {
                return Ok(ExitCode::SUCCESS);
            }
        }
    }
    println!(
        "{}: {} after {:.0} s of sim time ({wall_secs:.2} s wall)",
        source.name,
        if report.finished {
            "every slot done"
        } else {
            "stopped at the time limit"
        },
        report.sim_time_secs
    );
    println!(
        "UAV wall {}/{}, UGV wall {}/{}, points {}/{}, tasks {} completed, {} failed, {} cancelled{}",
        report.placed_uav_wall,
        report.expected_uav_wall,
        report.placed_ugv_wall,
        report.expected_ugv_wall,
        report.points,
        report.max_points,
        report.tasks_completed,
        report.tasks_failed,
        report.tasks_cancelled,
        if report.manual_mode { ", manual mode" } else { "" }
    );
    let at = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("at {t:.0} s"));
    println!(
        "last brick laid: UAV wall {}, UGV wall {}",
        at(report.uav_wall_last_placed_secs),
        at(report.ugv_wall_last_placed_secs)
    );
    if report.sim_time_secs > source.mission.rules.time_limit_secs {
        println!(
            "note: the trial's limit is {:.0} s",
            source.mission.rules.time_limit_secs
        );
    }
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&report)? + "\n";
        write_output(Some(path), &json)?;
    }
    Ok(ExitCode::SUCCESS)
}
