//! The live trial behind the window: stepped in bounded slices on the UI thread, so the window
//! stays responsive at any speed, with each agent's controller history kept for the plots.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use mason_planner::Mission;
use mason_planner::mission::AgentId;
use mason_sim::{Fault, Trial};

/// Controller samples are kept at this rate...
pub const HISTORY_HZ: f64 = 10.0;
/// ... for this long.
pub const HISTORY_SECS: f64 = 300.0;

/// Sim seconds per wall second; `None` runs as fast as the slice budget allows.
pub const SPEEDS: [(Option<f64>, &str); 9] = [
    (Some(0.1), "0.1x"),
    (Some(0.25), "0.25x"),
    (Some(0.5), "0.5x"),
    (Some(1.0), "1x"),
    (Some(2.0), "2x"),
    (Some(5.0), "5x"),
    (Some(10.0), "10x"),
    (Some(50.0), "50x"),
    (None, "max"),
];

/// One agent's controller over sim time: the seed's image errors and the commands they give.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub t: Vec<f64>,
    pub e_cx_px: Vec<f64>,
    pub e_cy_px: Vec<f64>,
    pub e_yaw_deg: Vec<f64>,
    pub e_area_px: Vec<f64>,
    pub cmd_vx_mps: Vec<f64>,
    pub cmd_vy_mps: Vec<f64>,
    pub cmd_vz_mps: Vec<f64>,
    pub cmd_yaw_rate_rad_s: Vec<f64>,
}

impl History {
    fn push(&mut self, t: f64, c: &mason_sim::onboard::ControlSample) {
        let cap = (HISTORY_SECS * HISTORY_HZ) as usize;
        if self.t.len() >= cap {
            let drop = self.t.len() + 1 - cap;
            for v in self.series_mut() {
                v.drain(..drop);
            }
            self.t.drain(..drop);
        }
        self.t.push(t);
        let values = [
            c.e_cx_px,
            c.e_cy_px,
            c.e_yaw_deg,
            c.e_area_px,
            c.cmd_v_mps[0],
            c.cmd_v_mps[1],
            c.cmd_v_mps[2],
            c.cmd_yaw_rate_rad_s,
        ];
        for (v, x) in self.series_mut().into_iter().zip(values) {
            v.push(x);
        }
    }

    fn series_mut(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.e_cx_px,
            &mut self.e_cy_px,
            &mut self.e_yaw_deg,
            &mut self.e_area_px,
            &mut self.cmd_vx_mps,
            &mut self.cmd_vy_mps,
            &mut self.cmd_vz_mps,
            &mut self.cmd_yaw_rate_rad_s,
        ]
    }

    /// The named series as plot points.
    pub fn series(&self) -> [(&'static str, Vec<[f64; 2]>); 8] {
        let pts = |v: &Vec<f64>| self.t.iter().zip(v).map(|(t, y)| [*t, *y]).collect();
        [
            ("e_cx (px)", pts(&self.e_cx_px)),
            ("e_cy (px)", pts(&self.e_cy_px)),
            ("yaw error (deg)", pts(&self.e_yaw_deg)),
            ("area error (px)", pts(&self.e_area_px)),
            ("cmd vx (m/s)", pts(&self.cmd_vx_mps)),
            ("cmd vy (m/s)", pts(&self.cmd_vy_mps)),
            ("cmd vz (m/s)", pts(&self.cmd_vz_mps)),
            ("cmd yaw rate (rad/s)", pts(&self.cmd_yaw_rate_rad_s)),
        ]
    }
}

/// A trial the window plays.
pub struct Live {
    pub mission: Mission,
    /// The fault schedule the trial runs under (a sweep's, when one of its trials is played);
    /// a restart keeps it.
    pub faults: Vec<Fault>,
    pub trial: Trial,
    pub playing: bool,
    /// Index into [`SPEEDS`].
    pub speed: usize,
    pub history: BTreeMap<AgentId, History>,
    next_sample_secs: f64,
    /// Sim seconds per wall second over the last slice.
    pub real_time_factor: f64,
    /// The error that stopped the trial, if one did.
    pub error: Option<String>,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Live")
            .field("time_secs", &self.trial.time_secs())
            .field("playing", &self.playing)
            .field("speed", &SPEEDS[self.speed].1)
            .finish_non_exhaustive()
    }
}

