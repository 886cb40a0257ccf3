//! What the station watches between decisions: telemetry (reconciled against what it believes
//! each vehicle carries), slots left without bricks, and separation between agents.

use glam::{DVec2, DVec3};

use super::airspace::Column;
use super::{AgentRecord, GroundStation, Link, Mode, YieldTo};

/// Below this speed an agent counts as at work in one place.
pub const WORKING_SPEED_MPS: f64 = 0.3;
/// How hard a UAV told to stop brakes, for where it will come to rest.
pub const BRAKE_MPS2: f64 = 2.5;
/// What a waiting point keeps beyond the separation box.
pub const ESCAPE_SPARE_M: f64 = 0.5;
/// How fast a UAV is taken to fly to its waiting point, for checking the way there against
/// the movers' predicted paths (slower than it flies: the check errs long).
pub const ESCAPE_SPEED_MPS: f64 = 1.5;
/// A vehicle back from a lost link without the brick of the place it was doing, this near the
/// slot in plan, laid it there.
pub const LATE_PLACE_M: f64 = 3.0;
/// The right of way an agent with a task has over every agent without one.
const PARKED_BELOW: i64 = 1_000_000;
/// A UAV with a brick never moves aside lower than this (the walls and piles stand below it,
/// and the brick hangs under it) ...
pub const ESCAPE_MIN_Z_M: f64 = 3.0;
/// ... nor one without lower than this.
pub const ESCAPE_MIN_Z_EMPTY_M: f64 = 2.4;
/// A UAV climbing with a brick, told to give way, stops no lower than this, so that the brick
/// hanging under it clears the pile it was taken from (a brick 0.2 m high, 0.27 m under the
/// UAV, over bricks whose tops stand 0.2 m up, with 0.3 m to spare).
pub const LADEN_CLIMB_STOP_Z_M: f64 = 1.0;
/// A UAV this high or higher is in the air (one lower stands on the ground or a pile).
const AIRBORNE_Z_M: f64 = 0.5;
/// Within this of its leg's end in plan, a UAV works there rather than climbing out to cruise.
const OVER_LEG_END_M: f64 = 1.0;
/// Below this speed across, a UAV with a leg to fly is still setting off along it.
const SETTING_OFF_SPEED_MPS: f64 = 1.0;
/// The shares of its cruise speed at which a UAV going on from a stop is judged to fly its way
/// ([`GroundStation::resume_meets`]): it takes a few seconds to get up to speed. (Seed 8 of the
/// issue's fault schedule: uav3, set off across uav1's way, would have crossed ahead of it at
/// once at cruise speed; still slow, it came within 1.11 m of it.)
const RESUME_SPEED_SHARES: [f64; 2] = [1.0, 0.5];
/// Within this of its leg's corridor in height, a UAV is at that corridor.
const SETTING_OFF_LEVEL_M: f64 = 1.0;
use crate::colour::{Colour, WallKind};
use crate::corridor::Leg;
use crate::dashboard::{BrickState, SlotStatus};
use crate::messages::{Command, Envelope, HoldReason, TaskKind, Telemetry, ToVehicle};
use crate::mission::{AgentId, SeparationParams};
use crate::separation::{self, Track};
use crate::station::EventKind;
use crate::tasks::TaskState;

impl GroundStation {
    pub(super) fn on_telemetry(&mut self, now: f64, agent: &AgentId, telemetry: Telemetry) {
        let Some(record) = self.agents.get_mut(agent) else {
            return;
        };
        // The vehicle knows best what it holds: bricks it no longer has were dropped.
        let believed: Vec<Colour> = record
            .carrying
            .iter()
            .map(|b| self.dashboard.brick(*b).colour)
            .collect();
        let mut lost = Vec::new();
        let mut remaining = telemetry.carrying.clone();
        // A brick being placed may leave the gripper before the place is reported done.
        let mut placing = match self.tasks.live(agent).map(|t| &t.kind) {
            Some(TaskKind::Place { colour, .. }) => Some(*colour),
            _ => None,
        };
        for (brick, colour) in record.carrying.iter().zip(&believed) {
            if let Some(i) = remaining.iter().position(|c| c == colour) {
                remaining.remove(i);
            } else if placing == Some(*colour) {
                placing = None;
            } else {
                lost.push(*brick);
            }
        }
        record.carrying.retain(|b| !lost.contains(b));
        let at = telemetry.position_m;
        record.telemetry = Some(telemetry);
        // A brick the vehicle holds but the station does not know of: a pick that finished
        // while the link was down, after the station had taken the task back.
        for colour in remaining {
            let recent = self
                .tasks
                .all()
                .filter(|t| &t.agent == agent && t.state == TaskState::Cancelled)
                .filter_map(|t| match t.kind {
                    TaskKind::Pick {
                        spot,
                        brick,
                        colour: c,
                        ..
                    } if c == colour => Some((t.id, spot, brick)),
                    _ => None,
                })
                .filter(|(_, _, brick)| {
                    matches!(self.dashboard.brick(*brick).state, BrickState::InPile { .. })
                })
                .last();
            match recent {
                Some((task, spot, brick)) => {
                    self.dashboard.spot_mut(spot).remaining.retain(|b| *b != brick);
                    self.picked(now, agent, task, spot, brick);
                }
                None => self.log(
                    now,
                    Some(agent),
                    EventKind::Rejected {
                        why: format!("reports carrying a {colour} brick the station does not know of"),
                    },
                ),
            }
        }
        for brick in lost {
            // A place that finished while the link was down, after the station had taken the
            // task back: laid, if the vehicle is by the slot and nobody else has it. Its look,
            // if any, was lost with the report.
            let colour = self.dashboard.brick(brick).colour;
            let late = self
                .tasks
                .all()
                .filter(|t| &t.agent == agent && t.state == TaskState::Cancelled)
                .filter_map(|t| match t.kind {
                    TaskKind::Place { slot, colour: c, .. } if c == colour => Some((t.id, slot)),
                    _ => None,
                })
                .last()
                .filter(|(_, slot)| {
                    let s = self.dashboard.slot(*slot);
                    s.status == SlotStatus::Open
                        && s.pose.p_m.truncate().distance(at.truncate()) <= LATE_PLACE_M
                });
            match late {
                Some((task, slot)) => self.laid(now, agent, task, slot, Some(brick), None),
                None => {
                    self.dashboard.set_brick(brick, BrickState::Dropped { at_m: at });
                    self.log(now, Some(agent), EventKind::BrickDropped { brick, at_m: at });
                }
            }
        }
        self.track_separation();
    }

