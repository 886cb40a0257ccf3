//! The place camera's look at a placement's reference (the channel's start or the last
//! brick's edge) from over the slot, averaged into the drop pose update, and the stages of the
//! place that follow from it.

use std::collections::VecDeque;

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::layout::{Layout, SlotId};
use mason_planner::messages::{PlaceReference, TaskKind};
use mason_planner::mission::AgentId;

use super::settle::TrackedReference;
use super::{Stage, UavMachine};
use crate::convert::Frame;
use crate::onboard::shared::{nearest_heading, nominal_reference};
use crate::onboard::{Ctx, StageResult};
use crate::perception::{CameraId, EdgeKind, PlaceTarget};
use crate::uav::UavSetpoint;
use crate::world::{SimError, World};

/// How far above its resting place a brick is let go.
pub const RELEASE_GAP_M: f64 = 0.04;
/// Largest believable distance between a seen reference edge and where the layout puts it:
/// five standard deviations of the GPS drift, short of the 0.3 m of the shortest brick (the
/// edge before it, seen when the last brick missed). Four would refuse the edge seen from a fix
/// 0.2 m off along the run, and the brick would go down where the fix puts it, off its slot; a
/// whole UAV wall on seed 2 meets such a fix (`uavs_lay_their_whole_wall_and_keep_the_rule_seed_2`
/// in `tests/tests/trial.rs`).
pub const MAX_REFERENCE_SHIFT_M: f64 = 0.25;
/// Detections averaged for the drop pose update.
pub const OBSERVE_FRAMES: usize = 8;

/// One place-camera detection in the vehicle's estimated world frame (its GPS error included,
/// as the drop it aims is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// The reference edge: the run's start or the last brick's far end.
    pub edge_m: DVec3,
    /// A point on the run's centre line, where the detector measures it.
    pub line_m: Option<DVec3>,
    /// The run's heading.
    pub yaw_rad: f64,
}

impl Seen {
    /// The mean of several detections (headings on the circle); the line only if every one
    /// measured it.
    fn mean(samples: &[Seen]) -> Option<Seen> {
        let n = samples.len();
        if n == 0 {
            return None;
        }
        let edge_m = samples.iter().map(|s| s.edge_m).sum::<DVec3>() / n as f64;
        let line_m = samples
            .iter()
            .map(|s| s.line_m)
            .sum::<Option<DVec3>>()
            .map(|sum| sum / n as f64);
        let (sx, sy) = samples
            .iter()
            .fold((0.0, 0.0), |(x, y), s| (x + s.yaw_rad.cos(), y + s.yaw_rad.sin()));
        Some(Seen {
            edge_m,
            line_m,
            yaw_rad: sy.atan2(sx),
        })
    }
}

impl UavMachine {
    /// The place camera's detections of the reference, averaged into the drop pose.
    pub(super) fn observe(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
        kind: &TaskKind,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let side_period = self.camera_period("side");
        let Some(Stage::Observe { samples, elapsed }) = self.stages.front_mut() else {
            unreachable!("step dispatches only an Observe stage here");
        };
        *elapsed += dt;
        let TaskKind::Place {
            slot,
            reference,
            colour,
            ..
        } = kind
        else {
            return self.advance();
        };
        let (slot, reference, colour) = (*slot, *reference, *colour);
        if ctx.now >= self.next_frame {
            self.next_frame = ctx.now + side_period;
            if let Some(seen) = look_at_reference(ctx, agent, slot, reference, &est)? {
                samples.push(seen);
            }
        }
        let n = samples.len();
        if n >= OBSERVE_FRAMES || *elapsed > 4.0 {
            let found = Seen::mean(samples);
            self.plan_drop(ctx.world, ctx.layout, slot, reference, colour, found, est)?;
            return self.advance();
        }
        ctx.world.command_uav(
            agent,
            UavSetpoint::Position {
                p_m: est.p_m,
                yaw_rad: crate::bricks::brick_yaw(&est),
            },
        )?;
        Ok(StageResult::Running)
    }

