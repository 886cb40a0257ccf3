//! Airspace reservations: the column of air over each UAV work point (a pick spot, a wall slot,
//! home). Reactive giving-way cannot keep two UAVs apart low beside a pile or wall, where the one
//! below has nowhere to go, so the space there is reserved before anyone goes down into it.
//!
//! - A UAV is granted the column over its target when no other UAV's column stands within
//!   twice the column radius plus the separation box: two UAVs working in their own columns are
//!   then always far enough apart.
//! - It goes down into the column only once it holds it and no other UAV is in it (below its
//!   top plus the vertical separation, within the radius plus the horizontal box). Until then it
//!   waits where it is, before the column, as a UAV that gives way.
//! - Every other UAV treats a held column as an obstacle in its predicted path, and gives way to
//!   it; its waiting point keeps clear of it.
//! - A column is given back once its UAV has been in it and has left it (climbed over its top, or
//!   moved out sideways), or has had no task for a few seconds: an idle UAV is then moved aside
//!   like any other that is in the way, and asks for a column again before it climbs out.

use glam::{DVec2, DVec3};

use super::{GroundStation, Link, Mode};
use crate::messages::TaskKind;
use crate::mission::{AgentId, SeparationParams};
use crate::separation::Track;

/// The radius of a column: how far from its centre a UAV working in it may be.
pub const COLUMN_RADIUS_M: f64 = 0.8;
/// A column's top above the brick it serves: the highest a UAV works there (the pick approach,
/// the place camera's look at the wall), with room to spare.
pub const COLUMN_HEADROOM_M: f64 = 2.3;
/// A UAV asks for its column when this close to it in plan.
pub const REQUEST_M: f64 = 10.0;
/// ... and stops to wait for it this far from its centre.
pub const GATE_M: f64 = 4.0;
/// Below this, a UAV setting off needs a column to climb out through.
const CLIMB_OUT_BELOW_M: f64 = 2.8;
/// A UAV without a task keeps its column this long (the next task is on its way).
const IDLE_KEEP_SECS: f64 = 5.0;
/// Beyond the radius or the top, by this much, a UAV has left its column.
const LEAVE_MARGIN_M: f64 = 0.3;
/// ... and this far inside both, it has gone into it (not just arrived over it in its corridor).
const ENTER_DEPTH_M: f64 = 0.5;

/// The air over one work point, held by one UAV.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub agent: AgentId,
    pub centre_m: DVec2,
    pub top_m: f64,
    /// The UAV has been inside it (after which leaving gives it back).
    pub entered: bool,
    /// Since when its UAV has had no task.
    pub idle_since: Option<f64>,
    /// The corridor its UAV, inside, is to climb out to, while someone else is in the air that
    /// adds: the others keep clear of it already (they wait out of it), the UAV waits inside.
    pub growing_to_m: Option<f64>,
}

impl Column {
    fn contains(&self, p: DVec3, margin: f64) -> bool {
        p.truncate().distance(self.centre_m) < COLUMN_RADIUS_M + margin && p.z < self.top_m + margin
    }

    /// Whether being at `p` keeps the separation box from anyone working in the column, or
    /// climbing out of it to where it grows.
    pub fn clear_of(&self, p: DVec3, params: &SeparationParams, spare: f64) -> bool {
        let top = self.top_m.max(self.growing_to_m.unwrap_or(0.0));
        p.truncate().distance(self.centre_m) >= COLUMN_RADIUS_M + params.min_horizontal_m + spare
            || p.z >= top + params.min_vertical_m + spare
    }

    /// The first time within the horizon at which `track` would come too near the column.
    pub fn first_conflict(&self, track: &Track, params: &SeparationParams) -> Option<(f64, f64, f64)> {
        self.first_conflict_along(|t| Some(track.predict(t)), params)
    }

    /// As [`Column::first_conflict`], for a way given as the position `t` seconds on.
    pub fn first_conflict_along(
        &self,
        at: impl Fn(f64) -> Option<DVec3>,
        params: &SeparationParams,
    ) -> Option<(f64, f64, f64)> {
        let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
        (0..=steps).find_map(|k| {
            let t = k as f64 * params.step_secs;
            let q = at(t)?;
            let h = (q.truncate().distance(self.centre_m) - COLUMN_RADIUS_M).max(0.0);
            let v = (q.z - self.top_m).max(0.0);
            (!self.clear_of(q, params, 0.0)).then_some((t, h, v))
        })
    }
}

