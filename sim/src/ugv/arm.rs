//! The UR5 on the UGV: joint state, analytic inverse kinematics through the planner's
//! `kinematics`, and synchronised joint-space moves within the joint speed limit.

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
}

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
    pub limit_rad: f64,
    pub max_speed_rad_s: f64,
    pub tool_length_m: f64,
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
            limit_rad: model.joint_limit_deg.to_radians(),
            max_speed_rad_s: model.joint_speed_deg_s.to_radians(),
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
        self.trajectory = Some(Trajectory::new(self.q_rad, q_rad, self.max_speed_rad_s));
    }

    pub fn moving(&self) -> bool {
        self.trajectory.as_ref().is_some_and(|t| !t.done())
    }

    /// Joint angles that put the gripper face at `face_m` (DH base frame) pointing straight down,
    /// its x axis at `yaw_rad`: of the (up to 8) analytic solutions within the limits, the one
    /// nearest the present joints, shifted by whole turns to the shortest move.
    pub fn solve_face_down(&self, face_m: DVec3, yaw_rad: f64) -> Result<[f64; 6], ArmError> {
        let flange = face_m + DVec3::Z * self.tool_length_m;
        let pose = kinematics::flange_down_pose(flange, yaw_rad);
        let solutions: Vec<[f64; 6]> = kinematics::inverse(&self.dh, &pose)
            .into_iter()
            .map(|q| self.shortest(q))
            .filter(|q| kinematics::within_limits(q, self.limit_rad))
            .collect();
        kinematics::nearest(&solutions, &self.q_rad)
            .map(|q| self.shortest(q))
            .ok_or(ArmError::Unreachable { target_m: face_m })
    }

    /// `q` moved by whole turns, joint by joint, to lie nearest the present joints.
    fn shortest(&self, q: [f64; 6]) -> [f64; 6] {
        std::array::from_fn(|i| {
            let near = self.q_rad[i] + wrap_angle(q[i] - self.q_rad[i]);
            if near.abs() <= self.limit_rad { near } else { q[i] }
        })
    }

    /// Advances the move in progress by `dt`.
    pub fn step(&mut self, dt: f64) {
        let before = self.q_rad;
        if let Some(t) = &mut self.trajectory {
            t.elapsed_secs += dt;
            self.q_rad = t.at(t.elapsed_secs);
        }
        self.q_rate_rad_s = std::array::from_fn(|i| (self.q_rad[i] - before[i]) / dt);
    }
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
    fn out_of_reach_is_an_error() {
        let a = arm();
        assert!(matches!(
            a.solve_face_down(DVec3::new(2.0, 0.0, 0.0), 0.0),
            Err(ArmError::Unreachable { .. })
        ));
    }
}
