//! Flying a path: transits in a corridor, exploration reporting each site object the down
//! camera sees, and the landing at home.

use glam::DVec3;
use mason_planner::messages::{FailReason, SiteObject, ToStation};
use mason_planner::mission::AgentId;

use super::{Stage, UavMachine};
use crate::convert::Frame;
use crate::onboard::shared::reached;
use crate::onboard::{Ctx, StageResult};
use crate::perception::CameraId;
use crate::uav::UavSetpoint;
use crate::world::SimError;

impl UavMachine {
    /// Through the path's points in turn, reporting sightings on an exploration.
    pub(super) fn fly(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Fly {
            path,
            yaw,
            explore,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Fly stage here");
        };
        *elapsed += dt;
        if *explore {
            report_sightings(ctx, agent, &mut self.reported)?;
        }
        let Some(target) = path.front().copied() else {
            return self.advance();
        };
        let last = path.len() == 1;
        let speed = ctx.world.vehicle_velocity(agent)?.length();
        // Through a corner within a quarter metre: a climb to a corridor ends near its
        // height before the transit leg begins, so corridors keep their spacing.
        let tol = if last { 0.12 } else { 0.25 };
        if reached(est.p_m, target, tol) && (!last || speed < 0.25) {
            path.pop_front();
            *elapsed = 0.0;
            if path.is_empty() {
                return self.advance();
            }
        }
        Ok(if *elapsed > 120.0 {
            StageResult::Failed(FailReason::Aborted)
        } else {
            ctx.world.command_uav(
                agent,
                UavSetpoint::Position {
                    p_m: target,
                    yaw_rad: *yaw,
                },
            )?;
            StageResult::Running
        })
    }

    /// Down to the ground and motors off.
    pub(super) fn land(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Land { elapsed }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a Land stage here");
        };
        *elapsed += dt;
        let low = est.p_m.z - self.model.gripper_offset_m < 0.05;
        if low || *elapsed > 10.0 {
            ctx.world.command_uav(agent, UavSetpoint::Off)?;
            return self.advance();
        }
        ctx.world.command_uav(
            agent,
            UavSetpoint::Velocity {
                v_mps: DVec3::new(0.0, 0.0, -0.5),
                yaw_rate_rad_s: 0.0,
            },
        )?;
        Ok(StageResult::Running)
    }
}

/// Objects of the site under the down camera: reported once each, at the pose the vehicle
/// estimates (its GPS error included).
fn report_sightings(
    ctx: &mut Ctx<'_>,
    agent: &AgentId,
    reported: &mut Vec<SiteObject>,
) -> Result<(), SimError> {
    let (cam, optical) = ctx.world.camera(&CameraId::new(agent, "down"))?;
    let gps_error = ctx.world.gps_fix(agent)? - ctx.world.vehicle_frame(agent)?.p_m;
    let poses = ctx.world.layout().poses;
    for (object, pose) in [
        (SiteObject::UavPile, poses.uav_pile),
        (SiteObject::UgvPile, poses.ugv_pile),
        (SiteObject::UavWall, poses.uav_wall),
        (SiteObject::UgvWall, poses.ugv_wall),
    ] {
        if reported.contains(&object) {
            continue;
        }
        let seen = cam
            .project(&optical, pose.p_m.extend(0.0))
            .is_some_and(|px| cam.in_image(px));
        if seen {
            reported.push(object);
            let mut pose = pose;
            pose.p_m += gps_error.truncate();
            ctx.out.push(ToStation::Discovery {
                agent: agent.clone(),
                object,
                pose,
            });
        }
    }
    Ok(())
}
