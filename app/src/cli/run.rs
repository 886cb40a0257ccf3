//! `mason run`: a whole headless trial in the rigid-body world: the ground station drives the
//! vehicles' onboard autonomy over the simulated link, an optional fault schedule strikes, and
//! the run ends with the as-built walls scored. Progress on stderr, a summary on stdout, an
//! optional JSON report and rerun recording.

use std::io::{IsTerminal as _, Write as _};
use std::path::PathBuf;
use std::process::ExitCode;

use mason_sim::probe::{EventLog, PlaceLog, ProbeSet, SeparationLog, SlotTally, TimeWindow, VehicleTrace};
use mason_sim::{Trial, TrialReport};
use serde::Serialize;

use super::{EXIT_INVALID, TrialArgs, write_output};
use mason::record::Recorder;
use mason::sensors::{
    LINE_OFF_M, PICK_OFF_PX, PLACE_OFF_M, PerceptionKind, RenderedPerception, SensorStats, SharedPerception,
    TruthCheck,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub trial: TrialArgs,
    /// A fault schedule (TOML, `[[fault]]` tables, as `assets/faults/example.toml`).
    #[arg(long, value_name = "FILE")]
    pub faults: Option<PathBuf>,
    /// Stop after this much sim time (default: the trial's time limit).
    #[arg(long, value_name = "SECS")]
    pub time_limit: Option<f64>,
    /// Write the outcome as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Write a rerun recording of the run.
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// What the vehicles' detectors see: the oracle's projection of the truth with the
    /// mission's camera noise, or images rendered with wgpu and run through the vision code.
    #[arg(long, value_enum, default_value = "oracle")]
    pub perception: PerceptionKind,
    #[command(flatten)]
    pub probes: ProbeArgs,
}

/// What to print as the trial goes, for debugging a run (on stdout, before the summary).
#[derive(Debug, Default, clap::Args)]
#[command(next_help_heading = "Probes")]
pub struct ProbeArgs {
    /// Print the station's events (decisions, reports, faults) as they are logged.
    #[arg(long)]
    pub events: bool,
    /// Trace every vehicle (task, position, link, controller; a UGV's stage, tool and the
    /// bricks moving near it) and the station's columns each 0.5 s of sim time in FROM-TO.
    #[arg(long, value_name = "FROM-TO")]
    pub trace: Option<TimeWindow>,
    /// List each episode in which two flying UAVs came closer than the rules' separation, and
    /// each UAV fall.
    #[arg(long)]
    pub separation: bool,
    /// List every UAV place against its slot: at release and at rest, misses flagged.
    #[arg(long)]
    pub places: bool,
    /// Follow the walls against the station's picture of them: bricks coming to rest in and
    /// leaving slots, drops, and at the end each UGV's time per kind of stage and every slot
    /// where the station's picture differs from the wall.
    #[arg(long)]
    pub tally: bool,
    /// With --tally: print the station's demand and its picture of the UGV wall at this sim
    /// time.
    #[arg(long, value_name = "SECS", requires = "tally")]
    pub demand_at: Option<f64>,
}

impl ProbeArgs {
    /// The probes asked for, in a fixed order.
    pub fn probes(&self) -> ProbeSet {
        let mut set = ProbeSet::default();
        if self.events {
            set.push(EventLog::default());
        }
        if let Some(window) = self.trace {
            set.push(VehicleTrace::new(window));
        }
        if self.separation {
            set.push(SeparationLog::default());
        }
        if self.places {
            set.push(PlaceLog::default());
        }
        if self.tally {
            set.push(SlotTally::new(self.demand_at));
        }
        set
    }
}

/// Prints the probes' lines and empties the buffer; a closed stdout is no reason to stop.
fn print_lines(lines: &mut Vec<String>) {
    if lines.is_empty() {
        return;
    }
    let mut out = std::io::stdout().lock();
    for line in lines.drain(..) {
        let _ = writeln!(out, "{line}");
    }
}

/// Camera frames rendered and the time they took (rendered perception only).
#[derive(Debug, Serialize)]
pub struct CameraFrames {
    pub frames: u64,
    pub render_ms_per_frame: f64,
    pub detect_ms_per_frame: f64,
    /// The place detector's answers against the truth (metres).
    pub place_vs_truth: TruthReport,
    /// The pick detector's centres against the truth (pixels).
    pub pick_vs_truth: TruthReport,
    /// The place detector's line of the run across from the truth's (metres).
    pub line_vs_truth: TruthReport,
}

#[derive(Debug, Serialize)]
pub struct TruthReport {
    pub compared: u64,
    pub mean_error: f64,
    pub max_error: f64,
    pub off: u64,
    pub missed: u64,
    pub spurious: u64,
}

