//! Commanding the UGV's arm: joint moves, the gripper face put down at a pose, and straight
//! lines of the tool in the chassis frame, each at the joint speed that keeps a held brick's far
//! corner within [`ARM_TIP_SPEED_MPS`](super::ARM_TIP_SPEED_MPS), and the ways round the
//! obstacles on the way ([`super::arm_path`]).

use super::*;

impl World {
    pub fn command_arm_joints(&mut self, agent: &AgentId, q_rad: [f64; 6]) -> Result<(), SimError> {
        // At the speed for what the magnet holds now, not for the last move's load.
        self.limit_arm_speed(agent)?;
        self.ugv_mut(agent)?.arm.move_joints(q_rad);
        Ok(())
    }

    /// Moves the gripper face to `face_world_m`, pointing down, along `yaw_rad`, with the base
    /// where it is now; an error when no IK solution is within the joint limits.
    pub fn command_arm_face_down(
        &mut self,
        agent: &AgentId,
        face_world_m: DVec3,
        yaw_rad: f64,
    ) -> Result<[f64; 6], SimError> {
        let chassis = self.vehicle_frame(agent)?;
        let face = chassis.inverse_transform_point(face_world_m);
        self.command_arm_face_down_chassis(agent, face, yaw_rad - bricks::brick_yaw(&chassis))
    }

    /// Like [`World::command_arm_face_down`], with the face and heading in the chassis frame:
    /// what a vehicle computes from its own cameras and joint encoders.
    pub fn command_arm_face_down_chassis(
        &mut self,
        agent: &AgentId,
        face_m: DVec3,
        yaw_rad: f64,
    ) -> Result<[f64; 6], SimError> {
        self.limit_arm_speed(agent)?;
        let u = self.ugv_mut(agent)?;
        let mut q = u
            .solve_face_down(&Frame::IDENTITY, face_m, yaw_rad)
            .map_err(|source| SimError::Arm {
                agent: agent.clone(),
                source,
            })?;
        if u.magnet.held.is_none() {
            q = crate::ugv::arm::centred_wrist(q);
        }
        u.arm.move_joints(q);
        Ok(q)
    }

    /// The gripper face to `face_m` (chassis frame), pointing down. The ways tried, in turn: up
    /// to the higher of the two heights, across, then down, so that a held brick never dips on
    /// the way over something it is carried across; the same round the arm's base axis, through
    /// a point pushed out from it or along an arc (a line from one side of the base to the other
    /// passes through the axis, where no pose points the face down), or rising on the way to
    /// that point; then straight to a point over the target, from as high as the arm can to the
    /// target itself, and down; then up, across and down again, up to
    /// `ARM_LIFTS` x `ARM_LIFT_STEP_M` higher. A held brick is never carried through a
    /// brick laid on a wall; through the chassis or a brick on its deck or in a pile only when
    /// no other way is in reach, and never when `strict`.
    pub fn command_arm_line_chassis(
        &mut self,
        agent: &AgentId,
        face_m: DVec3,
        yaw_rad: f64,
        strict: bool,
    ) -> Result<(), SimError> {
        self.limit_arm_speed(agent)?;
        let sweep = self.held_sweep(agent)?;
        let u = self.ugv_mut(agent)?;
        let base = u.arm_base(&Frame::IDENTITY);
        let local = base.inverse_transform_point(face_m);
        let yaw = yaw_rad - crate::bricks::brick_yaw(&base);
        let tool = u.arm.tool();
        let from = tool.w_axis.truncate();
        let from_yaw = tool.x_axis.y.atan2(tool.x_axis.x);
        let top = from.z.max(local.z);
        // Up, across at `z`, down: straight across, or round the base axis.
        let over = |z: f64| {
            let up = (from.z < z - 1e-3).then_some((from.truncate().extend(z), from_yaw));
            let mut down = Vec::new();
            if local.z < z - 1e-3 {
                down.push((local.truncate().extend(z), yaw));
            }
            down.push((local, yaw));
            let straight: Vec<_> = up.into_iter().chain(down.iter().copied()).collect();
            // Round the base through one point pushed out from its axis, or along an arc.
            let mid = ((from + local) / 2.0).truncate();
            let out = if mid.length() > 1e-6 {
                mid.normalize()
            } else {
                DVec2::Y
            };
            let via = (out * mid.length().max(ARM_VIA_RADIUS_M)).extend(z);
            let via_yaw = from_yaw + mason_planner::geometry::wrap_angle(yaw - from_yaw) / 2.0;
            let detour: Vec<_> = up
                .into_iter()
                .chain([(via, via_yaw)])
                .chain(down.iter().copied())
                .collect();
            // The same, rising on the way to the point pushed out: from the edge of the reach,
            // where the arm cannot go straight up.
            let rising: Vec<_> = [(via, via_yaw)].into_iter().chain(down.iter().copied()).collect();
            let arc: Vec<_> = up
                .into_iter()
                .chain(arc_round_axis(
                    from.truncate(),
                    from_yaw,
                    local.truncate(),
                    yaw,
                    z,
                ))
                .chain(down)
                .collect();
            [straight, detour, arc, rising]
        };
        let mut paths: Vec<Vec<(DVec3, f64)>> = over(top).into();
        let mut z = top - ARM_RAMP_STEP_M;
        while z > local.z + 1e-3 {
            paths.push(vec![(local.truncate().extend(z), yaw), (local, yaw)]);
            z -= ARM_RAMP_STEP_M;
        }
        paths.push(vec![(local, yaw)]);
        // Higher across, over what stands between (a held brick carried to the wall passes
        // over the layers already laid).
        for k in 1..=ARM_LIFTS {
            paths.extend(over(top + ARM_LIFT_STEP_M * f64::from(k)));
        }
        // Ways that keep a held brick clear first; failing all of them (and unless `strict`), the
        // first the arm can take that keeps it clear of the walls: a brick lifted off a pile at
        // the edge of the arm's reach cannot rise over the deck before it comes in, and the
        // bricks may then touch.
        let mut last = None;
        for soft in [true, false] {
            for path in &paths {
                if let Some(sweep) = &sweep
                    && !sweep.clear(&base, from, from_yaw, path, soft)
                {
                    continue;
                }
                match u
                    .arm
                    .move_face_down_path(path, ARM_LINE_STEP_M, u.magnet.held.is_none())
                {
                    Ok(()) => return Ok(()),
                    Err(e) => last = Some(e),
                }
            }
            // Failing those, up, a swing of the joints round the base axis, and down.
            // As high as the arm reaches over the target first, down to the target's height.
            let highest = top + ARM_LIFT_STEP_M * f64::from(ARM_LIFTS);
            let heights = (0..)
                .map(|k| highest - ARM_RAMP_STEP_M * f64::from(k))
                .take_while(|z| *z > local.z - 1e-3);
            for z in heights {
                match swing_way(
                    &u.arm,
                    sweep.as_ref(),
                    &base,
                    (from, from_yaw),
                    (local, yaw),
                    z,
                    soft,
                ) {
                    Ok(Some(joints)) => {
                        u.arm.start_move(joints);
                        return Ok(());
                    }
                    Ok(None) => {}
                    Err(e) => last = Some(e),
                }
            }
            if sweep.is_none() || strict {
                break;
            }
        }
        Err(SimError::Arm {
            agent: agent.clone(),
            source: last.unwrap_or(ArmError::Unreachable { target_m: local }),
        })
    }

