//! Onboard autonomy: one state machine per vehicle. It hears the ground station only through
//! the link, sees the world only through its sensors (GPS fix, the magnet's status, the
//! `Perception` detectors) and acts only through the world's vehicle commands.

mod computer;
#[cfg(test)]
mod harness;
mod link;
pub mod look;
pub mod pd;
pub mod route;
pub mod shared;
pub mod uav;
pub mod ugv;

use mason_planner::layout::Layout;
use mason_planner::messages::{FailReason, ToStation};
use serde::Serialize;

use crate::perception::Perception;
use crate::world::World;

pub use computer::{DOWN, GIVING_WAY, HELD, IDLE, Onboard, TaskInHand};
pub use link::{QUERY_RESEND_SECS, STATUS_REPEATS};
pub use look::{
    FALLEN_DEPTH_TOLERANCE, HEIGHT_SIGMAS, LetGo, at_height, fallen_at, look_at_place, plate_offset,
};
pub use shared::reached;

/// What a vehicle's controller is doing now, for plots and the report: the seed's image errors
/// and the commands its PD laws produced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ControlSample {
    pub e_cx_px: f64,
    pub e_cy_px: f64,
    pub e_yaw_deg: f64,
    pub e_area_px: f64,
    pub cmd_v_mps: [f64; 3],
    pub cmd_yaw_rate_rad_s: f64,
    /// A detection was used this frame.
    pub seen: bool,
}

/// What the behaviours need each step.
#[allow(missing_debug_implementations)]
pub struct Ctx<'a> {
    pub now: f64,
    pub dt: f64,
    pub world: &'a mut World,
    pub perception: &'a mut dyn Perception,
    pub layout: &'a Layout,
    pub out: &'a mut Vec<ToStation>,
}

/// How a stage of a task ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StageResult {
    Running,
    Done,
    Failed(FailReason),
}

/// Faults the trial arms on a vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Armed {
    /// The magnet lets go during the final descent of the next place.
    pub slip_next_place: bool,
}

/// Each vehicle kind's state machine.
#[derive(Debug, Clone)]
pub enum Machine {
    Uav(uav::UavMachine),
    Ugv(ugv::UgvMachine),
}