impl TruthReport {
    fn of(c: &TruthCheck) -> Self {
        Self {
            compared: c.compared,
            mean_error: c.mean(),
            max_error: c.error_max,
            off: c.off,
            missed: c.missed,
            spurious: c.spurious,
        }
    }
}

impl CameraFrames {
    fn of(s: &SensorStats) -> Self {
        let per = |d: std::time::Duration| d.as_secs_f64() * 1e3 / s.frames.max(1) as f64;
        Self {
            frames: s.frames,
            render_ms_per_frame: per(s.render),
            detect_ms_per_frame: per(s.detect),
            place_vs_truth: TruthReport::of(&s.place),
            pick_vs_truth: TruthReport::of(&s.pick),
            line_vs_truth: TruthReport::of(&s.line),
        }
    }
}

/// The JSON report: the trial's outcome and how the run went.
#[derive(Debug, Serialize)]
pub struct RunReport {
    pub mission: String,
    pub seed: u64,
    pub wall_time_secs: f64,
    pub perception: PerceptionKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_frames: Option<CameraFrames>,
    #[serde(flatten)]
    pub trial: TrialReport,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let Some(source) = args.trial.load_valid()? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    let faults = super::load_faults(args.faults.as_deref())?;
    let limit = args.time_limit.unwrap_or(source.mission.rules.time_limit_secs);
    if !(limit.is_finite() && limit > 0.0) {
        anyhow::bail!("--time-limit {limit}: expected a positive number of seconds");
    }
    let mut recorder = match &args.rrd {
        Some(path) => Some(Recorder::create(path, &source.mission)?),
        None => None,
    };
    let (mut trial, sensors) = match args.perception {
        PerceptionKind::Oracle => (Trial::new(&source.mission, faults)?, None),
        PerceptionKind::Rendered => {
            let sensors = SharedPerception::new(RenderedPerception::headless()?);
            eprintln!("rendered perception on {}", sensors.0.borrow().gpu_name());
            let world = mason_sim::World::new(&source.mission)?;
            let trial = Trial::with_perception(world, Box::new(sensors.clone()), faults)?;
            (trial, Some(sensors))
        }
    };
    let started = std::time::Instant::now();
    let mut progress = TrialProgress::new(limit);
    let mut record_error = None;
    let mut probes = args.probes.probes();
    let mut lines = Vec::new();
    let report = trial.run(limit, |t| {
        probes.observe(t, &mut lines);
        if !lines.is_empty() {
            progress.suspend(|| print_lines(&mut lines));
        }
        if let Some(r) = &mut recorder
            && record_error.is_none()
            && let Err(e) = r.record(t)
        {
            record_error = Some(e);
        }
        progress.update(t);
    })?;
    progress.finish();
    if let Some(e) = record_error {
        return Err(e);
    }
    probes.finish(&trial, &mut lines);
    print_lines(&mut lines);
    if let Some(r) = recorder {
        r.finish()?;
    }
    let wall_time_secs = started.elapsed().as_secs_f64();
    summary(
        &source.name,
        &report,
        wall_time_secs,
        source.mission.rules.time_limit_secs,
    );
    let camera_frames = sensors.map(|s| CameraFrames::of(&s.stats()));
    if let Some(f) = &camera_frames {
        println!(
            "camera frames rendered: {} ({:.2} ms render and read-back, {:.2} ms detection per frame)",
            f.frames, f.render_ms_per_frame, f.detect_ms_per_frame
        );
        let (p, k) = (&f.place_vs_truth, &f.pick_vs_truth);
        println!(
            "place detector against the truth: {} compared, error mean {:.3} m, max {:.3} m, {} off by more than {PLACE_OFF_M} m, {} missed, {} spurious",
            p.compared, p.mean_error, p.max_error, p.off, p.missed, p.spurious
        );
        println!(
            "pick detector against the truth: {} compared, centre error mean {:.2} px, max {:.2} px, {} off by more than {PICK_OFF_PX} px, {} missed, {} spurious",
            k.compared, k.mean_error, k.max_error, k.off, k.missed, k.spurious
        );
        let l = &f.line_vs_truth;
        println!(
            "the run's line against the truth (measured, not used): {} compared, across error mean {:.3} m, max {:.3} m, {} off by more than {LINE_OFF_M} m, {} missed, {} spurious",
            l.compared, l.mean_error, l.max_error, l.off, l.missed, l.spurious
        );
    }
    if let Some(path) = &args.report {
        let out = RunReport {
            mission: source.name.clone(),
            seed: source.mission.seed,
            wall_time_secs,
            perception: args.perception,
            camera_frames,
            trial: report,
        };
        write_output(Some(path), &(serde_json::to_string_pretty(&out)? + "\n"))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The run's progress on stderr: a bar of sim time with the bricks and points so far on a
/// terminal (indicatif), a plain line each minute of sim time elsewhere (a CI log).
struct TrialProgress {
    bar: Option<indicatif::ProgressBar>,
    limit_secs: f64,
    last_secs: f64,
}

/// Sim time between two updates: on a terminal, and in a log.
const BAR_PERIOD_SECS: f64 = 0.5;
const LOG_PERIOD_SECS: f64 = 60.0;

impl TrialProgress {
    fn new(limit_secs: f64) -> TrialProgress {
        let bar = std::io::stderr().is_terminal().then(|| {
            super::progress_bar(
                limit_secs.ceil() as u64,
                "[{bar:30}] {pos:>5}/{len} sim-s  {msg}  {elapsed} elapsed, ETA {eta}",
            )
        });
        TrialProgress {
            bar,
            limit_secs,
            last_secs: f64::NEG_INFINITY,
        }
    }

    fn update(&mut self, t: &Trial) {
        let now = t.time_secs();
        let period = if self.bar.is_some() {
            BAR_PERIOD_SECS
        } else {
            LOG_PERIOD_SECS
        };
        if now - self.last_secs < period {
            return;
        }
        self.last_secs = now;
        let score = t.score();
        let placed = score.uav_wall.placed + score.ugv_wall.placed;
        let expected = score.uav_wall.expected + score.ugv_wall.expected;
        let so_far = format!(
            "bricks {placed}/{expected}  points {}/{}",
            score.points, score.max_points
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position(now.min(self.limit_secs) as u64);
                bar.set_message(so_far);
            }
            // A closed stderr is no reason to stop the run.
            None => {
                let _ = writeln!(
                    std::io::stderr().lock(),
                    "{now:6.0}/{:.0} s  {so_far}",
                    self.limit_secs
                );
            }
        }
    }

    /// Runs `f` (which prints on stdout) with the bar out of the way.
    fn suspend(&self, f: impl FnOnce()) {
        match &self.bar {
            Some(bar) => bar.suspend(f),
            None => f(),
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

fn summary(name: &str, r: &TrialReport, wall_secs: f64, rules_limit: f64) {
    println!(
        "{name}: {} after {:.0} s of sim time ({wall_secs:.1} s wall)",
        match (r.completed, r.stalled_since_secs) {
            (true, _) => "every slot laid".to_string(),
            (false, Some(since)) => format!(
                "stopped by the watchdog: no brick changed hands or came to rest from {since:.0} s for {:.0} s,",
                mason_sim::trial::STALL_SECS
            ),
            (false, None) => "stopped at the time limit".to_string(),
        },
        r.sim_time_secs
    );
    println!(
        "points {}/{}; UAV wall {}/{}, UGV wall {}/{}; ledger {:?}",
        r.points,
        r.max_points,
        r.placed_uav_wall,
        r.expected_uav_wall,
        r.placed_ugv_wall,
        r.expected_ugv_wall,
        r.ledger
    );
    let e = &r.placement_errors;
    println!(
        "placement error over {} bricks: position mean {:.3} m, max {:.3} m; yaw mean {:.2} deg, max {:.2} deg",
        e.bricks, e.mean_position_m, e.max_position_m, e.mean_yaw_deg, e.max_yaw_deg
    );
    println!(
        "looks after a place: {} missed the slot, {} fell off the wall; the station's picture differs from the walls at {} slots",
        r.places_seen_missed, r.places_seen_fallen, r.station_view_errors
    );
    match &r.closest_approach {
        Some(c) => println!(
            "closest two flying UAVs came: {:.2} m ({} and {} at {:.1} s)",
            r.min_uav_separation_m, c.agents[0], c.agents[1], c.time_secs
        ),
        None => println!("no two UAVs were in the air together"),
    }
    for (agent, counts) in &r.per_agent {
        let mut spent: Vec<(&String, &f64)> = counts.secs_by_activity.iter().collect();
        spent.sort_by(|a, b| b.1.total_cmp(a.1));
        let spent: Vec<String> = spent
            .iter()
            .map(|(what, secs)| format!("{what} {secs:.0} s"))
            .collect();
        println!("{agent}'s time: {}", spent.join(", "));
    }
    for f in &r.faults {
        match f.fired_at_secs {
            Some(t) => println!(
                "fault {:?} at {t:.1} s; the station: {}",
                f.fault,
                f.handled.join(", ")
            ),
            None => println!("fault {:?} never fired", f.fault),
        }
    }
    if r.sim_time_secs > rules_limit {
        println!("note: the trial's limit is {rules_limit:.0} s");
    }
}
