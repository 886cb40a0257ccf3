//! Mason's simulated world: the layer between the planner and the app. It may depend on
//! `mason-planner` (and, later, rapier3d and image processing), never on windows, GPUs or
//! rerun. Data flows in through the planner's messages and out as telemetry and reports.
//!
//! For now it holds the kinematic [`rehearsal`]: stand-in vehicles that exercise the ground
//! station end to end without physics.

pub mod rehearsal;

pub use rehearsal::{Fault, Rehearsal, RehearsalParams, RehearsalReport};