    /// A vehicle that holds still when the station wants it moving, or moves when it should
    /// hold, missed a command on the link: send it again.
    pub(super) fn repeat_lost_command(&self, agent: &AgentId, stopped: bool, out: &mut Vec<Envelope>) {
        let Some(record) = self.agents.get(agent) else {
            return;
        };
        let command = match (&record.mode, stopped) {
            (Mode::Active, true) if !self.paused => Command::Resume,
            (Mode::Active, false) if self.paused => Command::Hold {
                reason: HoldReason::OperatorPause,
            },
            (Mode::Yielding { to }, false) => Command::Yield {
                to: to.clone(),
                hold_at_m: self.escapes.get(agent).copied(),
            },
            // Stopped, but not where it was told to wait: that Yield may have been lost.
            (Mode::Yielding { to }, true)
                if self.escapes.get(agent).is_some_and(|p| {
                    record
                        .telemetry
                        .as_ref()
                        .is_some_and(|t| t.position_m.distance(*p) > 1.0)
                }) =>
            {
                Command::Yield {
                    to: to.clone(),
                    hold_at_m: self.escapes.get(agent).copied(),
                }
            }
            (Mode::Held { .. }, false) => Command::Hold {
                reason: HoldReason::Collision,
            },
            _ => return,
        };
        out.push(Envelope {
            to: agent.clone(),
            message: ToVehicle::Command(command),
        });
    }

    pub(super) fn track_separation(&mut self) {
        let uavs: Vec<DVec3> = self
            .agents
            .values()
            .filter(|a| a.is_uav)
            .filter_map(|a| a.telemetry.as_ref().map(|t| t.position_m))
            .collect();
        for (i, a) in uavs.iter().enumerate() {
            for b in &uavs[i + 1..] {
                self.min_separation_m = self.min_separation_m.min(a.distance(*b));
            }
        }
    }

    pub(super) fn mark_unfillable(&mut self, now: f64) {
        for wall in WallKind::ALL {
            for colour in Colour::ALL {
                let supply = self
                    .dashboard
                    .bricks
                    .iter()
                    .filter(|b| b.colour == colour)
                    .filter(|b| match &b.state {
                        BrickState::InPile { spot } => self.dashboard.spot(*spot).spot.pile == wall,
                        BrickState::Picking { agent, .. } | BrickState::Carried { agent } => {
                            self.agents.get(agent).is_some_and(|a| a.wall == wall)
                        }
                        _ => false,
                    })
                    .count();
                let mut open: Vec<usize> = (0..self.dashboard.slots.len())
                    .filter(|i| {
                        let s = &self.dashboard.slots[*i];
                        s.wall == wall
                            && s.colour == colour
                            && matches!(s.status, SlotStatus::Open | SlotStatus::Reserved { .. })
                    })
                    .collect();
                if open.len() <= supply {
                    continue;
                }
                // The last slots in laying order go without.
                open.sort_by_key(|i| {
                    let s = &self.dashboard.slots[*i];
                    (std::cmp::Reverse(s.layer), std::cmp::Reverse(s.slot.index))
                });
                let short = open.len() - supply;
                let unreserved: Vec<usize> = open
                    .into_iter()
                    .filter(|i| self.dashboard.slots[*i].status == SlotStatus::Open)
                    .take(short)
                    .collect();
                for i in unreserved {
                    self.dashboard.slots[i].status = SlotStatus::Unfillable;
                    let slot = self.dashboard.slots[i].id;
                    self.log(now, None, EventKind::SlotUnfillable { slot });
                }
            }
        }
        // What rests on an unfillable slot, or follows it in its layer, cannot be laid either.
        loop {
            let next = self.dashboard.slots.iter().position(|s| {
                s.status == SlotStatus::Open
                    && s.slot
                        .precedence()
                        .any(|p| self.dashboard.slot(p).status == SlotStatus::Unfillable)
            });
            let Some(i) = next else { break };
            self.dashboard.slots[i].status = SlotStatus::Unfillable;
            let slot = self.dashboard.slots[i].id;
            self.log(now, None, EventKind::SlotUnfillable { slot });
        }
    }

