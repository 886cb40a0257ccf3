//! Where the UGV's gripper and chassis go: face targets for the deck and the drop with the grip
//! offset of the plate held, the wrist's wind-up forecast, the plate the arm camera sees in the
//! chassis frame, and the base poses from which the arm reaches a slot (or a pile plate) from
//! where the chassis stands.

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::geometry::{Pose2, wrap_angle};
use mason_planner::layout::{Layout, SlotId};
use mason_planner::mission::{AgentId, UgvModel};

use super::arm::{PICK_LIFT_FLOOR_M, lowered_heights};
use super::pick::{PICK_GRIP_HEIGHTS_M, PICK_LOOK_HEIGHTS_M};
use super::{FacePose, Target, UgvMachine};
use crate::convert::Frame;
use crate::onboard::Ctx;
use crate::perception::CameraId;
use crate::ugv::Ugv;
use crate::world::{SimError, World};

/// Space between the chassis' side and the wall's base when placing from alongside.
pub const ALONGSIDE_CLEARANCE_M: f64 = 0.05;
/// Spacing of the alongside base poses tried along the run, from 1 m short of the slot.
const ALONGSIDE_SHIFT_STEP_M: f64 = 0.1;
/// How many steps of [`ALONGSIDE_SHIFT_STEP_M`] past the first the alongside search goes.
const ALONGSIDE_SHIFTS: u32 = 20;
/// How far off its estimate a chassis may stand for [`reaches_from_here`] to hold.
const REACH_SLACK_M: f64 = 0.1;

impl UgvMachine {
    /// The gripper face targets for `to`, `up_m` above it, in the chassis frame, best first. The
    /// brick's centre goes where the target says; the face sits at the plate held, and either of
    /// two headings puts it there. Best is the one whose face the arm reaches at the target
    /// itself, then one that leaves the wrist room to turn (see [`UgvMachine::wrist_wind`]),
    /// then the one that keeps the heading the tool has: turning a long brick half a turn
    /// sweeps its ends round, into the deck or the chassis beside. Of two alike, the one that
    /// brings the face nearer the arm.
    pub(super) fn face_targets(
        &self,
        world: &World,
        agent: &AgentId,
        to: Target,
        up_m: f64,
    ) -> Result<Vec<FacePose>, SimError> {
        let u = world.ugv(agent)?;
        let arm = u.model.arm.mount_xyz_m.truncate();
        let base = u.arm_base(&Frame::IDENTITY);
        let base_yaw = crate::bricks::brick_yaw(&base);
        let tool = u.arm.tool();
        let tool_yaw = tool.x_axis.y.atan2(tool.x_axis.x) + base_yaw;
        let reaches = |face: DVec3, yaw: f64| {
            u.arm
                .solve_face_down(base.inverse_transform_point(face), yaw - base_yaw)
                .is_ok()
        };
        let centred = |centre: DVec3, yaw: f64, offset: DVec2| {
            let mut both: Vec<(DVec3, f64)> = [yaw, yaw + std::f64::consts::PI]
                .into_iter()
                .map(|y| {
                    (
                        centre - DVec2::from_angle(y).rotate(offset).extend(0.0),
                        wrap_angle(y),
                    )
                })
                .collect();
            // Held at its centre, the two are one face half a turn apart, and the second is
            // for a wrist that cannot turn on along the first.
            both.sort_by_key(|(face, y)| {
                // Wound to within half a turn of its stop, the wrist cannot turn on much.
                let wound = Self::wrist_wind(u, *face + DVec3::Z * up_m, *y)
                    .is_none_or(|w| w > u.arm.limit_rad - std::f64::consts::PI);
                (
                    !reaches(*face, *y),
                    wound,
                    wrap_angle(*y - tool_yaw).abs() > std::f64::consts::FRAC_PI_2,
                    (face.truncate().distance(arm) * 1e4) as i64,
                )
            });
            both
        };
        let base = match to {
            Target::Looked => self.looked.into_iter().map(|f| (f.p_m, f.yaw_rad)).collect(),
            Target::Drop => self
                .drop
                .map(|d| centred(d.p_m, d.yaw_rad, self.grip_offset))
                .unwrap_or_default(),
            Target::Deck(k) => {
                let colour = self.deck[k as usize].or(self.holding);
                let t = world.mission().bricks.get(colour.unwrap_or(Colour::Red));
                let slot = u.deck_slot(k, t.length_m, t.height_m);
                let top = slot.p_m + DVec3::Z * (t.height_m / 2.0);
                centred(top, crate::bricks::brick_yaw(&slot), self.grip_offset)
            }
        };
        Ok(base
            .into_iter()
            .map(|(p, yaw)| FacePose {
                p_m: p + DVec3::Z * up_m,
                yaw_rad: yaw,
            })
            .collect())
    }

