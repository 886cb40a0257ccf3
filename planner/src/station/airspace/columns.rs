//! Airspace reservations: the column of air over each UAV work point (a pick spot, a wall slot,
//! home). Reactive giving-way cannot keep two UAVs apart low beside a pile or wall, where the one
//! below has nowhere to go, so the space there is reserved before anyone goes down into it.
//!
//! - A UAV is granted the column over its target when no other UAV's column stands within
//!   twice the column radius plus the separation box: two UAVs working in their own columns are
//!   then always far enough apart.
//! - It goes down into the column only once it holds it and no other UAV is in it (below its
//!   top plus the vertical separation, within the radius plus the horizontal box). Until then it
//!   waits where it is, before the column, as a UAV that gives way (held by
//!   `a_uav_waits_before_a_column_another_holds_and_goes_down_once_it_is_given_back`).
//! - Every other UAV treats a held column as an obstacle in its predicted path, and gives way to
//!   it; its waiting point keeps clear of it.
//! - A column is given back once its UAV has been in it and has left it (climbed over its top, or
//!   moved out sideways), or has had no task for a few seconds: an idle UAV is then moved aside
//!   like any other that is in the way, and asks for a column again before it climbs out.
//!
//! [`update`] runs these rules once a tick, over plain data: the columns held, the UAVs as last
//! heard ([`Fleet`]) and what their tasks ask ([`Duties`](super::fleet::Duties)).

use glam::{DVec2, DVec3};

use super::super::agent::{Link, Mode};
use super::fleet::{BRAKE_MPS2, Fleet, Sky, WorkPoint, YieldTo, horizon_steps};
use super::lost::region_if_lost;
use crate::messages::TaskKind;
use crate::mission::{AgentId, SeparationParams};
use crate::separation::{Approach, Track};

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

    /// The first time within the horizon at which `track` would come too near the column, and
    /// how far it would be then from the column's side and above its top.
    pub fn first_conflict(&self, track: &Track, params: &SeparationParams) -> Option<Approach> {
        self.first_conflict_along(|t| Some(track.predict(t)), params)
    }

    /// As [`Column::first_conflict`], for a way given as the position `t` seconds on.
    pub fn first_conflict_along(
        &self,
        at: impl Fn(f64) -> Option<DVec3>,
        params: &SeparationParams,
    ) -> Option<Approach> {
        let steps = horizon_steps(params);
        (0..=steps).find_map(|k| {
            let t = k as f64 * params.step_secs;
            let q = at(t)?;
            let h = (q.truncate().distance(self.centre_m) - COLUMN_RADIUS_M).max(0.0);
            let v = (q.z - self.top_m).max(0.0);
            (!self.clear_of(q, params, 0.0)).then_some(Approach {
                in_secs: t,
                horizontal_m: h,
                vertical_m: v,
            })
        })
    }

    /// As [`Column::first_conflict`], as whom `track` must give way to: the column's UAV.
    pub fn yield_to(&self, track: &Track, params: &SeparationParams) -> Option<YieldTo> {
        self.first_conflict(track, params)
            .map(|a| YieldTo::new(self.agent.clone(), a))
    }
}

/// A UAV that may not go down into its column yet (or climb out of where it waits low), and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Gate {
    /// The UAV that waits.
    pub agent: AgentId,
    /// Who holds a column too near, or is in the way inside its own.
    pub blocker: AgentId,
}

/// Where a UAV works next for a live task of `kind`, and its column's top: the task's target, up
/// to the corridor it comes down from (it climbs out there too). Exploring needs no column.
pub fn work_point(kind: &TaskKind) -> Option<WorkPoint> {
    let corridor = kind.corridor_m().unwrap_or(0.0);
    let (centre_m, top_m) = match kind {
        TaskKind::Pick { pose, .. } | TaskKind::Place { pose, .. } | TaskKind::Stage { pose, .. } => {
            (pose.xy(), (pose.p_m.z + COLUMN_HEADROOM_M).max(corridor))
        }
        TaskKind::ReturnHome { position_m, .. } => (*position_m, COLUMN_HEADROOM_M.max(corridor)),
        TaskKind::Explore { .. } => return None,
    };
    Some(WorkPoint { centre_m, top_m })
}

