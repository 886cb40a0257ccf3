//! The wgpu renderer: a scene of instanced solids drawn by long-lived pipelines (WGSL in
//! `shaders/`, one file per pipeline after `common.wgsl`), rendered offscreen from any pinhole camera and read back
//! as RGBA rows. Onboard cameras, `mason shot` and the image tests all go through
//! [`Renderer::render`].

pub mod capture;
pub mod gpu;
pub mod mesh;
pub mod offscreen;
pub mod scene;
pub mod view;

pub use gpu::{Gpu, RenderError};
pub use offscreen::Renderer;
pub use scene::{DrawList, Overlays, SceneRenderer};
pub use view::ViewCamera;
