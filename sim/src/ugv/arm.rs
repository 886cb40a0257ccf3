//! The UR5 on the UGV: joint state, analytic inverse kinematics through the planner's
//! `kinematics`, and synchronised joint-space moves within the joint speed limit.

#[cfg(test)]
use glam::DVec2;
use glam::{DMat4, DVec3};
use mason_planner::geometry::wrap_angle;
use mason_planner::kinematics::{self, DhRow};
use mason_planner::mission::ArmModel;

/// Joint angles of a folded arm: upper arm up, forearm forward and down, flange down.
pub const HOME_RAD: [f64; 6] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    #[error("the arm's DH table has {0} rows, expected 6")]
    DhRows(usize),
    #[error(
        "no inverse-kinematics solution puts the tool at {target_m:?} (in the arm base) within the joint limits"
    )]
    Unreachable { target_m: DVec3 },
    #[error(
        "a joint must turn {jump_rad:.2} rad at once to keep the tool on its line at {target_m:?} (in the arm base)"
    )]
    Discontinuous { target_m: DVec3, jump_rad: f64 },
}

/// Largest turn of the gripper about the vertical in one step of a line move.
pub const MAX_TURN_STEP_RAD: f64 = 0.1;
/// Largest turn of any joint in one step of a line move. Steady steps take under 0.5 rad, and
/// a change of branch near the base axis up to about 2.6 rad (the joint move between the two
/// points then strays off the line for a moment); a wrist at its stop turns back a whole turn.
pub const MAX_JOINT_STEP_RAD: f64 = 4.0;

/// A joint-space move: every joint starts and stops together, on a cubic so velocity is zero at
/// both ends and peaks at 1.5 times the mean.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub from: [f64; 6],
    pub to: [f64; 6],
    pub duration_secs: f64,
    pub elapsed_secs: f64,
}

impl Trajectory {
    pub fn new(from: [f64; 6], to: [f64; 6], max_speed_rad_s: f64) -> Self {
        let largest = from
            .iter()
            .zip(&to)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        Self {
            from,
            to,
            duration_secs: (1.5 * largest / max_speed_rad_s).max(1e-3),
            elapsed_secs: 0.0,
        }
    }

    pub fn at(&self, t_secs: f64) -> [f64; 6] {
        let s = (t_secs / self.duration_secs).clamp(0.0, 1.0);
        let blend = s * s * (3.0 - 2.0 * s);
        std::array::from_fn(|i| self.from[i] + (self.to[i] - self.from[i]) * blend)
    }

    pub fn done(&self) -> bool {
        self.elapsed_secs >= self.duration_secs
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    pub dh: [DhRow; 6],
    pub q_rad: [f64; 6],
    pub q_rate_rad_s: [f64; 6],
    pub trajectory: Option<Trajectory>,
    /// Further moves after the one in progress (a Cartesian line as joint-space steps).
    pub queued: std::collections::VecDeque<[f64; 6]>,
    pub limit_rad: f64,
    pub max_speed_rad_s: f64,
    pub tool_length_m: f64,
    /// Joint speed used for moves, at most `max_speed_rad_s`: lower while a long brick is held,
    /// so its far end does not whip round (and tear off the magnet).
    pub speed_rad_s: f64,
}

impl Arm {
    pub fn new(model: &ArmModel) -> Result<Arm, ArmError> {
        let dh: [DhRow; 6] = model
            .dh
            .clone()
            .try_into()
            .map_err(|v: Vec<DhRow>| ArmError::DhRows(v.len()))?;
        Ok(Arm {
            dh,
            q_rad: HOME_RAD,
            q_rate_rad_s: [0.0; 6],
            trajectory: None,
            queued: std::collections::VecDeque::new(),
            limit_rad: model.joint_limit_deg.to_radians(),
            max_speed_rad_s: model.joint_speed_deg_s.to_radians(),
            speed_rad_s: model.joint_speed_deg_s.to_radians(),
            tool_length_m: model.tool_length_m,
        })
    }

    /// The flange in the DH base frame.
    pub fn flange(&self) -> DMat4 {
        kinematics::forward(&self.dh, &self.q_rad)
    }

    /// The gripper face (flange moved out by the tool length) in the DH base frame.
    pub fn tool(&self) -> DMat4 {
        self.flange() * DMat4::from_translation(DVec3::Z * self.tool_length_m)
    }

    /// Starts a joint-space move to `q_rad`.
    pub fn move_joints(&mut self, q_rad: [f64; 6]) {
        self.queued.clear();
        self.trajectory = Some(Trajectory::new(self.q_rad, q_rad, self.speed_rad_s));
    }

    /// Moves the gripper face along the straight line to `face_m`, pointing down, turning
    /// evenly to `yaw_rad`, as joint-space steps of at most `step_m`: what a careful pick or
    /// place needs, where a plain joint move would sweep the brick sideways. `wrist_free`: the
    /// gripper holds nothing, so the move may start by turning the last joint back whole turns
    /// (the wrist does not then wind up against its limit over a pick and a place).
    pub fn move_face_down_line(
        &mut self,
        face_m: DVec3,
        yaw_rad: f64,
        step_m: f64,
        wrist_free: bool,
    ) -> Result<(), ArmError> {
        self.move_face_down_path(&[(face_m, yaw_rad)], step_m, wrist_free)
    }

