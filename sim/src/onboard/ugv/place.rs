//! The place's looks: the arm camera over the placement's reference before the brick is taken
//! off the deck (the drop, from where it sees the reference), and down at the brick let go.

use std::collections::BTreeSet;

use glam::{DVec2, DVec3};
use mason_planner::geometry::wrap_angle;
use mason_planner::layout::{Layout, SlotId};
use mason_planner::messages::PlaceLook;
use mason_planner::mission::AgentId;

use super::{FacePose, LOOK_HEIGHT_M, Stage, UgvMachine};
use crate::convert::Frame;
use crate::onboard::look::{CHECK_LOOKS, LetGo, look_at_place};
use crate::onboard::shared::{nearest_heading, nominal_reference};
use crate::onboard::{Ctx, StageResult};
use crate::perception::{CameraId, PlaceTarget};
use crate::world::{SimError, World};

/// The arm looks from this far above the top of any slot it laid within [`LOOK_CLEAR_RADIUS_M`]
/// in plan.
pub const LOOK_CLEARANCE_M: f64 = 0.1;
/// How far in plan from the point it looks at the arm's wrist and camera reach.
pub const LOOK_CLEAR_RADIUS_M: f64 = 0.3;
/// How far short of the reference (towards the arm's base) the look at a wall may be taken.
pub const LOOK_SHIFTS_M: [f64; 4] = [0.0, 0.1, 0.2, 0.3];
/// A look taken short of its reference by at most this times its height keeps the reference
/// well inside the arm camera's view (70 degrees wide: 0.7 times the height either side).
pub const LOOK_SHIFT_PER_HEIGHT: f64 = 0.5;

impl UgvMachine {
    /// The arm camera over the placement's reference, with the gripper empty: the drop, from
    /// where it sees the reference.
    pub(super) fn look_place(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::LookPlace {
            slot,
            reference,
            started,
            samples,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a LookPlace stage here");
        };
        *elapsed += dt;
        let s = ctx.layout.slot(*slot).clone();
        let nominal_ref = nominal_reference(ctx.world, ctx.layout, s.wall, s.run, s.layer, *reference);
        Ok(if !*started {
            *started = true;
            let at = est.inverse_transform_point(nominal_ref);
            // Along the run either way: first the one that leaves the wrist the more
            // room for the move down to the drop, which keeps the look's heading.
            let run_yaw = s.pose.yaw_rad - crate::bricks::brick_yaw(&est);
            let mut yaws = Vec::new();
            for yaw in [run_yaw, wrap_angle(run_yaw + std::f64::consts::PI)] {
                let wind = Self::wrist_wind(ctx.world.ugv(agent)?, at + DVec3::Z * LOOK_HEIGHT_M, yaw);
                yaws.push((wind.unwrap_or(f64::INFINITY), yaw));
            }
            yaws.sort_by(|a, b| a.0.total_cmp(&b.0));
            // As high as the arm reaches over the reference, for the widest view, and
            // clear of the bricks it laid around it: the layers above stand there already
            // where their supports were laid first, and an arm pressing on them knocks
            // them off.
            let near = nominal_ref.truncate();
            let clear_up = wall_top_near(ctx.world, ctx.layout, &self.laid, near, LOOK_CLEAR_RADIUS_M)
                .map_or(0.0, |top| top + LOOK_CLEARANCE_M - nominal_ref.z);
            let heights = [clear_up.max(LOOK_HEIGHT_M), LOOK_HEIGHT_M, 0.28, 0.22, 0.16];
            // Over the reference, or short of it towards the arm's base, the reference
            // then off the middle of the view but in it: high over a tall stack, or
            // at the edge of the reach, the point over it is out of the arm's reach.
            let towards_arm = (self.model.arm.mount_xyz_m.truncate() - at.truncate())
                .normalize_or_zero()
                .extend(0.0);
            let reached = [true, false].into_iter().any(|strict| {
                heights.iter().filter(|h| **h >= clear_up).any(|h| {
                    LOOK_SHIFTS_M
                        .iter()
                        .filter(|shift| **shift <= LOOK_SHIFT_PER_HEIGHT * *h)
                        .any(|shift| {
                            yaws.iter().any(|(_, yaw)| {
                                let over = at + towards_arm * *shift + DVec3::Z * *h;
                                ctx.world
                                    .command_arm_line_chassis(agent, over, *yaw, strict)
                                    .is_ok()
                            })
                        })
                })
            });
            if !reached {
                // Out of reach to look: place by the layout and the GPS alone.
                *elapsed = 1e9;
            }
            StageResult::Running
        } else if ctx.world.arm_moving(agent)? && *elapsed < 1e8 {
            StageResult::Running
        } else {
            let target = PlaceTarget {
                wall: s.wall,
                run: s.run,
                layer: s.layer,
            };
            if *elapsed < 1e8
                && let Some(d) = ctx
                    .perception
                    .place(ctx.world, &CameraId::new(agent, "arm"), target)?
            {
                samples.push((d.point_body_m, d.yaw_body_rad));
            }
            if samples.len() >= 5 || *elapsed > 4.0 {
                let nominal_c = est.inverse_transform_point(nominal_ref);
                let slot_c = est.inverse_transform_point(s.pose.p_m);
                let run_yaw_c = s.pose.yaw_rad - crate::bricks::brick_yaw(&est);
                let (shift, yaw) = if samples.is_empty() {
                    (DVec3::ZERO, run_yaw_c)
                } else {
                    let n = samples.len() as f64;
                    let p = samples.iter().map(|s| s.0).sum::<DVec3>() / n;
                    let (c, sn) = samples
                        .iter()
                        .fold((0.0, 0.0), |(c, s), x| (c + x.1.cos(), s + x.1.sin()));
                    ((p - nominal_c) * DVec3::new(1.0, 1.0, 0.0), sn.atan2(c))
                };
                let h = ctx.world.mission().bricks.get(s.colour).height_m;
                let top = slot_c + shift + DVec3::Z * (h / 2.0);
                self.drop = Some(FacePose {
                    p_m: top,
                    yaw_rad: nearest_heading(yaw, 0.0),
                });
                StageResult::Done
            } else {
                StageResult::Running
            }
        })
    }

