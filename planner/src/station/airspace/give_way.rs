//! Who gives way to whom, decided afresh every tick. Agents are taken in order of right of way
//! ([`right_of_way`]); one gives way when its path (resumed, if it is stopped) would lose
//! separation with an agent ahead of it in that order that keeps moving, with one at work in one
//! place, one still braking to a stop or where a lost one may be, or would come into another
//! UAV's column. A UAV a column gate holds ([`super::columns::update`]) waits before it. The
//! order is total, so no two agents ever wait for each other; where columns close a circle of
//! waiting UAVs anyway, one of them passes through ([`decide`]).

use super::super::agent::{AgentRecord, Link, Mode};
use super::columns::{Column, Gate};
use super::fleet::{Sky, WORKING_SPEED_MPS, YieldTo, has_task};
use super::flown::{flown_into, flown_way, resume_meets, setting_off};
use super::lost::{lost_regions, stopping_track};
use crate::mission::AgentId;
use crate::separation::{self, Approach, Track};

/// The right of way an agent with a task has over every agent without one.
const PARKED_BELOW: i64 = 1_000_000;
/// A UAV this high or higher is in the air (one lower stands on the ground or a pile).
const AIRBORNE_Z_M: f64 = 0.5;
/// A stopped agent waits for a way clear by this much more than the horizontal box
/// (hysteresis, so that it does not start and stop on the edge of it).
const RESUME_MARGIN_SHARE: f64 = 1.2;

/// An agent's right of way, higher first: any agent with work (`has_task`) over one parked,
/// whatever the parked one carries (a UAV waiting with a brick for its slot to open must not hold
/// up the one laying the brick before it: held by
/// `an_agent_with_work_has_the_right_of_way_over_a_parked_one_whatever_it_carries`); then
/// heavier loads first (`heaviest_kg`, its heaviest brick), then an agent placing.
pub fn right_of_way(has_task: bool, heaviest_kg: f64, placing: bool) -> i64 {
    i64::from(has_task) * PARKED_BELOW + (heaviest_kg * 100.0) as i64 * 4 + 2 * i64::from(placing)
}

/// The agent's track as it would move if it were not stopped: along its leg at cruise speed.
pub fn resumed_track(a: &AgentRecord, priority: i64) -> Track {
    let mut track = super::fleet::track(a, priority);
    if matches!(a.mode, Mode::Yielding { .. })
        && let Some(leg) = a.leg
    {
        let dir = (leg.to_m - track.position_m.truncate()).normalize_or_zero();
        track.velocity_mps = (dir * a.cruise_speed_mps).extend(0.0);
    }
    track
}

/// An agent the rules decide for: its track (resumed), and whether it gives way now.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub track: Track,
    pub yielding: bool,
}

/// A UAV told to give way that has not stopped yet, and the one it gives way to.
#[derive(Debug, Clone)]
pub struct Braking {
    /// From where it is to where it stops.
    pub track: Track,
    pub giving_way_to: AgentId,
}

/// The traffic of one tick, as the rules see it.
#[derive(Debug, Clone)]
pub struct Traffic {
    /// The agents heard, with telemetry and not held, in order of right of way.
    pub candidates: Vec<Candidate>,
    /// Of those, the ones at work in one place (hovering over a brick, placing): an obstacle to
    /// every other, whatever its right of way, so nobody flies into it. Agents stopped because
    /// they give way are not, so the waiting never goes round in a circle; nor are idle ones,
    /// which may wait for work for ever.
    pub working: Vec<Track>,
    /// A UAV told to give way at cruise speed still flies on a few metres while it brakes:
    /// until it has stopped, the way to where it stops is taken for every agent but the one it
    /// gives way to (that one keeps its right of way, or both would stop).
    pub braking: Vec<Braking>,
    /// Where the lost UAVs may be ([`super::lost::lost_regions`]): taken for every agent, for as
    /// long as they are lost (held by
    /// `a_lost_uav_holds_where_it_was_last_heard_and_nobody_flies_into_it`).
    pub lost: Vec<Track>,
    /// The UAVs the columns hold back, and by whom.
    pub gates: Vec<Gate>,
}