    /// How far round the last joint would be after a straight move to `face` along `yaw`
    /// (chassis frame); `None` if the arm cannot make that move. The wrist stops a whole turn
    /// either way from zero, and a line move cannot pass a stop: the less it is wound, the more
    /// room the moves after have.
    pub(super) fn wrist_wind(u: &Ugv, face: DVec3, yaw: f64) -> Option<f64> {
        let base = u.arm_base(&Frame::IDENTITY);
        let line = [(
            base.inverse_transform_point(face),
            yaw - crate::bricks::brick_yaw(&base),
        )];
        u.arm
            .plan_face_down_path(&line, crate::world::ARM_LINE_STEP_M, u.magnet.held.is_none())
            .ok()
            .map(|path| path.back().map_or(u.arm.q_rad[5], |q| q[5]).abs())
    }
}

/// The plate the arm camera sees: its centre on the plate's surface and its heading, both in
/// the chassis frame, from the blob's centre, the depth its area gives, and its axis.
pub(super) fn locate_plate(
    ctx: &mut Ctx<'_>,
    agent: &AgentId,
    colour: Colour,
    chassis: &Frame,
) -> Result<Option<FacePose>, SimError> {
    let cam_id = CameraId::new(agent, "arm");
    let Some(d) = ctx.perception.pick(ctx.world, &cam_id, Some(colour))? else {
        return Ok(None);
    };
    let (cam, optical) = ctx.world.camera(&cam_id)?;
    let plate = ctx.world.mission().bricks.get(colour).largest_plate_area_m2();
    let z = cam.fx_px * (plate / d.area_px.max(1.0)).sqrt();
    let at = |px: DVec2| chassis.inverse_transform_point(optical.transform_point(cam.ray(px) * z));
    let axis = DVec2::from_angle(d.yaw_deg.to_radians()) * 30.0;
    let a = at(d.centre_px - axis);
    let b = at(d.centre_px + axis);
    let yaw = (b - a).truncate().to_angle();
    Ok(Some(FacePose {
        p_m: at(d.centre_px),
        yaw_rad: yaw,
    }))
}

/// What decides whether the arm reaches a slot from a chassis pose: the other runs of its wall
/// (the chassis must keep clear of them) and the arm's solutions at the brick's top and 0.2 m
/// over it, pointing down along the slot.
struct SlotReach<'a> {
    model: &'a UgvModel,
    others: Vec<&'a mason_planner::layout::Run>,
    dh: [mason_planner::kinematics::DhRow; 6],
    top: DVec3,
    yaw_rad: f64,
    limit_rad: f64,
}

impl<'a> SlotReach<'a> {
    fn new(
        world: &'a World,
        model: &'a UgvModel,
        slot: SlotId,
    ) -> Option<(Self, &'a mason_planner::layout::Run)> {
        let layout: &Layout = world.layout();
        let s = layout.slot(slot);
        let run = layout.run(s.wall, s.run)?;
        let h = world.mission().bricks.get(s.colour).height_m;
        let reach = SlotReach {
            model,
            others: layout
                .runs
                .iter()
                .filter(|r| r.wall == s.wall && r.number != run.number)
                .collect(),
            dh: model.arm.dh.clone().try_into().ok()?,
            top: s.pose.p_m + DVec3::Z * (h / 2.0),
            yaw_rad: s.pose.yaw_rad,
            limit_rad: model.arm.joint_limit_deg.to_radians(),
        };
        Some((reach, run))
    }

    fn reaches(&self, chassis: &Pose2, face: DVec3) -> bool {
        let solve = |at: DVec3| {
            mason_planner::reach::solve(&self.dh, self.model, chassis, at, self.yaw_rad, self.limit_rad)
                .is_some()
        };
        mason_planner::reach::clear_of_runs(self.model, chassis, self.others.iter().copied())
            && solve(face + DVec3::Z * 0.2)
            && solve(face)
    }

    /// The arm reaches the brick held `grip_offset_m` off its centre: by either end plate.
    fn reaches_slot(&self, chassis: &Pose2, axis: DVec3, grip_offset_m: f64) -> bool {
        if grip_offset_m < 1e-6 {
            return self.reaches(chassis, self.top);
        }
        [self.top + axis * grip_offset_m, self.top - axis * grip_offset_m]
            .iter()
            .any(|e| self.reaches(chassis, *e))
    }
}

/// Where the UGV stands to place a brick: a chassis pose from which the arm reaches the slot,
/// and the free point it is driven to that pose from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    pub chassis: Pose2,
    pub entry_m: DVec2,
}

