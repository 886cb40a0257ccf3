//! The plain data the separation rules read at one moment: the agents as the station last heard
//! them ([`Fleet`]), what each one's task asks of it ([`Duty`]), and the answer the rules give,
//! whom an agent gives way to ([`YieldTo`]).

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};

use super::super::agent::{AgentRecord, Mode};
use crate::mission::{AgentId, SeparationParams};
use crate::separation::{Approach, Track};

/// How hard a UAV told to stop brakes, for where it will come to rest.
pub const BRAKE_MPS2: f64 = 2.5;
/// Below this speed an agent counts as at work in one place.
pub const WORKING_SPEED_MPS: f64 = 0.3;

/// The agents, and where each UAV that gives way was told to wait.
#[derive(Debug, Clone, Copy)]
pub struct Fleet<'a> {
    pub agents: &'a BTreeMap<AgentId, AgentRecord>,
    pub waiting_points: &'a BTreeMap<AgentId, DVec3>,
}

/// Where a UAV works next ([`super::columns::work_point`]): the column it needs there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkPoint {
    pub centre_m: DVec2,
    pub top_m: f64,
}

/// What an agent's task asks of it, as the separation rules need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Duty {
    /// It has a live task.
    pub has_task: bool,
    /// Its right of way ([`super::give_way::right_of_way`]).
    pub priority: i64,
    /// Where it works next, if its task has a work point.
    pub work_point: Option<WorkPoint>,
}

/// Every agent's [`Duty`], by agent.
pub type Duties = BTreeMap<AgentId, Duty>;

/// Whether `agent` has a live task.
pub fn has_task(duties: &Duties, agent: &AgentId) -> bool {
    duties.get(agent).is_some_and(|d| d.has_task)
}

/// Who an agent must give way to, how soon they would come too near, and how far apart then.
#[derive(Debug, Clone, PartialEq)]
pub struct YieldTo {
    pub to: AgentId,
    pub in_secs: f64,
    pub horizontal_m: f64,
    pub vertical_m: f64,
}

impl YieldTo {
    pub fn new(to: AgentId, approach: Approach) -> YieldTo {
        YieldTo {
            to,
            in_secs: approach.in_secs,
            horizontal_m: approach.horizontal_m,
            vertical_m: approach.vertical_m,
        }
    }
}

/// The agent's track with right of way `priority`: from its last telemetry (home, at rest,
/// without any), moving only while it is active, and stopping at its leg's end.
pub fn track(a: &AgentRecord, priority: i64) -> Track {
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
    Track {
        agent: a.id.clone(),
        position_m,
        velocity_mps,
        leg_end_m: a.leg.map(|l| l.to_m.extend(l.altitude_m)),
        priority,
    }
}

/// What one tick's rules read: the fleet, the duties, how long a lost UAV flies on before it
/// holds (the vehicles' heartbeat time-out), and the separation to keep.
#[derive(Debug, Clone, Copy)]
pub struct Sky<'a> {
    pub fleet: Fleet<'a>,
    pub duties: &'a Duties,
    pub lost_coast_secs: f64,
    pub params: &'a SeparationParams,
}

/// The track of `a` with its right of way from `duties` (0 for an agent not in them).
pub fn track_of(a: &AgentRecord, duties: &Duties) -> Track {
    track(a, duties.get(&a.id).map_or(0, |d| d.priority))
}

/// The number of prediction steps over the horizon.
pub fn horizon_steps(params: &SeparationParams) -> usize {
    (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize
}
