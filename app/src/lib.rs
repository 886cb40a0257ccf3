//! Mason's top layer as a library: the wgpu renderer and the camera sensors built on it, rerun
//! recordings, and the desktop app (`gui`), used by the `mason` command line and the tests.

pub mod fault_file;
pub mod fuzz;
pub mod gui;
pub mod record;
pub mod render;
pub mod sensors;
pub mod sweep_dir;
