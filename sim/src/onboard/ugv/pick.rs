//! The pick's look: the arm camera over where the layout puts a pile plate, the plate it finds
//! in the chassis frame, and the grip offset that follows.

use glam::{DVec2, DVec3};
use mason_planner::messages::FailReason;
use mason_planner::mission::AgentId;

use super::geometry::locate_plate;
use super::{LOOK_HEIGHT_M, Stage, UgvMachine};
use crate::convert::Frame;
use crate::onboard::{Ctx, StageResult};
use crate::world::SimError;

/// Heights of the gripper face over a pile brick's plate from which the pick's look is tried,
/// highest (the widest view) first.
pub const PICK_LOOK_HEIGHTS_M: [f64; 3] = [LOOK_HEIGHT_M, 0.25, 0.15];
/// How far below where the layout puts a pile plate the arm camera's ranged height may put it.
pub const PICK_RANGE_SLACK_M: f64 = 0.02;
/// Heights of the gripper face over the plate in the pick's grip: over it, on it, lifted off.
pub const PICK_GRIP_HEIGHTS_M: [f64; 3] = [0.12, 0.002, 0.45];

impl UgvMachine {
    /// Face down over where the layout says a pile plate is, then the arm camera finds it.
    pub(super) fn look_pick(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
        chassis: &Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::LookPick {
            colour,
            expected,
            plate_offset_m,
            expected_yaw,
            started,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a LookPick stage here");
        };
        *elapsed += dt;
        Ok(if !*started {
            *started = true;
            let yaw = *expected_yaw - crate::bricks::brick_yaw(&est);
            let at = est.inverse_transform_point(*expected);
            // As high as the arm reaches, for the widest view.
            let reached = PICK_LOOK_HEIGHTS_M.iter().any(|h| {
                ctx.world
                    .command_arm_face_down_chassis(agent, at + DVec3::Z * *h, yaw)
                    .is_ok()
            });
            if reached {
                StageResult::Running
            } else {
                StageResult::Failed(FailReason::NotFound)
            }
        } else if ctx.world.arm_moving(agent)? {
            StageResult::Running
        } else {
            let colour = *colour;
            let offset = *plate_offset_m;
            match locate_plate(ctx, agent, colour, chassis)? {
                Some(mut found) => {
                    // The plate's height is ranged from its apparent size, and a plate
                    // seen smaller than it is (cut by the frame's edge) reads too far:
                    // gripped there, the arm would press the brick into the ground, and a
                    // brick pressed in some centimetres is flung out of the grip. So no lower
                    // than the layout puts it, less a margin (held by
                    // `a_pile_plate_ranged_too_far_is_gripped_where_the_layout_puts_it_not_pressed_into_the_ground`
                    // in `sim/tests/onboard.rs`).
                    let floor = chassis.inverse_transform_point(*expected).z - PICK_RANGE_SLACK_M;
                    found.p_m.z = found.p_m.z.max(floor);
                    self.looked = Some(found);
                    self.holding = Some(colour);
                    // The brick's centre lies along its axis, away from the chassis.
                    let axis = DVec2::from_angle(found.yaw_rad);
                    let away = if axis.dot(found.p_m.truncate()) >= 0.0 {
                        1.0
                    } else {
                        -1.0
                    };
                    self.grip_offset = DVec2::new(away * offset, 0.0);
                    StageResult::Done
                }
                None if *elapsed > 6.0 => StageResult::Failed(FailReason::NotFound),
                None => StageResult::Running,
            }
        })
    }
}
