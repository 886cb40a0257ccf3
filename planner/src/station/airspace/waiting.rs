//! Waiting points: where a UAV told to give way waits. It stops where its braking takes it if
//! that point is clear of every mover's predicted path, of where the others wait, of the rest of
//! their transit legs and of their columns; else at the nearest point that is, and that it can
//! reach without passing through another UAV, meeting a mover on the way, or climbing or sinking
//! into the height a mover nearby flies at.

use glam::{DVec2, DVec3};

use super::super::agent::{Link, Mode};
use super::columns::Column;
use super::fleet::{BRAKE_MPS2, Fleet, horizon_steps};
use crate::mission::{AgentId, SeparationParams};
use crate::separation::Track;

/// What a waiting point keeps beyond the separation box.
pub const ESCAPE_SPARE_M: f64 = 0.5;
/// How fast a UAV is taken to fly to its waiting point, for checking the way there against
/// the movers' predicted paths (slower than it flies: the check errs long).
pub const ESCAPE_SPEED_MPS: f64 = 1.5;
/// A UAV with a brick never moves aside lower than this (the walls and piles stand below it,
/// and the brick hangs under it) ...
pub const ESCAPE_MIN_Z_M: f64 = 3.0;
/// ... nor one without lower than this.
pub const ESCAPE_MIN_Z_EMPTY_M: f64 = 2.4;
/// A UAV climbing with a brick, told to give way, stops no lower than this, so that the brick
/// hanging under it clears the pile it was taken from (a brick 0.2 m high, 0.27 m under the
/// UAV, over bricks whose tops stand 0.2 m up, with 0.3 m to spare).
pub const LADEN_CLIMB_STOP_Z_M: f64 = 1.0;

/// What a waiting point must keep clear of, besides the movers: the other agents and where they
/// wait, the columns held, and the arena and its corridors.
#[derive(Debug, Clone, Copy)]
pub struct Surroundings<'a> {
    pub fleet: Fleet<'a>,
    pub columns: &'a [Column],
    /// The arena's size: waiting points stay a metre inside it.
    pub arena_m: DVec3,
    /// The corridors' heights, at which a UAV may also wait.
    pub corridor_altitudes_m: &'a [f64],
}