    /// What a brick held by `agent`'s arm must keep out of, if it holds one: the chassis and
    /// every other brick within [`ARM_SWEEP_RADIUS_M`], each as a column from the ground (the
    /// deck for the deck's) to its top.
    fn held_sweep(&self, agent: &AgentId) -> Result<Option<HeldSweep>, SimError> {
        let u = self.ugv(agent)?;
        let Some(held) = &u.magnet.held else {
            return Ok(None);
        };
        let chassis = self.vehicle_frame(agent)?;
        let to_chassis = chassis.inverse();
        let size = u.model.size_m;
        let mut obstacles = vec![Obstacle {
            footprint: Rect::new(DVec2::ZERO, size.truncate(), 0.0),
            top_m: size.z,
            hard: false,
        }];
        for b in &self.bricks {
            if b.id == held.brick {
                continue;
            }
            let f = to_chassis.compose(&self.brick_frame(b.id));
            if f.p_m.truncate().length() > ARM_SWEEP_RADIUS_M {
                continue;
            }
            obstacles.push(Obstacle::brick(
                &f,
                b.size_m,
                matches!(b.state, BrickState::Placed { .. }),
            ));
        }
        Ok(Some(HeldSweep {
            local: held.local,
            size_m: self.bricks[held.brick.0 as usize].size_m,
            obstacles,
        }))
    }

    /// While the magnet holds a brick, the arm knows the brick's corners (for its tool speed
    /// limit, [`crate::ugv::Arm::start_move`]) and its joints accelerate as gently as they
    /// would at the joint speed that keeps the brick's farthest point within
    /// [`ARM_TIP_SPEED_MPS`] whichever joint turns.
    fn limit_arm_speed(&mut self, agent: &AgentId) -> Result<(), SimError> {
        let (lever, load) = match self.ugv(agent)?.magnet.held {
            Some(held) => {
                let half = self.bricks[held.brick.0 as usize].size_m / 2.0;
                let corners = (0..8)
                    .map(|k| {
                        let sign = |bit: u32| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
                        held.local.transform_point(DVec3::new(
                            sign(0) * half.x,
                            sign(1) * half.y,
                            sign(2) * half.z,
                        ))
                    })
                    .collect();
                (held.local.p_m.truncate().length() + half.x.hypot(half.y), corners)
            }
            None => (0.0, Vec::new()),
        };
        let u = self.ugv_mut(agent)?;
        u.arm.load_m = load;
        let reach = lever + u.model.arm.reach_m;
        u.arm.speed_rad_s = u
            .arm
            .max_speed_rad_s
            .min(ARM_TIP_SPEED_MPS / reach.max(1e-3))
            .max(0.05);
        if lever == 0.0 {
            u.arm.speed_rad_s = u.arm.max_speed_rad_s;
        }
        Ok(())
    }

    /// Whether the UGV's arm is still moving.
    pub fn arm_moving(&self, agent: &AgentId) -> Result<bool, SimError> {
        Ok(self.ugv(agent)?.arm.moving())
    }
}
