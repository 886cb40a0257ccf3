//! Ways as UAVs fly them: up or down to their leg's corridor where they are, then across at
//! cruise speed to the leg's end ([`flown_way`]). A UAV's velocity shows where it goes only once
//! it cruises; judged by the way it will fly, one climbing out or setting off is seen coming
//! before it is fast. These rules say whom a UAV meets along such ways.

use glam::DVec3;

use super::super::agent::{AgentRecord, Link, Mode};
use super::fleet::{Duties, Fleet, YieldTo, has_task, horizon_steps, track_of};
use crate::mission::{AgentId, SeparationParams};
use crate::separation::{Approach, Track};

/// Within this of its leg's end in plan, a UAV works there rather than climbing out to cruise.
const OVER_LEG_END_M: f64 = 1.0;
/// Below this speed across, a UAV with a leg to fly is still setting off along it.
const SETTING_OFF_SPEED_MPS: f64 = 1.0;
/// The shares of its cruise speed at which a UAV going on from a stop is judged to fly its way
/// ([`resume_meets`]): it takes a few seconds to get up to speed, so one that would cross ahead
/// of another only at full speed must not count on it.
const RESUME_SPEED_SHARES: [f64; 2] = [1.0, 0.5];
/// Within this of its leg's corridor in height, a UAV is at that corridor.
const SETTING_OFF_LEVEL_M: f64 = 1.0;

/// Where `a` would be `t` seconds on if it flew its leg from where it is now, as a UAV does: up
/// or down to the leg's corridor where it is, then across at cruise speed to the leg's end. One
/// over its leg's end works there and stays. `None` without a position or a leg.
pub fn flown_way(a: &AgentRecord, t: f64) -> Option<DVec3> {
    flown_way_at(a, t, 1.0)
}

/// [`flown_way`] at `share` of the cruise speed across.
fn flown_way_at(a: &AgentRecord, t: f64, share: f64) -> Option<DVec3> {
    let p = a.telemetry.as_ref()?.position_m;
    let leg = a.leg?;
    let across = leg.to_m - p.truncate();
    if across.length() < OVER_LEG_END_M {
        return Some(p);
    }
    let dz = leg.altitude_m - p.z;
    let (up, down) = a.vertical_speeds_mps;
    let rate = if dz > 0.0 { up } else { down }.max(1e-3);
    let climb_secs = dz.abs() / rate;
    if t <= climb_secs {
        return Some(p + DVec3::Z * dz.signum() * rate * t);
    }
    let run = (share * a.cruise_speed_mps * (t - climb_secs)).min(across.length());
    Some((p.truncate() + across.normalize() * run).extend(leg.altitude_m))
}

/// How far apart `s` (where a UAV will be) and `q` (where another will be) are then, in plan and
/// in height, if `s` is inside the box round `q` and nearer it than `now` (how far apart the two
/// are now).
fn nearing(s: DVec3, q: DVec3, now: f64, params: &SeparationParams) -> Option<(f64, f64)> {
    let h = s.truncate().distance(q.truncate());
    let v = (s.z - q.z).abs();
    (h < params.min_horizontal_m && v < params.min_vertical_m && s.distance(q) < now - 0.05).then_some((h, v))
}

/// The [`YieldTo`] to `to` at `t` seconds, `h` and `v` apart.
fn yield_to(to: &AgentId, t: f64, (h, v): (f64, f64)) -> YieldTo {
    YieldTo::new(
        to.clone(),
        Approach {
            in_secs: t,
            horizontal_m: h,
            vertical_m: v,
        },
    )
}

