//! Lost regions: where a UAV the station no longer hears may be by now. Its lost-link failsafe
//! flies on as it was going until its own heartbeat time-out, then holds where it is; so the
//! region covers its way on from its last report, its way to where it was told to wait, and its
//! transit leg as far as it can have flown. Every other UAV keeps clear of the whole region (its
//! way, its waiting point, its column's intruders) for as long as the UAV is lost (held by
//! `a_lost_uav_may_have_flown_on_along_its_leg_and_nobody_flies_where_it_may_be`).

use glam::DVec3;

use super::super::agent::{AgentRecord, Link};
use super::fleet::{BRAKE_MPS2, Fleet};
use crate::corridor::Leg;
use crate::separation::Track;

/// Spacing of the points that stand for where a lost UAV may be ([`lost_region`]).
const LOST_REGION_STEP_M: f64 = 1.0;

/// Where a lost UAV `a` may be now, as standing points a metre apart:
/// - on its stopping track (flying on as it was going for `coast_secs` from its last report,
///   then braking);
/// - on the straight way from its last report to `waiting_at_m`, where it was told to wait;
/// - along `leg`, the transit it was flying, as far as it flies at cruise speed in that time and
///   brakes: to the leg's corridor where it is, then on towards the leg's end, at the corridor's
///   height and at the height it was last heard at (one that set off low flies on below its
///   corridor). Its velocity alone points wrong where the way turns, or where it had only just
///   set off and was heard still.
pub fn lost_region(
    a: &AgentRecord,
    coast_secs: f64,
    waiting_at_m: Option<DVec3>,
    leg: Option<Leg>,
) -> Vec<Track> {
    let Some(track) = stopping_track(a, coast_secs) else {
        return Vec::new();
    };
    let from = track.position_m;
    let mut points = vec![from];
    let segment = |points: &mut Vec<DVec3>, p: DVec3, q: DVec3| {
        let n = (p.distance(q) / LOST_REGION_STEP_M).ceil() as usize;
        points.extend((1..=n).map(|k| p.lerp(q, k as f64 / n as f64)));
    };
    for end in track.leg_end_m.into_iter().chain(waiting_at_m) {
        segment(&mut points, from, end);
    }
    if let Some(leg) = leg {
        let speed = a.cruise_speed_mps;
        let mut left = speed * coast_secs + speed * speed / (2.0 * BRAKE_MPS2);
        let mut at = from;
        for to in [
            from.truncate().extend(leg.altitude_m),
            leg.to_m.extend(leg.altitude_m),
        ] {
            let step = at.distance(to).min(left);
            if step <= 0.0 {
                continue;
            }
            let next = at + (to - at).normalize_or_zero() * step;
            segment(&mut points, at, next);
            if (next.z - at.z).abs() < 1e-9 {
                let level = |q: DVec3| q.truncate().extend(from.z);
                segment(&mut points, level(at), level(next));
            }
            left -= step;
            at = next;
        }
    }
    points
        .into_iter()
        .map(|p| Track {
            agent: a.id.clone(),
            position_m: p,
            velocity_mps: DVec3::ZERO,
            leg_end_m: Some(p),
            priority: 0,
        })
        .collect()
}

/// Where `a` may be if its link is lost ([`lost_region`], coasting for `coast_secs`, the
/// vehicles' heartbeat time-out); nothing while it is heard.
pub fn region_if_lost(a: &AgentRecord, coast_secs: f64) -> Vec<Track> {
    match a.link {
        Link::Lost {
            waiting_at_m, leg, ..
        } => lost_region(a, coast_secs, waiting_at_m, leg),
        Link::Up => Vec::new(),
    }
}

/// Where every lost UAV may be, UAV by UAV in roster order.
pub fn lost_regions(fleet: Fleet<'_>, coast_secs: f64) -> Vec<Track> {
    fleet
        .agents
        .values()
        .filter(|a| a.is_uav)
        .flat_map(|a| region_if_lost(a, coast_secs))
        .collect()
}

/// Where `a` goes from its last report if it flies on as it was going for `coast_secs`, then
/// brakes to a stop: a UAV told to give way (no coasting), or one lost (coasting until its
/// own heartbeat time-out runs out).
pub fn stopping_track(a: &AgentRecord, coast_secs: f64) -> Option<Track> {
    let t = a.telemetry.as_ref()?;
    let v = t.velocity_mps;
    Some(Track {
        agent: a.id.clone(),
        position_m: t.position_m,
        velocity_mps: v,
        leg_end_m: Some(t.position_m + v * (coast_secs + v.length() / (2.0 * BRAKE_MPS2))),
        priority: 0,
    })
}