    /// Decides afresh every tick who gives way. First the reserved columns over UAV work points
    /// ([`super::airspace`]): a UAV whose column is not free waits before it. Then agents are
    /// taken in order of right of way, and one yields when its path (resumed, if it is stopped)
    /// would lose separation with an agent ahead of it in that order that keeps moving, or come
    /// into another UAV's column. The order is total, so no two agents ever wait for each other.
    pub(super) fn supervise_separation(&mut self, now: f64, out: &mut Vec<Envelope>) {
        let params = self.mission.planner.separation.clone();
        let gates = self.update_columns(now);
        let mut tracks: Vec<(Track, bool)> = self
            .agents
            .values()
            .filter(|a| a.link == Link::Up && a.telemetry.is_some() && !matches!(a.mode, Mode::Held { .. }))
            .map(|a| (self.resumed_track(a), matches!(a.mode, Mode::Yielding { .. })))
            .collect();
        tracks.sort_by(|(a, _), (b, _)| b.priority.cmp(&a.priority).then(a.agent.cmp(&b.agent)));
        // An agent at work in one place (hovering over a brick, placing) is an obstacle to
        // every other, whatever its right of way: nobody flies into it. Agents stopped because
        // they yield are not, so the waiting never goes round in a circle; nor are idle ones,
        // which may wait for work for ever.
        let busy = |t: &Track| self.tasks.live(&t.agent).is_some();
        let working: Vec<&Track> = tracks
            .iter()
            .filter(|(t, yielding)| !*yielding && t.velocity_mps.length() < WORKING_SPEED_MPS && busy(t))
            .map(|(t, _)| t)
            .collect();
        // A UAV told to give way at cruise speed still flies on a few metres while it brakes:
        // until it has stopped, the way to where it stops is taken for every agent but the one
        // it gives way to (that one keeps its right of way, or both would stop).
        let braking: Vec<(Track, AgentId)> = self
            .agents
            .values()
            .filter(|a| a.is_uav && a.link == Link::Up)
            .filter_map(|a| {
                let Mode::Yielding { to } = &a.mode else {
                    return None;
                };
                let track = stopping_track(a, 0.0)?;
                (track.velocity_mps.length() >= WORKING_SPEED_MPS).then(|| (track, to.clone()))
            })
            .collect();
        // A UAV the station has lost flies on until its own heartbeat time-out, then holds
        // where it is (its lost-link failsafe): it is somewhere on its way from where it was
        // last heard, the way it was going, for that long and its braking distance, or on its
        // way to where it was told to wait, if it was giving way. All of that is taken for
        // every agent, for as long as it is lost: a track from where it was last heard would
        // have it still flying there a minute later. (Its column, if it had one, is kept too:
        // it may have gone down into it.)
        let timeout = self.mission.planner.heartbeat_timeout_secs;
        let lost: Vec<Track> = self
            .agents
            .values()
            .filter(|a| a.is_uav)
            .flat_map(|a| match a.link {
                Link::Lost {
                    waiting_at_m, leg, ..
                } => lost_region(a, timeout, waiting_at_m, leg),
                Link::Up => Vec::new(),
            })
            .collect();
        let is_uav = |agent: &AgentId| self.agents.get(agent).is_some_and(|a| a.is_uav);
        // Who gives way to whom, by right of way; `passes` are (agent, column's UAV) pairs in
        // which the agent may pass through the column. Each answer says whether a column (not
        // the UAV itself) is what stops the agent.
        let decide = |passes: &[(AgentId, AgentId)]| {
            let passes_through =
                |me: &AgentId, c: &Column| passes.iter().any(|(a, o)| a == me && *o == c.agent);
            let mut moving: Vec<&Track> = Vec::new();
            let mut decisions: Vec<(AgentId, Option<YieldTo>, bool)> = Vec::new();
            for (track, yielding) in &tracks {
                if let Some((_, gate)) = gates.iter().find(|(a, _)| *a == track.agent) {
                    let there = self
                        .agents
                        .get(&gate.blocker)
                        .map_or(track.position_m, |b| b.position_m());
                    let h = there.truncate().distance(track.position_m.truncate());
                    let v = (there.z - track.position_m.z).abs();
                    decisions.push((
                        track.agent.clone(),
                        Some((gate.blocker.clone(), 0.0, h, v)),
                        false,
                    ));
                    continue;
                }
                let mut margin = params.clone();
                if *yielding {
                    // Hysteresis: a stopped agent waits for a clearly free way.
                    margin.min_horizontal_m *= 1.2;
                }
                let still = !*yielding && track.velocity_mps.length() < WORKING_SPEED_MPS && busy(track);
                let obstacles = working
                    .iter()
                    .copied()
                    .filter(|_| !still)
                    .chain(
                        braking
                            .iter()
                            .filter(|(_, to)| *to != track.agent)
                            .map(|(b, _)| b),
                    )
                    .chain(&lost)
                    .filter(|o| o.agent != track.agent);
                let conflict = moving.iter().copied().chain(obstacles).find_map(|other| {
                    separation::first_conflict(track, other, &margin)
                        .map(|(t, h, v)| (other.agent.clone(), t, h, v))
                });
                let by_uav = conflict.is_some();
                let conflict = conflict.or_else(|| {
                    if !is_uav(&track.agent) {
                        return None;
                    }
                    // Without the hysteresis: a column stands still, so a waiting UAV's way past it
                    // never flickers between clear and not; and with it, two UAVs each waiting
                    // beside the other's column, each just inside the wider margin, wait for ever.
                    self.columns
                        .iter()
                        .filter(|c| c.agent != track.agent && !passes_through(&track.agent, c))
                        .find_map(|c| {
                            c.first_conflict(track, &params)
                                .map(|(t, h, v)| (c.agent.clone(), t, h, v))
                        })
                });
                // A UAV setting off, still slow, is judged by the way it will fly too: at cruise
                // speed it would be in another's column before the next few ticks told it to stop.
                // A column whose UAV waits for this one does not count, or the two would wait for
                // each other (each low in its own column, each on its way through the other's).
                let conflict = conflict.or_else(|| {
                    let me = self.agents.get(&track.agent).filter(|a| a.is_uav && !*yielding)?;
                    self.columns
                        .iter()
                        .filter(|c| c.agent != track.agent && !passes_through(&track.agent, c))
                        .filter(|c| {
                            self.agents.get(&c.agent).is_none_or(
                                |o| !matches!(&o.mode, Mode::Yielding { to } if *to == track.agent),
                            )
                        })
                        .find_map(|c| {
                            c.first_conflict_along(|t| flown_way(me, t), &params)
                                .map(|(t, h, v)| (c.agent.clone(), t, h, v))
                        })
                });
                let by_column = !by_uav && conflict.is_some();
                // A UAV in the air with no task gives way to a mover whose way, flown as it will
                // fly it, comes into its box: judged by its velocity, one climbing out to its
                // corridor is seen coming only once it cruises, a second away. (Seed 51: uav3,
                // waiting 3 m up beside the UAV pile with a brick and no slot for it, stood on
                // the way uav1 set off along at that height; told to give way 2.7 m from it,
                // it found nowhere to go, and they came within 0.82 m.)
                let conflict = conflict.or_else(|| {
                    let idle = is_uav(&track.agent) && !busy(track) && track.position_m.z > AIRBORNE_Z_M;
                    idle.then(|| self.flown_into(track.position_m, &params, &moving))
                        .flatten()
                });
                // A UAV that gives way goes on only once its own way, flown as it will fly it, is
                // clear of the others' ways flown as they will fly them: one waiting low climbs out
                // where it waits, into one that is still climbing out of its column but cruises over
                // a second later.
                // So does one in the air setting off on a new leg, still slow: judged by its
                // velocity, it is seen coming only once it is fast. (Seed 8 of the fault
                // schedule: uav3, heard again after its lost link, was given its way home across
                // the way uav1 flew past where it had held, and they came within 1.11 m.)
                let conflict = conflict.or_else(|| {
                    (is_uav(&track.agent) && (*yielding || self.setting_off(&track.agent)))
                        .then(|| self.resume_meets(&track.agent, &params, &moving, &lost))
                        .flatten()
                });
                if conflict.is_none() {
                    moving.push(track);
                }
                decisions.push((track.agent.clone(), conflict, by_column));
            }
            decisions
        };
        // UAVs each stopped by the next one's column, round in a circle, would wait for each
        // other to the end of the trial: the first of the circle by right of way that a column
        // stops passes through it. (Seed 47: two on their way to columns granted past the
        // other's. Seed 37: two inside their columns, 18 m apart, each with its next leg through
        // the other's. The rehearsal's crash test: three, one of them gated from its next column
        // by the second's.) Its way still keeps clear of the column's UAV itself, which gives
        // way, and that UAV cannot go down into its column while this one is in it.
        let first = decide(&[]);
        let passes = circle_breaks(&first, |agent| self.tasks.live(agent).is_some());
        let decisions: Vec<(AgentId, Option<YieldTo>)> =
            if passes.is_empty() { first } else { decide(&passes) }
                .into_iter()
                .map(|(agent, conflict, _)| (agent, conflict))
                .collect();
        // Waiting points keep clear of where a lost UAV may be, as of the movers' ways.
        let movers: Vec<Track> = tracks
            .iter()
            .zip(&decisions)
            .filter(|(_, (_, c))| c.is_none())
            .map(|((t, _), _)| t.clone())
            .chain(lost.iter().cloned())
            .collect();
        for ((track, _), (agent, conflict)) in tracks.iter().zip(decisions) {
            let Some(record) = self.agents.get(&agent) else {
                continue;
            };
            let is_uav = record.is_uav;
            match (conflict, record.mode.clone()) {
                (Some((to, in_secs, horizontal_m, vertical_m)), Mode::Active) => {
                    let hold_at_m = is_uav.then(|| self.escape(track, &movers, &params)).flatten();
                    self.set_escape(&agent, hold_at_m);
                    if let Some(record) = self.agents.get_mut(&agent) {
                        record.mode = Mode::Yielding { to: to.clone() };
                    }
                    out.push(Envelope {
                        to: agent.clone(),
                        message: ToVehicle::Command(Command::Yield {
                            to: to.clone(),
                            hold_at_m,
                        }),
                    });
                    let kind = EventKind::Yield {
                        to,
                        in_secs,
                        horizontal_m,
                        vertical_m,
                    };
                    self.log(now, Some(&agent), kind);
                }
                (Some(_), Mode::Yielding { to }) if is_uav => {
                    // Keep the waiting point while it stays out of the way; find another when
                    // the traffic has moved onto it.
                    let held = self.escapes.get(&agent).copied();
                    let at = held.unwrap_or(track.position_m);
                    if !self.clear_of(at, &movers, &agent, &params) {
                        // From where it is and how fast it still moves (the track is the one
                        // it would fly if resumed, at cruise along its leg: toward the traffic).
                        let (position_m, velocity_mps) = record
                            .telemetry
                            .as_ref()
                            .map_or((at, DVec3::ZERO), |t| (t.position_m, t.velocity_mps));
                        let from = Track {
                            position_m,
                            velocity_mps,
                            ..track.clone()
                        };
                        let hold_at_m = self.escape(&from, &movers, &params);
                        if hold_at_m.is_some() && hold_at_m != held {
                            self.set_escape(&agent, hold_at_m);
                            out.push(Envelope {
                                to: agent.clone(),
                                message: ToVehicle::Command(Command::Yield { to, hold_at_m }),
                            });
                        }
                    }
                }
                (None, Mode::Yielding { .. }) => {
                    self.escapes.remove(&agent);
                    if let Some(record) = self.agents.get_mut(&agent) {
                        record.mode = Mode::Active;
                    }
                    out.push(Envelope {
                        to: agent.clone(),
                        message: ToVehicle::Command(Command::Resume),
                    });
                    self.log(now, Some(&agent), EventKind::YieldCleared);
                }
                _ => {}
            }
        }
    }

