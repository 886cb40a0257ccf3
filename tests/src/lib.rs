#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Cross-crate and end-to-end tests for Mason live in `tests/tests/`; this crate holds what they
//! share: the image-regression helper and staged scenes.

pub mod snapshot;
pub mod stage;
