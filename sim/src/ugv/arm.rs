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
/// Largest turn of any joint in one step of a line move. Steady steps take under 0.5 rad; a
/// change of branch near the base axis (up to about 2.6 rad) would sweep the tool off the line
/// between two points, unchecked, and a wrist at its stop would turn back a whole turn: both
/// are refused, and the arm swings round the base axis instead ([`Arm::swing_targets`]).
/// Refusing only the whole turn (4 rad) made 1.1 points fewer a trial over 64 seeds.
pub const MAX_JOINT_STEP_RAD: f64 = 1.0;

/// How near two face-down poses' tilt joints must be for a straight joint move between them
/// to keep the face down (see [`Arm::swing_targets`]).
pub const SWING_TILT_TOLERANCE_RAD: f64 = 1e-4;
/// Largest turn of any joint between the points at which a swing is checked.
pub const SWING_CHECK_STEP_RAD: f64 = 0.02;

/// The points of a straight joint-space move from `from` to `to`, past `from`, no joint
/// turning more than [`SWING_CHECK_STEP_RAD`] between them.
pub fn swing_points(from: &[f64; 6], to: &[f64; 6]) -> Vec<[f64; 6]> {
    let n = ((largest_travel(from, to) / SWING_CHECK_STEP_RAD).ceil() as usize).max(1);
    (1..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            std::array::from_fn(|j| from[j] + (to[j] - from[j]) * t)
        })
        .collect()
}

/// Time a path move takes to reach its joint speed from rest, and to stop from it: the
/// joints accelerate at the speed over this.
pub const ARM_RAMP_SECS: f64 = 0.25;
/// How long a change of direction at a point of a path move may take: the joints may turn a
/// corner no faster than the acceleration changes their speed in this time.
pub const ARM_BLEND_SECS: f64 = 0.1;

/// A move through joint-space points in turn, as a controller that blends its waypoints moves:
/// every joint starts and stops together, the joints go straight (in joint space) from point
/// to point, the speed ramps up and down at a bounded acceleration, runs on at the joint speed
/// through points where the path goes on nearly straight (the steps of a Cartesian line), slows
/// where it bends, and stops where it turns back by more than a right angle.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMove {
    /// The points, the first where the move started.
    points: Vec<[f64; 6]>,
    /// Each leg's length, the largest single-joint travel from one point to the next: at a
    /// path speed of 1 rad/s no joint turns faster than 1 rad/s.
    lengths: Vec<f64>,
    /// The fastest the move may pass each point (zero at the last).
    pass_rad_s: Vec<f64>,
    /// The joint speed the move keeps to.
    pub max_speed_rad_s: f64,
    accel_rad_s2: f64,
    leg: usize,
    along: f64,
    speed: f64,
}

impl PathMove {
    pub fn new(from: [f64; 6], points: impl IntoIterator<Item = [f64; 6]>, max_speed_rad_s: f64) -> Self {
        let mut all = vec![from];
        for q in points {
            // A point where the path already is adds no leg.
            if largest_travel(all.last().unwrap_or(&from), &q) > 1e-12 {
                all.push(q);
            }
        }
        let lengths: Vec<f64> = all.windows(2).map(|w| largest_travel(&w[0], &w[1])).collect();
        let accel = max_speed_rad_s / ARM_RAMP_SECS;
        let direction = |i: usize| -> [f64; 6] {
            let d: [f64; 6] = std::array::from_fn(|j| all[i + 1][j] - all[i][j]);
            let n = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
            d.map(|x| x / n)
        };
        let mut pass = vec![0.0; all.len()];
        for (i, p) in pass
            .iter_mut()
            .enumerate()
            .take(all.len().saturating_sub(1))
            .skip(1)
        {
            let (a, b) = (direction(i - 1), direction(i));
            let cos: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            *p = if cos <= 0.0 {
                0.0
            } else {
                // The change of the joints' velocity, per unit speed, is |b - a|.
                let change = (2.0 - 2.0 * cos).max(0.0).sqrt();
                (accel * ARM_BLEND_SECS / change.max(1e-12)).min(max_speed_rad_s)
            };
        }
        Self {
            points: all,
            lengths,
            pass_rad_s: pass,
            max_speed_rad_s,
            accel_rad_s2: accel,
            leg: 0,
            along: 0.0,
            speed: 0.0,
        }
    }

    pub fn done(&self) -> bool {
        self.leg >= self.lengths.len()
    }

    /// Where the move ends.
    pub fn end(&self) -> [f64; 6] {
        self.points.last().copied().unwrap_or([0.0; 6])
    }