    /// Whether `agent`, resumed now, would fly its leg into another UAV's box within the
    /// horizon, with both flown as UAVs fly their legs ([`flown_way`]; the other also on as it
    /// moves now), coming nearer than they are: who, when, and how far apart then. The others
    /// are those going about their tasks and those in `moving` (resumed this tick); and
    /// wherever a lost UAV may be (`lost`, standing points from [`lost_region`]).
    fn resume_meets(
        &self,
        agent: &AgentId,
        params: &SeparationParams,
        moving: &[&Track],
        lost: &[Track],
    ) -> Option<YieldTo> {
        let me = self.agents.get(agent)?;
        let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
        let start = me.position_m();
        // Those going about their tasks, and those resumed already this tick (two that gave way
        // would otherwise both go on at once, each blind to the other: seed 62).
        let goes = |o: &AgentRecord| o.mode == Mode::Active || moving.iter().any(|m| m.agent == o.id);
        let near = |s: DVec3, q: DVec3, now: f64| {
            let h = s.truncate().distance(q.truncate());
            let v = (s.z - q.z).abs();
            (h < params.min_horizontal_m && v < params.min_vertical_m && s.distance(q) < now - 0.05)
                .then_some((h, v))
        };
        let uavs = self
            .agents
            .values()
            .filter(|o| o.is_uav && o.id != *agent && o.link == Link::Up && goes(o))
            .filter(|o| o.telemetry.is_some())
            .find_map(|o| {
                let now = start.distance(o.position_m());
                let track = self.track(o);
                (0..=steps).find_map(|k| {
                    let t = k as f64 * params.step_secs;
                    // At cruise speed at once, or slower to get going: one that would cross
                    // ahead of the other only at full speed does not count on it.
                    RESUME_SPEED_SHARES.iter().find_map(|share| {
                        let s = flown_way_at(me, t, *share)?;
                        [Some(track.predict(t)), flown_way(o, t)]
                            .into_iter()
                            .flatten()
                            .find_map(|q| near(s, q, now).map(|(h, v)| (o.id.clone(), t, h, v)))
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
                        near(s, q, now).map(|(h, v)| (o.agent.clone(), t, h, v))
                    })
                })
            })
        })
    }

    /// Whether `agent` is a UAV going about its task, at its leg's corridor already, that has
    /// not yet picked up speed along the leg: neither over the leg's end (at work there) nor
    /// flying at more than [`SETTING_OFF_SPEED_MPS`]. (Lower down, over the piles and the wall,
    /// the columns and the climbs out of them keep the UAVs apart.)
    fn setting_off(&self, agent: &AgentId) -> bool {
        let Some(a) = self.agents.get(agent) else {
            return false;
        };
        let (Some(t), Some(leg)) = (a.telemetry.as_ref(), a.leg) else {
            return false;
        };
        a.is_uav
            && a.mode == Mode::Active
            && self.tasks.live(agent).is_some()
            && (t.position_m.z - leg.altitude_m).abs() < SETTING_OFF_LEVEL_M
            && t.velocity_mps.truncate().length() < SETTING_OFF_SPEED_MPS
            && t.position_m.truncate().distance(leg.to_m) >= OVER_LEG_END_M
    }

    /// The first of `moving` (UAVs with a leg) whose way, flown as it will fly it
    /// ([`flown_way`]), comes within the horizon into the box round `p` nearer than it is now:
    /// who, when, and how far apart then.
    fn flown_into(&self, p: DVec3, params: &SeparationParams, moving: &[&Track]) -> Option<YieldTo> {
        let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
        moving
            .iter()
            .filter_map(|m| self.agents.get(&m.agent).filter(|o| o.is_uav))
            .find_map(|o| {
                let now = p.distance(o.position_m());
                (0..=steps).find_map(|k| {
                    let t = k as f64 * params.step_secs;
                    let q = flown_way(o, t)?;
                    let h = q.truncate().distance(p.truncate());
                    let v = (q.z - p.z).abs();
                    (h < params.min_horizontal_m && v < params.min_vertical_m && q.distance(p) < now - 0.05)
                        .then(|| (o.id.clone(), t, h, v))
                })
            })
    }

    fn set_escape(&mut self, agent: &AgentId, at: Option<DVec3>) {
        match at {
            Some(p) => self.escapes.insert(agent.clone(), p),
            None => self.escapes.remove(agent),
        };
    }

    /// True when waiting at `p` keeps clear of every mover's predicted path, of where the others
    /// wait, of the rest of their transit legs and of their columns (the agent itself aside),
    /// with half a metre to spare.
    fn clear_of(&self, p: DVec3, movers: &[Track], agent: &AgentId, params: &SeparationParams) -> bool {
        let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
        let paths = movers
            .iter()
            .filter(|m| &m.agent != agent)
            .all(|m| (0..=steps).all(|k| apart(m.predict(k as f64 * params.step_secs), p, params)));
        // Nor near where another UAV stopped to give way waits.
        let waiting = self
            .agents
            .values()
            .filter(|a| a.is_uav && &a.id != agent && matches!(a.mode, Mode::Yielding { .. }))
            .filter_map(|a| {
                self.escapes
                    .get(&a.id)
                    .copied()
                    .or(a.telemetry.as_ref().map(|t| t.position_m))
            })
            .all(|q| apart(q, p, params));
        // Nor on the rest of another UAV's transit leg, at its corridor: it will fly there.
        let legs = self
            .agents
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
            && self
                .columns
                .iter()
                .filter(|c| &c.agent != agent)
                .all(|c| c.clear_of(p, params, ESCAPE_SPARE_M))
    }

    /// Where a UAV that must give way should wait: where it comes to a stop if that is clear
    /// (see [`Self::clear_of`]), else the nearest point that is, stepping sideways at a safe
    /// height or a corridor's (in eight directions, up to 10 m) or straight up or down, inside
    /// the arena. `None`: no point is clear, and it stops where it is.
    fn escape(&self, track: &Track, movers: &[Track], params: &SeparationParams) -> Option<DVec3> {
        // Where it comes to a stop from its speed now: the station then knows where it waits.
        let v = track.velocity_mps;
        let p = track.position_m + v * (v.length() / (2.0 * BRAKE_MPS2));
        let laden = self
            .agents
            .get(&track.agent)
            .is_some_and(|a| !a.carrying.is_empty());
        // Climbing off a pile with a brick, it goes on up until the brick is clear of the pile's:
        // held where it stopped, 0.6 m up, the brick among them dragged and tipped the UAV
        // (seed 24, 580 s), and it never rose again.
        let p = if laden && v.z > 0.0 && p.z < LADEN_CLIMB_STOP_Z_M {
            p.truncate().extend(LADEN_CLIMB_STOP_Z_M)
        } else {
            p
        };
        if self.clear_of(p, movers, &track.agent, params) {
            return Some(p);
        }
        let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
        let arena = self.mission.arena.size_m;
        // Sideways at its own height, never over the arena's edge or lower than walls and piles
        // with a brick hanging under it.
        let floor = if laden {
            ESCAPE_MIN_Z_M
        } else {
            ESCAPE_MIN_Z_EMPTY_M
        };
        let inside = |q: DVec3| {
            q.x > 1.0 && q.y > 1.0 && q.x < arena.x - 1.0 && q.y < arena.y - 1.0 && q.z < arena.z - 1.0
        };
        // Sideways at its own height (or up to the floor first), or at a corridor's.
        let mut heights = vec![p.z.max(floor)];
        heights.extend(
            self.mission
                .corridors
                .altitudes_m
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
        // Straight up or down, but never through the height of a mover nearby.
        let reach = params.min_horizontal_m + ESCAPE_SPARE_M + 0.5;
        let near_z: Vec<f64> = movers
            .iter()
            .filter(|m| m.agent != track.agent)
            .flat_map(|m| (0..=steps).map(move |k| m.predict(k as f64 * params.step_secs)))
            .filter(|q| q.truncate().distance(p.truncate()) < reach)
            .map(|q| q.z)
            .collect();
        let lift = params.min_vertical_m + ESCAPE_SPARE_M;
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
        // The nearest, counting a change of height three times over: other UAVs fly the
        // corridors above and below.
        let cost = |q: &DVec3| q.truncate().distance(p.truncate()) + 3.0 * (q.z - p.z).abs();
        // Cheapest first, so that only the points up to the first clear one are checked.
        candidates.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
        // The way there, from where it is now (both callers pass its reported position), must
        // not pass through another UAV or where one waits: one that waits is no mover, and a
        // waiting point clear at its end can still lie beyond it.
        let from = track.position_m;
        let others: Vec<DVec3> = self
            .agents
            .values()
            .filter(|a| a.is_uav && a.id != track.agent && a.link == Link::Up)
            .filter_map(|a| a.telemetry.as_ref().map(|t| t.position_m))
            .chain(
                self.escapes
                    .iter()
                    .filter(|(a, _)| **a != track.agent)
                    .map(|(_, p)| *p),
            )
            .collect();
        let through = |q: &DVec3| others.iter().any(|o| passes_through(from, *q, *o, params));
        // Nor meet a mover on the way, at the same moment (see `meets_on_the_way`).
        let movers_near: Vec<Track> = movers
            .iter()
            .filter(|m| m.agent != track.agent)
            .cloned()
            .collect();
        // Nor climb or sink to within the box of the height a mover nearby flies at, or
        // through it: a UAV below a corridor's traffic stays below it. (Seed 1: a UAV waiting
        // low with a brick, 2.4 m under one setting off in the 3 m corridor, was sent up to 3 m
        // to give way to it, and came within 1.13 m of it.)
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
                && self.clear_of(*q, movers, &track.agent, params)
        })
    }

    /// The agent's track as it would move if it were not stopped: along its leg at cruise speed.
    pub(super) fn resumed_track(&self, a: &AgentRecord) -> Track {
        let mut track = self.track(a);
        if matches!(a.mode, Mode::Yielding { .. })
            && let Some(leg) = a.leg
        {
            let dir = (leg.to_m - track.position_m.truncate()).normalize_or_zero();
            track.velocity_mps = (dir * a.cruise_speed_mps).extend(0.0);
        }
        track
    }

    pub(super) fn track(&self, a: &AgentRecord) -> Track {
        let (position_m, velocity_mps) = a
            .telemetry
            .as_ref()
            .map_or((a.home_m.extend(0.0), DVec3::ZERO), |t| {
                (t.position_m, t.velocity_mps)
            });
        let velocity_mps = if matches!(a.mode, Mode::Active) {
            velocity_mps
        } else {
            DVec3::ZERO
        };
        let heaviest = a
            .carrying
            .iter()
            .map(|b| self.mission.bricks.get(self.dashboard.brick(*b).colour).mass_kg)
            .fold(0.0, f64::max);
        let placing = self
            .tasks
            .live(&a.id)
            .is_some_and(|t| matches!(t.kind, TaskKind::Place { .. }) && t.state == TaskState::Engaged);
        Track {
            agent: a.id.clone(),
            position_m,
            velocity_mps,
            leg_end_m: a.leg.map(|l| l.to_m.extend(l.altitude_m)),
            // Any agent with work over one parked, whatever the parked one carries (a UAV
            // waiting with a brick for its slot to open must not hold up the one laying the
            // brick before it); then heavier loads first, then an agent placing.
            priority: i64::from(self.tasks.live(&a.id).is_some()) * PARKED_BELOW
                + (heaviest * 100.0) as i64 * 4
                + 2 * i64::from(placing),
        }
    }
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
    let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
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

