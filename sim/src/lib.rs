//! Mason's simulated world: the layer between the planner and the app. It depends on
//! `mason-planner` and rapier3d, never on windows, GPUs or rerun.
//!
//! - [`world`]: the site, bricks and vehicles on rapier3d, stepped at a fixed rate, with the
//!   brick ledger checked every step.
//! - [`uav`], [`ugv`], [`magnet`]: vehicle dynamics and low-level control, the gripper.
//! - [`camera`], [`perception`]: pinhole cameras and the oracle behind the `Perception` trait.
//! - [`onboard`]: each vehicle's onboard computer: the link to the station and the task's stages.
//! - [`vision`]: the seed's detectors on RGBA buffers.
//! - [`trial`]: the world, the ground station, the onboard computers, the link and the faults
//!   stepped together, and the report; [`scoring`] judges the walls as built.
//! - [`probe`]: read-only observers of a running trial that print what happens.
//! - [`rehearsal`]: kinematic stand-in vehicles that exercise the ground station without physics.

pub mod bricks;
pub mod camera;
pub mod convert;
pub mod faults;
pub mod link;
pub mod magnet;
pub mod noise;
pub mod onboard;
pub mod palette;
pub mod perception;
pub mod probe;
pub mod rehearsal;
pub mod scene;
pub mod scoring;
pub mod site;
pub mod sweep;
pub mod trial;
pub mod uav;
pub mod ugv;
pub mod vision;
pub mod world;

pub use bricks::{Balance, BrickId, BrickState};
pub use convert::Frame;
pub use perception::{BlobDetection, CameraId, EdgeDetection, Oracle, Perception, PlaceTarget};
pub use rehearsal::{Fault, Rehearsal, RehearsalParams, RehearsalReport};
pub use trial::{Trial, TrialError, TrialReport};
pub use world::{SimError, Vehicle, World, WorldEvent, WorldEventKind};

/// Standard gravity, as the mission states it.
pub const GRAVITY: f64 = mason_planner::mission::GRAVITY_MPS2;