    /// As [`Arm::move_face_down_line`], through several points in turn; nothing moves unless
    /// the whole path is within reach.
    pub fn move_face_down_path(
        &mut self,
        points: &[(DVec3, f64)],
        step_m: f64,
        wrist_free: bool,
    ) -> Result<(), ArmError> {
        let mut path = self.plan_face_down_path(points, step_m, wrist_free)?;
        let first = path.pop_front().unwrap_or(self.q_rad);
        self.trajectory = Some(Trajectory::new(self.q_rad, first, self.speed_rad_s));
        self.queued = path;
        Ok(())
    }

    /// The joints at each step of [`Arm::move_face_down_path`], without moving: the last are
    /// where the wrist will be wound to. `wrist_free` as for [`Arm::move_face_down_line`].
    pub fn plan_face_down_path(
        &self,
        points: &[(DVec3, f64)],
        step_m: f64,
        wrist_free: bool,
    ) -> Result<std::collections::VecDeque<[f64; 6]>, ArmError> {
        let tool = self.tool();
        let mut from = tool.w_axis.truncate();
        let mut from_yaw = tool.x_axis.y.atan2(tool.x_axis.x);
        let mut reference = self.q_rad;
        let mut path = std::collections::VecDeque::new();
        let mut first = true;
        for &(face_m, yaw_rad) in points {
            let dyaw = wrap_angle(yaw_rad - from_yaw);
            // Steps short in distance and in turn: a long brick held by one end sweeps far.
            let by_turn = (dyaw.abs() / MAX_TURN_STEP_RAD).ceil() as usize;
            let n = ((face_m.distance(from) / step_m).ceil() as usize)
                .max(by_turn)
                .clamp(1, 400);
            for k in 1..=n {
                let t = k as f64 / n as f64;
                let mut q =
                    self.solve_face_down_from(from.lerp(face_m, t), from_yaw + dyaw * t, &reference)?;
                // An empty gripper may start with the last joint turned back whole turns
                // towards zero: what follows then has half a turn of room either way.
                let spin = std::mem::take(&mut first) && wrist_free;
                if spin {
                    q = centred_wrist(q);
                }
                // A joint at its stop turns back a whole turn: the tool would spin where it
                // stands, and a held brick with it.
                let joints = if spin { 5 } else { 6 };
                let jump = (0..joints)
                    .map(|i| (q[i] - reference[i]).abs())
                    .fold(0.0, f64::max);
                if jump > MAX_JOINT_STEP_RAD {
                    return Err(ArmError::Discontinuous {
                        target_m: from.lerp(face_m, t),
                        jump_rad: jump,
                    });
                }
                path.push_back(q);
                reference = q;
            }
            (from, from_yaw) = (face_m, from_yaw + dyaw);
        }
        Ok(path)
    }

    pub fn moving(&self) -> bool {
        self.trajectory.as_ref().is_some_and(|t| !t.done()) || !self.queued.is_empty()
    }

    /// Joint angles that put the gripper face at `face_m` (DH base frame) pointing straight down,
    /// its x axis at `yaw_rad`: of the (up to 8) analytic solutions within the limits, the one
    /// nearest the present joints, shifted by whole turns to the shortest move.
    pub fn solve_face_down(&self, face_m: DVec3, yaw_rad: f64) -> Result<[f64; 6], ArmError> {
        self.solve_face_down_from(face_m, yaw_rad, &self.q_rad)
    }

    /// As [`Arm::solve_face_down`], nearest `reference` instead of the present joints.
    pub fn solve_face_down_from(
        &self,
        face_m: DVec3,
        yaw_rad: f64,
        reference: &[f64; 6],
    ) -> Result<[f64; 6], ArmError> {
        let flange = face_m + DVec3::Z * self.tool_length_m;
        let pose = kinematics::flange_down_pose(flange, yaw_rad);
        let solutions: Vec<[f64; 6]> = kinematics::inverse(&self.dh, &pose)
            .into_iter()
            .map(|q| shortest(q, reference, self.limit_rad))
            .filter(|q| kinematics::within_limits(q, self.limit_rad))
            .collect();
        kinematics::nearest(&solutions, reference)
            .map(|q| shortest(q, reference, self.limit_rad))
            .ok_or(ArmError::Unreachable { target_m: face_m })
    }

