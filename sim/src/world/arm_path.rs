//! The ways the UGV's arm takes between two gripper poses: an arc round its base axis, and the
//! check that a held brick keeps clear of the chassis and the bricks on its deck.

use glam::{DQuat, DVec2, DVec3};
use mason_planner::geometry::{Rect, wrap_angle};

use crate::convert::Frame;
use crate::ugv::ArmError;
use crate::ugv::arm::{Arm, swing_points};

/// How far from the arm's base axis the point a move goes round it through is pushed.
pub const ARM_VIA_RADIUS_M: f64 = 0.4;
/// The arc an arm move takes round its base axis keeps at least this far from it.
pub const ARM_DETOUR_RADIUS_M: f64 = 0.3;
/// Largest turn about the base axis between the points of that arc.
const ARM_ARC_STEP_RAD: f64 = 0.15;
/// Steps down in height of the points over a target that an arm move tries to go straight to.
pub const ARM_RAMP_STEP_M: f64 = 0.05;
/// Steps up in height of the higher ways across an arm move tries, and how many.
pub const ARM_LIFT_STEP_M: f64 = 0.1;
pub const ARM_LIFTS: u32 = 6;
/// Height a held brick keeps above the chassis and the bricks near it while it moves across
/// them.
pub const ARM_HELD_CLEARANCE_M: f64 = 0.02;
/// How much of a held brick's footprint, on every side, may pass over a neighbour lower than
/// it should on the way down to its target: a brick let go beside another within the GPS error.
pub const ARM_HELD_SIDE_SLACK_M: f64 = 0.03;
/// The way down to a target is the part of a path whose face stays within this distance of the
/// target in plan; only there is the footprint taken [`ARM_HELD_SIDE_SLACK_M`] short. Across
/// the wall, a slack that let an orange brick's edge pass 2 cm into a red one it swung past
/// knocked the red off (test `a_held_brick_swung_past_a_laid_neighbour_keeps_its_whole_footprint_clear`).
pub const ARM_HELD_SLACK_NEAR_M: f64 = 0.05;
/// Bricks whose centre is within this distance of the chassis centre in plan are obstacles to
/// a held brick: the arm's reach and the longest brick's length.
pub const ARM_SWEEP_RADIUS_M: f64 = 3.0;

/// The points of an arc at height `z_m` round the arm's base axis, from `from` (face yaw
/// `from_yaw`) to `to` (face yaw `to_yaw`), both in the base frame: the angle about the axis, the
/// distance from it (never under [`ARM_DETOUR_RADIUS_M`]) and the face's yaw change evenly. The
/// first point is past `from`; the last is over `to`.
pub(super) fn arc_round_axis(
    from: DVec2,
    from_yaw: f64,
    to: DVec2,
    to_yaw: f64,
    z_m: f64,
) -> Vec<(DVec3, f64)> {
    let (a0, a1) = (from.to_angle(), to.to_angle());
    let turn = wrap_angle(a1 - a0);
    let dyaw = wrap_angle(to_yaw - from_yaw);
    let (r0, r1) = (from.length(), to.length());
    let n = ((turn.abs() / ARM_ARC_STEP_RAD).ceil() as usize).max(1);
    (1..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let r = if k == n {
                r1
            } else {
                (r0 + (r1 - r0) * t).max(ARM_DETOUR_RADIUS_M)
            };
            (
                (DVec2::from_angle(a0 + turn * t) * r).extend(z_m),
                from_yaw + dyaw * t,
            )
        })
        .collect()
}

