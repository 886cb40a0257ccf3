//! Over the drop: settle at a point, still following the reference so that the GPS fix
//! drifting does not move the drop, then let the brick go.

use mason_planner::layout::SlotId;
use mason_planner::messages::PlaceReference;
use mason_planner::mission::AgentId;

use super::observe::{DropShift, drop_shift, look_at_reference};
use super::{Stage, UavMachine};
use crate::convert::Frame;
use crate::onboard::shared::reached;
use crate::onboard::{Ctx, StageResult};
use crate::uav::UavSetpoint;
use crate::world::SimError;

/// How close and how long the vehicle holds over a drop pose before it lets go.
pub const SETTLE_TOLERANCE_M: f64 = 0.03;
pub const SETTLE_SECS: f64 = 0.4;
/// A vehicle that cannot settle (gusts of its own downwash off the wall) lets go anyway.
pub const SETTLE_TIMEOUT_SECS: f64 = 6.0;
/// How far each place-camera frame moves a tracked drop towards where that frame puts it.
pub const TRACK_GAIN: f64 = 0.5;

/// The placement reference a settle over a drop keeps looking at, and the slot it is measured
/// for: the drop follows where the place camera sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedReference {
    pub slot: SlotId,
    pub reference: PlaceReference,
}

impl UavMachine {
    /// To one point and settle there, following the reference over a drop.
    pub(super) fn settle(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let side_period = self.camera_period("side");
        let Some(Stage::Settle {
            to,
            yaw,
            still,
            elapsed,
            track,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Settle stage here");
        };
        *elapsed += dt;
        if let Some(t) = *track
            && ctx.now >= self.next_frame
        {
            self.next_frame = ctx.now + side_period;
            let seen = look_at_reference(ctx, agent, t.slot, t.reference, &est)?;
            if let Some(DropShift { shift_m: shift, .. }) =
                drop_shift(ctx.world, ctx.layout, t.slot, t.reference, seen)
            {
                let aim = ctx.layout.slot(t.slot).pose.p_m.truncate() + shift;
                let xy = to.truncate() + (aim - to.truncate()) * TRACK_GAIN;
                *to = xy.extend(to.z);
            }
        }
        let speed = ctx.world.vehicle_velocity(agent)?.length();
        *still = if reached(est.p_m, *to, SETTLE_TOLERANCE_M) && speed < 0.1 {
            *still + dt
        } else {
            0.0
        };
        if *still >= SETTLE_SECS || *elapsed > SETTLE_TIMEOUT_SECS {
            let (xy, tracked) = (to.truncate(), track.is_some());
            if tracked {
                // The later stages over the same drop follow where it has moved.
                for later in self.stages.iter_mut().skip(1) {
                    match later {
                        Stage::Settle {
                            to, track: Some(_), ..
                        } => *to = xy.extend(to.z),
                        Stage::Check { drop, .. } => *drop = xy.extend(drop.z),
                        _ => {}
                    }
                }
            }
            return self.advance();
        }
        ctx.world.command_uav(
            agent,
            UavSetpoint::Position {
                p_m: *to,
                yaw_rad: *yaw,
            },
        )?;
        Ok(StageResult::Running)
    }

    /// Magnet off above the drop pose; wait for the brick to leave.
    pub(super) fn release(&mut self, ctx: &mut Ctx<'_>, agent: &AgentId) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Release { elapsed }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a Release stage here");
        };
        if *elapsed == 0.0 {
            ctx.world.set_magnet(agent, false)?;
            self.carrying = None;
        }
        *elapsed += dt;
        if *elapsed >= 0.6 {
            return self.advance();
        }
        Ok(StageResult::Running)
    }
}