/// A chassis pose from which the arm reaches the slot, and the free point it is driven to
/// from ([`BasePose`]). A brick held by its centre is placed facing the wall (the outer side of the L first, the
/// slot ahead or 0.2 m to either side); one held `grip_offset_m` off centre (the orange brick by an
/// end plate) is placed from alongside the run, driven in straight from beyond its far end.
///
/// `overhang_m`: how far the bricks on the deck stand out past the chassis' left and right
/// sides. Alongside the run, the chassis keeps that much further off it on the run's side.
pub fn base_pose(
    world: &World,
    model: &UgvModel,
    slot: SlotId,
    grip_offset_m: f64,
    overhang_m: [f64; 2],
) -> Option<BasePose> {
    let (reach, run) = SlotReach::new(world, model, slot)?;
    let s = world.layout().slot(slot);
    let along = (s.start_m + s.end_m) / 2.0;
    let side = run.dir.perp();
    let outer = if reach
        .others
        .iter()
        .any(|r| (r.footprint().centre_m - run.start_m.truncate()).dot(side) > 0.0)
    {
        -1.0
    } else {
        1.0
    };
    let axis = run.dir.extend(0.0);
    if grip_offset_m < 1e-6 {
        let standoff = run.width_m / 2.0 + mason_planner::reach::BASE_CLEARANCE_M + model.size_m.x / 2.0;
        for sign in [outer, -outer] {
            for shift in [0.0, -0.2, 0.2] {
                let p = run.start_m.truncate() + run.dir * (along + shift) + side * (sign * standoff);
                let chassis = Pose2::new(p, (-side * sign).to_angle());
                if reach.reaches(&chassis, reach.top) {
                    return Some(BasePose {
                        chassis,
                        entry_m: p - DVec2::from_angle(chassis.yaw_rad) * 1.5,
                    });
                }
            }
        }
        return None;
    }
    // Alongside, heading back towards the run's start, the arm beside one end plate; near a
    // corner, a little further out, to keep clear of the run it meets. Of the shifts along the run
    // from which the arm reaches, the middle of the longest stretch: the first one found is at
    // the edge of the reach, and the GPS error of the pose driven to then puts the slot out of it.
    for sign in [outer, -outer] {
        for extra in [0.0, 0.05, 0.1] {
            // Heading back towards the run's start, the run is on the chassis' left on the
            // outer side (`sign` 1).
            let overhang = if sign > 0.0 { overhang_m[0] } else { overhang_m[1] };
            let lateral = run.width_m / 2.0 + ALONGSIDE_CLEARANCE_M + extra + overhang + model.size_m.y / 2.0;
            let at = |k: u32| {
                let shift = -1.0 + ALONGSIDE_SHIFT_STEP_M * f64::from(k);
                let p = run.start_m.truncate() + run.dir * (along + shift) + side * (sign * lateral);
                (shift, Pose2::new(p, (-run.dir).to_angle()))
            };
            let reached: Vec<bool> = (0..=ALONGSIDE_SHIFTS)
                .map(|k| reach.reaches_slot(&at(k).1, axis, grip_offset_m))
                .collect();
            if let Some(k) = middle_of_longest_stretch(&reached) {
                let (shift, chassis) = at(k);
                let beyond = run.length_m - (along + shift) + 2.0;
                return Some(BasePose {
                    chassis,
                    entry_m: chassis.p_m + run.dir * beyond,
                });
            }
        }
    }
    None
}

/// Whether the arm reaches the slot from where the chassis stands, and still would were the
/// chassis `REACH_SLACK_M` off in any direction (the estimate's GPS error): then a place there
/// needs no drive, after one beside it on the same run.
pub fn reaches_from_here(
    world: &World,
    model: &UgvModel,
    slot: SlotId,
    grip_offset_m: f64,
    chassis: &Pose2,
) -> bool {
    let Some((reach, run)) = SlotReach::new(world, model, slot) else {
        return false;
    };
    let axis = run.dir.extend(0.0);
    within_slack(chassis, |c| reach.reaches_slot(c, axis, grip_offset_m))
}

/// Whether `holds` for the chassis where it stands and `REACH_SLACK_M` off it in each of four
/// directions (the estimate's GPS error).
fn within_slack(chassis: &Pose2, holds: impl Fn(&Pose2) -> bool) -> bool {
    [DVec2::ZERO, DVec2::X, -DVec2::X, DVec2::Y, -DVec2::Y]
        .iter()
        .all(|d| holds(&Pose2::new(chassis.p_m + *d * REACH_SLACK_M, chassis.yaw_rad)))
}

