//! The GPU: a wgpu device found without a window (a real adapter, or Mesa's software Vulkan,
//! lavapipe, in CI). With no adapter it fails with what to install; it never draws blank.

use std::fmt;

/// A device and its queue, and what the adapter is.
#[derive(Debug)]
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: wgpu::AdapterInfo,
}

#[derive(Debug)]
pub enum RenderError {
    NoAdapter(String),
    NoDevice(String),
    ReadBack(String),
    Image(String),
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::NoAdapter(why) => write!(
                f,
                "no GPU adapter for offscreen rendering ({why}). Mason renders with wgpu on a GPU \
                 or on Mesa's software Vulkan: on Debian or Ubuntu install it with \
                 `apt-get install mesa-vulkan-drivers libvulkan1` (and libegl1 libegl-mesa0 for \
                 GL); WGPU_BACKEND=vulkan or gl picks a backend"
            ),
            RenderError::NoDevice(why) => write!(f, "the GPU adapter refused a device: {why}"),
            RenderError::ReadBack(why) => write!(f, "reading the rendered image back failed: {why}"),
            RenderError::Image(why) => write!(f, "{why}"),
        }
    }
}

impl std::error::Error for RenderError {}

impl Gpu {
    /// The first adapter wgpu finds without a window (backends from `WGPU_BACKEND`, if set).
    pub fn headless() -> Result<Gpu, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("mason offscreen"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoDevice(e.to_string()))?;
        Ok(Gpu {
            device,
            queue,
            adapter: adapter.get_info(),
        })
    }

    /// "llvmpipe (Vulkan)" and the like.
    pub fn describe(&self) -> String {
        format!("{} ({:?})", self.adapter.name, self.adapter.backend)
    }
}
