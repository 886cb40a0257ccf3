//! The pick: the seed's camera PD laws over the plate until centred, aligned and at the grip
//! height, then the touch-down with the magnet on until it holds.

use glam::{DVec2, DVec3};
use mason_planner::messages::FailReason;
use mason_planner::mission::AgentId;

use super::{Stage, UavMachine};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::onboard::pd::Pd;
use crate::onboard::{ControlSample, Ctx, StageResult};
use crate::perception::{CameraId, polygon::normalise_axis_deg};
use crate::uav::UavSetpoint;
use crate::world::SimError;

/// Height of the down camera above a plate while the seed's PD laws align over it.
pub const ALIGN_HEIGHT_M: f64 = 1.0;
/// Speed of the final descent onto a plate.
pub const TOUCH_DOWN_MPS: f64 = 0.35;

impl UavMachine {
    /// The seed's PD laws over the plate until centred, aligned and at the grip height.
    pub(super) fn align_pick(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let down_period = self.camera_period("down");
        let Some(Stage::AlignPick {
            colour,
            desired_area,
            stable,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only an AlignPick stage here");
        };
        *elapsed += dt;
        let outcome = if *elapsed > 25.0 {
            StageResult::Failed(FailReason::NotFound)
        } else if ctx.now >= self.next_frame {
            self.next_frame = ctx.now + down_period;
            let cam = CameraId::new(agent, "down");
            match ctx.perception.pick(ctx.world, &cam, Some(*colour))? {
                Some(d) => {
                    let (cx, cy) = (320.0f64, 240.0f64);
                    let (w, h) = self.model.cameras.first().map_or((cx * 2.0, cy * 2.0), |c| {
                        (f64::from(c.width_px), f64::from(c.height_px))
                    });
                    let e_cx = d.centre_px.x - w / 2.0;
                    let e_cy = d.centre_px.y - h / 2.0;
                    // The brick is taken across the body (along its y), which is the
                    // image's x: then the place camera, looking along the body's y, sees
                    // the edge the brick goes beside.
                    let e_yaw = normalise_axis_deg(-d.yaw_deg);
                    let e_area = d.area_px - *desired_area;
                    let vx_b = -self.pd[1].update(e_cy);
                    let vy_b = -self.pd[0].update(e_cx);
                    let wz = self.pd[2].update(e_yaw);
                    let vz = self.pd[3].update(e_area).clamp(-0.8, 0.8);
                    let yaw = crate::bricks::brick_yaw(&est);
                    let v = DVec2::from_angle(yaw)
                        .rotate(DVec2::new(vx_b, vy_b))
                        .clamp_length_max(1.0);
                    let cmd = DVec3::new(v.x, v.y, vz);
                    *control = ControlSample {
                        e_cx_px: e_cx,
                        e_cy_px: e_cy,
                        e_yaw_deg: e_yaw,
                        e_area_px: e_area,
                        cmd_v_mps: cmd.to_array(),
                        cmd_yaw_rate_rad_s: wz.to_radians(),
                        seen: true,
                    };
                    ctx.world.command_uav(
                        agent,
                        UavSetpoint::Velocity {
                            v_mps: cmd,
                            yaw_rate_rad_s: wz.to_radians(),
                        },
                    )?;
                    let good = e_cx.abs() < 6.0
                        && e_cy.abs() < 6.0
                        && e_yaw.abs() < 1.0
                        && e_area.abs() < 0.08 * *desired_area;
                    *stable = if good { *stable + down_period } else { 0.0 };
                }
                None => {
                    control.seen = false;
                    self.pd.iter_mut().for_each(Pd::reset);
                    // Nothing in view: hold still and look again.
                    ctx.world.command_uav(
                        agent,
                        UavSetpoint::Velocity {
                            v_mps: DVec3::ZERO,
                            yaw_rate_rad_s: 0.0,
                        },
                    )?;
                }
            }
            StageResult::Running
        } else {
            StageResult::Running
        };
        if *stable >= 0.5 {
            return self.advance();
        }
        Ok(outcome)
    }

    /// Magnet on, straight down at a fixed speed, still re-centring, until it holds.
    pub(super) fn touch_down(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let down_period = self.camera_period("down");
        let Some(Stage::TouchDown {
            colour,
            start_z,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a TouchDown stage here");
        };
        if *elapsed == 0.0 {
            *start_z = est.p_m.z;
            ctx.world.set_magnet(agent, true)?;
        }
        *elapsed += dt;
        let status = ctx.world.magnet_status(agent)?;
        if let MagnetStatus::Holding { .. } = status {
            self.carrying = Some(*colour);
            return self.advance();
        }
        let fell_short = est.p_m.z < *start_z - (ALIGN_HEIGHT_M + 0.3);
        if matches!(status, MagnetStatus::Failed { .. }) || *elapsed > 8.0 || fell_short {
            ctx.world.set_magnet(agent, false)?;
            self.stages.clear();
            return Ok(StageResult::Failed(FailReason::AttachFailed));
        }
        let mut v = DVec3::new(0.0, 0.0, -TOUCH_DOWN_MPS);
        if ctx.now >= self.next_frame {
            self.next_frame = ctx.now + down_period;
            let cam = CameraId::new(agent, "down");
            if let Some(d) = ctx.perception.pick(ctx.world, &cam, Some(*colour))? {
                let vx_b = -self.pd[1].update(d.centre_px.y - 240.0);
                let vy_b = -self.pd[0].update(d.centre_px.x - 320.0);
                let yaw = crate::bricks::brick_yaw(&est);
                let h = DVec2::from_angle(yaw)
                    .rotate(DVec2::new(vx_b, vy_b))
                    .clamp_length_max(0.3);
                v = DVec3::new(h.x, h.y, v.z);
                control.cmd_v_mps = v.to_array();
            }
            ctx.world.command_uav(
                agent,
                UavSetpoint::Velocity {
                    v_mps: v,
                    yaw_rate_rad_s: 0.0,
                },
            )?;
        }
        Ok(StageResult::Running)
    }
}