/// The joints of a way for the face from `from` to `to` (each a point and the face's yaw, in the
/// arm's base frame): straight up to `z_m`, one straight joint-space swing to over `to` that
/// keeps the face down ([`Arm::swing_targets`]), and straight down. `None` where every swing
/// there would carry a held brick through what `sweep` keeps it out of (as
/// [`HeldSweep::clear`], with `soft`); an error where the arm reaches no swing at all.
pub(super) fn swing_way(
    arm: &Arm,
    sweep: Option<&HeldSweep>,
    base: &Frame,
    from: (DVec3, f64),
    to: (DVec3, f64),
    z_m: f64,
    soft: bool,
) -> Result<Option<Vec<[f64; 6]>>, ArmError> {
    let step = super::ARM_LINE_STEP_M;
    let wrist_free = sweep.is_none();
    let lifted = (from.0.truncate().extend(z_m), from.1);
    let up: Vec<[f64; 6]> = if from.0.z < z_m - 1e-3 {
        arm.plan_face_down_path_from(&arm.q_rad, &[lifted], step, wrist_free)?
            .into()
    } else {
        Vec::new()
    };
    let start = up.last().copied().unwrap_or(arm.q_rad);
    let over = to.0.truncate().extend(z_m);
    let targets = arm.swing_targets(&start, over, to.1);
    if targets.is_empty() {
        return Err(ArmError::Unreachable { target_m: over });
    }
    // A swing may bow up between its ends, never down: below them it could carry a held
    // brick into the ground or the bricks it passes over, unchecked where nothing is held.
    let lowest = arm.tool_at(&start).w_axis.z.min(z_m) - 1e-3;
    let mut last = None;
    for target in targets {
        let swing = swing_points(&start, &target);
        // The face at each point of the swing, and its yaw.
        let swung: Vec<(DVec3, f64)> = swing
            .iter()
            .map(|q| {
                let tool = arm.tool_at(q);
                (tool.w_axis.truncate(), tool.x_axis.y.atan2(tool.x_axis.x))
            })
            .collect();
        if swung.iter().any(|(p, _)| p.z < lowest) {
            continue;
        }
        let down: Vec<[f64; 6]> = if to.0.z < z_m - 1e-3 {
            match arm.plan_face_down_path_from(&target, &[to], step, false) {
                Ok(d) => d.into(),
                Err(e) => {
                    last = Some(e);
                    continue;
                }
            }
        } else {
            Vec::new()
        };
        if let Some(sweep) = sweep {
            let mut faces: Vec<(DVec3, f64)> = Vec::new();
            if !up.is_empty() {
                faces.push(lifted);
            }
            faces.extend(swung);
            if !down.is_empty() {
                faces.push(to);
            }
            if !sweep.clear(base, from.0, from.1, &faces, soft) {
                continue;
            }
        }
        return Ok(Some(up.into_iter().chain(swing).chain(down).collect()));
    }
    match last {
        Some(e) => Err(e),
        None => Ok(None),
    }
}

/// A brick held by the UGV's arm, and what it must keep above, in the chassis frame: the chassis
/// body and the bricks near it, each a footprint and the height of its top (every one taken as
/// standing on what is below it).
pub(super) struct HeldSweep {
    /// The brick in the tool frame.
    pub(super) local: Frame,
    pub(super) size_m: DVec3,
    pub(super) obstacles: Vec<Obstacle>,
}

/// Something a held brick is not carried through.
pub(super) struct Obstacle {
    pub(super) footprint: Rect,
    pub(super) top_m: f64,
    /// A brick laid on a wall, which a touch knocks off: never passed through. The chassis and
    /// the bricks on the deck or in a pile may be, when no other way is in reach.
    pub(super) hard: bool,
}

impl Obstacle {
    /// A brick of `size_m` at `frame` (chassis frame), tilted or not: its footprint, and its
    /// top from the highest of its corners.
    pub(super) fn brick(frame: &Frame, size_m: DVec3, hard: bool) -> Self {
        let half = size_m / 2.0;
        let axes = glam::DMat3::from_quat(frame.q);
        let up = axes.x_axis.z.abs() * half.x + axes.y_axis.z.abs() * half.y + axes.z_axis.z.abs() * half.z;
        Self {
            footprint: Rect::new(
                frame.p_m.truncate(),
                size_m.truncate(),
                crate::bricks::brick_yaw(frame),
            ),
            top_m: frame.p_m.z + up,
            hard,
        }
    }
}