    /// The joints now.
    pub fn at(&self) -> [f64; 6] {
        if self.done() {
            return self.end();
        }
        let (a, b) = (&self.points[self.leg], &self.points[self.leg + 1]);
        let t = self.along / self.lengths[self.leg];
        std::array::from_fn(|j| a[j] + (b[j] - a[j]) * t)
    }

    /// Advances the move by `dt`.
    pub fn step(&mut self, dt: f64) {
        if self.done() {
            return;
        }
        // The fastest it may go now and still slow to each point ahead in time for it.
        let mut allowed = self.max_speed_rad_s;
        let mut ahead = self.lengths[self.leg] - self.along;
        for k in self.leg + 1..self.points.len() {
            let pass = self.pass_rad_s[k];
            allowed = allowed.min((pass * pass + 2.0 * self.accel_rad_s2 * ahead).sqrt());
            if (2.0 * self.accel_rad_s2 * ahead).sqrt() >= self.max_speed_rad_s || k >= self.lengths.len() {
                break;
            }
            ahead += self.lengths[k];
        }
        self.speed = (self.speed + self.accel_rad_s2 * dt).min(allowed);
        // A step that would reach a point where the move stops ends there (the move then
        // sets off again from rest, or is done).
        let mut travel = self.speed * dt;
        while travel > 0.0 && !self.done() {
            let left = self.lengths[self.leg] - self.along;
            if travel < left {
                self.along += travel;
                break;
            }
            travel -= left;
            self.leg += 1;
            self.along = 0.0;
            if self.pass_rad_s[self.leg] == 0.0 {
                self.speed = 0.0;
                break;
            }
        }
        if self.done() {
            self.speed = 0.0;
        }
    }
}

/// The largest single-joint difference between two sets of joints.
fn largest_travel(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (y - x).abs()).fold(0.0, f64::max)
}