/// Of each circle of agents each waiting for the next, the first in `decisions` (their right of
/// way) that a column stops and that has work to go to (`has_work`), and the column's UAV: it
/// may pass through that column. One without work would only stay where it is, in the column,
/// and the circle would never open: it gives way to the column instead, moved aside like any
/// other. (Seed 39: a UAV that picked a brick with no slot ready for it waited low beside the
/// pile, in the column of the next UAV to pick there, for 1,100 s.)
fn circle_breaks(
    decisions: &[(AgentId, Option<YieldTo>, bool)],
    has_work: impl Fn(&AgentId) -> bool,
) -> Vec<(AgentId, AgentId)> {
    let next = |agent: &AgentId| {
        decisions
            .iter()
            .find(|(a, _, _)| a == agent)
            .and_then(|(_, c, by_column)| c.as_ref().map(|c| (c.0.clone(), *by_column)))
    };
    let mut breaks: Vec<(AgentId, AgentId)> = Vec::new();
    let mut seen: Vec<AgentId> = Vec::new();
    for (start, _, _) in decisions {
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
            .filter(|(a, _, _)| circle.contains(a))
            .filter(|(a, _, _)| has_work(a))
            .find_map(|(a, _, _)| {
                next(a)
                    .filter(|(_, by_column)| *by_column)
                    .map(|(b, _)| (a.clone(), b))
            })
        {
            breaks.push((agent, blocker));
        }
    }
    breaks
}