impl HeldSweep {
    /// Whether the brick stays above every obstacle it passes over (the hard ones only, unless
    /// `soft`) while the face goes from `from` (yaw `from_yaw`) through `path`, both in the arm's
    /// base frame `base` (chassis frame), as [`crate::ugv::Arm::move_face_down_path`] moves it.
    /// A move only straight up or down over one point is not checked: that is how a brick goes
    /// onto and off its deck fixture or the wall. The brick's footprint is taken
    /// [`ARM_HELD_SIDE_SLACK_M`] short on every side on the way down to the target
    /// ([`ARM_HELD_SLACK_NEAR_M`]), so that a neighbour in its layer a few centimetres off does
    /// not bar the way down beside it, and whole elsewhere. An obstacle the brick is already on or beside at `from` may
    /// be passed over at that height, not lower.
    pub(super) fn clear(
        &self,
        base: &Frame,
        from: DVec3,
        from_yaw: f64,
        path: &[(DVec3, f64)],
        soft: bool,
    ) -> bool {
        let start = self.at(base, from, from_yaw, ARM_HELD_SIDE_SLACK_M);
        let floors: Vec<f64> = self
            .obstacles
            .iter()
            .map(|o| {
                let below = if start.1 < o.top_m + ARM_HELD_CLEARANCE_M && o.footprint.overlaps(&start.0) {
                    start.1 - 1e-3
                } else {
                    o.top_m + ARM_HELD_CLEARANCE_M
                };
                if o.hard || soft { below } else { f64::NEG_INFINITY }
            })
            .collect();
        // A move that is only straight down or up over one point: onto or off a fixture or
        // the wall.
        let only_vertical = match path {
            [(p1, yaw)] => {
                p1.truncate().distance(from.truncate()) < 0.01 && wrap_angle(yaw - from_yaw).abs() < 0.01
            }
            _ => false,
        };
        let target = path.last().map_or(from, |(p, _)| *p).truncate();
        let (mut p0, mut y0) = (from, from_yaw);
        for &(p1, yaw) in path {
            let dyaw = wrap_angle(yaw - y0);
            if !only_vertical {
                let n = ((p1.distance(p0) / super::ARM_LINE_STEP_M).ceil() as usize).max(1);
                for k in 1..=n {
                    let t = k as f64 / n as f64;
                    let face = p0.lerp(p1, t);
                    let slack = if face.truncate().distance(target) <= ARM_HELD_SLACK_NEAR_M {
                        ARM_HELD_SIDE_SLACK_M
                    } else {
                        0.0
                    };
                    let (footprint, bottom) = self.at(base, face, y0 + dyaw * t, slack);
                    if self
                        .obstacles
                        .iter()
                        .zip(&floors)
                        .any(|(o, floor)| bottom < *floor && o.footprint.overlaps(&footprint))
                    {
                        return false;
                    }
                }
            }
            (p0, y0) = (p1, y0 + dyaw);
        }
        true
    }