/// The UAVs as the column rules see them this tick: where each is heard, and where each works
/// next, in roster order.
struct Uavs {
    positions: Vec<(AgentId, DVec3)>,
    targets: Vec<(AgentId, Option<WorkPoint>)>,
}

impl Uavs {
    fn of(sky: &Sky<'_>) -> Uavs {
        let agents = sky.fleet.agents;
        Uavs {
            positions: agents
                .values()
                .filter(|a| a.is_uav)
                .filter_map(|a| a.telemetry.as_ref().map(|t| (a.id.clone(), t.position_m)))
                .collect(),
            targets: agents
                .values()
                .filter(|a| a.is_uav)
                .map(|a| (a.id.clone(), sky.duties.get(&a.id).and_then(|d| d.work_point)))
                .collect(),
        }
    }

    fn position(&self, agent: &AgentId) -> Option<DVec3> {
        self.positions.iter().find(|(a, _)| a == agent).map(|(_, p)| *p)
    }

    fn target(&self, agent: &AgentId) -> Option<WorkPoint> {
        self.targets
            .iter()
            .find(|(a, _)| a == agent)
            .and_then(|(_, t)| *t)
    }

    /// Whether `column` stands over `agent`'s next work point.
    fn over_work(&self, column: &Column) -> bool {
        self.target(&column.agent)
            .is_some_and(|w| w.centre_m.distance(column.centre_m) < 1e-6)
    }
}

/// A UAV's request for a column, with its right of way.
struct Request {
    priority: i64,
    agent: AgentId,
    centre_m: DVec2,
    top_m: f64,
    at_m: DVec3,
}

/// Gives back the columns left, grants the ones asked for, and says which UAVs must wait
/// before going down (by right of way, so the result is deterministic).
pub fn update(columns: &mut Vec<Column>, sky: &Sky<'_>, now: f64) -> Vec<Gate> {
    let uavs = Uavs::of(sky);
    let mut gates = grow_and_enter(columns, sky, &uavs, now);
    give_back(columns, sky, &uavs, now);
    let requests = requests(columns, sky, &uavs);
    grant(columns, sky, requests, &mut gates);
    gate_climbs_out(columns, sky, &uavs, &mut gates);
    gates
}

/// The corridor a UAV will climb to from where it is: that of its live task's leg.
fn climb_to(fleet: Fleet<'_>, agent: &AgentId) -> Option<f64> {
    fleet.agents.get(agent)?.leg.map(|l| l.altitude_m)
}

