//! Cross-crate and end-to-end tests for Mason live in `tests/tests/`; this crate has no code of
//! its own.