/// Whether the arm takes a pile brick's plate, whose top is at `plate_top`, from where the
/// chassis stands, and still would were the chassis `REACH_SLACK_M` off in any direction: it
/// looks from one of the heights the pick's look tries and reaches each height of the grip.
pub fn picks_from_here(model: &UgvModel, plate_top: DVec3, yaw_rad: f64, chassis: &Pose2) -> bool {
    let Ok(dh) = <[mason_planner::kinematics::DhRow; 6]>::try_from(model.arm.dh.clone()) else {
        return false;
    };
    let limit = model.arm.joint_limit_deg.to_radians();
    within_slack(chassis, |c| {
        let solves = |h: &f64| {
            mason_planner::reach::solve(&dh, model, c, plate_top + DVec3::Z * *h, yaw_rad, limit).is_some()
        };
        // The arm stage lowers a height it cannot reach, 5 cm at a time, down to 15 cm.
        let lowered = |up: &f64| lowered_heights(*up, PICK_LIFT_FLOOR_M.min(*up)).any(|h| solves(&h));
        PICK_LOOK_HEIGHTS_M.iter().any(solves) && PICK_GRIP_HEIGHTS_M.iter().all(lowered)
    })
}

/// The index in the middle of the longest run of `true` in `flags` (the first such run when two
/// are as long).
fn middle_of_longest_stretch(flags: &[bool]) -> Option<u32> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for (k, f) in flags.iter().chain([&false]).enumerate() {
        match (f, start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                if best.is_none_or(|(b0, b1)| k - a > b1 - b0) {
                    best = Some((a, k));
                }
                start = None;
            }
            _ => {}
        }
    }
    best.map(|(a, b)| ((a + b - 1) / 2) as u32)
}

#[cfg(test)]
mod tests {
    use super::middle_of_longest_stretch;
    use crate::convert::Frame;
    use crate::magnet::Held;
    use crate::onboard::ugv::UgvMachine;
    use crate::world::{ARM_LINE_STEP_M, World};
    use glam::DVec3;
    use mason_planner::mission::{AgentId, Mission};

    #[test]
    fn the_wrist_forecast_goes_by_the_magnet_not_by_the_last_move() {
        let mut world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let agent = AgentId::new("ugv1");
        let base = world.ugv(&agent).unwrap().arm_base(&Frame::IDENTITY);
        let base_yaw = crate::bricks::brick_yaw(&base);
        let at = DVec3::new(0.5, 0.1, 0.0);
        let arm = &world.ugv(&agent).unwrap().arm;
        // The wrist wound a whole turn, within 0.5 rad of its stop.
        let (yaw, q) = (0..64)
            .map(|i| f64::from(i) * 0.1)
            .find_map(|yaw| {
                let mut q = arm.solve_face_down(at, yaw).ok()?;
                q[5] = mason_planner::geometry::wrap_angle(q[5]) - std::f64::consts::TAU;
                (q[5] > -arm.limit_rad && q[5] < -arm.limit_rad + 0.5).then_some((yaw, q))
            })
            .expect("some heading winds the wrist near its stop");
        let brick = world.bricks().first().map(|b| b.id).expect("bricks");
        let u = world.ugv_mut(&agent).unwrap();
        u.arm.q_rad = q;
        // The last move was made empty-handed; since then the magnet took a brick.
        u.magnet.held = Some(Held {
            brick,
            plate: 0,
            joint: rapier3d::prelude::ImpulseJointHandle::invalid(),
            local: Frame::IDENTITY,
        });
        let line = |to: f64| [(at, to)];
        let plan = |to: f64, free: bool| {
            let arm = &world.ugv(&agent).unwrap().arm;
            arm.plan_face_down_path(&line(to), ARM_LINE_STEP_M, free)
                .ok()
                .map(|p| p.back().map_or(arm.q_rad[5], |q| q[5]).abs())
        };
        let mut differs = false;
        for to in [yaw + 1.0, yaw - 1.0] {
            let forecast = UgvMachine::wrist_wind(
                world.ugv(&agent).unwrap(),
                base.transform_point(at),
                to + base_yaw,
            );
            assert_eq!(forecast, plan(to, false), "turning to {to}");
            differs |= plan(to, true) != plan(to, false);
        }
        assert!(differs, "an empty gripper would have unwound the wrist");
    }

    #[test]
    fn the_alongside_pose_is_taken_from_the_middle_of_the_reach() {
        assert_eq!(middle_of_longest_stretch(&[]), None);
        assert_eq!(middle_of_longest_stretch(&[false, false]), None);
        assert_eq!(middle_of_longest_stretch(&[false, true, false]), Some(1));
        // The longer stretch wins, and its middle (rounded down) is taken.
        assert_eq!(
            middle_of_longest_stretch(&[true, false, true, true, true, true, false]),
            Some(3)
        );
        // A stretch that runs to the end.
        assert_eq!(middle_of_longest_stretch(&[false, true, true, true]), Some(2));
        // Two as long: the first.
        assert_eq!(
            middle_of_longest_stretch(&[true, true, false, true, true]),
            Some(0)
        );
    }
}
