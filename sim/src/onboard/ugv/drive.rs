//! The chassis' moves: routes round the runs and piles, with the clearance a turn on the spot
//! needs, the drive along them, the back-out from a stand-off, and the seed's front-camera
//! approach to a pile brick.

use std::collections::VecDeque;

use glam::DVec2;
use mason_planner::geometry::{Rect, wrap_angle};
use mason_planner::messages::FailReason;
use mason_planner::mission::AgentId;

use super::{Stage, UgvMachine};
use crate::convert::Frame;
use crate::onboard::route::{ARRIVE_M, Grid, WAYPOINT_PASS_M, braking_speed, follow, turn_rate};
use crate::onboard::{ControlSample, Ctx, StageResult};
use crate::perception::CameraId;
use crate::world::{SimError, World};

/// Inside this distance of the stand-off the approach holds its heading instead of steering
/// by the image (the brick fills the view, and a turn there would sweep the pile).
pub const APPROACH_HOLD_M: f64 = 0.6;
/// A drive that has not arrived after this long is given up.
pub const DRIVE_TIMEOUT_SECS: f64 = 240.0;
/// The longest it backs out for.
pub const REVERSE_TIMEOUT_SECS: f64 = 16.0;
/// The slowest the chassis backs out and closes the last of an approach: a drive that brakes
/// to a stop at a point would crawl the last centimetres, and at 5 cm/s the last 15 cm of an
/// approach took 3 s (test `the_approach_closes_on_the_stand_off_without_crawling`).
pub const CREEP_MPS: f64 = 0.15;
/// The fastest the front-camera approach closes on a brick.
pub const APPROACH_MAX_MPS: f64 = 0.5;
/// Clearance kept around obstacles by routes: the chassis' half diagonal and a margin.
pub const ROUTE_CLEARANCE_M: f64 = 0.75;
/// Margin kept between what a turn on the spot sweeps (the chassis, and the ends of long bricks
/// on its deck) and the runs and piles round it.
pub const TURN_MARGIN_M: f64 = 0.15;
/// A chassis this near the line of a drive in (beside it, between its entry and its end) drives
/// straight on along it.
pub const ON_RUN_IN_M: f64 = 0.05;

impl UgvMachine {
    /// The clearance routes keep round the runs and piles: the chassis' half diagonal, or the
    /// furthest a corner of a brick it believes on its deck stands from its centre, and
    /// [`TURN_MARGIN_M`]; never under [`ROUTE_CLEARANCE_M`].
    pub(super) fn clearance(&self, world: &World, agent: &AgentId) -> Result<f64, SimError> {
        let radius = self
            .deck_footprints(world, agent)?
            .into_iter()
            .map(|f| (f.centre_m.abs() + f.half_extents_m).length())
            .fold((self.model.size_m.truncate() / 2.0).length(), f64::max);
        // In whole centimetres, so that loads alike share a grid.
        let clearance = ((radius + TURN_MARGIN_M) * 100.0).ceil() / 100.0;
        Ok(clearance.max(ROUTE_CLEARANCE_M))
    }

    /// The route grid that keeps `clearance_m` round the runs and the pile bricks.
    pub(super) fn grid(&mut self, world: &World, clearance_m: f64) -> &Grid {
        let k = match self.grids.iter().position(|(c, _)| *c == clearance_m) {
            Some(k) => k,
            None => {
                let m = world.mission();
                let layout = world.layout();
                let mut obstacles: Vec<Rect> = layout.runs.iter().map(|r| r.footprint()).collect();
                for b in &layout.pile_bricks {
                    let t = m.bricks.get(b.colour);
                    obstacles.push(Rect::new(
                        b.pose.xy(),
                        DVec2::new(t.length_m, t.width_m),
                        b.pose.yaw_rad,
                    ));
                }
                // The staging spots, each as long as the longest brick laid there may be.
                let largest = mason_planner::staging::largest_brick_m(m);
                for s in &layout.staging {
                    obstacles.push(Rect::new(s.pose.p_m, largest, s.pose.yaw_rad));
                }
                let grid = Grid::new(DVec2::ZERO, m.arena.size_m.truncate(), &obstacles, clearance_m);
                self.grids.push((clearance_m, grid));
                self.grids.len() - 1
            }
        };
        &self.grids[k].1
    }

    /// A route to `entry` (then straight on to `goal`), keeping `clearance_m`. Starting on the
    /// line from `entry` to `goal` already (backed out along it), it goes straight on to `goal`.
    pub(super) fn route(
        &mut self,
        world: &World,
        clearance_m: f64,
        from: DVec2,
        entry: DVec2,
        goal: DVec2,
    ) -> VecDeque<DVec2> {
        let run_in = goal - entry;
        if run_in.length() > 1e-6 {
            let along = (from - entry).dot(run_in) / run_in.length_squared();
            let off = (from - entry).perp_dot(run_in).abs() / run_in.length();
            if (0.0..1.0).contains(&along) && off < ON_RUN_IN_M {
                return VecDeque::from([goal]);
            }
        }
        let mut path: VecDeque<DVec2> = self
            .grid(world, clearance_m)
            .route(from, entry)
            .unwrap_or_else(|| vec![from, entry])
            .into_iter()
            .skip(1)
            .collect();
        if goal.distance(entry) > 1e-6 {
            path.push_back(goal);
        }
        path
    }