/// Marks the columns their UAVs have gone into, and the ones whose UAV has no task, and grows
/// them up to their UAV's next corridor. A UAV climbs out of a column where it worked up to its
/// next corridor, so the column reaches that high while it is inside. The column grows that high
/// only once nobody else is in the air it adds, on the way in, or waiting there: a UAV given its
/// next task at the wall, in a corridor above the one it came down from, would otherwise climb
/// into one cruising over it. Until then it waits inside the column as it is (held by
/// `a_uav_done_low_climbs_to_a_higher_corridor_only_once_nobody_cruises_over_it`); the gates
/// returned hold those UAVs.
fn grow_and_enter(columns: &mut [Column], sky: &Sky<'_>, uavs: &Uavs, now: f64) -> Vec<Gate> {
    let climbs: Vec<Option<f64>> = columns.iter().map(|c| climb_to(sky.fleet, &c.agent)).collect();
    let mut held_low: Vec<Gate> = Vec::new();
    let mut grown: Vec<(Option<f64>, Option<f64>)> = Vec::new();
    for (column, climb) in columns.iter().zip(&climbs) {
        let p = uavs.position(&column.agent);
        let wanted = climb.filter(|climb| {
            *climb > column.top_m && p.is_some_and(|p| column.entered && column.contains(p, LEAVE_MARGIN_M))
        });
        let top = wanted.filter(|top| {
            let higher = Column {
                top_m: *top,
                growing_to_m: None,
                ..column.clone()
            };
            match intruder(sky, &higher, &column.agent) {
                Some(blocker) => {
                    held_low.push(Gate {
                        agent: column.agent.clone(),
                        blocker,
                    });
                    false
                }
                None => true,
            }
        });
        grown.push((top, wanted.filter(|_| top.is_none())));
    }
    for ((column, climb), (top, growing)) in columns.iter_mut().zip(climbs).zip(grown) {
        column.growing_to_m = growing;
        let Some(p) = uavs.position(&column.agent) else {
            continue;
        };
        if p.truncate().distance(column.centre_m) < COLUMN_RADIUS_M && p.z < column.top_m - ENTER_DEPTH_M {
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
    held_low
}

/// Gives back the columns their UAVs have left, and those of UAVs idle for longer than
/// [`IDLE_KEEP_SECS`].
fn give_back(columns: &mut Vec<Column>, sky: &Sky<'_>, uavs: &Uavs, now: f64) {
    columns.retain(|c| {
        let Some(p) = uavs.position(&c.agent) else {
            return true;
        };
        // A lost UAV may be in its column, or have gone down into it since it was last heard
        // (its task taken back or not, it holds where it is once it hears nothing): the column
        // stays until it is heard again (held by `a_lost_uav_keeps_its_column_until_it_is_heard_again`).
        if sky
            .fleet
            .agents
            .get(&c.agent)
            .is_some_and(|a| matches!(a.link, Link::Lost { .. }))
        {
            return true;
        }
        let still_wanted = uavs.over_work(c);
        // A UAV left without work for a while (a pick done and no slot ready for its brick)
        // gives its column up, so that it can be moved aside for one that has work there
        // (held by `a_uav_waiting_low_with_no_slot_for_its_brick_is_moved_out_of_the_column_of_one_with_work`).
        // Between two tasks it keeps it.
        let idle = c.idle_since.is_some_and(|t| now - t > IDLE_KEEP_SECS);
        let inside = c.contains(p, LEAVE_MARGIN_M) && !idle;
        inside || (!c.entered && still_wanted)
    });
}

/// The columns asked for, by right of way: the column over the next work point of each UAV
/// heard within [`REQUEST_M`] of it, and, for a UAV low with work to go to and no column around
/// it (one that waited idle), the column it climbs out through.
fn requests(columns: &[Column], sky: &Sky<'_>, uavs: &Uavs) -> Vec<Request> {
    let agents = sky.fleet.agents;
    let priority = |agent: &AgentId| sky.duties.get(agent).map_or(0, |d| d.priority);
    let mut requests: Vec<Request> = uavs
        .targets
        .iter()
        .filter_map(|(agent, target)| {
            let w = (*target)?;
            let p = uavs.position(agent)?;
            let record = agents.get(agent)?;
            (record.link == Link::Up && p.truncate().distance(w.centre_m) < REQUEST_M).then(|| Request {
                priority: priority(&record.id),
                agent: agent.clone(),
                centre_m: w.centre_m,
                top_m: w.top_m,
                at_m: p,
            })
        })
        .collect();
    for (agent, p) in &uavs.positions {
        let Some(record) = agents.get(agent) else {
            continue;
        };
        let Some(climb) = climb_to(sky.fleet, agent) else {
            continue;
        };
        let covered = columns
            .iter()
            .any(|c| &c.agent == agent && c.contains(*p, LEAVE_MARGIN_M));
        if p.z < CLIMB_OUT_BELOW_M && !covered && record.link == Link::Up {
            requests.push(Request {
                priority: priority(&record.id),
                agent: agent.clone(),
                centre_m: p.truncate(),
                top_m: climb,
                at_m: *p,
            });
        }
    }
    requests.sort_by(|a, b| b.priority.cmp(&a.priority).then(a.agent.cmp(&b.agent)));
    requests
}

/// Grants the requests in turn, each unless another UAV's column stands too near (twice the
/// radius plus the horizontal box), and gates the UAVs near enough to their column to stop:
/// those refused one, and those whose column someone else is in, on the way into, or waits in.
fn grant(columns: &mut Vec<Column>, sky: &Sky<'_>, requests: Vec<Request>, gates: &mut Vec<Gate>) {
    let spacing = 2.0 * COLUMN_RADIUS_M + sky.params.min_horizontal_m;
    for Request {
        agent,
        centre_m: xy,
        top_m: top,
        at_m: p,
        ..
    } in requests
    {
        let own = columns
            .iter()
            .position(|c| c.agent == agent && c.centre_m.distance(xy) < 1e-6);
        let own = match own {
            Some(i) => i,
            None => {
                let taken = columns
                    .iter()
                    .find(|c| c.agent != agent && c.centre_m.distance(xy) < spacing);
                if let Some(c) = taken {
                    if p.truncate().distance(xy) < gate_m(sky.fleet, &agent) {
                        gates.push(Gate {
                            agent,
                            blocker: c.agent.clone(),
                        });
                    }
                    continue;
                }
                columns.push(Column {
                    agent: agent.clone(),
                    centre_m: xy,
                    top_m: top,
                    entered: false,
                    idle_since: None,
                    growing_to_m: None,
                });
                columns.len() - 1
            }
        };
        let column = columns[own].clone();
        if column.entered || p.truncate().distance(xy) >= gate_m(sky.fleet, &agent) {
            continue;
        }
        // Held, but somebody else is in it, or on the way in, or waits there: wait until they
        // are out.
        if let Some(other) = intruder(sky, &column, &agent) {
            gates.push(Gate {
                agent,
                blocker: other,
            });
        }
    }
}

/// A UAV climbing out of a column it was granted low, where it waited idle, is gated until it is
/// out of the low air, not only when the column is granted: a UAV on its way there a moment
/// later (a second after it gave way to the column, say) would meet it coming up (held by
/// `a_uav_climbing_out_low_waits_while_another_is_on_its_way_there_however_slowly`).
fn gate_climbs_out(columns: &[Column], sky: &Sky<'_>, uavs: &Uavs, gates: &mut Vec<Gate>) {
    let climbing: Vec<(AgentId, Column)> = columns
        .iter()
        .filter(|c| {
            !uavs.over_work(c)
                && climb_to(sky.fleet, &c.agent).is_some()
                && uavs.position(&c.agent).is_some_and(|p| p.z < CLIMB_OUT_BELOW_M)
                && !gates.iter().any(|g| g.agent == c.agent)
        })
        .map(|c| (c.agent.clone(), c.clone()))
        .collect();
    for (agent, column) in climbing {
        if let Some(other) = intruder(sky, &column, &agent) {
            gates.push(Gate {
                agent,
                blocker: other,
            });
        }
    }
}

/// How far from its work point a UAV is stopped to wait for the column there: [`GATE_M`], and
/// as far again as it flies while braking from its speed in plan, so that one arriving fast
/// still stops before the column (held by
/// `a_uav_arriving_at_speed_is_stopped_far_enough_out_to_brake_before_a_column_another_holds`).
fn gate_m(fleet: Fleet<'_>, agent: &AgentId) -> f64 {
    let speed = fleet
        .agents
        .get(agent)
        .and_then(|a| a.telemetry.as_ref())
        .map_or(0.0, |t| t.velocity_mps.truncate().length());
    GATE_M + speed * speed / (2.0 * BRAKE_MPS2)
}

/// Another UAV in `column`, on its way in within 2 s, or told to wait there. On its way: at the
/// speed it flies now, and, for one going about its task, at its cruise speed along its leg too
/// (a UAV that has just set off again is still slow). A lost one, anywhere it may be by now.
fn intruder(sky: &Sky<'_>, column: &Column, agent: &AgentId) -> Option<AgentId> {
    let params = sky.params;
    sky.fleet
        .agents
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
            let waits = sky.fleet.waiting_points.get(&a.id).copied();
            let lost = region_if_lost(a, sky.lost_coast_secs);
            ahead
                .chain(cruise.into_iter().flatten())
                .chain(waits)
                .chain(lost.iter().map(|t| t.position_m))
                .any(|q| !column.clear_of(q, params, 0.0))
        })
        .map(|a| a.id.clone())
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
        let Approach {
            in_secs: t,
            horizontal_m: h,
            ..
        } = column()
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