/// Whether `agent`, resumed now, would fly its leg into another UAV's box within the horizon,
/// with both flown as UAVs fly their legs ([`flown_way`]; the other also on as it moves now),
/// coming nearer than they are: who, when, and how far apart then. The others are those going
/// about their tasks and those in `moving` (resumed this tick, so that two that gave way do not
/// both go on at once, each blind to the other: held by
/// `of_two_uavs_giving_way_only_one_goes_on_when_their_ways_would_meet`); and wherever a lost
/// UAV may be (`lost`, standing points from [`super::lost::lost_region`]).
pub fn resume_meets(
    fleet: Fleet<'_>,
    duties: &Duties,
    agent: &AgentId,
    params: &SeparationParams,
    moving: &[&Track],
    lost: &[Track],
) -> Option<YieldTo> {
    let me = fleet.agents.get(agent)?;
    let steps = horizon_steps(params);
    let start = me.position_m();
    let goes = |o: &AgentRecord| o.mode == Mode::Active || moving.iter().any(|m| m.agent == o.id);
    let uavs = fleet
        .agents
        .values()
        .filter(|o| o.is_uav && o.id != *agent && o.link == Link::Up && goes(o))
        .filter(|o| o.telemetry.is_some())
        .find_map(|o| {
            let now = start.distance(o.position_m());
            let track = track_of(o, duties);
            (0..=steps).find_map(|k| {
                let t = k as f64 * params.step_secs;
                // At cruise speed at once, or slower to get going: one that would cross
                // ahead of the other only at full speed does not count on it.
                RESUME_SPEED_SHARES.iter().find_map(|share| {
                    let s = flown_way_at(me, t, *share)?;
                    [Some(track.predict(t)), flown_way(o, t)]
                        .into_iter()
                        .flatten()
                        .find_map(|q| nearing(s, q, now, params).map(|hv| yield_to(&o.id, t, hv)))
                })
            })
        });
    uavs.or_else(|| {
        lost.iter().filter(|o| o.agent != *agent).find_map(|o| {
            let (q, now) = (o.position_m, start.distance(o.position_m));
            (0..=steps).find_map(|k| {
                let t = k as f64 * params.step_secs;
                RESUME_SPEED_SHARES.iter().find_map(|share| {
                    let s = flown_way_at(me, t, *share)?;
                    nearing(s, q, now, params).map(|hv| yield_to(&o.agent, t, hv))
                })
            })
        })
    })
}

/// Whether `agent` is a UAV going about its task, at its leg's corridor already, that has not
/// yet picked up speed along the leg: neither over the leg's end (at work there) nor flying at
/// more than [`SETTING_OFF_SPEED_MPS`]. (Lower down, over the piles and the wall, the columns and
/// the climbs out of them keep the UAVs apart.)
pub fn setting_off(fleet: Fleet<'_>, duties: &Duties, agent: &AgentId) -> bool {
    let Some(a) = fleet.agents.get(agent) else {
        return false;
    };
    let (Some(t), Some(leg)) = (a.telemetry.as_ref(), a.leg) else {
        return false;
    };
    a.is_uav
        && a.mode == Mode::Active
        && has_task(duties, agent)
        && (t.position_m.z - leg.altitude_m).abs() < SETTING_OFF_LEVEL_M
        && t.velocity_mps.truncate().length() < SETTING_OFF_SPEED_MPS
        && t.position_m.truncate().distance(leg.to_m) >= OVER_LEG_END_M
}

/// The first of `moving` (UAVs with a leg) whose way, flown as it will fly it ([`flown_way`]),
/// comes within the horizon into the box round `p` nearer than it is now: who, when, and how far
/// apart then.
pub fn flown_into(
    fleet: Fleet<'_>,
    p: DVec3,
    params: &SeparationParams,
    moving: &[&Track],
) -> Option<YieldTo> {
    let steps = horizon_steps(params);
    moving
        .iter()
        .filter_map(|m| fleet.agents.get(&m.agent).filter(|o| o.is_uav))
        .find_map(|o| {
            let now = p.distance(o.position_m());
            (0..=steps).find_map(|k| {
                let t = k as f64 * params.step_secs;
                let q = flown_way(o, t)?;
                let h = q.truncate().distance(p.truncate());
                let v = (q.z - p.z).abs();
                (h < params.min_horizontal_m && v < params.min_vertical_m && q.distance(p) < now - 0.05)
                    .then(|| yield_to(&o.id, t, (h, v)))
            })
        })
}
