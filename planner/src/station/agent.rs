//! What the station knows of one agent ([`AgentRecord`]): its make-up, its link ([`Link`]), what
//! it is told to do about the others ([`Mode`]), and its last telemetry. Plain data, read by the
//! station and by the separation rules in [`super::airspace`].

use glam::{DVec2, DVec3};

use crate::colour::{Colour, WallKind};
use crate::corridor::Leg;
use crate::layout::PileBrickId;
use crate::messages::{TaskId, Telemetry};
use crate::mission::AgentId;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Link {
    Up,
    /// Silent since then; `took_back` is the task the station took back from it then, whose
    /// cancel went out while the link was down and is sent again when the agent is heard.
    Lost {
        since_secs: f64,
        took_back: Option<TaskId>,
        /// Where it was told to wait, if it was giving way: it may have flown there since.
        waiting_at_m: Option<DVec3>,
        /// The transit leg it was flying, if any: it may have flown on along it since.
        leg: Option<Leg>,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    Active,
    /// Held after a collision, until the time given or, with `None`, until the operator releases.
    Held {
        until_secs: Option<f64>,
    },
    Yielding {
        to: AgentId,
    },
}

/// What the station knows of one agent.
#[derive(Debug, Clone)]
pub struct AgentRecord {
    pub id: AgentId,
    /// The wall its kind builds.
    pub builds: WallKind,
    /// The wall it works on now: the one it builds, or the UGV wall for a UAV helping there
    /// (see `collaboration.rs`).
    pub wall: WallKind,
    pub capacity: usize,
    pub cruise_speed_mps: f64,
    /// Fastest climb and descent, m/s.
    pub vertical_speeds_mps: (f64, f64),
    pub can_carry: Vec<Colour>,
    pub home_m: DVec2,
    pub link: Link,
    pub last_heard_secs: f64,
    pub telemetry: Option<Telemetry>,
    pub carrying: Vec<PileBrickId>,
    pub mode: Mode,
    /// The transit leg of the live task, for corridors and separation.
    pub leg: Option<Leg>,
    pub is_uav: bool,
}

impl AgentRecord {
    pub fn position_m(&self) -> DVec3 {
        self.telemetry
            .as_ref()
            .map_or(self.home_m.extend(0.0), |t| t.position_m)
    }
}