impl Traffic {
    /// The traffic as `sky` shows it, with the column `gates` of this tick.
    pub fn of(sky: &Sky<'_>, gates: Vec<Gate>) -> Traffic {
        let agents = sky.fleet.agents;
        let mut candidates: Vec<Candidate> = agents
            .values()
            .filter(|a| a.link == Link::Up && a.telemetry.is_some() && !matches!(a.mode, Mode::Held { .. }))
            .map(|a| Candidate {
                track: resumed_track(a, sky.duties.get(&a.id).map_or(0, |d| d.priority)),
                yielding: matches!(a.mode, Mode::Yielding { .. }),
            })
            .collect();
        candidates.sort_by(|a, b| {
            b.track
                .priority
                .cmp(&a.track.priority)
                .then(a.track.agent.cmp(&b.track.agent))
        });
        let working = candidates
            .iter()
            .filter(|c| !c.yielding && is_working(sky, &c.track))
            .map(|c| c.track.clone())
            .collect();
        let braking = agents
            .values()
            .filter(|a| a.is_uav && a.link == Link::Up)
            .filter_map(|a| {
                let Mode::Yielding { to } = &a.mode else {
                    return None;
                };
                let track = stopping_track(a, 0.0)?;
                (track.velocity_mps.length() >= WORKING_SPEED_MPS).then(|| Braking {
                    track,
                    giving_way_to: to.clone(),
                })
            })
            .collect();
        Traffic {
            candidates,
            working,
            braking,
            lost: lost_regions(sky.fleet, sky.lost_coast_secs),
            gates,
        }
    }

    /// The agents that go on this tick by `decisions`, and wherever a lost UAV may be: what
    /// waiting points keep clear of.
    pub fn movers(&self, decisions: &[Decision]) -> Vec<Track> {
        self.candidates
            .iter()
            .zip(decisions)
            .filter(|(_, d)| d.give_way.is_none())
            .map(|(c, _)| c.track.clone())
            .chain(self.lost.iter().cloned())
            .collect()
    }
}

/// Whether `track`'s agent, not giving way, is at work in one place: slower than
/// [`WORKING_SPEED_MPS`], with a task.
fn is_working(sky: &Sky<'_>, track: &Track) -> bool {
    track.velocity_mps.length() < WORKING_SPEED_MPS && has_task(sky.duties, &track.agent)
}

/// What the rules decide for one agent.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub agent: AgentId,
    /// Whom it gives way to, if anyone.
    pub give_way: Option<YieldTo>,
    /// A column, not a UAV itself, is what stops it.
    pub by_column: bool,
}

/// Who gives way to whom this tick, one decision per candidate in right-of-way order.
///
/// UAVs each stopped by the next one's column, round in a circle, would wait for each other to
/// the end of the trial: the first of the circle by right of way that a column stops passes
/// through it ([`circle_breaks`]; held by
/// `two_uavs_each_on_the_way_to_a_column_past_the_other_s_do_not_wait_for_each_other` and
/// `two_uavs_each_inside_its_column_on_the_way_through_the_other_s_do_not_wait_for_each_other`).
/// Its way still keeps clear of the column's UAV itself, which gives way, and that UAV cannot go
/// down into its column while this one is in it.
pub fn decide(sky: &Sky<'_>, columns: &[Column], traffic: &Traffic) -> Vec<Decision> {
    let first = decide_with(sky, columns, traffic, &[]);
    let passes = circle_breaks(&first, |agent| has_task(sky.duties, agent));
    if passes.is_empty() {
        first
    } else {
        decide_with(sky, columns, traffic, &passes)
    }
}

/// One round of decisions, in which each of `passes` (agent, column's UAV) may pass through
/// that column.
fn decide_with(
    sky: &Sky<'_>,
    columns: &[Column],
    traffic: &Traffic,
    passes: &[(AgentId, AgentId)],
) -> Vec<Decision> {
    let round = Round {
        sky,
        columns,
        traffic,
        passes,
    };
    let mut moving: Vec<&Track> = Vec::new();
    let mut decisions: Vec<Decision> = Vec::new();
    for candidate in &traffic.candidates {
        let decision = round.decide(candidate, &moving);
        if decision.give_way.is_none() {
            moving.push(&candidate.track);
        }
        decisions.push(decision);
    }
    decisions
}

