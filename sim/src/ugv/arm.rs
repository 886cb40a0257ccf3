//! The UR5 on the UGV: joint state, analytic inverse kinematics through the planner's
//! `kinematics`, and synchronised joint-space moves within the joint speed limit.

#[cfg(test)]
use glam::DVec2;
use glam::{DMat4, DVec3};
use mason_planner::geometry::wrap_angle;
use mason_planner::kinematics::{self, DhRow};
use mason_planner::mission::ArmModel;

use super::path_move::largest_travel;
pub use super::path_move::{ARM_BLEND_SECS, ARM_RAMP_SECS, PathMove};

/// Fastest any point of a held brick may move from the arm's rotation.
pub const ARM_TIP_SPEED_MPS: f64 = 1.0;
/// Largest joint turn between the points at which a leg's tip speed is measured.
pub const TIP_SPEED_CHECK_STEP_RAD: f64 = 0.02;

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
    /// so its far end does not whip round (and tear off the magnet). The joints accelerate at
    /// this over [`ARM_RAMP_SECS`]; they cruise faster where the held brick's points still keep
    /// within [`ARM_TIP_SPEED_MPS`] ([`Arm::start_move`]).
    pub speed_rad_s: f64,
    /// How much faster than `speed_rad_s` it may cruise with a brick held, where the tool
    /// speed limit allows (the mission's `arm.loaded_cruise_factor`). Unbounded, a blue brick
    /// held by its centre tore off the magnet as the wrist swung it to the deck (the fixed
    /// joint that holds it lags a turn that fast); `docs/design/ugv-deck.md` has the measure.
    pub loaded_cruise_factor: f64,
    /// Points of what the magnet holds (a held brick's corners) in the gripper face's frame;
    /// empty when it holds nothing.
    pub load_m: Vec<DVec3>,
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
            loaded_cruise_factor: model.loaded_cruise_factor,
            load_m: Vec::new(),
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
        // Held and cruising faster than the length bound, in the steps its tip speed is checked
        // in; otherwise one leg.
        if !self.cruises_loaded() {
            self.start_move([q_rad]);
        } else {
            self.start_move(swing_points(&self.q_rad, &q_rad));
        }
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
        self.start_move(path);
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

    /// Starts a move through `points` as a UR5 controller runs it under a tool speed limit:
    /// empty, at the joint speed; holding a brick, each leg as fast as keeps every point of the
    /// brick within [`ARM_TIP_SPEED_MPS`], up to [`Arm::loaded_cruise_factor`] times the
    /// length bound and the joint speed, with the joints accelerating
    /// no harder than at [`Arm::speed_rad_s`]. A bound from the brick's length alone (the
    /// joint speed at which its farthest point could reach the limit, whichever joint turns)
    /// slowed every loaded move alike, where most of them swing the brick at a fraction of it.
    pub fn start_move(&mut self, points: impl IntoIterator<Item = [f64; 6]>) {
        if !self.cruises_loaded() {
            self.motion = Some(PathMove::new(self.q_rad, points, self.speed_rad_s));
            return;
        }
        let accel = self.speed_rad_s / ARM_RAMP_SECS;
        let cruise = self
            .max_speed_rad_s
            .min(self.loaded_cruise_factor * self.speed_rad_s);
        let motion = PathMove::capped(self.q_rad, points, cruise, accel, |a, b| self.leg_cap_rad_s(a, b));
        self.motion = Some(motion);
    }

    /// Whether a move now cruises past the length bound: a brick held, and a loaded cruise
    /// factor above 1 (at 1 the moves are the length bound's alone).
    fn cruises_loaded(&self) -> bool {
        !self.load_m.is_empty() && self.loaded_cruise_factor > 1.0
    }

    /// The fastest a straight joint move from `a` to `b` may run (in largest-joint rad/s) with
    /// no point of the load faster than [`ARM_TIP_SPEED_MPS`]; unbounded with no load.
    pub fn leg_cap_rad_s(&self, a: &[f64; 6], b: &[f64; 6]) -> f64 {
        let travel = largest_travel(a, b);
        if self.load_m.is_empty() || travel < 1e-12 {
            return f64::INFINITY;
        }
        let n = ((travel / TIP_SPEED_CHECK_STEP_RAD).ceil() as usize).max(1);
        let at = |k: usize| -> Vec<DVec3> {
            let t = k as f64 / n as f64;
            let q: [f64; 6] = std::array::from_fn(|j| a[j] + (b[j] - a[j]) * t);
            let tool = self.tool_at(&q);
            self.load_m.iter().map(|p| tool.transform_point3(*p)).collect()
        };
        let mut before = at(0);
        let mut fastest_m_per_rad: f64 = 0.0;
        for k in 1..=n {
            let now = at(k);
            let moved = before
                .iter()
                .zip(&now)
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f64::max);
            fastest_m_per_rad = fastest_m_per_rad.max(moved / (travel / n as f64));
            before = now;
        }
        ARM_TIP_SPEED_MPS / fastest_m_per_rad.max(1e-9)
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
    fn a_held_brick_keeps_within_the_tip_speed_and_moves_faster_than_its_length_bound() {
        let mut a = arm();
        a.q_rad = a.solve_face_down(DVec3::new(0.5, -0.3, -0.1), 0.0).unwrap();
        // A blue brick (1.2 m) held by its centre plate, its top 2 cm under the face.
        let half = DVec3::new(0.6, 0.1, 0.05);
        a.load_m = (0..8)
            .map(|k| {
                let s = |bit: u32| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
                DVec3::new(s(0) * half.x, s(1) * half.y, -0.02 - half.z + s(2) * half.z)
            })
            .collect();
        let lever = half.x.hypot(half.y);
        a.speed_rad_s = ARM_TIP_SPEED_MPS / (lever + 0.85);
        a.loaded_cruise_factor = 2.0;
        let corners = |a: &Arm| -> Vec<DVec3> {
            let tool = a.tool();
            a.load_m.iter().map(|p| tool.transform_point3(*p)).collect()
        };
        // Across the front, turning the brick a quarter turn: base, shoulder and wrist all move.
        let to = a.solve_face_down(DVec3::new(0.45, 0.35, 0.1), 1.2).unwrap();
        let from = a.q_rad;
        a.move_joints(to);
        let dt = 0.002;
        let (mut secs, mut fastest_mps, mut fastest_joint) = (0.0, 0.0_f64, 0.0_f64);
        let mut before = corners(&a);
        while a.moving() {
            a.step(dt);
            secs += dt;
            let now = corners(&a);
            let moved = before
                .iter()
                .zip(&now)
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f64::max);
            fastest_mps = fastest_mps.max(moved / dt);
            fastest_joint = a.q_rate_rad_s.iter().fold(fastest_joint, |m, r| m.max(r.abs()));
            before = now;
        }
        assert_eq!(a.q_rad, to);
        assert!(
            fastest_mps <= ARM_TIP_SPEED_MPS * 1.02,
            "a corner moved at {fastest_mps:.3} m/s"
        );
        assert!(fastest_joint <= a.loaded_cruise_factor * a.speed_rad_s * 1.001);
        // The same move at the length bound throughout.
        let mut bound = PathMove::new(from, swing_points(&from, &to), a.speed_rad_s);
        let mut bound_secs = 0.0;
        while !bound.done() {
            bound.step(dt);
            bound_secs += dt;
        }
        assert!(
            secs < 0.9 * bound_secs,
            "{secs:.2} s under the tool speed limit, {bound_secs:.2} s at the length bound"
        );
        // A factor of 1 keeps to the length bound.
        a.q_rad = from;
        a.loaded_cruise_factor = 1.0;
        a.move_joints(to);
        let mut at_one_secs = 0.0;
        while a.moving() {
            a.step(dt);
            at_one_secs += dt;
        }
        assert!(
            (at_one_secs - bound_secs).abs() < 2.0 * dt,
            "{at_one_secs:.3} s at a factor of 1, {bound_secs:.3} s at the length bound"
        );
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