#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    pub dh: [DhRow; 6],
    pub q_rad: [f64; 6],
    pub q_rate_rad_s: [f64; 6],
    /// The move under way, if any.
    pub motion: Option<PathMove>,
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
            motion: None,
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
        self.tool_at(&self.q_rad)
    }

    /// The gripper face in the DH base frame with the joints at `q_rad`.
    pub fn tool_at(&self, q_rad: &[f64; 6]) -> DMat4 {
        kinematics::forward(&self.dh, q_rad) * DMat4::from_translation(DVec3::Z * self.tool_length_m)
    }

    /// Joints that put the gripper face at `face_m` (DH base frame) pointing down, its x axis at
    /// `yaw_rad`, that one straight joint-space move from `from` (a face-down pose) reaches with
    /// the face down all the way: the face's tilt depends only on the fifth joint and on the
    /// sum of the second to the fourth, so those keep their values at `from`. The arm swings
    /// round its base axis as a controller's joint move would, where a straight line in space
    /// would pass over the axis (out of reach) or need the wrist wound past its stop. Of the
    /// analytic solutions within the limits, each joint moved by whole turns nearest `from`,
    /// those whose largest single-joint move is least come first.
    pub fn swing_targets(&self, from: &[f64; 6], face_m: DVec3, yaw_rad: f64) -> Vec<[f64; 6]> {
        let flange = face_m + DVec3::Z * self.tool_length_m;
        let pose = kinematics::flange_down_pose(flange, yaw_rad);
        let tilt = |q: &[f64; 6]| q[1] + q[2] + q[3];
        let mut targets: Vec<[f64; 6]> = Vec::new();
        for q in kinematics::inverse(&self.dh, &pose) {
            let mut q = shortest(q, from, self.limit_rad);
            if (q[4] - from[4]).abs() > SWING_TILT_TOLERANCE_RAD {
                continue;
            }
            // The sum may be off by whole turns: the fourth joint takes them up.
            let turns = ((tilt(from) - tilt(&q)) / std::f64::consts::TAU).round();
            q[3] += turns * std::f64::consts::TAU;
            if (tilt(&q) - tilt(from)).abs() > SWING_TILT_TOLERANCE_RAD
                || !kinematics::within_limits(&q, self.limit_rad)
            {
                continue;
            }
            if !targets.iter().any(|t| largest_travel(t, &q) < 1e-6) {
                targets.push(q);
            }
        }
        targets.sort_by(|a, b| largest_travel(from, a).total_cmp(&largest_travel(from, b)));
        targets
    }

    /// Starts a joint-space move to `q_rad`.
    pub fn move_joints(&mut self, q_rad: [f64; 6]) {
        self.motion = Some(PathMove::new(self.q_rad, [q_rad], self.speed_rad_s));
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
        let path = self.plan_face_down_path(points, step_m, wrist_free)?;
        self.motion = Some(PathMove::new(self.q_rad, path, self.speed_rad_s));
        Ok(())
    }

    /// The joints at each step of [`Arm::move_face_down_path`], without moving: the last are
    /// where the wrist will be wound to. `wrist_free` as for [`Arm::move_face_down_line`].
    ///
    /// An empty gripper that would end its move with the wrist wound past half a turn turns
    /// the other way round instead, where that leaves it less wound: the next move would
    /// otherwise start by spinning the wrist back a whole turn, over the brick it is to take.
    pub fn plan_face_down_path(
        &self,
        points: &[(DVec3, f64)],
        step_m: f64,
        wrist_free: bool,
    ) -> Result<std::collections::VecDeque<[f64; 6]>, ArmError> {
        self.plan_face_down_path_from(&self.q_rad, points, step_m, wrist_free)
    }

    /// As [`Arm::plan_face_down_path`], from the joints `start` instead of the present ones.
    pub fn plan_face_down_path_from(
        &self,
        start: &[f64; 6],
        points: &[(DVec3, f64)],
        step_m: f64,
        wrist_free: bool,
    ) -> Result<std::collections::VecDeque<[f64; 6]>, ArmError> {
        let path = self.plan_turning(start, points, step_m, wrist_free, false)?;
        let wound = |p: &std::collections::VecDeque<[f64; 6]>| p.back().map_or(0.0, |q| q[5].abs());
        if wrist_free
            && wound(&path) > std::f64::consts::PI
            && let Ok(other) = self.plan_turning(start, points, step_m, wrist_free, true)
            && wound(&other) < wound(&path)
        {
            return Ok(other);
        }
        Ok(path)
    }

    /// The steps of a face-down path; `long_way`: each turn of the face of over a right angle
    /// goes the other way round.
    fn plan_turning(
        &self,
        start: &[f64; 6],
        points: &[(DVec3, f64)],
        step_m: f64,
        wrist_free: bool,
        long_way: bool,
    ) -> Result<std::collections::VecDeque<[f64; 6]>, ArmError> {
        let tool = self.tool_at(start);
        let mut from = tool.w_axis.truncate();
        let mut from_yaw = tool.x_axis.y.atan2(tool.x_axis.x);
        let mut reference = *start;
        let mut path = std::collections::VecDeque::new();
        let mut first = true;
        for &(face_m, yaw_rad) in points {
            let mut dyaw = wrap_angle(yaw_rad - from_yaw);
            if long_way && dyaw.abs() > std::f64::consts::FRAC_PI_2 {
                dyaw -= std::f64::consts::TAU.copysign(dyaw);
            }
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
        self.motion.as_ref().is_some_and(|m| !m.done())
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
        if let Some(m) = &mut self.motion {
            m.step(dt);
            self.q_rad = m.at();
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

    /// Steps `m` to its end; returns the time it took and its fastest joint speed.
    fn run_to_end(m: &mut PathMove, dt: f64) -> (f64, f64) {
        let (mut t, mut peak, mut q) = (0.0, 0.0_f64, m.at());
        while !m.done() {
            m.step(dt);
            t += dt;
            let now = m.at();
            peak = peak.max(largest_travel(&q, &now) / dt);
            q = now;
        }
        (t, peak)
    }

    #[test]
    fn a_path_move_runs_through_a_line_of_steps_and_stops_where_it_turns_back() {
        let v = 1.0;
        // Forty collinear steps of 0.05 rad: one ramp up, the joint speed, one ramp down.
        let line: Vec<[f64; 6]> = (1..=40)
            .map(|k| [0.05 * f64::from(k), 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let mut m = PathMove::new([0.0; 6], line.clone(), v);
        let (t, peak) = run_to_end(&mut m, 0.005);
        let ideal = 2.0 / v + ARM_RAMP_SECS;
        assert!(
            (t - ideal).abs() < 0.05,
            "{t:.3} s for 2 rad at {v} rad/s, {ideal:.3} s ideal"
        );
        assert!(peak <= v * 1.001, "{peak} rad/s over {v}");
        assert_eq!(m.at(), line[39]);
        // Stopping and starting at every step (as separate moves) would take half as long again.
        let mut apart = 0.0;
        let mut from = [0.0; 6];
        for q in &line {
            let (t, _) = run_to_end(&mut PathMove::new(from, [*q], v), 0.005);
            apart += t;
            from = *q;
        }
        assert!(apart > 1.5 * t, "apart {apart:.2} s, through {t:.2} s");
        // Out and back: the move stops at the far point before it turns.
        let out_back = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6]];
        let mut m = PathMove::new([0.0; 6], out_back, v);
        let mut slowest_at_far: f64 = f64::INFINITY;
        let mut q = m.at();
        while !m.done() {
            m.step(0.005);
            let now = m.at();
            if (now[0] - 1.0).abs() < 0.02 {
                slowest_at_far = slowest_at_far.min(largest_travel(&q, &now) / 0.005);
            }
            q = now;
        }
        assert!(
            slowest_at_far < 0.2,
            "passes the turning point at {slowest_at_far:.2} rad/s"
        );
        // A bend: slower through the corner than on the straight, but it does not stop.
        let bend = [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [2.0, 0.6, 0.0, 0.0, 0.0, 0.0]];
        let m = PathMove::new([0.0; 6], bend, v);
        assert!(m.pass_rad_s[1] > 0.0 && m.pass_rad_s[1] < v, "{:?}", m.pass_rad_s);
    }

    #[test]
    fn an_empty_gripper_turns_whichever_way_leaves_its_wrist_within_half_a_turn() {
        let mut a = arm();
        let (from, to) = (DVec3::new(0.5, 0.1, 0.2), DVec3::new(0.5, -0.1, 0.2));
        // A start with the wrist turned about a quarter turn one way.
        let (q, yaw0) = (0..64)
            .map(|k| f64::from(k) * 0.1 - 3.2)
            .find_map(|y| {
                let q = a.solve_face_down(from, y).ok()?;
                (1.2..2.0).contains(&q[5]).then_some((q, y))
            })
            .unwrap_or_else(|| panic!("no start with the wrist a quarter turn round"));
        a.q_rad = q;
        // Nearly half a turn of the face either way: one of the two, the short way round,
        // would wind the wrist past half a turn.
        for turn in [2.8, -2.8] {
            let path = a.plan_face_down_path(&[(to, yaw0 + turn)], 0.04, true).unwrap();
            let end = path.back().unwrap();
            assert!(
                end[5].abs() <= std::f64::consts::PI + 1e-6,
                "turning {turn}: wrist at {:.2}",
                end[5]
            );
            let face = kinematics::forward(&a.dh, end) * DMat4::from_translation(DVec3::Z * a.tool_length_m);
            assert!((face.w_axis.truncate() - to).length() < 1e-6);
            let yaw = face.x_axis.y.atan2(face.x_axis.x);
            assert!(wrap_angle(yaw - (yaw0 + turn)).abs() < 1e-6, "face at {yaw:.3}");
            // Holding a brick, the wrist keeps to the short way (the brick would sweep round).
            let held = a.plan_face_down_path(&[(to, yaw0 + turn)], 0.04, false).unwrap();
            let step = held
                .iter()
                .zip(held.iter().skip(1))
                .map(|(p, q)| (q[5] - p[5]).abs())
                .fold(0.0, f64::max);
            assert!(step < 0.2, "{step}");
        }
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

    #[test]
    fn a_swing_round_the_base_axis_keeps_the_face_down_where_a_line_cannot_pass() {
        let mut a = arm();
        // From over a deck fixture beside the base axis to a drop on the far side of it: the
        // line between them passes 9 cm from the axis.
        let (from, to) = (DVec3::new(0.0, -0.23, 0.55), DVec3::new(0.34, 0.59, 0.3));
        a.q_rad = a.solve_face_down(from, 0.0).unwrap();
        assert!(a.plan_face_down_path(&[(to, 0.0)], 0.04, false).is_err());
        let targets = a.swing_targets(&a.q_rad, to, 0.0);
        assert!(!targets.is_empty());
        for pair in targets.windows(2) {
            assert!(largest_travel(&a.q_rad, &pair[0]) <= largest_travel(&a.q_rad, &pair[1]));
        }
        let swing = swing_points(&a.q_rad, &targets[0]);
        assert!(swing.len() > 10, "{}", swing.len());
        let mut before = a.q_rad;
        for q in &swing {
            let tool = a.tool_at(q);
            assert!(
                tool.z_axis.truncate().distance(DVec3::NEG_Z) < 1e-6,
                "the face tilted to {} at {q:?}",
                tool.z_axis
            );
            assert!(largest_travel(&before, q) <= SWING_CHECK_STEP_RAD + 1e-12);
            assert!(kinematics::within_limits(q, a.limit_rad));
            before = *q;
        }
        let end = a.tool_at(&swing[swing.len() - 1]);
        assert!(position(&end).distance(to) < 1e-6, "{}", position(&end));
        assert!(wrap_angle(end.x_axis.y.atan2(end.x_axis.x)).abs() < 1e-6);
        // Out of reach, no swing.
        assert!(
            a.swing_targets(&a.q_rad, DVec3::new(1.5, 0.0, 0.3), 0.0)
                .is_empty()
        );
    }
}