/// One round of decisions: what every rule reads.
struct Round<'a> {
    sky: &'a Sky<'a>,
    columns: &'a [Column],
    traffic: &'a Traffic,
    passes: &'a [(AgentId, AgentId)],
}

impl Round<'_> {
    /// The decision for `candidate`, given the agents ahead of it that go on (`moving`): held by
    /// its column gate; else the first rule that stops it, in turn: another agent's predicted
    /// path, a column in its predicted path, a column in its flown way while it sets off, a
    /// mover's flown way into an idle UAV's box, and its own flown way into another's as it goes
    /// on.
    fn decide(&self, candidate: &Candidate, moving: &[&Track]) -> Decision {
        let track = &candidate.track;
        if let Some(gate) = self.traffic.gates.iter().find(|g| g.agent == track.agent) {
            return Decision {
                agent: track.agent.clone(),
                give_way: Some(self.gated(track, gate)),
                by_column: false,
            };
        }
        let conflict = self.agent_in_the_way(candidate, moving);
        let by_uav = conflict.is_some();
        let conflict = conflict
            .or_else(|| self.column_in_the_way(track))
            .or_else(|| self.column_on_the_way_off(candidate));
        let by_column = !by_uav && conflict.is_some();
        let conflict = conflict
            .or_else(|| self.idle_in_a_flown_way(track, moving))
            .or_else(|| self.flown_way_meets(candidate, moving));
        Decision {
            agent: track.agent.clone(),
            give_way: conflict,
            by_column,
        }
    }

    fn is_uav(&self, agent: &AgentId) -> bool {
        self.sky.fleet.agents.get(agent).is_some_and(|a| a.is_uav)
    }

    /// Whether `me` may pass through column `c` this round.
    fn passes_through(&self, me: &AgentId, c: &Column) -> bool {
        self.passes.iter().any(|(a, o)| a == me && *o == c.agent)
    }

    /// A UAV held by a column gate gives way to the gate's blocker, at once, as far apart as they
    /// are now.
    fn gated(&self, track: &Track, gate: &Gate) -> YieldTo {
        let there = self
            .sky
            .fleet
            .agents
            .get(&gate.blocker)
            .map_or(track.position_m, |b| b.position_m());
        let h = there.truncate().distance(track.position_m.truncate());
        let v = (there.z - track.position_m.z).abs();
        YieldTo::new(
            gate.blocker.clone(),
            Approach {
                in_secs: 0.0,
                horizontal_m: h,
                vertical_m: v,
            },
        )
    }

    /// The first agent whose predicted path the candidate's would come too near: one ahead of
    /// it that goes on (`moving`), one at work in one place (unless the candidate is at work in
    /// one place too), one braking to a stop that it does not give way to, or where a lost UAV
    /// may be. A stopped agent waits for a way clear by [`RESUME_MARGIN_SHARE`] of the box.
    fn agent_in_the_way(&self, candidate: &Candidate, moving: &[&Track]) -> Option<YieldTo> {
        let (track, yielding) = (&candidate.track, candidate.yielding);
        let mut margin = self.sky.params.clone();
        if yielding {
            margin.min_horizontal_m *= RESUME_MARGIN_SHARE;
        }
        let still = !yielding && is_working(self.sky, track);
        let obstacles = self
            .traffic
            .working
            .iter()
            .filter(|_| !still)
            .chain(
                self.traffic
                    .braking
                    .iter()
                    .filter(|b| b.giving_way_to != track.agent)
                    .map(|b| &b.track),
            )
            .chain(&self.traffic.lost)
            .filter(|o| o.agent != track.agent);
        moving.iter().copied().chain(obstacles).find_map(|other| {
            separation::first_conflict(track, other, &margin).map(|a| YieldTo::new(other.agent.clone(), a))
        })
    }

    /// For a UAV, the first other UAV's column (one it may not pass through) its predicted path
    /// comes into. Judged without the hysteresis: a column stands still, so a waiting UAV's way
    /// past it never flickers between clear and not; and with it, two UAVs each waiting beside
    /// the other's column, each just inside the wider margin, would wait for ever.
    fn column_in_the_way(&self, track: &Track) -> Option<YieldTo> {
        if !self.is_uav(&track.agent) {
            return None;
        }
        self.columns
            .iter()
            .filter(|c| c.agent != track.agent && !self.passes_through(&track.agent, c))
            .find_map(|c| c.yield_to(track, self.sky.params))
    }

    /// A UAV setting off, still slow, is judged by the way it will fly too ([`flown_way`]): at
    /// cruise speed it would be in another's column before the next few ticks told it to stop
    /// (held by `a_uav_setting_off_towards_another_s_column_gives_way_before_it_speeds_up`). A
    /// column whose UAV waits for this one does not count, or the two would wait for each other
    /// (each low in its own column, each on its way through the other's).
    fn column_on_the_way_off(&self, candidate: &Candidate) -> Option<YieldTo> {
        let track = &candidate.track;
        let agents = self.sky.fleet.agents;
        let me = agents
            .get(&track.agent)
            .filter(|a| a.is_uav && !candidate.yielding)?;
        self.columns
            .iter()
            .filter(|c| c.agent != track.agent && !self.passes_through(&track.agent, c))
            .filter(|c| {
                agents
                    .get(&c.agent)
                    .is_none_or(|o| !matches!(&o.mode, Mode::Yielding { to } if *to == track.agent))
            })
            .find_map(|c| {
                c.first_conflict_along(|t| flown_way(me, t), self.sky.params)
                    .map(|a| YieldTo::new(c.agent.clone(), a))
            })
    }

    /// A UAV in the air with no task gives way to a mover whose way, flown as it will fly it,
    /// comes into its box ([`flown_into`]): judged by its velocity, one climbing out to its
    /// corridor is seen coming only once it cruises, a second away, too late for the idle one to
    /// find somewhere to go (held by
    /// `a_uav_waiting_in_the_air_with_no_task_gives_way_to_one_climbing_out_before_it_cruises`).
    fn idle_in_a_flown_way(&self, track: &Track, moving: &[&Track]) -> Option<YieldTo> {
        let idle = self.is_uav(&track.agent)
            && !has_task(self.sky.duties, &track.agent)
            && track.position_m.z > AIRBORNE_Z_M;
        idle.then(|| flown_into(self.sky.fleet, track.position_m, self.sky.params, moving))
            .flatten()
    }

    /// A UAV that gives way goes on only once its own way, flown as it will fly it, is clear of
    /// the others' ways flown as they will fly them ([`resume_meets`]): one waiting low climbs
    /// out where it waits, into one that is still climbing out of its column but cruises over a
    /// second later (held by
    /// `a_uav_waiting_low_goes_on_only_once_its_climb_is_clear_of_one_about_to_cruise_over_it`).
    /// So does one in the air setting off on a new leg, still slow ([`setting_off`]): judged by
    /// its velocity, it is seen coming only once it is fast (held by
    /// `a_uav_setting_off_on_a_new_leg_gives_way_before_it_speeds_up_across_a_cruising_one` and
    /// `a_uav_setting_off_gives_way_to_where_a_lost_one_may_be_before_it_speeds_up`).
    fn flown_way_meets(&self, candidate: &Candidate, moving: &[&Track]) -> Option<YieldTo> {
        let agent = &candidate.track.agent;
        let sky = self.sky;
        (self.is_uav(agent) && (candidate.yielding || setting_off(sky.fleet, sky.duties, agent)))
            .then(|| {
                resume_meets(
                    sky.fleet,
                    sky.duties,
                    agent,
                    sky.params,
                    moving,
                    &self.traffic.lost,
                )
            })
            .flatten()
    }
}

