//! Scripted faults, shared by the kinematic rehearsal and the physical trial: a schedule read
//! from a file (`[[fault]]` tables) or built through the API.

use mason_planner::messages::OperatorCommand;
use mason_planner::mission::AgentId;
use serde::{Deserialize, Serialize};

/// A scripted fault.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fault", rename_all = "kebab-case")]
pub enum Fault {
    /// No message gets through to or from `agent` between the two times.
    CommLoss {
        agent: AgentId,
        from_secs: f64,
        to_secs: f64,
    },
    /// The agent's `nth` pick (1-based) fails to attach.
    AttachFail { agent: AgentId, nth: u32 },
    /// The brick slips during the agent's `nth` place and falls beside the wall, intact.
    PlaceSlip { agent: AgentId, nth: u32 },
    /// The agent crashes at `at_secs` (losing what it carries) and reboots `reboot_secs` later.
    Crash {
        agent: AgentId,
        at_secs: f64,
        reboot_secs: f64,
    },
    /// Two agents report touching each other.
    Collision {
        agent: AgentId,
        other: AgentId,
        at_secs: f64,
    },
    /// The operator at the ground station.
    Operator { at_secs: f64, command: OperatorCommand },
}
