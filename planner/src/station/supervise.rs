//! Separation supervision: every tick the station gathers what the separation rules read (the
//! fleet, each agent's duty, the columns), runs them ([`super::airspace`]), and acts on their
//! answers: it tells the agents to give way, where to wait, and when to go on.

use glam::DVec3;

use super::GroundStation;
use super::agent::{AgentRecord, Mode};
use super::airspace::columns::{self, Column, Gate};
use super::airspace::fleet::{Duties, Duty, Fleet, Sky, YieldTo};
use super::airspace::give_way::{self, Decision, Traffic};
use super::airspace::waiting::{self, Surroundings};
use super::events::EventKind;
use crate::messages::{Command, Envelope, TaskKind, ToVehicle};
use crate::mission::{AgentId, SeparationParams};
use crate::separation::Track;
use crate::tasks::TaskState;

/// What acting on one tick's decisions needs besides the station: the time, the agents that go on
/// (and where lost ones may be), which waiting points keep clear of, and the separation to keep.
struct Acting<'a> {
    now: f64,
    movers: &'a [Track],
    params: &'a SeparationParams,
}

impl GroundStation {
    /// Where a UAV that gives way was told to wait.
    pub fn waiting_point(&self, agent: &AgentId) -> Option<DVec3> {
        self.escapes.get(agent).copied()
    }

    /// The columns held now.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Decides afresh every tick who gives way ([`give_way::decide`]), after the reserved columns
    /// over UAV work points have been updated ([`columns::update`]), and tells the agents.
    pub(super) fn supervise_separation(&mut self, now: f64, out: &mut Vec<Envelope>) {
        let params = self.mission.planner.separation.clone();
        let gates = self.update_columns(now);
        let duties = self.duties();
        let sky = Sky {
            fleet: self.fleet(),
            duties: &duties,
            lost_coast_secs: self.mission.planner.heartbeat_timeout_secs,
            params: &params,
        };
        let traffic = Traffic::of(&sky, gates);
        let decisions = give_way::decide(&sky, &self.columns, &traffic);
        let movers = traffic.movers(&decisions);
        let acting = Acting {
            now,
            movers: &movers,
            params: &params,
        };
        for (candidate, decision) in traffic.candidates.iter().zip(decisions) {
            self.act_on(&acting, &candidate.track, decision, out);
        }
    }

    /// Gives back the columns left, grants the ones asked for, and says which UAVs must wait
    /// before going down ([`columns::update`]).
    pub(super) fn update_columns(&mut self, now: f64) -> Vec<Gate> {
        let duties = self.duties();
        let sky = Sky {
            fleet: Fleet {
                agents: &self.agents,
                waiting_points: &self.escapes,
            },
            duties: &duties,
            lost_coast_secs: self.mission.planner.heartbeat_timeout_secs,
            params: &self.mission.planner.separation,
        };
        columns::update(&mut self.columns, &sky, now)
    }

    /// One agent's decision, acted on: an active agent told to give way starts to, with a
    /// waiting point if it is a UAV; a UAV giving way keeps its waiting point while that stays
    /// out of the way; one no longer stopped goes on.
    fn act_on(&mut self, acting: &Acting<'_>, track: &Track, decision: Decision, out: &mut Vec<Envelope>) {
        let agent = decision.agent;
        let Some(record) = self.agents.get(&agent) else {
            return;
        };
        let is_uav = record.is_uav;
        match (decision.give_way, record.mode.clone()) {
            (Some(give_way), Mode::Active) => self.start_giving_way(acting, track, &agent, give_way, out),
            (Some(_), Mode::Yielding { to }) if is_uav => {
                self.keep_waiting_clear(acting, track, &agent, to, out)
            }
            (None, Mode::Yielding { .. }) => self.go_on(acting.now, &agent, out),
            _ => {}
        }
    }