/// Why a UAV may not go down into its column yet.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Gate {
    /// Who holds a column too near, or is in the way inside its own.
    pub blocker: AgentId,
}

impl GroundStation {
    /// Where a UAV works next, and its column's top: the target of its live task, up to the
    /// corridor it comes down from (it climbs out there too).
    fn work_point(&self, agent: &AgentId) -> Option<(DVec2, f64)> {
        let task = self.tasks.live(agent)?;
        let corridor = task.kind.corridor_m().unwrap_or(0.0);
        match &task.kind {
            TaskKind::Pick { pose, .. } | TaskKind::Place { pose, .. } => {
                Some((pose.xy(), (pose.p_m.z + COLUMN_HEADROOM_M).max(corridor)))
            }
            TaskKind::ReturnHome { position_m, .. } => Some((*position_m, COLUMN_HEADROOM_M.max(corridor))),
            TaskKind::Explore { .. } => None,
        }
    }

    /// How far from its work point a UAV is stopped to wait for the column there: [`GATE_M`],
    /// and as far again as it flies while braking from its speed in plan. (Seed 3: one arriving
    /// at 4 m/s, gated 4.25 m from the UAV in the column beside its target, braked 3.4 m on, to
    /// 1.84 m from it climbing out.)
    fn gate_m(&self, agent: &AgentId) -> f64 {
        let speed = self
            .agents
            .get(agent)
            .and_then(|a| a.telemetry.as_ref())
            .map_or(0.0, |t| t.velocity_mps.truncate().length());
        GATE_M + speed * speed / (2.0 * super::supervise::BRAKE_MPS2)
    }

    /// The corridor a UAV will climb to from where it is: that of its live task's leg.
    fn climb_to(&self, agent: &AgentId) -> Option<f64> {
        self.agents.get(agent)?.leg.map(|l| l.altitude_m)
    }

    /// Another UAV in `column`, on its way in within 2 s, or told to wait there. On its way:
    /// at the speed it flies now, and, for one going about its task, at its cruise speed along
    /// its leg too (a UAV that has just set off again is still slow).
    fn intruder(&self, column: &Column, agent: &AgentId, params: &SeparationParams) -> Option<AgentId> {
        self.agents
            .values()
            .filter(|a| a.is_uav && a.id != *agent)
            .find(|a| {
                let Some(t) = a.telemetry.as_ref() else {
                    return false;
                };
                let at = |k: u32| f64::from(k) * 0.25;
                let ahead = (0..=8).map(|k| t.position_m + t.velocity_mps * at(k));
                let cruise = a.leg.filter(|_| a.mode == Mode::Active).map(|leg| {
                    let to = leg.to_m.extend(t.position_m.z);
                    let left = to.distance(t.position_m);
                    let dir = (to - t.position_m).normalize_or_zero();
                    (0..=8).map(move |k| t.position_m + dir * (a.cruise_speed_mps * at(k)).min(left))
                });
                let waits = self.escapes.get(&a.id).copied();
                // A lost one anywhere it may be by now.
                let lost = match a.link {
                    Link::Lost {
                        waiting_at_m, leg, ..
                    } => {
                        let timeout = self.mission.planner.heartbeat_timeout_secs;
                        super::supervise::lost_region(a, timeout, waiting_at_m, leg)
                    }
                    Link::Up => Vec::new(),
                };
                ahead
                    .chain(cruise.into_iter().flatten())
                    .chain(waits)
                    .chain(lost.iter().map(|t| t.position_m))
                    .any(|q| !column.clear_of(q, params, 0.0))
            })
            .map(|a| a.id.clone())
    }

    /// Where a UAV that gives way was told to wait.
    pub fn waiting_point(&self, agent: &AgentId) -> Option<DVec3> {
        self.escapes.get(agent).copied()
    }

