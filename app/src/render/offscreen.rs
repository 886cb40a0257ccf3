//! Rendering into a texture and reading it back as RGBA rows: what the camera sensors,
//! screenshots and image tests all call.

use std::collections::HashMap;

use image::RgbaImage;

use super::gpu::{Gpu, RenderError};
use super::scene::{DEPTH_FORMAT, DrawList, SceneRenderer};
use super::view::ViewCamera;

pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// What is behind everything: a pale sky.
pub const SKY: wgpu::Color = wgpu::Color {
    r: 0.62,
    g: 0.72,
    b: 0.82,
    a: 1.0,
};

/// A colour and depth target of one size, with the buffer its pixels are copied into.
struct Target {
    width: u32,
    height: u32,
    colour: wgpu::Texture,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Target {
    fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |format, usage, label| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let colour = texture(
            COLOUR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            "offscreen colour",
        );
        let depth = texture(
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            "offscreen depth",
        );
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen read-back"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            width,
            height,
            colour,
            depth,
            readback,
            padded_row,
        }
    }
}

/// The scene renderer on a headless device, with a target per image size it has drawn.
pub struct Renderer {
    pub gpu: Gpu,
    scene: SceneRenderer,
    targets: HashMap<(u32, u32), Target>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("gpu", &self.gpu.describe())
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// A renderer on the first adapter found; fails with what to install when there is none.
    pub fn headless() -> Result<Renderer, RenderError> {
        let gpu = Gpu::headless()?;
        let scene = SceneRenderer::new(&gpu.device, COLOUR_FORMAT);
        Ok(Renderer {
            gpu,
            scene,
            targets: HashMap::new(),
        })
    }

    /// Draws `list` as `view` sees it and reads the image back, row by row from the top.
    pub fn render(&mut self, list: &DrawList, view: &ViewCamera) -> Result<RgbaImage, RenderError> {
        let (w, h) = (view.width_px(), view.height_px());
        if w == 0 || h == 0 || w > 8192 || h > 8192 {
            return Err(RenderError::Image(format!(
                "image size {w}x{h} is out of range: expected 1 to 8192 pixels each way"
            )));
        }
        let device = &self.gpu.device;
        let target = self
            .targets
            .entry((w, h))
            .or_insert_with(|| Target::new(device, w, h));
        self.scene.prepare(device, &self.gpu.queue, list, view);
        let colour_view = target.colour.create_view(&Default::default());
        let depth_view = target.depth.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen"),
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("offscreen"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &colour_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(SKY),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.scene.draw(&mut pass);
        }
        encoder.copy_texture_to_buffer(
            target.colour.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([encoder.finish()]);
        read_back(&self.gpu, target)
    }
}

fn read_back(gpu: &Gpu, target: &Target) -> Result<RgbaImage, RenderError> {
    let slice = target.readback.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::ReadBack(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::ReadBack(e.to_string()))?
        .map_err(|e| RenderError::ReadBack(e.to_string()))?;
    let mut pixels = Vec::with_capacity((target.width * target.height * 4) as usize);
    {
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::ReadBack(e.to_string()))?;
        for row in data.chunks(target.padded_row as usize) {
            pixels.extend_from_slice(&row[..(target.width * 4) as usize]);
        }
    }
    target.readback.unmap();
    RgbaImage::from_raw(target.width, target.height, pixels)
        .ok_or_else(|| RenderError::ReadBack("read-back size does not match the image".into()))
}