    /// The brick's footprint, `slack_m` short on every side, and the height of its bottom with
    /// the face at `face` (yaw `yaw`) in the arm's base frame `base`.
    fn at(&self, base: &Frame, face: DVec3, yaw: f64, slack_m: f64) -> (Rect, f64) {
        let face = base.compose(&Frame::new(
            face,
            DQuat::from_rotation_z(yaw) * DQuat::from_rotation_x(std::f64::consts::PI),
        ));
        let brick = face.compose(&self.local);
        (
            Rect::new(
                brick.p_m.truncate(),
                self.size_m.truncate() - DVec2::splat(2.0 * slack_m),
                crate::bricks::brick_yaw(&brick),
            ),
            brick.p_m.z - self.size_m.z / 2.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arc_goes_round_the_base_axis_not_through_it() {
        // From one side of the base to the other: a straight line would pass over the axis.
        let (from, to) = (DVec2::new(0.0, -0.23), DVec2::new(0.05, 0.6));
        let arc = arc_round_axis(from, 0.0, to, 1.0, 0.5);
        assert!(arc.len() > 5, "{}", arc.len());
        for (p, _) in &arc[..arc.len() - 1] {
            assert!(p.truncate().length() >= ARM_DETOUR_RADIUS_M - 1e-9, "{p}");
            assert!((p.z - 0.5).abs() < 1e-12);
        }
        let (last, yaw) = arc[arc.len() - 1];
        assert!(last.truncate().distance(to) < 1e-9, "{last}");
        assert!((yaw - 1.0).abs() < 1e-9);
        // Every step turns the same way about the axis (the shorter way: 175 degrees
        // anticlockwise, by the front), by no more than the step.
        for w in arc.windows(2) {
            let turn = wrap_angle(w[1].0.truncate().to_angle() - w[0].0.truncate().to_angle());
            assert!(turn > 0.0 && turn <= ARM_ARC_STEP_RAD + 1e-9, "{turn}");
        }
        assert!(
            arc.iter()
                .any(|(p, _)| p.x > ARM_DETOUR_RADIUS_M - 1e-9 && p.y.abs() < 0.1)
        );
    }

    #[test]
    fn a_brick_standing_on_end_reaches_higher_than_one_lying() {
        let size = DVec3::new(1.2, 0.2, 0.2);
        let lying = Obstacle::brick(
            &Frame::new(DVec3::new(1.0, 0.0, 0.1), DQuat::IDENTITY),
            size,
            true,
        );
        assert!((lying.top_m - 0.2).abs() < 1e-9, "{}", lying.top_m);
        let on_end = Frame::new(
            DVec3::new(1.0, 0.0, 0.6),
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
        );
        let standing = Obstacle::brick(&on_end, size, false);
        assert!((standing.top_m - 1.2).abs() < 1e-9, "{}", standing.top_m);
        assert!(!standing.hard && lying.hard);
    }

    fn sweep() -> HeldSweep {
        // A 1.2 m brick held by its centre under a face-down tool (the tool's z points out of
        // the face, down); a 1 m by 0.7 m chassis 0.4 m high, with a brick on its deck.
        HeldSweep {
            local: Frame::new(DVec3::new(0.0, 0.0, 0.1), DQuat::IDENTITY),
            size_m: DVec3::new(1.2, 0.2, 0.2),
            obstacles: vec![
                Obstacle {
                    footprint: Rect::new(DVec2::ZERO, DVec2::new(1.0, 0.7), 0.0),
                    top_m: 0.4,
                    hard: false,
                },
                Obstacle {
                    footprint: Rect::new(DVec2::new(0.3, 0.23), DVec2::new(0.3, 0.2), 0.0),
                    top_m: 0.6,
                    hard: false,
                },
                // A wall's run beside the chassis, two layers high.
                Obstacle {
                    footprint: Rect::new(DVec2::new(1.2, -1.0), DVec2::new(0.2, 1.0), 0.0),
                    top_m: 0.4,
                    hard: true,
                },
            ],
        }
    }

    #[test]
    fn a_held_brick_is_carried_over_the_chassis_its_deck_and_the_wall_not_through_them() {
        let s = sweep();
        let base = Frame::IDENTITY;
        let clear = |from: DVec3, path: &[(DVec3, f64)], soft: bool| s.clear(&base, from, 0.0, path, soft);
        // Out in front at 0.5 m (the brick's bottom at 0.3 m), back over the deck at 1 m.
        let front = DVec3::new(1.3, 0.0, 0.5);
        let over_deck = DVec3::new(0.0, 0.0, 1.0);
        // Straight there: the brick comes over the chassis before it is higher than the deck.
        assert!(!clear(front, &[(over_deck, 0.0)], true));
        // The chassis is soft: passable when nothing else is.
        assert!(clear(front, &[(over_deck, 0.0)], false));
        // Up first, then across: clear.
        assert!(clear(
            front,
            &[(front.truncate().extend(1.0), 0.0), (over_deck, 0.0)],
            true
        ));
        // Low beside the chassis, wholly outside it: clear.
        let beside = DVec3::new(0.0, 1.0, 0.3);
        assert!(clear(beside, &[(DVec3::new(0.5, 1.0, 0.3), 0.0)], true));
        // Along the chassis over the deck brick: clear just above its top, not just below.
        let along = |z: f64| (DVec3::new(-0.5, 0.23, z), [(DVec3::new(0.5, 0.23, z), 0.0)]);
        let (from, path) = along(0.85);
        assert!(clear(from, &path, true));
        let (from, path) = along(0.8);
        assert!(!clear(from, &path, true));
        // Across above the wall's run, then down into it: the way down is checked too.
        let high = DVec3::new(1.2, 0.5, 1.0);
        let into = [
            (DVec3::new(1.2, -1.0, 1.0), 0.0),
            (DVec3::new(1.2, -1.0, 0.5), 0.0),
        ];
        assert!(!clear(high, &into, false));
        // Straight down onto a fixture is how a brick is stowed: not checked.
        assert!(clear(over_deck, &[(DVec3::new(0.0, 0.0, 0.6), 0.0)], true));
        // Across the wall's run below its top: never, soft or not; above it: clear.
        let across = |z: f64| (DVec3::new(1.2, 0.5, z), [(DVec3::new(1.2, -1.0, z), 0.0)]);
        let (from, path) = across(0.5);
        assert!(!clear(from, &path, false));
        let (from, path) = across(0.7);
        assert!(clear(from, &path, true));
        // Resting on the run's top already (a brick just laid beside it): along it at that
        // height, yes; lower, no.
        let on_top = DVec3::new(1.2, -1.0, 0.6);
        assert!(clear(on_top, &[(DVec3::new(1.2, -0.5, 0.6), 0.0)], true));
        assert!(!clear(on_top, &[(DVec3::new(1.2, -0.5, 0.55), 0.0)], true));
    }

    #[test]
    fn a_held_brick_swung_past_a_laid_neighbour_keeps_its_whole_footprint_clear() {
        // A 1.8 m brick held by its centre; a laid 0.2 m brick whose top is 0.1 m above the held
        // brick's bottom, its side 2 cm inside the held brick's path.
        let s = HeldSweep {
            local: Frame::new(DVec3::new(0.0, 0.0, 0.1), DQuat::IDENTITY),
            size_m: DVec3::new(1.8, 0.2, 0.2),
            obstacles: vec![Obstacle {
                footprint: Rect::new(DVec2::new(1.0, 0.18), DVec2::new(0.2, 0.2), 0.0),
                top_m: 0.8,
                hard: true,
            }],
        };
        let base = Frame::IDENTITY;
        // Along its length past the neighbour, far from where it goes down: the 2 cm overlap
        // bars the way.
        let from = DVec3::new(-0.5, 0.0, 0.8);
        let past = [(DVec3::new(2.5, 0.0, 0.8), 0.0)];
        assert!(!s.clear(&base, from, 0.0, &past, false));
        // Going down beside it, over the target: the GPS error's slack lets it by.
        let target = DVec3::new(1.0, 0.0, 0.75);
        let down = [(DVec3::new(1.0, 0.0, 0.8), 0.0), (target, 0.0)];
        assert!(s.clear(&base, DVec3::new(1.0, 0.0, 1.2), 0.0, &down, false));
        // Wholly clear of it: clear along the same line.
        let beside = [(DVec3::new(2.5, -0.1, 0.8), 0.0)];
        assert!(s.clear(&base, DVec3::new(-0.5, -0.1, 0.8), 0.0, &beside, false));
    }

    #[test]
    fn a_swing_rises_goes_round_the_base_axis_and_comes_down_clear_of_what_stands_in_its_way() {
        let mut arm = Arm::new(&mason_planner::mission::husky_ur5().arm).unwrap();
        let from = (DVec3::new(0.0, -0.23, 0.3), 0.0);
        let to = (DVec3::new(0.34, 0.59, 0.1), 0.0);
        arm.q_rad = arm.solve_face_down(from.0, from.1).unwrap();
        let base = Frame::IDENTITY;
        let joints = swing_way(&arm, None, &base, from, to, 0.45, true)
            .unwrap()
            .unwrap();
        let faces: Vec<DVec3> = joints.iter().map(|q| arm.tool_at(q).w_axis.truncate()).collect();
        // Straight up to 0.45 m, ...
        let rise = faces
            .iter()
            .position(|p| p.truncate().distance(from.0.truncate()) > 1e-6)
            .unwrap();
        assert!(
            rise > 0 && (faces[rise - 1].z - 0.45).abs() < 1e-6,
            "{:?}",
            &faces[..rise]
        );
        // ... round the axis, never lower than it set off, ...
        let over = faces
            .iter()
            .position(|p| p.truncate().distance(to.0.truncate()) < 1e-6)
            .unwrap();
        assert!(faces[rise..over].iter().all(|p| p.z > 0.45 - 1e-6));
        // ... and straight down onto the drop.
        assert!((faces[over].z - 0.45).abs() < 1e-6, "{}", faces[over]);
        assert!(
            faces[over..]
                .iter()
                .all(|p| p.truncate().distance(to.0.truncate()) < 1e-6)
        );
        assert!(faces[faces.len() - 1].distance(to.0) < 1e-6);
        // A held brick: a column as high as the swing, where it passes, bars it; one lower
        // does not.
        let mid = faces[(rise + over) / 2];
        let column = |top_m: f64| HeldSweep {
            local: Frame::new(DVec3::new(0.0, 0.0, 0.1), DQuat::IDENTITY),
            size_m: DVec3::new(0.3, 0.2, 0.2),
            obstacles: vec![Obstacle {
                footprint: Rect::new(mid.truncate(), DVec2::splat(0.2), 0.0),
                top_m,
                hard: true,
            }],
        };
        let swing = |sweep: &HeldSweep| swing_way(&arm, Some(sweep), &base, from, to, 0.45, true).unwrap();
        assert!(swing(&column(0.7)).is_none());
        assert!(swing(&column(0.1)).is_some());
    }
}