    /// `agent` gives way as `give_way` says: told where to wait (a UAV, if anywhere is clear),
    /// and the event logged.
    fn start_giving_way(
        &mut self,
        acting: &Acting<'_>,
        track: &Track,
        agent: &AgentId,
        give_way: YieldTo,
        out: &mut Vec<Envelope>,
    ) {
        let is_uav = self.agents.get(agent).is_some_and(|a| a.is_uav);
        let YieldTo {
            to,
            in_secs,
            horizontal_m,
            vertical_m,
        } = give_way;
        let hold_at_m = is_uav
            .then(|| self.escape(track, acting.movers, acting.params))
            .flatten();
        self.set_escape(agent, hold_at_m);
        if let Some(record) = self.agents.get_mut(agent) {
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
        self.log(acting.now, Some(agent), kind);
    }

    /// A UAV still giving way (to `to`) keeps its waiting point while it stays out of the way,
    /// and is sent to another when the traffic has moved onto it.
    fn keep_waiting_clear(
        &mut self,
        acting: &Acting<'_>,
        track: &Track,
        agent: &AgentId,
        to: AgentId,
        out: &mut Vec<Envelope>,
    ) {
        let held = self.escapes.get(agent).copied();
        let at = held.unwrap_or(track.position_m);
        if self.clear_of(at, acting.movers, agent, acting.params) {
            return;
        }
        // From where it is and how fast it still moves (the track is the one it would fly if
        // resumed, at cruise along its leg: toward the traffic).
        let (position_m, velocity_mps) = self
            .agents
            .get(agent)
            .and_then(|r| r.telemetry.as_ref())
            .map_or((at, DVec3::ZERO), |t| (t.position_m, t.velocity_mps));
        let from = Track {
            position_m,
            velocity_mps,
            ..track.clone()
        };
        let hold_at_m = self.escape(&from, acting.movers, acting.params);
        if hold_at_m.is_some() && hold_at_m != held {
            self.set_escape(agent, hold_at_m);
            out.push(Envelope {
                to: agent.clone(),
                message: ToVehicle::Command(Command::Yield { to, hold_at_m }),
            });
        }
    }

    /// `agent` no longer gives way: it forgets its waiting point and goes on.
    fn go_on(&mut self, now: f64, agent: &AgentId, out: &mut Vec<Envelope>) {
        self.escapes.remove(agent);
        if let Some(record) = self.agents.get_mut(agent) {
            record.mode = Mode::Active;
        }
        out.push(Envelope {
            to: agent.clone(),
            message: ToVehicle::Command(Command::Resume),
        });
        self.log(now, Some(agent), EventKind::YieldCleared);
    }

    /// The agents, and where the UAVs that give way wait.
    fn fleet(&self) -> Fleet<'_> {
        Fleet {
            agents: &self.agents,
            waiting_points: &self.escapes,
        }
    }

    /// What a waiting point keeps clear of, besides the movers.
    fn surroundings(&self) -> Surroundings<'_> {
        Surroundings {
            fleet: self.fleet(),
            columns: &self.columns,
            arena_m: self.mission.arena.size_m,
            corridor_altitudes_m: &self.mission.corridors.altitudes_m,
        }
    }

    /// What each agent's task asks of it, for the separation rules.
    fn duties(&self) -> Duties {
        self.agents
            .values()
            .map(|a| {
                let task = self.tasks.live(&a.id);
                let duty = Duty {
                    has_task: task.is_some(),
                    priority: self.right_of_way(a),
                    work_point: task.and_then(|t| columns::work_point(&t.kind)),
                };
                (a.id.clone(), duty)
            })
            .collect()
    }

    /// `a`'s right of way ([`give_way::right_of_way`]), from its task and its heaviest brick.
    fn right_of_way(&self, a: &AgentRecord) -> i64 {
        let heaviest = a
            .carrying
            .iter()
            .map(|b| self.mission.bricks.get(self.dashboard.brick(*b).colour).mass_kg)
            .fold(0.0, f64::max);
        let placing = self.tasks.live(&a.id).is_some_and(|t| {
            matches!(t.kind, TaskKind::Place { .. } | TaskKind::Stage { .. }) && t.state == TaskState::Engaged
        });
        give_way::right_of_way(self.tasks.live(&a.id).is_some(), heaviest, placing)
    }

    /// `a`'s track as the separation rules see it, with its right of way.
    #[cfg(test)]
    pub(super) fn track(&self, a: &AgentRecord) -> Track {
        super::airspace::fleet::track(a, self.right_of_way(a))
    }

    fn set_escape(&mut self, agent: &AgentId, at: Option<DVec3>) {
        match at {
            Some(p) => self.escapes.insert(agent.clone(), p),
            None => self.escapes.remove(agent),
        };
    }

    /// Whether waiting at `p` keeps `agent` clear of the others ([`waiting::clear_of`]).
    fn clear_of(&self, p: DVec3, movers: &[Track], agent: &AgentId, params: &SeparationParams) -> bool {
        waiting::clear_of(&self.surroundings(), p, movers, agent, params)
    }

    /// Where the UAV of `track` should wait ([`waiting::escape`]).
    fn escape(&self, track: &Track, movers: &[Track], params: &SeparationParams) -> Option<DVec3> {
        waiting::escape(&self.surroundings(), track, movers, params)
    }
}

#[cfg(test)]
mod tests {
    use super::super::airspace::waiting::LADEN_CLIMB_STOP_Z_M;
    use super::*;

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
}
