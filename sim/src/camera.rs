//! Pinhole cameras: intrinsics from a horizontal field of view, a mount on the body or the tool,
//! and projection of world points to pixels (x right, y down, origin at the top-left corner).

use glam::{DMat3, DQuat, DVec2, DVec3};
use mason_planner::mission::Camera;

use crate::convert::Frame;

/// Nearest depth a point is projected at.
pub const NEAR_M: f64 = 0.02;

#[derive(Debug, Clone, PartialEq)]
pub struct PinholeCamera {
    pub name: String,
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    /// The optical frame (x right, y down, z along the view) in the mount link's frame.
    pub mount: Frame,
}

impl PinholeCamera {
    pub fn new(camera: &Camera) -> Self {
        let w = f64::from(camera.width_px);
        let fx = w / 2.0 / (camera.hfov_deg.to_radians() / 2.0).tan();
        Self {
            name: camera.name.clone(),
            width_px: camera.width_px,
            height_px: camera.height_px,
            fx_px: fx,
            fy_px: fx,
            cx_px: w / 2.0,
            cy_px: f64::from(camera.height_px) / 2.0,
            mount: Frame::new(camera.mount_xyz_m, optical_rotation(camera.mount_rpy_deg)),
        }
    }

    /// Vertical field of view, from the square pixels.
    pub fn vfov_rad(&self) -> f64 {
        2.0 * (f64::from(self.height_px) / 2.0 / self.fy_px).atan()
    }

    /// A point in the optical frame to pixels, or `None` behind the near plane.
    pub fn project_optical(&self, p: DVec3) -> Option<DVec2> {
        (p.z > NEAR_M).then(|| {
            DVec2::new(
                self.cx_px + self.fx_px * p.x / p.z,
                self.cy_px + self.fy_px * p.y / p.z,
            )
        })
    }

    /// A world point to pixels, the camera's optical frame being `optical` in the world. The
    /// pixel may lie outside the image; [`PinholeCamera::in_image`] tells.
    pub fn project(&self, optical: &Frame, p_world: DVec3) -> Option<DVec2> {
        self.project_optical(optical.inverse_transform_point(p_world))
    }

    pub fn in_image(&self, px: DVec2) -> bool {
        px.x >= 0.0 && px.y >= 0.0 && px.x <= f64::from(self.width_px) && px.y <= f64::from(self.height_px)
    }

    /// The ray through a pixel, in the optical frame (z = 1).
    pub fn ray(&self, px: DVec2) -> DVec3 {
        DVec3::new(
            (px.x - self.cx_px) / self.fx_px,
            (px.y - self.cy_px) / self.fy_px,
            1.0,
        )
    }
}

/// The optical frame for a mount's roll, pitch and yaw (degrees) in a body frame with x forward,
/// y left, z up: yaw turns the view left, pitch raises it (-90 looks straight down), roll turns
/// the image about the view axis.
pub fn optical_rotation(rpy_deg: DVec3) -> DQuat {
    let (roll, pitch, yaw) = (
        rpy_deg.x.to_radians(),
        rpy_deg.y.to_radians(),
        rpy_deg.z.to_radians(),
    );
    let view = DVec3::new(pitch.cos() * yaw.cos(), pitch.cos() * yaw.sin(), pitch.sin());
    let right0 = DVec3::new(yaw.sin(), -yaw.cos(), 0.0);
    let down0 = view.cross(right0);
    let (s, c) = roll.sin_cos();
    let right = right0 * c + down0 * s;
    let down = down0 * c - right0 * s;
    DQuat::from_mat3(&DMat3::from_cols(right, down, view)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::heavy_lift;

    fn down_camera() -> PinholeCamera {
        PinholeCamera::new(&heavy_lift().cameras[0])
    }

    #[test]
    fn intrinsics_follow_the_field_of_view() {
        let c = down_camera();
        // 640 px over 80 degrees.
        assert!((c.fx_px - 320.0 / 40f64.to_radians().tan()).abs() < 1e-9);
        assert_eq!((c.cx_px, c.cy_px), (320.0, 240.0));
    }

    #[test]
    fn a_point_below_a_down_camera_lands_at_the_image_centre() {
        let c = down_camera();
        let body = Frame::yaw(DVec3::new(10.0, 20.0, 5.0), 0.0);
        let optical = body.compose(&c.mount);
        let below = body.transform_point(c.mount.p_m) - DVec3::Z * 3.0;
        let px = c.project(&optical, below).unwrap();
        assert!((px - DVec2::new(320.0, 240.0)).length() < 1e-9, "{px}");
        // Forward of the body is up in the image; left of the body is left in the image.
        let ahead = c.project(&optical, below + DVec3::X).unwrap();
        assert!(ahead.y < 240.0 && (ahead.x - 320.0).abs() < 1e-9, "{ahead}");
        let left = c.project(&optical, below + DVec3::Y).unwrap();
        assert!(left.x < 320.0 && (left.y - 240.0).abs() < 1e-9, "{left}");
        // One metre off-axis at three metres is fx / 3 pixels.
        assert!(((240.0 - ahead.y) - c.fx_px / 3.0).abs() < 1e-9);
        // Behind the camera: nothing.
        assert!(c.project(&optical, below + DVec3::Z * 6.0).is_none());
    }

    #[test]
    fn a_forward_camera_sees_a_point_ahead_at_the_centre_and_above_it_higher() {
        let cam = Camera {
            mount_rpy_deg: DVec3::ZERO,
            ..heavy_lift().cameras[0].clone()
        };
        let c = PinholeCamera::new(&cam);
        let optical = Frame::IDENTITY.compose(&c.mount);
        let ahead = c.project(&optical, c.mount.p_m + DVec3::X * 4.0).unwrap();
        assert!((ahead - DVec2::new(320.0, 240.0)).length() < 1e-9);
        let up = c
            .project(&optical, c.mount.p_m + DVec3::new(4.0, 0.0, 1.0))
            .unwrap();
        assert!(up.y < 240.0);
        let right = c
            .project(&optical, c.mount.p_m + DVec3::new(4.0, -1.0, 0.0))
            .unwrap();
        assert!(right.x > 320.0);
    }

    #[test]
    fn rays_invert_projection() {
        let c = down_camera();
        let p = DVec3::new(0.3, -0.2, 2.5);
        let px = c.project_optical(p).unwrap();
        assert!((c.ray(px) * p.z - p).length() < 1e-12);
    }
}
