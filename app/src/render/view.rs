//! Where a picture is taken from: a pinhole camera (intrinsics in pixels, optical frame x right,
//! y down, z along the view) turned into wgpu's clip space. Onboard cameras come straight from
//! the sim's camera model; the operator's overview is a pinhole camera placed by orbit angles.

use glam::{DMat3, DMat4, DQuat, DVec3, Mat4};
use mason_sim::Frame;
use mason_sim::camera::PinholeCamera;

/// Depth range drawn, metres.
pub const NEAR_M: f64 = 0.05;
pub const FAR_M: f64 = 400.0;

#[derive(Debug, Clone, PartialEq)]
pub struct ViewCamera {
    /// The intrinsics (its mount is not used: `optical` places the view).
    pub camera: PinholeCamera,
    /// The optical frame in the world.
    pub optical: Frame,
}

impl ViewCamera {
    /// An onboard camera as the sim models it, its optical frame at `optical`.
    pub fn pinhole(camera: &PinholeCamera, optical: Frame) -> Self {
        Self {
            camera: camera.clone(),
            optical,
        }
    }

    pub fn width_px(&self) -> u32 {
        self.camera.width_px
    }

    pub fn height_px(&self) -> u32 {
        self.camera.height_px
    }

    /// The same camera at another image size: the field of view is kept, the centre moves.
    pub fn resized(&self, width_px: u32, height_px: u32) -> Self {
        let c = &self.camera;
        let s = f64::from(width_px) / f64::from(c.width_px);
        Self {
            camera: PinholeCamera {
                width_px,
                height_px,
                fx_px: c.fx_px * s,
                fy_px: c.fy_px * s,
                cx_px: c.cx_px * s,
                cy_px: c.cy_px * f64::from(height_px) / f64::from(c.height_px),
                ..c.clone()
            },
            optical: self.optical,
        }
    }

    /// A camera at `eye` looking at `target`, world z up in the image, with a horizontal field
    /// of view of `hfov_deg`.
    pub fn look_at(eye: DVec3, target: DVec3, hfov_deg: f64, width_px: u32, height_px: u32) -> Self {
        let view = (target - eye).normalize_or(DVec3::X);
        let right = view.cross(DVec3::Z).normalize_or(DVec3::Y);
        let down = view.cross(right);
        let optical = Frame::new(
            eye,
            DQuat::from_mat3(&DMat3::from_cols(right, down, view)).normalize(),
        );
        let w = f64::from(width_px);
        let fx = w / 2.0 / (hfov_deg.to_radians() / 2.0).tan();
        Self {
            camera: PinholeCamera {
                name: String::new(),
                width_px,
                height_px,
                fx_px: fx,
                fy_px: fx,
                cx_px: w / 2.0,
                cy_px: f64::from(height_px) / 2.0,
                mount: Frame::IDENTITY,
            },
            optical,
        }
    }

    /// Orbit about `target`: `yaw_deg` from +x towards +y, `pitch_deg` above the horizon.
    pub fn orbit(
        target: DVec3,
        distance_m: f64,
        yaw_deg: f64,
        pitch_deg: f64,
        width_px: u32,
        height_px: u32,
    ) -> Self {
        let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
        let eye =
            target + DVec3::new(pitch.cos() * yaw.cos(), pitch.cos() * yaw.sin(), pitch.sin()) * distance_m;
        Self::look_at(eye, target, 60.0, width_px, height_px)
    }

    /// World to clip space. Pixel x = fx X/Z + cx lands on framebuffer x in [0, width], so a
    /// pixel (i, j) of the read-back image covers [i, i + 1] x [j, j + 1] in the sim's pixel
    /// coordinates, as the oracle and the detectors assume.
    pub fn view_proj(&self) -> Mat4 {
        let c = &self.camera;
        let (w, h) = (f64::from(c.width_px), f64::from(c.height_px));
        let (n, f) = (NEAR_M, FAR_M);
        // Columns of the projection acting on optical (X, Y, Z, 1).
        let proj = DMat4::from_cols_array(&[
            2.0 * c.fx_px / w,
            0.0,
            0.0,
            0.0,
            0.0,
            -2.0 * c.fy_px / h,
            0.0,
            0.0,
            2.0 * c.cx_px / w - 1.0,
            1.0 - 2.0 * c.cy_px / h,
            f / (f - n),
            1.0,
            0.0,
            0.0,
            -f * n / (f - n),
            0.0,
        ]);
        let world_to_optical = DMat4::from_rotation_translation(self.optical.q, self.optical.p_m).inverse();
        (proj * world_to_optical).as_mat4()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, Vec4Swizzles};
    use mason_planner::mission::heavy_lift;

    /// Clip space back to the sim's pixel coordinates.
    fn to_pixels(v: &ViewCamera, p: DVec3) -> DVec2 {
        let c = v.view_proj() * p.as_vec3().extend(1.0);
        let ndc = c.xy() / c.w;
        DVec2::new(
            (f64::from(ndc.x) + 1.0) / 2.0 * f64::from(v.width_px()),
            (1.0 - f64::from(ndc.y)) / 2.0 * f64::from(v.height_px()),
        )
    }

    #[test]
    fn clip_space_agrees_with_the_sim_camera_model() {
        let cam = PinholeCamera::new(&heavy_lift().cameras[0]);
        let body = Frame::yaw(DVec3::new(12.0, 7.0, 3.0), 0.7);
        let optical = body.compose(&cam.mount);
        let v = ViewCamera::pinhole(&cam, optical);
        for p in [
            DVec3::new(12.3, 7.2, 0.2),
            DVec3::new(11.5, 6.0, 0.0),
            DVec3::new(12.0, 7.0, 1.0),
        ] {
            let expected = cam.project(&optical, p).unwrap();
            let got = to_pixels(&v, p);
            assert!((got - expected).length() < 1e-3, "{p}: {got} vs {expected}");
        }
    }

    #[test]
    fn look_at_puts_the_target_in_the_middle_with_up_up() {
        let v = ViewCamera::look_at(
            DVec3::new(-10.0, -10.0, 20.0),
            DVec3::new(20.0, 15.0, 0.0),
            60.0,
            640,
            480,
        );
        let c = to_pixels(&v, DVec3::new(20.0, 15.0, 0.0));
        assert!((c - DVec2::new(320.0, 240.0)).length() < 1e-3, "{c}");
        let above = to_pixels(&v, DVec3::new(20.0, 15.0, 2.0));
        assert!(above.y < c.y);
    }

    #[test]
    fn resizing_keeps_the_field_of_view() {
        let v = ViewCamera::look_at(
            DVec3::new(0.0, 0.0, 10.0),
            DVec3::new(10.0, 0.0, 0.0),
            60.0,
            640,
            480,
        );
        let r = v.resized(320, 240);
        let p = DVec3::new(10.0, 1.0, 0.5);
        assert!((to_pixels(&r, p) * 2.0 - to_pixels(&v, p)).length() < 1e-3);
    }
}