    /// The arm, risen over the brick it let go, looks down: how far from the drop did it land?
    pub(super) fn check_place(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let Some(Stage::CheckPlace { slot, colour, looks }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a CheckPlace stage here");
        };
        // Let go over the slot: laid or fallen, no longer carried.
        self.unstowed = None;
        let cam = CameraId::new(agent, "arm");
        let blob = ctx.perception.pick(ctx.world, &cam, Some(*colour))?;
        *looks += 1;
        // A frame can miss what is there: only several in a row say it is gone.
        Ok(if blob.is_none() && *looks < CHECK_LOOKS {
            StageResult::Running
        } else {
            if let Some(FacePose {
                p_m: top,
                yaw_rad: yaw,
            }) = self.drop
            {
                // The arm's pose on the chassis is known exactly from its joints; the
                // chassis is where the vehicle estimates it is.
                let (camera, optical_true) = ctx.world.camera(&cam)?;
                let chassis_true = ctx.world.vehicle_frame(agent)?;
                let optical = est.compose(&chassis_true.inverse().compose(&optical_true));
                let let_go = LetGo {
                    colour: *colour,
                    top_m: est.transform_point(top),
                    yaw_rad: yaw + crate::bricks::brick_yaw(&est),
                };
                // On the arena's floor, it knows its own height.
                self.look = look_at_place(ctx.world, &camera, &optical, blob, &let_go, 0.0);
                if matches!(self.look, Some(PlaceLook::OnWall { .. }) | None) {
                    self.laid.insert(*slot);
                }
            }
            StageResult::Done
        })
    }
}

/// The highest top of the slots in `laid` whose footprint comes within `radius_m` of `at` in
/// plan.
fn wall_top_near(
    world: &World,
    layout: &Layout,
    laid: &BTreeSet<SlotId>,
    at: DVec2,
    radius_m: f64,
) -> Option<f64> {
    let bricks = &world.mission().bricks;
    laid.iter()
        .map(|id| layout.slot(*id))
        .filter(|s| {
            let t = bricks.get(s.colour);
            let local = DVec2::from_angle(-s.pose.yaw_rad).rotate(at - s.pose.p_m.truncate());
            let outside = (local.abs() - DVec2::new(t.length_m, t.width_m) / 2.0).max(DVec2::ZERO);
            outside.length() <= radius_m
        })
        .map(|s| s.pose.p_m.z + bricks.get(s.colour).height_m / 2.0)
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::colour::WallKind;
    use mason_planner::mission::Mission;

    #[test]
    fn the_arm_looks_from_above_the_bricks_it_laid_around_the_reference() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let layout = world.layout();
        let bricks = &world.mission().bricks;
        let top = |s: &mason_planner::layout::Slot| s.pose.p_m.z + bricks.get(s.colour).height_m / 2.0;
        let run: Vec<_> = layout
            .slots
            .iter()
            .filter(|s| s.wall == WallKind::Ugv && s.run == 1)
            .collect();
        let first = run[0];
        let at = first.pose.p_m.truncate();
        // Nothing laid: nothing to keep above.
        assert_eq!(wall_top_near(&world, layout, &BTreeSet::new(), at, 0.3), None);
        // The whole run laid: over its first brick, the highest layer that reaches there.
        let laid: BTreeSet<SlotId> = run.iter().map(|s| s.id).collect();
        let highest = run.iter().map(|s| top(s)).fold(f64::MIN, f64::max);
        let near = wall_top_near(&world, layout, &laid, at, 0.3).unwrap_or_else(|| panic!("laid slots"));
        assert!(near > top(first) + 0.1, "{near} against {}", top(first));
        assert!((near - highest).abs() < 1e-9, "{near} against {highest}");
        // Far from the wall, nothing.
        assert_eq!(
            wall_top_near(&world, layout, &laid, DVec2::new(-50.0, -50.0), 0.3),
            None
        );
    }
}