    /// The drop pose update: the slot's nominal pose moved by how far the reference was seen
    /// from where the layout puts it ([`drop_shift`]), turned to the run's seen heading; then
    /// down, let go, up, looking at the reference all the way down.
    #[allow(clippy::too_many_arguments)]
    fn plan_drop(
        &mut self,
        world: &World,
        layout: &Layout,
        slot: SlotId,
        reference: PlaceReference,
        colour: Colour,
        seen: Option<Seen>,
        est: Frame,
    ) -> Result<(), SimError> {
        let s = layout.slot(slot);
        let DropShift {
            shift_m: shift,
            yaw_rad: yaw,
        } = drop_shift(world, layout, slot, reference, seen).unwrap_or(DropShift {
            shift_m: DVec2::ZERO,
            yaw_rad: s.pose.yaw_rad,
        });
        // Followed on the way down only where the detector measures the run's line: one that
        // fits its line on the last brick sees it worse from low down, beside the brick carried.
        let track = seen
            .and_then(|s| s.line_m)
            .map(|_| TrackedReference { slot, reference });
        let h = world.mission().bricks.get(colour).height_m;
        let drop = (s.pose.p_m.truncate() + shift)
            .extend(s.pose.p_m.z + h / 2.0 + RELEASE_GAP_M + self.model.gripper_offset_m);
        // The brick lies across the body: the body's heading is the run's plus a right angle.
        let run_yaw = yaw;
        let yaw = nearest_heading(yaw + std::f64::consts::FRAC_PI_2, crate::bricks::brick_yaw(&est));
        let corridor = est.p_m.z.max(drop.z + 1.0);
        let above = drop.truncate().extend(est.p_m.z);
        self.stages.insert(
            1,
            Stage::Fly {
                path: VecDeque::from(vec![above]),
                yaw,
                explore: false,
                elapsed: 0.0,
            },
        );
        // Settle over the drop first, then straight down into the channel: coming in at a slant,
        // the brick would catch the channel's side.
        self.stages.insert(
            2,
            Stage::Settle {
                to: above,
                yaw,
                still: 0.0,
                elapsed: 0.0,
                track,
            },
        );
        self.stages.insert(
            3,
            Stage::Settle {
                to: drop,
                yaw,
                still: 0.0,
                elapsed: 0.0,
                track,
            },
        );
        self.stages.insert(4, Stage::Release { elapsed: 0.0 });
        self.stages.insert(
            5,
            Stage::Check {
                drop,
                colour,
                top_z: s.pose.p_m.z + h / 2.0,
                yaw_rad: run_yaw,
                elapsed: 0.0,
                looks: 0,
                slipped: None,
            },
        );
        self.stages.insert(
            6,
            Stage::Fly {
                path: VecDeque::from(vec![drop.truncate().extend(corridor)]),
                yaw,
                explore: false,
                elapsed: 0.0,
            },
        );
        Ok(())
    }
}

/// The place camera's view of a placement's reference now, in the estimated frame; `None` when
/// it sees nothing or another kind of reference than the task names.
pub(super) fn look_at_reference(
    ctx: &mut Ctx<'_>,
    agent: &AgentId,
    slot: SlotId,
    reference: PlaceReference,
    est: &Frame,
) -> Result<Option<Seen>, SimError> {
    let s = ctx.layout.slot(slot);
    let target = PlaceTarget {
        wall: s.wall,
        run: s.run,
        layer: s.layer,
    };
    let cam = CameraId::new(agent, "side");
    let Some(d) = ctx.perception.place(ctx.world, &cam, target)? else {
        return Ok(None);
    };
    let expected = match reference {
        PlaceReference::Channel => EdgeKind::Channel,
        PlaceReference::LastBrick { .. } => EdgeKind::BrickEdge,
    };
    Ok((d.kind == expected).then(|| Seen {
        edge_m: est.transform_point(d.point_body_m),
        line_m: d.line_body_m.map(|l| est.transform_point(l)),
        yaw_rad: crate::bricks::brick_yaw(est) + d.yaw_body_rad,
    }))
}

/// How far to move a slot's nominal drop in the plane, and the run's heading as seen
/// ([`drop_shift`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropShift {
    pub shift_m: DVec2,
    pub yaw_rad: f64,
}

/// How far to move a slot's nominal drop, in the plane, and the run's heading, from what the
/// place camera saw. Along the run the shift follows the reference edge, so that the brick
/// abuts the last one; across it, the run's centre line where the detector measured it, else
/// the edge too. A reference seen farther from where the layout puts it than the position
/// estimate can be wrong is another edge (the brick before missed its slot): the layout's place
/// is trusted there instead. `None` when nothing was seen, or only such an edge and no line.
pub fn drop_shift(
    world: &World,
    layout: &Layout,
    slot: SlotId,
    reference: PlaceReference,
    seen: Option<Seen>,
) -> Option<DropShift> {
    let s = layout.slot(slot);
    let nominal_ref = nominal_reference(world, layout, s.wall, s.run, s.layer, reference);
    let seen = seen?;
    let by_edge = (seen.edge_m - nominal_ref).truncate();
    let shift = match (seen.line_m, layout.run(s.wall, s.run)) {
        // With the line measured, only the edge's place along the run is in question.
        // An edge too far along is another one: the layout's place along the run stands, the
        // line's across it still holds.
        (Some(line), Some(run)) => {
            let along = by_edge.dot(run.dir);
            let along = if along.abs() > MAX_REFERENCE_SHIFT_M {
                0.0
            } else {
                along
            };
            let across = run.dir.perp();
            run.dir * along + across * (line - nominal_ref).truncate().dot(across)
        }
        _ if by_edge.length() > MAX_REFERENCE_SHIFT_M => return None,
        _ => by_edge,
    };
    Some(DropShift {
        shift_m: shift,
        yaw_rad: seen.yaw_rad,
    })
}