    /// Advances the move in progress by `dt`.
    pub fn step(&mut self, dt: f64) {
        let before = self.q_rad;
        if let Some(t) = &mut self.trajectory {
            t.elapsed_secs += dt;
            self.q_rad = t.at(t.elapsed_secs);
            if t.done()
                && let Some(next) = self.queued.pop_front()
            {
                self.trajectory = Some(Trajectory::new(self.q_rad, next, self.speed_rad_s));
            }
        }
        self.q_rate_rad_s = std::array::from_fn(|i| (self.q_rad[i] - before[i]) / dt);
    }
}

/// `q` with its last joint (the tool's spin) moved by whole turns to lie nearest zero.
pub fn centred_wrist(mut q: [f64; 6]) -> [f64; 6] {
    q[5] = wrap_angle(q[5]);
    q
}

/// `q` moved by whole turns, joint by joint, to lie nearest `reference`.
fn shortest(q: [f64; 6], reference: &[f64; 6], limit_rad: f64) -> [f64; 6] {
    std::array::from_fn(|i| {
        let near = reference[i] + wrap_angle(q[i] - reference[i]);
        if near.abs() <= limit_rad { near } else { q[i] }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::husky_ur5;

    fn arm() -> Arm {
        Arm::new(&husky_ur5().arm).unwrap()
    }

    fn position(m: &DMat4) -> DVec3 {
        m.w_axis.truncate()
    }

    #[test]
    fn moves_respect_the_joint_speed_limit_and_arrive() {
        let mut a = arm();
        let goal = [1.0, -1.0, 2.0, -2.5, -1.2, 3.0];
        a.move_joints(goal);
        let dt = 0.005;
        let mut peak: f64 = 0.0;
        while a.moving() {
            a.step(dt);
            peak = a.q_rate_rad_s.iter().fold(peak, |m, r| m.max(r.abs()));
        }
        assert!(
            peak <= a.max_speed_rad_s * 1.001,
            "{peak} > {}",
            a.max_speed_rad_s
        );
        assert!(
            peak > a.max_speed_rad_s * 0.95,
            "the slowest joint should use the limit: {peak}"
        );
        assert_eq!(a.q_rad, goal);
    }

    #[test]
    fn tool_down_solution_reproduces_the_target() {
        let mut a = arm();
        for (target, yaw) in [
            (DVec3::new(0.4, 0.2, -0.2), 0.3),
            (DVec3::new(-0.5, 0.1, 0.1), -1.0),
            (DVec3::new(0.0, -0.6, -0.3), 2.0),
        ] {
            let q = a.solve_face_down(target, yaw).unwrap();
            a.q_rad = q;
            let tool = a.tool();
            assert!(
                (position(&tool) - target).length() < 1e-9,
                "{target} -> {}",
                position(&tool)
            );
            assert!((tool.z_axis.truncate() - DVec3::NEG_Z).length() < 1e-9);
        }
    }

    #[test]
    fn a_line_move_keeps_the_face_on_the_line() {
        let mut a = arm();
        let start = DVec3::new(0.5, 0.1, 0.0);
        a.q_rad = a.solve_face_down(start, 0.2).unwrap();
        let end = DVec3::new(0.5, 0.1, -0.35);
        a.move_face_down_line(end, 0.2, 0.05, false).unwrap();
        let mut worst: f64 = 0.0;
        while a.moving() {
            a.step(0.005);
            let p = a.tool().w_axis.truncate();
            worst = worst.max(DVec2::new(p.x - 0.5, p.y - 0.1).length());
        }
        assert!(worst < 0.005, "strays {worst} m off the line");
        assert!((a.tool().w_axis.truncate() - end).length() < 1e-9);
    }

    #[test]
    fn a_wrist_at_its_stop_will_not_spin_round_and_an_empty_one_unwinds_first() {
        let mut a = arm();
        let start = DVec3::new(0.5, 0.1, 0.0);
        // A heading at which the wrist, wound a whole turn, is within 0.5 rad of its stop.
        let (yaw, q) = (0..64)
            .map(|i| f64::from(i) * 0.1)
            .find_map(|yaw| {
                let mut q = a.solve_face_down(start, yaw).ok()?;
                q[5] = wrap_angle(q[5]) - std::f64::consts::TAU;
                (q[5] > -a.limit_rad && q[5] < -a.limit_rad + 0.5).then_some((yaw, q))
            })
            .expect("some heading winds the wrist near its stop");
        a.q_rad = q;
        let turns = [yaw + 1.0, yaw - 1.0].map(|to| a.clone().move_face_down_line(start, to, 0.05, false));
        assert!(
            turns
                .iter()
                .any(|r| matches!(r, Err(ArmError::Discontinuous { .. }))),
            "one way round passes the stop: {turns:?}"
        );
        for to in [yaw + 1.0, yaw - 1.0] {
            let mut b = a.clone();
            b.move_face_down_line(start, to, 0.05, true).unwrap();
            while b.moving() {
                b.step(0.01);
            }
            assert!(
                b.q_rad[5].abs() <= std::f64::consts::PI + 1.0 + 1e-9,
                "still wound: {:?}",
                b.q_rad
            );
            assert!((b.tool().w_axis.truncate() - start).length() < 1e-9);
        }
    }

    #[test]
    fn out_of_reach_is_an_error() {
        let a = arm();
        assert!(matches!(
            a.solve_face_down(DVec3::new(2.0, 0.0, 0.0), 0.0),
            Err(ArmError::Unreachable { .. })
        ));
    }
}
