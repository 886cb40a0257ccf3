//! Pictures of a world: from an onboard camera (`uav1/down`) or from the operator's overview,
//! at the camera's own size or another, as PNG bytes.

use glam::DVec3;
use image::RgbaImage;
use mason_planner::mission::AgentId;
use mason_planner::station::GroundStation;
use mason_sim::{CameraId, World};

use super::gpu::RenderError;
use super::offscreen::Renderer;
use super::scene::{DrawList, Overlays};
use super::view::ViewCamera;

/// Where a picture is taken from.
#[derive(Debug, Clone, PartialEq)]
pub enum Viewpoint {
    /// The whole arena from above its southern edge, with the operator's overlays.
    Overview,
    Camera(CameraId),
}

impl Viewpoint {
    /// `AGENT/CAMERA`, as `uav1/down`.
    pub fn camera(spec: &str) -> Result<Viewpoint, String> {
        match spec.split_once('/') {
            Some((agent, camera)) if !agent.is_empty() && !camera.is_empty() && !camera.contains('/') => {
                Ok(Viewpoint::Camera(CameraId::new(&AgentId::new(agent), camera)))
            }
            _ => Err(format!(
                "camera {spec:?}: expected AGENT/CAMERA, as uav1/down or ugv1/front"
            )),
        }
    }
}

/// The overview of a world's arena at `width` x `height` pixels.
pub fn overview(world: &World, width_px: u32, height_px: u32) -> ViewCamera {
    let a = world.mission().arena.size_m;
    let centre = DVec3::new(a.x / 2.0, a.y / 2.0, 0.0);
    let span = a.x.max(a.y);
    let eye = centre + DVec3::new(0.0, -0.75 * a.y - 0.25 * span, 0.55 * span);
    ViewCamera::look_at(
        eye,
        centre + DVec3::new(0.0, 0.05 * a.y, 0.0),
        60.0,
        width_px,
        height_px,
    )
}

/// The view and draw list of a viewpoint in the world now; `size` overrides the camera's own.
pub fn frame(
    world: &World,
    station: Option<&GroundStation>,
    viewpoint: &Viewpoint,
    size: Option<(u32, u32)>,
) -> Result<(ViewCamera, DrawList), mason_sim::SimError> {
    Ok(match viewpoint {
        Viewpoint::Overview => {
            let (w, h) = size.unwrap_or((1280, 720));
            (
                overview(world, w, h),
                DrawList::world(world, None).with_overlays(world, station, Overlays::ALL),
            )
        }
        Viewpoint::Camera(id) => {
            let (camera, optical) = world.camera(id)?;
            let mut view = ViewCamera::pinhole(&camera, optical);
            if let Some((w, h)) = size {
                view = view.resized(w, h);
            }
            (view, DrawList::world(world, Some(&id.agent)))
        }
    })
}

/// The picture a viewpoint takes of the world now (with the station's planned legs, if given).
pub fn capture(
    renderer: &mut Renderer,
    world: &World,
    station: Option<&GroundStation>,
    viewpoint: &Viewpoint,
    size: Option<(u32, u32)>,
) -> Result<RgbaImage, CaptureError> {
    let (view, list) = frame(world, station, viewpoint, size)?;
    Ok(renderer.render(&list, &view)?)
}

#[derive(Debug)]
pub enum CaptureError {
    Sim(mason_sim::SimError),
    Render(RenderError),
}

impl std::fmt::Display for CaptureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaptureError::Sim(e) => write!(f, "{e}"),
            CaptureError::Render(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for CaptureError {}

impl From<mason_sim::SimError> for CaptureError {
    fn from(e: mason_sim::SimError) -> Self {
        CaptureError::Sim(e)
    }
}

impl From<RenderError> for CaptureError {
    fn from(e: RenderError) -> Self {
        CaptureError::Render(e)
    }
}

/// PNG bytes of an image.
pub fn encode_png(img: &RgbaImage) -> Result<Vec<u8>, RenderError> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| RenderError::Image(format!("cannot encode PNG: {e}")))?;
    Ok(out.into_inner())
}

/// `WxH`, as `640x480`.
pub fn parse_size(spec: &str) -> Result<(u32, u32), String> {
    let bad = || format!("size {spec:?}: expected WIDTHxHEIGHT in pixels, as 640x480");
    let (w, h) = spec.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!("size {spec:?}: each side must be 1 to 8192 pixels"));
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewpoints_and_sizes_parse_or_say_what_was_expected() {
        assert_eq!(
            Viewpoint::camera("uav1/down").unwrap(),
            Viewpoint::Camera(CameraId::new(&AgentId::new("uav1"), "down"))
        );
        for bad in ["uav1", "/down", "uav1/", "a/b/c"] {
            assert!(
                Viewpoint::camera(bad).unwrap_err().contains("AGENT/CAMERA"),
                "{bad}"
            );
        }
        assert_eq!(parse_size("640x480").unwrap(), (640, 480));
        assert!(parse_size("640").unwrap_err().contains("WIDTHxHEIGHT"));
        assert!(parse_size("0x10").unwrap_err().contains("1 to 8192"));
    }
}