/// Where `a` would be `t` seconds on if it flew its leg from where it is now, as a UAV does: up
/// or down to the leg's corridor where it is, then across at cruise speed to the leg's end. One
/// over its leg's end works there and stays. `None` without a position or a leg.
fn flown_way(a: &AgentRecord, t: f64) -> Option<DVec3> {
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

/// Whether `q` and `p` are more than the separation box apart, with the waiting point's spare.
fn apart(q: DVec3, p: DVec3, params: &SeparationParams) -> bool {
    q.truncate().distance(p.truncate()) >= params.min_horizontal_m + ESCAPE_SPARE_M
        || (q.z - p.z).abs() >= params.min_vertical_m + ESCAPE_SPARE_M
}

/// Spacing of the points that stand for where a lost UAV may be ([`lost_region`]).
const LOST_REGION_STEP_M: f64 = 1.0;

/// Where a lost UAV `a` may be now, as standing points a metre apart:
/// - on its stopping track (flying on as it was going for `coast_secs` from its last report,
///   then braking);
/// - on the straight way from its last report to `waiting_at_m`, where it was told to wait;
/// - along `leg`, the transit it was flying, as far as it flies at cruise speed in that time and
///   brakes: to the leg's corridor where it is, then on towards the leg's end, at the corridor's
///   height and at the height it was last heard at (one that set off low flies on below its
///   corridor). Its velocity alone points wrong where the way turns (seed 27: 2.8 m off after
///   3 s), or where it had only just set off (seed 5: heard still, then 7 m on).
pub(super) fn lost_region(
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

/// Where `a` goes from its last report if it flies on as it was going for `coast_secs`, then
/// brakes to a stop: a UAV told to give way (no coasting), or one lost (coasting until its
/// own heartbeat time-out runs out).
fn stopping_track(a: &AgentRecord, coast_secs: f64) -> Option<Track> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn of_a_circle_of_waiting_uavs_the_first_a_column_stops_with_work_to_go_to_passes_it() {
        let id = |n: u32| AgentId::new(&format!("uav{n}"));
        let waits = |a: u32, b: u32, by_column: bool| (id(a), Some((id(b), 0.0, 0.0, 0.0)), by_column);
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
        let chain = [waits(2, 3, true), waits(1, 2, true), (id(3), None, false)];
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

    #[test]
    fn a_uav_climbing_off_a_pile_with_a_brick_waits_only_once_the_brick_is_clear_of_the_pile() {
        let mut mission = crate::mission::Mission::default();
        mission.planner.exploration.layout_known = true;
        let mut s = GroundStation::new(&mission).unwrap();
        let params = s.mission.planner.separation.clone();
        let uav = AgentId::new("uav2");
        // Just lifted off the UAV pile, climbing at 0.4 m/s: it would stop 0.53 m up, its brick
        // among the pile's.
        let track = Track {
            agent: uav.clone(),
            position_m: DVec3::new(7.0, 29.7, 0.5),
            velocity_mps: DVec3::new(0.0, 0.0, 0.4),
            leg_end_m: None,
            priority: 0,
        };
        s.agents
            .get_mut(&uav)
            .unwrap()
            .carrying
            .push(crate::layout::PileBrickId(0));
        let at = s.escape(&track, &[], &params).unwrap();
        assert!(at.z >= LADEN_CLIMB_STOP_Z_M, "{at}");
        assert!(
            at.truncate().distance(track.position_m.truncate()) < 1e-9,
            "straight up: {at}"
        );
        // Empty-handed it stops where it would.
        s.agents.get_mut(&uav).unwrap().carrying.clear();
        let at = s.escape(&track, &[], &params).unwrap();
        assert!(at.z < 0.6, "{at}");
    }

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