    /// Along the route's points, then turning on the spot to the final heading, if any.
    pub(super) fn drive(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Drive {
            path,
            final_yaw,
            turning,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Drive stage here");
        };
        *elapsed += dt;
        let heading = crate::bricks::brick_yaw(&est);
        Ok(if *elapsed > DRIVE_TIMEOUT_SECS {
            ctx.world.command_drive(agent, 0.0, 0.0)?;
            StageResult::Failed(FailReason::Aborted)
        } else {
            let limits = &self.model.limits;
            match path.front().copied() {
                Some(to) => {
                    let pass = if path.len() == 1 {
                        ARRIVE_M
                    } else {
                        WAYPOINT_PASS_M
                    };
                    if to.distance(est.p_m.truncate()) < pass {
                        path.pop_front();
                    } else {
                        let (v, w) = follow(path, est.p_m.truncate(), heading, limits, turning);
                        ctx.world.command_drive(agent, v, w)?;
                    }
                    StageResult::Running
                }
                None => match final_yaw {
                    Some(yaw) if wrap_angle(*yaw - heading).abs() > 0.01 => {
                        let w = turn_rate(wrap_angle(*yaw - heading), limits);
                        ctx.world.command_drive(agent, 0.0, w)?;
                        StageResult::Running
                    }
                    _ => {
                        ctx.world.command_drive(agent, 0.0, 0.0)?;
                        StageResult::Done
                    }
                },
            }
        })
    }

    /// Straight back out of a stand-off, the way it came in, until clear: as fast as the chassis
    /// may go while it can still brake to a stop where it is clear.
    pub(super) fn reverse(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Reverse {
            from,
            distance_m,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Reverse stage here");
        };
        *elapsed += dt;
        let left_m = *distance_m - est.p_m.truncate().distance(*from);
        Ok(if left_m <= 0.0 || *elapsed > REVERSE_TIMEOUT_SECS {
            ctx.world.command_drive(agent, 0.0, 0.0)?;
            StageResult::Done
        } else {
            let v = braking_speed(left_m, &self.model.limits).max(CREEP_MPS);
            ctx.world.command_drive(agent, -v, 0.0)?;
            StageResult::Running
        })
    }

    /// The seed's front-camera approach to the stand-off: area to speed, centre error to yaw
    /// rate, the heading held near the end.
    pub(super) fn approach(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Approach {
            colour,
            standoff,
            heading,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only an Approach stage here");
        };
        *elapsed += dt;
        let left = standoff.distance(est.p_m.truncate());
        let toward = (*standoff - est.p_m.truncate()).dot(DVec2::from_angle(crate::bricks::brick_yaw(&est)));
        Ok(if left < 0.03 || toward <= 0.0 || *elapsed > 30.0 {
            ctx.world.command_drive(agent, 0.0, 0.0)?;
            StageResult::Done
        } else {
            if ctx.now >= self.next_frame {
                self.next_frame = ctx.now + 1.0 / self.model.cameras.first().map_or(15.0, |c| c.rate_hz);
                let cam = CameraId::new(agent, "front");
                let gains = &self.model.front_pd;
                let (v, w) = match ctx.perception.front(ctx.world, &cam, *colour)? {
                    Some(d) => {
                        let e_cx = d.centre_px.x - f64::from(self.model.cameras[0].width_px) / 2.0;
                        let v = gains.kp_v * (gains.desired_area_px - d.area_px);
                        // The image's x grows to the right; a positive yaw rate turns left.
                        let w = -self.pd_yaw.update(e_cx);
                        *control = ControlSample {
                            e_cx_px: e_cx,
                            e_area_px: d.area_px - gains.desired_area_px,
                            cmd_v_mps: [v, 0.0, 0.0],
                            cmd_yaw_rate_rad_s: w,
                            seen: true,
                            ..ControlSample::default()
                        };
                        (v, w)
                    }
                    None => {
                        control.seen = false;
                        (0.2, 0.0)
                    }
                };
                // Never past the stand-off the layout gives, braking to it. Where the brick
                // fills the view the area law asks to stop short of the stand-off, and the
                // rest is closed at the creep speed.
                let v = v
                    .clamp(CREEP_MPS, APPROACH_MAX_MPS)
                    .min(braking_speed(left, &self.model.limits).max(CREEP_MPS));
                let w = if left < APPROACH_HOLD_M {
                    2.0 * wrap_angle(*heading - crate::bricks::brick_yaw(&est))
                } else {
                    w.clamp(-0.3, 0.3)
                };
                ctx.world.command_drive(agent, v, w)?;
            }
            StageResult::Running
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::colour::{Colour, WallKind};
    use mason_planner::mission::Mission;

    #[test]
    fn long_bricks_on_the_deck_widen_the_clearance_routes_keep() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let agent = AgentId::new("ugv1");
        let Some(mason_planner::mission::VehicleModel::Ugv(model)) = world.mission().model(&agent) else {
            panic!("no ugv1")
        };
        let mut m = UgvMachine::new(model.clone());
        let clearance = |m: &UgvMachine| m.clearance(&world, &agent).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(clearance(&m), ROUTE_CLEARANCE_M);
        // A short brick lies within the chassis' turning circle.
        m.deck[0] = Some(Colour::Red);
        assert_eq!(clearance(&m), ROUTE_CLEARANCE_M);
        // An orange one stands out 0.8 m behind it, and a turn on the spot sweeps its end round.
        m.deck[1] = Some(Colour::Orange);
        let wide = clearance(&m);
        assert!(wide > 1.4 && wide < 1.6, "{wide}");
        // So a point 1.2 m beyond the end of the orange run is on a route for the bare chassis,
        // and not with the orange brick on the deck.
        let run = world
            .layout()
            .runs
            .iter()
            .find(|r| r.wall == WallKind::Ugv && r.number == 2)
            .unwrap_or_else(|| panic!("no run 2"));
        let beyond = run.point(run.length_m + 1.2, 0.0).truncate();
        assert!(m.grid(&world, ROUTE_CLEARANCE_M).is_free(beyond));
        assert!(!m.grid(&world, wide).is_free(beyond));
    }
}
