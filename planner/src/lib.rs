//! Mason's planner: the lowest layer, pure domain logic with no physics, GPU or GUI.
//!
//! It may depend on serde, toml, glam and rand only. Data flows in one direction: a [`Mission`]
//! (TOML on disk) is checked by [`validate`], turned into placement slots and pickup spots by
//! [`layout`], and drives the [`GroundStation`], which takes
//! [`messages`] from the vehicles and the operator and answers with assignments and commands.

pub mod colour;
pub mod corridor;
pub mod dashboard;
pub mod edit;
pub mod explore;
pub mod geometry;
pub mod kinematics;
pub mod layout;
pub mod messages;
pub mod mission;
pub mod pattern;
pub mod reach;
pub mod rng;
pub mod scheduler;
pub mod score;
pub mod separation;
pub mod staging;
pub mod station;
pub mod tasks;
pub mod validate;

pub use colour::{Colour, WallKind};
pub use mission::Mission;
pub use pattern::Pattern;
pub use station::GroundStation;