impl Live {
    pub fn new(mission: &Mission) -> anyhow::Result<Live> {
        Live::with_faults(mission, Vec::new())
    }

    /// The trial of `mission` under a fault schedule.
    pub fn with_faults(mission: &Mission, faults: Vec<Fault>) -> anyhow::Result<Live> {
        Ok(Live {
            trial: Trial::new(mission, faults.clone())?,
            faults,
            mission: mission.clone(),
            playing: false,
            speed: 3,
            history: BTreeMap::new(),
            next_sample_secs: 0.0,
            real_time_factor: 0.0,
            error: None,
        })
    }

    /// Starts the trial again from time zero with `seed` (the same seed replays it exactly).
    pub fn restart(&mut self, seed: u64) -> anyhow::Result<()> {
        let mut mission = self.mission.clone();
        mission.seed = seed;
        *self = Live {
            playing: self.playing,
            speed: self.speed,
            ..Live::with_faults(&mission, self.faults.clone())?
        };
        Ok(())
    }

    pub fn seed(&self) -> u64 {
        self.mission.seed
    }

    /// One physics step.
    pub fn step_once(&mut self) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.trial.step() {
            self.error = Some(e.to_string());
            self.playing = false;
        }
        self.sample();
    }

    /// Plays `wall_dt` seconds of wall time at the chosen speed, stopping when `budget` of wall
    /// time is spent; returns the sim seconds advanced.
    pub fn advance(&mut self, wall_dt: f64, budget: Duration) -> f64 {
        if !self.playing || self.error.is_some() {
            self.real_time_factor = 0.0;
            return 0.0;
        }
        let started = Instant::now();
        let t0 = self.trial.time_secs();
        let goal = SPEEDS[self.speed].0.map_or(f64::INFINITY, |s| t0 + s * wall_dt);
        while self.trial.time_secs() < goal && started.elapsed() < budget && self.error.is_none() {
            self.step_once();
        }
        let advanced = self.trial.time_secs() - t0;
        self.real_time_factor = advanced / wall_dt.max(1e-6);
        advanced
    }

    pub fn inject(&mut self, fault: Fault) {
        self.trial.inject(fault);
    }

    fn sample(&mut self) {
        let now = self.trial.time_secs();
        if now < self.next_sample_secs {
            return;
        }
        self.next_sample_secs = now + 1.0 / HISTORY_HZ;
        for o in self.trial.onboard() {
            self.history
                .entry(o.agent.clone())
                .or_default()
                .push(now, &o.control);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playing_advances_by_speed_and_pausing_stops() {
        let mut live = Live::new(&Mission::default()).unwrap();
        assert_eq!(live.advance(0.1, Duration::from_secs(5)), 0.0, "paused");
        live.playing = true;
        live.speed = 3; // 1x
        let dt = live.advance(0.5, Duration::from_secs(30));
        assert!((dt - 0.5).abs() < 0.01, "{dt}");
        live.step_once();
        let step = live.trial.world().step_secs();
        assert!((live.trial.time_secs() - 0.5 - step).abs() < 0.01);
        assert!(!live.history.is_empty());
    }

    #[test]
    fn restart_with_the_same_seed_replays() {
        let mut live = Live::new(&Mission::default()).unwrap();
        live.playing = true;
        live.advance(2.0, Duration::from_secs(60));
        let hash = live.trial.world().state_hash();
        live.restart(live.seed()).unwrap();
        assert_eq!(live.trial.time_secs(), 0.0);
        live.advance(2.0, Duration::from_secs(60));
        assert_eq!(live.trial.world().state_hash(), hash);
    }
}
