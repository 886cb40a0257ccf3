//! A trace of every vehicle and the station's columns over a window of sim time (`mason run
//! --trace FROM-TO`): each vehicle's task, position, link and controller every half second; a
//! UGV's stage, tool and magnet and the bricks moving near its tool; every column of air the
//! station has granted.

use std::str::FromStr;

use super::{Probe, on_period};
use crate::Trial;
use crate::onboard::Machine;
use crate::world::MountFrames;

/// How often the trace samples, in sim seconds.
pub const TRACE_PERIOD_SECS: f64 = 0.5;
/// Bricks this near a UGV's tool and faster than this are listed under it.
const NEAR_TOOL_M: f64 = 2.0;
const MOVING_MPS: f64 = 0.02;

/// A closed window of sim time, `FROM-TO` in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeWindow {
    pub from_secs: f64,
    pub to_secs: f64,
}

impl TimeWindow {
    pub fn contains(&self, t_secs: f64) -> bool {
        (self.from_secs..=self.to_secs).contains(&t_secs)
    }
}

impl FromStr for TimeWindow {
    type Err = String;

    fn from_str(s: &str) -> Result<TimeWindow, String> {
        let expected = || format!("{s:?}: expected FROM-TO in sim seconds, e.g. 300-340");
        let (from, to) = s.split_once('-').ok_or_else(expected)?;
        let from_secs: f64 = from.trim().parse().map_err(|_| expected())?;
        let to_secs: f64 = to.trim().parse().map_err(|_| expected())?;
        if !(from_secs.is_finite() && to_secs.is_finite() && 0.0 <= from_secs && from_secs <= to_secs) {
            return Err(format!("{s:?}: expected 0 <= FROM <= TO"));
        }
        Ok(TimeWindow { from_secs, to_secs })
    }
}

/// Prints every vehicle and column each [`TRACE_PERIOD_SECS`] inside its window.
#[derive(Debug)]
pub struct VehicleTrace {
    window: TimeWindow,
}

impl VehicleTrace {
    pub fn new(window: TimeWindow) -> VehicleTrace {
        VehicleTrace { window }
    }
}

impl Probe for VehicleTrace {
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let now = trial.time_secs();
        if !self.window.contains(now) || !on_period(now, TRACE_PERIOD_SECS) {
            return;
        }
        for o in trial.onboard() {
            trace_vehicle(trial, o, out);
        }
        for c in trial.station().columns() {
            out.push(format!(
                "{now:7.1} s   column {} at {:.2?} top {:.1} m entered {}",
                c.agent, c.centre_m, c.top_m, c.entered
            ));
        }
    }
}

fn trace_vehicle(trial: &Trial, o: &crate::onboard::Onboard, out: &mut Vec<String>) {
    let w = trial.world();
    let now = trial.time_secs();
    let Ok(frame) = w.vehicle_frame(&o.agent) else {
        return;
    };
    let station = trial.station();
    let mode = station.agents().get(&o.agent).map(|r| &r.mode);
    out.push(format!(
        "{now:7.1} s {} task {:?} at {:.2?} frozen {} link hold {} mode {mode:?} waits at {:.2?} control {:?}",
        o.agent,
        o.task.as_ref().map(|t| t.kind.name()),
        frame.p_m,
        o.frozen,
        o.holding_for_link(),
        station.waiting_point(&o.agent),
        o.control
    ));
    let Machine::Ugv(m) = &o.machine else {
        return;
    };
    let Ok(MountFrames { tool: Some(tool), .. }) = w.mount_frames(&o.agent) else {
        return;
    };
    let magnet = w
        .magnet_status(&o.agent)
        .map(|m| format!("{m:?}"))
        .unwrap_or_default();
    out.push(format!(
        "{now:7.1} s   {} stage {} tool {:.2?} magnet {magnet}",
        o.agent,
        m.stage(),
        tool.p_m
    ));
    for b in w.bricks() {
        let f = w.brick_frame(b.id);
        let v = w.bodies()[b.body].linvel();
        let speed_mps = f64::from((v.x * v.x + v.y * v.y + v.z * v.z).sqrt());
        if f.p_m.distance(tool.p_m) < NEAR_TOOL_M && speed_mps > MOVING_MPS {
            let (axis, angle) = f.q.to_axis_angle();
            out.push(format!(
                "{now:7.1} s     {} {:?} at {:.3?} {:.1} deg about {:.2?}, {speed_mps:.2} m/s, {:?}",
                b.id,
                b.colour,
                f.p_m,
                angle.to_degrees(),
                axis,
                b.state
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_reads_from_dash_to() {
        let w: TimeWindow = "300-340.5".parse().unwrap();
        assert_eq!((w.from_secs, w.to_secs), (300.0, 340.5));
        assert!(w.contains(300.0) && w.contains(340.5) && !w.contains(341.0));
        assert!("340-300".parse::<TimeWindow>().is_err());
        assert!("300".parse::<TimeWindow>().is_err());
        assert!("a-b".parse::<TimeWindow>().is_err());
    }
}