/// True when waiting at `p` keeps clear of every mover's predicted path, of where the others
/// wait, of the rest of their transit legs and of their columns (the agent itself aside), with
/// half a metre to spare.
pub fn clear_of(
    around: &Surroundings<'_>,
    p: DVec3,
    movers: &[Track],
    agent: &AgentId,
    params: &SeparationParams,
) -> bool {
    let agents = around.fleet.agents;
    let steps = horizon_steps(params);
    let paths = movers
        .iter()
        .filter(|m| &m.agent != agent)
        .all(|m| (0..=steps).all(|k| apart(m.predict(k as f64 * params.step_secs), p, params)));
    // Nor near where another UAV stopped to give way waits.
    let waiting = agents
        .values()
        .filter(|a| a.is_uav && &a.id != agent && matches!(a.mode, Mode::Yielding { .. }))
        .filter_map(|a| {
            around
                .fleet
                .waiting_points
                .get(&a.id)
                .copied()
                .or(a.telemetry.as_ref().map(|t| t.position_m))
        })
        .all(|q| apart(q, p, params));
    // Nor on the rest of another UAV's transit leg, at its corridor: it will fly there.
    let legs = agents
        .values()
        .filter(|a| a.is_uav && &a.id != agent && a.link == Link::Up)
        .filter_map(|a| Some((a.leg?, a.telemetry.as_ref()?.position_m)))
        .all(|(leg, at)| {
            let (a, b) = (at.truncate(), leg.to_m);
            let ab = b - a;
            let t = ((p.truncate() - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
            apart((a + ab * t).extend(leg.altitude_m), p, params)
        });
    paths
        && waiting
        && legs
        && around
            .columns
            .iter()
            .filter(|c| &c.agent != agent)
            .all(|c| c.clear_of(p, params, ESCAPE_SPARE_M))
}

/// Where a UAV that must give way should wait: where it comes to a stop if that is clear
/// (see [`clear_of`]), else the nearest point that is, stepping sideways at a safe height or a
/// corridor's (in eight directions, up to 10 m) or straight up or down, inside the arena.
/// `None`: no point is clear, and it stops where it is.
pub fn escape(
    around: &Surroundings<'_>,
    track: &Track,
    movers: &[Track],
    params: &SeparationParams,
) -> Option<DVec3> {
    let laden = around
        .fleet
        .agents
        .get(&track.agent)
        .is_some_and(|a| !a.carrying.is_empty());
    let p = stopping_point(track, laden);
    if clear_of(around, p, movers, &track.agent, params) {
        return Some(p);
    }
    let floor = if laden {
        ESCAPE_MIN_Z_M
    } else {
        ESCAPE_MIN_Z_EMPTY_M
    };
    let near_z = movers_heights_near(p, track, movers, params);
    let mut candidates = sideways(p, floor, around.corridor_altitudes_m);
    candidates.extend(up_or_down(p, floor, &near_z, params));
    // The nearest, counting a change of height three times over: other UAVs fly the corridors
    // above and below.
    let cost = |q: &DVec3| q.truncate().distance(p.truncate()) + 3.0 * (q.z - p.z).abs();
    // Cheapest first, so that only the points up to the first clear one are checked.
    candidates.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
    first_reachable(around, track, p, candidates, &near_z, movers, params)
}

/// Where the UAV of `track` comes to a stop from its speed now: the station then knows where it
/// waits. One climbing off a pile with a brick (`laden`) goes on up until the brick is clear of
/// the pile's: held lower, the brick among the pile's drags and tips it (held by
/// `a_uav_climbing_off_a_pile_with_a_brick_waits_only_once_the_brick_is_clear_of_the_pile`).
fn stopping_point(track: &Track, laden: bool) -> DVec3 {
    let v = track.velocity_mps;
    let p = track.position_m + v * (v.length() / (2.0 * BRAKE_MPS2));
    if laden && v.z > 0.0 && p.z < LADEN_CLIMB_STOP_Z_M {
        p.truncate().extend(LADEN_CLIMB_STOP_Z_M)
    } else {
        p
    }
}

/// The points beside `p` a UAV may wait at: at its own height (or up to `floor` first), or at a
/// corridor's at or above `floor`; in eight directions, 1 to 10 m off. Never lower than walls
/// and piles with a brick hanging under it.
fn sideways(p: DVec3, floor: f64, corridor_altitudes_m: &[f64]) -> Vec<DVec3> {
    let mut heights = vec![p.z.max(floor)];
    heights.extend(
        corridor_altitudes_m
            .iter()
            .copied()
            .filter(|z| *z >= floor && (z - p.z).abs() > 0.5),
    );
    let mut candidates = Vec::new();
    for z in heights {
        if (z - p.z).abs() > 1e-6 {
            candidates.push(p.truncate().extend(z));
        }
        for k in 0..8 {
            let dir = DVec2::from_angle(f64::from(k) * std::f64::consts::FRAC_PI_4);
            for d in [1.0, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0] {
                candidates.push((p.truncate() + dir * d).extend(z));
            }
        }
    }
    candidates
}

/// The heights at which the movers other than `track`'s agent fly near `p` in plan (within the
/// box, its spare and half a metre) over the horizon.
fn movers_heights_near(p: DVec3, track: &Track, movers: &[Track], params: &SeparationParams) -> Vec<f64> {
    let steps = horizon_steps(params);
    let reach = params.min_horizontal_m + ESCAPE_SPARE_M + 0.5;
    movers
        .iter()
        .filter(|m| m.agent != track.agent)
        .flat_map(|m| (0..=steps).map(move |k| m.predict(k as f64 * params.step_secs)))
        .filter(|q| q.truncate().distance(p.truncate()) < reach)
        .map(|q| q.z)
        .collect()
}

/// The points straight above or below `p`: never through the height of a mover nearby
/// (`near_z`), nor under `floor`.
fn up_or_down(p: DVec3, floor: f64, near_z: &[f64], params: &SeparationParams) -> Vec<DVec3> {
    let lift = params.min_vertical_m + ESCAPE_SPARE_M;
    let mut candidates = Vec::new();
    if near_z.iter().all(|z| *z < p.z) {
        let top = near_z.iter().copied().fold(p.z, f64::max);
        candidates.push(p.truncate().extend(top.max(p.z) + lift));
        candidates.push(p.truncate().extend(p.z + 1.0));
        candidates.push(p.truncate().extend(p.z + 2.0));
    }
    if near_z.iter().all(|z| *z > p.z) {
        let bottom = near_z.iter().copied().fold(p.z, f64::min);
        let down = bottom - lift;
        if down >= floor {
            candidates.push(p.truncate().extend(down.min(p.z)));
        }
    }
    candidates
}

/// The first of `candidates` (around `p`, where the UAV would stop) inside the arena that is
/// clear ([`clear_of`]) and that the UAV can reach from where it is now (both callers pass its
/// reported position) without passing through another UAV or where one waits (one that waits is
/// no mover, and a waiting point clear at its end can still lie beyond it), without meeting a
/// mover on the way at the same moment ([`meets_on_the_way`]), and without climbing or sinking
/// to within the box of the height a mover nearby flies at (`near_z`), or through it: a UAV
/// below a corridor's traffic stays below it (held by
/// `a_uav_low_under_one_passing_in_a_corridor_is_not_sent_up_into_it_to_give_way`).
fn first_reachable(
    around: &Surroundings<'_>,
    track: &Track,
    p: DVec3,
    candidates: Vec<DVec3>,
    near_z: &[f64],
    movers: &[Track],
    params: &SeparationParams,
) -> Option<DVec3> {
    let arena = around.arena_m;
    let inside = |q: DVec3| {
        q.x > 1.0 && q.y > 1.0 && q.x < arena.x - 1.0 && q.y < arena.y - 1.0 && q.z < arena.z - 1.0
    };
    let from = track.position_m;
    let others: Vec<DVec3> = around
        .fleet
        .agents
        .values()
        .filter(|a| a.is_uav && a.id != track.agent && a.link == Link::Up)
        .filter_map(|a| a.telemetry.as_ref().map(|t| t.position_m))
        .chain(
            around
                .fleet
                .waiting_points
                .iter()
                .filter(|(a, _)| **a != track.agent)
                .map(|(_, p)| *p),
        )
        .collect();
    let through = |q: &DVec3| others.iter().any(|o| passes_through(from, *q, *o, params));
    let movers_near: Vec<Track> = movers
        .iter()
        .filter(|m| m.agent != track.agent)
        .cloned()
        .collect();
    let lift = params.min_vertical_m + ESCAPE_SPARE_M;
    let crosses = |q: &DVec3| {
        let (lo, hi) = if q.z >= p.z {
            (p.z, q.z + lift)
        } else {
            (q.z - lift, p.z)
        };
        (q.z - p.z).abs() > 1e-6 && near_z.iter().any(|z| *z > lo && *z < hi)
    };
    candidates.into_iter().find(|q| {
        inside(*q)
            && !through(q)
            && !crosses(q)
            && !meets_on_the_way(from, *q, &movers_near, params)
            && clear_of(around, *q, movers, &track.agent, params)
    })
}

/// Whether flying straight from `from` to `to` comes into the separation box around `o` nearer
/// than it starts (a UAV already too near may still move away).
fn passes_through(from: DVec3, to: DVec3, o: DVec3, params: &SeparationParams) -> bool {
    let start = from.distance(o);
    let n = (from.distance(to) / 0.25).ceil().max(1.0) as usize;
    (1..=n).any(|k| {
        let s = from.lerp(to, k as f64 / n as f64);
        s.truncate().distance(o.truncate()) < params.min_horizontal_m
            && (s.z - o.z).abs() < params.min_vertical_m
            && s.distance(o) < start - 0.05
    })
}

/// Whether a UAV flying from `from` to `to` at [`ESCAPE_SPEED_MPS`] comes, at some moment of
/// the horizon, inside a mover's box there and then, and nearer it than if it had stayed put: a
/// UAV low under one passing over must not climb into it on its way aside.
fn meets_on_the_way(from: DVec3, to: DVec3, movers: &[Track], params: &SeparationParams) -> bool {
    let steps = horizon_steps(params);
    let d = from.distance(to).max(1e-6);
    (0..=steps).any(|k| {
        let t = k as f64 * params.step_secs;
        let s = from.lerp(to, (t * ESCAPE_SPEED_MPS / d).min(1.0));
        movers.iter().any(|m| {
            let o = m.predict(t);
            o.truncate().distance(s.truncate()) < params.min_horizontal_m
                && (o.z - s.z).abs() < params.min_vertical_m
                && s.distance(o) < from.distance(o) - 0.05
        })
    })
}

/// Whether `q` and `p` are more than the separation box apart, with the waiting point's spare.
fn apart(q: DVec3, p: DVec3, params: &SeparationParams) -> bool {
    q.truncate().distance(p.truncate()) >= params.min_horizontal_m + ESCAPE_SPARE_M
        || (q.z - p.z).abs() >= params.min_vertical_m + ESCAPE_SPARE_M
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_way_to_a_waiting_point_may_not_pass_through_another_uav() {
        let params = SeparationParams::default();
        let from = DVec3::new(10.0, 10.0, 3.0);
        let to = DVec3::new(20.0, 10.0, 3.0);
        // Beside the way, half a metre off it and a little higher: through.
        assert!(passes_through(from, to, DVec3::new(15.0, 10.5, 3.3), &params));
        // A whole box aside in plan, or above it: clear.
        assert!(!passes_through(from, to, DVec3::new(15.0, 14.0, 3.0), &params));
        assert!(!passes_through(from, to, DVec3::new(15.0, 10.0, 6.0), &params));
        // Beyond the waiting point: the way stops short of it.
        assert!(!passes_through(from, to, DVec3::new(24.0, 10.0, 3.0), &params));
        // Climbing through one standing above.
        let up = DVec3::new(10.0, 10.0, 8.0);
        assert!(passes_through(from, up, DVec3::new(10.5, 10.0, 5.5), &params));
        // Already too near one: moving away is allowed, moving past it is not.
        let near = DVec3::new(11.0, 10.0, 3.0);
        assert!(!passes_through(from, DVec3::new(4.0, 10.0, 3.0), near, &params));
        assert!(passes_through(from, DVec3::new(14.0, 10.0, 3.0), near, &params));
    }

    #[test]
    fn the_way_to_a_waiting_point_may_not_climb_into_one_passing_over() {
        let params = SeparationParams::default();
        // Low, with another passing 1 m aside at 3.3 m, east at 3 m/s, over it in a second.
        let low = DVec3::new(10.0, 10.0, 0.5);
        let over = Track {
            agent: AgentId::new("uav1"),
            position_m: DVec3::new(7.0, 11.0, 3.3),
            velocity_mps: DVec3::new(3.0, 0.0, 0.0),
            leg_end_m: None,
            priority: 0,
        };
        let movers = [over];
        // Up to 3 m, 4.5 m aside: under it as it passes.
        assert!(meets_on_the_way(
            low,
            DVec3::new(10.0, 14.5, 3.0),
            &movers,
            &params
        ));
        // Aside at its own height, or after it has gone (far east, behind it): clear.
        assert!(!meets_on_the_way(
            low,
            DVec3::new(10.0, 6.0, 0.5),
            &movers,
            &params
        ));
        assert!(!meets_on_the_way(
            low,
            DVec3::new(4.0, 10.0, 0.5),
            &movers,
            &params
        ));
        // Staying put is never worse than itself.
        assert!(!meets_on_the_way(low, low, &movers, &params));
    }
}