    /// The columns held now.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Gives back the columns left, grants the ones asked for, and says which UAVs must wait
    /// before going down (by right of way, so the result is deterministic).
    pub(super) fn update_columns(&mut self, now: f64) -> Vec<(AgentId, Gate)> {
        let params = self.mission.planner.separation.clone();
        let positions: Vec<(AgentId, DVec3)> = self
            .agents
            .values()
            .filter(|a| a.is_uav)
            .filter_map(|a| a.telemetry.as_ref().map(|t| (a.id.clone(), t.position_m)))
            .collect();
        let position = |agent: &AgentId| positions.iter().find(|(a, _)| a == agent).map(|(_, p)| *p);
        let targets: Vec<(AgentId, Option<(DVec2, f64)>)> = self
            .agents
            .values()
            .filter(|a| a.is_uav)
            .map(|a| (a.id.clone(), self.work_point(&a.id)))
            .collect();
        // Entered and left. A UAV climbs out of a column where it worked up to its next
        // corridor, so the column reaches that high while it is inside.
        // The column grows that high only once nobody else is in the air it adds, on the way
        // in, or waiting there: a UAV given its next task at the wall, in a corridor above the
        // one it came down from, would otherwise climb into one cruising over it. Until then
        // it waits inside the column as it is.
        let climbs: Vec<Option<f64>> = self.columns.iter().map(|c| self.climb_to(&c.agent)).collect();
        let mut held_low: Vec<(AgentId, Gate)> = Vec::new();
        let mut grown: Vec<(Option<f64>, Option<f64>)> = Vec::new();
        for (column, climb) in self.columns.iter().zip(&climbs) {
            let p = position(&column.agent);
            let wanted = climb.filter(|climb| {
                *climb > column.top_m
                    && p.is_some_and(|p| column.entered && column.contains(p, LEAVE_MARGIN_M))
            });
            let top = wanted.filter(|top| {
                let higher = Column {
                    top_m: *top,
                    growing_to_m: None,
                    ..column.clone()
                };
                match self.intruder(&higher, &column.agent, &params) {
                    Some(blocker) => {
                        held_low.push((column.agent.clone(), Gate { blocker }));
                        false
                    }
                    None => true,
                }
            });
            grown.push((top, wanted.filter(|_| top.is_none())));
        }
        for ((column, climb), (top, growing)) in self.columns.iter_mut().zip(climbs).zip(grown) {
            column.growing_to_m = growing;
            let Some(p) = position(&column.agent) else {
                continue;
            };
            if p.truncate().distance(column.centre_m) < COLUMN_RADIUS_M && p.z < column.top_m - ENTER_DEPTH_M
            {
                column.entered = true;
            }
            if let Some(top) = top {
                column.top_m = top;
            }
            match (climb, column.idle_since) {
                (Some(_), _) => column.idle_since = None,
                (None, None) => column.idle_since = Some(now),
                (None, Some(_)) => {}
            }
        }
        self.columns.retain(|c| {
            let Some(p) = position(&c.agent) else {
                return true;
            };
            // A lost UAV may be in its column, or have gone down into it since it was last
            // heard (its task taken back or not, it holds where it is once it hears nothing):
            // the column stays until it is heard again.
            if self
                .agents
                .get(&c.agent)
                .is_some_and(|a| matches!(a.link, Link::Lost { .. }))
            {
                return true;
            }
            let target = targets.iter().find(|(a, _)| *a == c.agent).and_then(|(_, t)| *t);
            let still_wanted = target.is_some_and(|(xy, _)| xy.distance(c.centre_m) < 1e-6);
            // A UAV left without work for a while (a pick done and no slot ready for its
            // brick) gives its column up, so that it can be moved aside for one that has work
            // there. Between two tasks it keeps it.
            let idle = c.idle_since.is_some_and(|t| now - t > IDLE_KEEP_SECS);
            let inside = c.contains(p, LEAVE_MARGIN_M) && !idle;
            inside || (!c.entered && still_wanted)
        });
        // Asked for, by right of way: the column over the next work point, and, for a UAV low
        // with work to go to and no column around it (one that waited idle), the column it
        // climbs out through.
        let mut askers: Vec<(i64, AgentId, DVec2, f64, DVec3)> = targets
            .iter()
            .filter_map(|(agent, target)| {
                let (xy, top) = (*target)?;
                let p = position(agent)?;
                let record = self.agents.get(agent)?;
                (record.link == Link::Up && p.truncate().distance(xy) < REQUEST_M)
                    .then(|| (self.track(record).priority, agent.clone(), xy, top, p))
            })
            .collect();
        for (agent, p) in &positions {
            let Some(record) = self.agents.get(agent) else {
                continue;
            };
            let Some(climb) = self.climb_to(agent) else {
                continue;
            };
            let covered = self
                .columns
                .iter()
                .any(|c| &c.agent == agent && c.contains(*p, LEAVE_MARGIN_M));
            if p.z < CLIMB_OUT_BELOW_M && !covered && record.link == Link::Up {
                askers.push((
                    self.track(record).priority,
                    agent.clone(),
                    p.truncate(),
                    climb,
                    *p,
                ));
            }
        }
        askers.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let spacing = 2.0 * COLUMN_RADIUS_M + params.min_horizontal_m;
        let mut gates = held_low;
        for (_, agent, xy, top, p) in askers {
            let own = self
                .columns
                .iter()
                .position(|c| c.agent == agent && c.centre_m.distance(xy) < 1e-6);
            let own = match own {
                Some(i) => i,
                None => {
                    let taken = self
                        .columns
                        .iter()
                        .find(|c| c.agent != agent && c.centre_m.distance(xy) < spacing);
                    if let Some(c) = taken {
                        if p.truncate().distance(xy) < self.gate_m(&agent) {
                            gates.push((
                                agent,
                                Gate {
                                    blocker: c.agent.clone(),
                                },
                            ));
                        }
                        continue;
                    }
                    self.columns.push(Column {
                        agent: agent.clone(),
                        centre_m: xy,
                        top_m: top,
                        entered: false,
                        idle_since: None,
                        growing_to_m: None,
                    });
                    self.columns.len() - 1
                }
            };
            let column = self.columns[own].clone();
            if column.entered || p.truncate().distance(xy) >= self.gate_m(&agent) {
                continue;
            }
            // Held, but somebody else is in it, or on the way in, or waits there: wait until
            // they are out.
            if let Some(other) = self.intruder(&column, &agent, &params) {
                gates.push((agent, Gate { blocker: other }));
            }
        }
        // A UAV climbing out of a column it was granted low, where it waited idle, is gated
        // until it is out of the low air, not only when the column is granted: a UAV on its
        // way there a moment later (a second after it gave way to the column, say) would meet
        // it coming up.
        let climbing: Vec<(AgentId, Column)> = self
            .columns
            .iter()
            .filter(|c| {
                let over_work = targets
                    .iter()
                    .find(|(a, _)| *a == c.agent)
                    .and_then(|(_, t)| *t)
                    .is_some_and(|(xy, _)| xy.distance(c.centre_m) < 1e-6);
                !over_work
                    && self.climb_to(&c.agent).is_some()
                    && position(&c.agent).is_some_and(|p| p.z < CLIMB_OUT_BELOW_M)
                    && !gates.iter().any(|(a, _)| *a == c.agent)
            })
            .map(|c| (c.agent.clone(), c.clone()))
            .collect();
        for (agent, column) in climbing {
            if let Some(other) = self.intruder(&column, &agent, &params) {
                gates.push((agent, Gate { blocker: other }));
            }
        }
        gates
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column() -> Column {
        Column {
            agent: AgentId("uav1".into()),
            centre_m: DVec2::new(10.0, 10.0),
            top_m: 4.0,
            entered: false,
            idle_since: None,
            growing_to_m: None,
        }
    }

    #[test]
    fn a_column_keeps_the_box_sideways_and_above() {
        let params = SeparationParams::default();
        let c = column();
        let reach = COLUMN_RADIUS_M + params.min_horizontal_m;
        assert!(!c.clear_of(DVec3::new(10.0 + reach - 0.1, 10.0, 3.0), &params, 0.0));
        assert!(c.clear_of(DVec3::new(10.0 + reach + 0.1, 10.0, 3.0), &params, 0.0));
        assert!(!c.clear_of(
            DVec3::new(10.0, 10.0, 4.0 + params.min_vertical_m - 0.1),
            &params,
            0.0
        ));
        assert!(c.clear_of(
            DVec3::new(10.0, 10.0, 4.0 + params.min_vertical_m + 0.1),
            &params,
            0.0
        ));
    }

    #[test]
    fn a_track_flying_into_a_column_conflicts_before_it_gets_there() {
        let params = SeparationParams::default();
        let track = Track {
            agent: AgentId("uav2".into()),
            position_m: DVec3::new(2.0, 10.0, 3.0),
            velocity_mps: DVec3::new(4.0, 0.0, 0.0),
            leg_end_m: None,
            priority: 0,
        };
        let (t, h, _) = column()
            .first_conflict(&track, &params)
            .expect("it flies into the column");
        assert!(t > 0.5 && t < params.horizon_secs, "{t}");
        assert!(h < params.min_horizontal_m, "{h}");
        let over = Track {
            position_m: DVec3::new(2.0, 10.0, 7.0),
            ..track
        };
        assert_eq!(
            column().first_conflict(&over, &params),
            None,
            "above the top and the box"
        );
    }
}
