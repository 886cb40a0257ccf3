//! The plan of each UAV task: the stages it goes through, from the transit in its corridor to
//! the last stage, and the heights it flies them at.

use std::collections::VecDeque;

use glam::{DVec2, DVec3};
use mason_planner::messages::TaskKind;
use mason_planner::mission::AgentId;

use super::RELEASE_GAP_M;
use super::pick::ALIGN_HEIGHT_M;
use super::{Stage, UavMachine};
use crate::onboard::shared::nearest_heading;
use crate::world::{SimError, World};

/// Height of the down camera above a plate when the alignment starts.
pub const APPROACH_HEIGHT_M: f64 = 1.6;
/// Height of the gripper face above the slot's top while the place camera observes.
pub const OBSERVE_HEIGHT_M: f64 = 1.0;
/// The points of a transit: up to the corridor over the start, across, down over the target.
pub(super) const TRANSIT_POINTS: usize = 3;

impl UavMachine {
    /// Plans a task.
    pub fn start(&mut self, world: &mut World, agent: &AgentId, kind: &TaskKind) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.slipped_at = None;
        self.look = None;
        let est = Self::estimate(world, agent)?;
        let here = est.p_m;
        let yaw_now = crate::bricks::brick_yaw(&est);
        let corridor = kind.corridor_m().unwrap_or(5.0).max(here.z);
        let transit = |to: DVec2, arrive_z: f64| {
            VecDeque::from(vec![
                here.truncate().extend(corridor),
                to.extend(corridor),
                to.extend(arrive_z),
            ])
        };
        match kind {
            TaskKind::Explore { waypoints_m } => {
                let mut path: VecDeque<DVec3> = waypoints_m.iter().copied().collect();
                if let Some(first) = path.front().copied() {
                    path.push_front(here.truncate().extend(first.z));
                }
                self.stages.push_back(Stage::Fly {
                    path,
                    yaw: yaw_now,
                    explore: true,
                    elapsed: 0.0,
                });
            }
            TaskKind::Pick { colour, pose, .. } => {
                let brick = world.mission().bricks.get(*colour).clone();
                let top = pose.p_m.z + brick.height_m / 2.0;
                let yaw = nearest_heading(pose.yaw_rad + std::f64::consts::FRAC_PI_2, yaw_now);
                let approach = top + APPROACH_HEIGHT_M - self.down_camera_z();
                self.stages.push_back(Stage::Fly {
                    path: transit(pose.xy(), approach),
                    yaw,
                    explore: false,
                    elapsed: 0.0,
                });
                let fx = self.down_fx();
                let plate = brick.largest_plate_area_m2();
                self.stages.push_back(Stage::AlignPick {
                    colour: *colour,
                    desired_area: fx * fx * plate / (ALIGN_HEIGHT_M * ALIGN_HEIGHT_M),
                    stable: 0.0,
                    elapsed: 0.0,
                });
                // Done once the magnet holds: the place task climbs out in its corridor.
                self.stages.push_back(Stage::TouchDown {
                    colour: *colour,
                    start_z: 0.0,
                    elapsed: 0.0,
                });
            }
            TaskKind::Place { slot, colour, .. } => {
                let layout = world.layout();
                let s = layout.slot(*slot);
                let Some(run) = layout.run(s.wall, s.run).cloned() else {
                    return Ok(());
                };
                // Above the slot, the brick (across the body) along the run, the body's y and the
                // place camera looking back along the run at the reference edge.
                let h = world.mission().bricks.get(*colour).height_m;
                let above = s.pose.p_m.z + h / 2.0 + OBSERVE_HEIGHT_M + self.model.gripper_offset_m;
                let obs_yaw = run.yaw_rad() + std::f64::consts::FRAC_PI_2;
                self.stages.push_back(Stage::Fly {
                    path: transit(s.pose.xy(), above),
                    yaw: obs_yaw,
                    explore: false,
                    elapsed: 0.0,
                });
                self.stages.push_back(Stage::Observe {
                    samples: Vec::new(),
                    elapsed: 0.0,
                });
            }
            TaskKind::Stage { colour, pose, .. } => self.plan_stage(world, *colour, pose, yaw_now, transit),
            TaskKind::ReturnHome {
                position_m, discard, ..
            } => {
                self.stages.push_back(Stage::Fly {
                    path: transit(*position_m, 1.0 + self.model.gripper_offset_m),
                    yaw: yaw_now,
                    explore: false,
                    elapsed: 0.0,
                });
                self.stages.push_back(Stage::Land { elapsed: 0.0 });
                // Sent home to discard what it carries: landed on it, it lets it go. The station
                // books it removed; a UAV that kept it reported it on every telemetry after.
                // Test: `a_uav_sent_home_to_discard_its_brick_lets_it_go`.
                if *discard && self.carrying.is_some() {
                    self.stages.push_back(Stage::Release { elapsed: 0.0 });
                }
            }
        }
        Ok(())
    }

    /// A stage in the drop zone: over the spot at the observe height, the brick along the
    /// spot's heading; settled there, straight down to the release height and let go; then up
    /// again, clear of the bricks staged beside it. No reference to align on (the ground is
    /// flat and the spot's pose is the station's), and no look: the UGV's pick finds it.
    fn plan_stage(
        &mut self,
        world: &World,
        colour: mason_planner::Colour,
        pose: &mason_planner::geometry::Pose3,
        yaw_now: f64,
        transit: impl Fn(DVec2, f64) -> VecDeque<DVec3>,
    ) {
        let h = world.mission().bricks.get(colour).height_m;
        let drop = pose
            .p_m
            .truncate()
            .extend(pose.p_m.z + h / 2.0 + RELEASE_GAP_M + self.model.gripper_offset_m);
        let above = drop + DVec3::Z * OBSERVE_HEIGHT_M;
        let yaw = nearest_heading(pose.yaw_rad + std::f64::consts::FRAC_PI_2, yaw_now);
        self.stages.push_back(Stage::Fly {
            path: transit(pose.xy(), above.z),
            yaw,
            explore: false,
            elapsed: 0.0,
        });
        for to in [above, drop] {
            self.stages.push_back(Stage::Settle {
                to,
                yaw,
                still: 0.0,
                elapsed: 0.0,
                track: None,
            });
        }
        self.stages.push_back(Stage::Release { elapsed: 0.0 });
        self.stages.push_back(Stage::Fly {
            path: VecDeque::from(vec![above]),
            yaw,
            explore: false,
            elapsed: 0.0,
        });
    }
}
