//! Mason's top layer as a library: the wgpu renderer and the camera sensors built on it, used
//! by the `mason` command line, the desktop app and the image-regression tests.

pub mod render;
pub mod sensors;