/// Of each circle of agents each waiting for the next, the first in `decisions` (their right of
/// way) that a column stops and that has work to go to (`has_work`), and the column's UAV: it
/// may pass through that column. One without work would only stay where it is, in the column,
/// and the circle would never open: it gives way to the column instead, moved aside like any
/// other (held by
/// `a_uav_waiting_low_with_no_slot_for_its_brick_is_moved_out_of_the_column_of_one_with_work`).
fn circle_breaks(decisions: &[Decision], has_work: impl Fn(&AgentId) -> bool) -> Vec<(AgentId, AgentId)> {
    let next = |agent: &AgentId| {
        decisions
            .iter()
            .find(|d| d.agent == *agent)
            .and_then(|d| d.give_way.as_ref().map(|c| (c.to.clone(), d.by_column)))
    };
    let mut breaks: Vec<(AgentId, AgentId)> = Vec::new();
    let mut seen: Vec<AgentId> = Vec::new();
    for Decision { agent: start, .. } in decisions {
        let mut circle = vec![start.clone()];
        let mut at = start.clone();
        while let Some((to, _)) = next(&at) {
            if to == *start {
                break;
            }
            if circle.contains(&to) || circle.len() > decisions.len() {
                circle.clear();
                break;
            }
            circle.push(to.clone());
            at = to;
        }
        let closed = next(&at).is_some_and(|(to, _)| to == *start);
        if !closed || circle.iter().any(|a| seen.contains(a)) {
            continue;
        }
        seen.extend(circle.iter().cloned());
        // The circle's members in right-of-way order are those in `decisions` order.
        if let Some((agent, blocker)) = decisions
            .iter()
            .filter(|d| circle.contains(&d.agent))
            .filter(|d| has_work(&d.agent))
            .find_map(|d| {
                next(&d.agent)
                    .filter(|(_, by_column)| *by_column)
                    .map(|(b, _)| (d.agent.clone(), b))
            })
        {
            breaks.push((agent, blocker));
        }
    }
    breaks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn of_a_circle_of_waiting_uavs_the_first_a_column_stops_with_work_to_go_to_passes_it() {
        let id = |n: u32| AgentId::new(&format!("uav{n}"));
        let decision =
            |agent: AgentId, give_way: Option<(AgentId, f64, f64, f64)>, by_column: bool| Decision {
                agent,
                give_way: give_way.map(|(to, in_secs, horizontal_m, vertical_m)| YieldTo {
                    to,
                    in_secs,
                    horizontal_m,
                    vertical_m,
                }),
                by_column,
            };
        let waits =
            |a: u32, b: u32, by_column: bool| decision(id(a), Some((id(b), 0.0, 0.0, 0.0)), by_column);
        // As in the rehearsal's crash test: uav1 gated from its next column by uav2's (not a
        // column it may pass through), uav2 stopped by uav3's column, uav3 by uav1's. Right of
        // way: uav2, uav1, uav3.
        let circle = [waits(2, 3, true), waits(1, 2, false), waits(3, 1, true)];
        let all = |_: &AgentId| true;
        assert_eq!(circle_breaks(&circle, all), vec![(id(2), id(3))]);
        // ... but uav2 has no task: it would only hover in uav3's column. The next that a
        // column stops and that has work passes instead.
        assert_eq!(circle_breaks(&circle, |a| *a != id(2)), vec![(id(3), id(1))]);
        // No circle: a chain ending at one that goes.
        let chain = [waits(2, 3, true), waits(1, 2, true), decision(id(3), None, false)];
        assert!(circle_breaks(&chain, all).is_empty());
        // A circle only UAVs stop, not columns: nothing to pass.
        let uavs = [waits(1, 2, false), waits(2, 1, false)];
        assert!(circle_breaks(&uavs, all).is_empty());
        // A waiter on a circle, not in it, changes nothing.
        let tail = [waits(3, 1, true), waits(1, 2, true), waits(2, 1, true)];
        assert_eq!(circle_breaks(&tail, all), vec![(id(1), id(2))]);
        // Seed 39: uav2 gated from its pick's column by uav3, which picked a brick with no slot
        // ready and waits in that column without a task. Nobody passes: uav3 gives way to the
        // column, and is moved aside.
        let idle = [waits(2, 3, false), waits(3, 2, true)];
        assert!(circle_breaks(&idle, |a| *a != id(3)).is_empty());
    }
}
