//! Vehicle models (presets) and the roster. Defaults from `docs/reference/vehicles.md`: the PX4
//! IRIS, a
//! heavy-lift IRIS-shaped UAV that can carry every brick, and the Husky A200 with a UR5.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::colour::WallKind;

/// Standard gravity.
pub const GRAVITY_MPS2: f64 = 9.80665;

/// Names agents in messages and maps ("uav1", "ugv1").
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AgentId(pub String);

impl AgentId {
    pub fn new(name: &str) -> Self {
        Self(name.to_string())
    }
}

impl std::fmt::Display for AgentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// One vehicle of the roster: which preset it is and where it starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    pub preset: String,
    pub start_m: DVec2,
    #[serde(default)]
    pub start_yaw_deg: f64,
}

/// A vehicle model, by kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum VehicleModel {
    Uav(UavModel),
    Ugv(UgvModel),
}

impl VehicleModel {
    /// The wall this kind of vehicle builds.
    pub fn wall(&self) -> WallKind {
        match self {
            VehicleModel::Uav(_) => WallKind::Uav,
            VehicleModel::Ugv(_) => WallKind::Ugv,
        }
    }

    pub fn cameras(&self) -> &[Camera] {
        match self {
            VehicleModel::Uav(m) => &m.cameras,
            VehicleModel::Ugv(m) => &m.cameras,
        }
    }

    /// Cruise speed the planner uses for travel-time estimates.
    pub fn cruise_speed_mps(&self) -> f64 {
        match self {
            VehicleModel::Uav(m) => m.limits.max_horizontal_speed_mps,
            VehicleModel::Ugv(m) => m.limits.max_speed_mps,
        }
    }

    /// Fastest climb and descent, m/s (a ground vehicle neither climbs nor descends).
    pub fn vertical_speeds_mps(&self) -> (f64, f64) {
        match self {
            VehicleModel::Uav(m) => (m.limits.max_up_mps, m.limits.max_down_mps),
            VehicleModel::Ugv(_) => (0.0, 0.0),
        }
    }

    /// Whether this vehicle can carry `payload_kg`, and with what margin: thrust to weight for a
    /// UAV, arm payload over brick mass for a UGV.
    pub fn lift_margin(&self, payload_kg: f64) -> f64 {
        match self {
            VehicleModel::Uav(m) => m.thrust_to_weight(payload_kg),
            VehicleModel::Ugv(m) => m.arm.payload_kg / payload_kg.max(1e-9),
        }
    }
}

/// A rotor: position in the body frame (x forward, y left) and spin direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    pub position_flu_m: DVec2,
    pub spin: Spin,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    Ccw,
    Cw,
}

/// A multirotor with an electro-permanent magnet gripper under it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavModel {
    pub mass_kg: f64,
    pub inertia_kg_m2: DVec3,
    pub rotors: Vec<Rotor>,
    /// k_f in F = k_f * w^2.
    pub thrust_coef: f64,
    pub max_rotor_speed_rad_s: f64,
    /// k_m in M = k_m * F.
    pub moment_coef_m: f64,
    pub motor_tau_up_secs: f64,
    pub motor_tau_down_secs: f64,
    /// Rotor drag: F = -|w| * coef * v_perpendicular, per rotor.
    pub rotor_drag_coef: f64,
    pub limits: UavLimits,
    pub gains: UavGains,
    pub vision_pd: VisionPdGains,
    /// Gripper face below the body origin.
    pub gripper_offset_m: f64,
    pub cameras: Vec<Camera>,
}

impl UavModel {
    pub fn max_thrust_n(&self) -> f64 {
        self.rotors.len() as f64 * self.thrust_coef * self.max_rotor_speed_rad_s.powi(2)
    }

    pub fn thrust_to_weight(&self, payload_kg: f64) -> f64 {
        self.max_thrust_n() / ((self.mass_kg + payload_kg) * GRAVITY_MPS2)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavLimits {
    pub max_horizontal_speed_mps: f64,
    pub max_up_mps: f64,
    pub max_down_mps: f64,
    pub max_tilt_deg: f64,
    pub max_roll_pitch_rate_deg_s: f64,
    pub max_yaw_rate_deg_s: f64,
}

/// The PX4-like cascade's gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavGains {
    pub position_p_xy: f64,
    pub position_p_z: f64,
    pub velocity_xy: Pid,
    pub velocity_z: Pid,
    pub attitude_p_roll_pitch: f64,
    pub attitude_p_yaw: f64,
    pub rate_roll_pitch: Pid,
    pub rate_yaw: Pid,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pid {
    pub p: f64,
    #[serde(default)]
    pub i: f64,
    #[serde(default)]
    pub d: f64,
}

/// The seed's camera PD laws (kp, kd per error). Pixel errors give m/s, degrees give rad/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisionPdGains {
    pub centre: PdGains,
    pub yaw: PdGains,
    pub area: PdGains,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    pub kp: f64,
    pub kd: f64,
}

/// A pinhole camera with a stated horizontal field of view, mounted on the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub name: String,
    pub width_px: u32,
    pub height_px: u32,
    pub hfov_deg: f64,
    /// Position in the body frame (x forward, y left, z up).
    pub mount_xyz_m: DVec3,
    /// Roll, pitch, yaw of the optical axis relative to the body; pitch -90 looks straight down.
    pub mount_rpy_deg: DVec3,
    pub rate_hz: f64,
    /// What the mount is relative to: the vehicle body, or the arm's tool (x along the flange's
    /// x, z pointing back out of the gripper face, so pitch -90 looks where the tool points).
    #[serde(default)]
    pub mount_link: MountLink,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MountLink {
    #[default]
    Body,
    Tool,
}

impl Camera {
    /// Width of ground seen by a downward camera at `height_m`.
    pub fn ground_width_m(&self, height_m: f64) -> f64 {
        2.0 * height_m * (self.hfov_deg.to_radians() / 2.0).tan()
    }
}

/// A skid-steer ground vehicle with an arm and a deck for bricks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UgvModel {
    pub size_m: DVec3,
    pub mass_kg: f64,
    pub payload_kg: f64,
    pub wheel_radius_m: f64,
    pub track_m: f64,
    pub wheelbase_m: f64,
    pub effective_track_m: f64,
    pub limits: UgvLimits,
    pub arm: ArmModel,
    /// Bricks the deck carries at once.
    pub deck_capacity: u32,
    pub front_pd: FrontPdGains,
    pub cameras: Vec<Camera>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UgvLimits {
    pub max_speed_mps: f64,
    pub max_accel_mps2: f64,
    pub max_yaw_rate_rad_s: f64,
    pub max_yaw_accel_rad_s2: f64,
}

/// The seed's UGV approach law: V = kp_v (d_area - b_area), w = kp_z e_Cx + kd_z de_Cx.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontPdGains {
    pub kp_v: f64,
    pub yaw: PdGains,
    /// The seed's d_area: the target brick's area in the front image at the stand-off.
    #[serde(default = "default_front_area_px")]
    pub desired_area_px: f64,
}

fn default_front_area_px() -> f64 {
    60_000.0
}

/// A serial arm given by standard DH rows (T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmModel {
    pub dh: Vec<DhRow>,
    pub joint_limit_deg: f64,
    pub joint_speed_deg_s: f64,
    pub payload_kg: f64,
    pub reach_m: f64,
    /// The DH base origin in the chassis frame (x forward, y left, z up from the ground).
    pub mount_xyz_m: DVec3,
    /// Yaw of the DH base relative to the chassis.
    pub mount_yaw_deg: f64,
    /// Gripper face beyond the flange, along the flange's z.
    pub tool_length_m: f64,
    /// How much faster than its length bound (the joint speed at which a held brick's farthest
    /// point could reach the tool speed limit, whichever joint turns) the arm may cruise with a
    /// brick held, where the tool speed limit itself allows: 1 keeps to the length bound.
    #[serde(default = "default_loaded_cruise_factor")]
    pub loaded_cruise_factor: f64,
}

/// Twice the length bound: it lays more UGV bricks than 1 (the length bound alone) or 3 over
/// the same seeds (`docs/figures.md`, "UGV arm pace"; `docs/design/ugv-deck.md`).
pub fn default_loaded_cruise_factor() -> f64 {
    2.0
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhRow {
    pub a_m: f64,
    pub d_m: f64,
    pub alpha_rad: f64,
}

fn camera(name: &str, size: (u32, u32), hfov_deg: f64, xyz: DVec3, rpy: DVec3, rate_hz: f64) -> Camera {
    Camera {
        name: name.into(),
        width_px: size.0,
        height_px: size.1,
        hfov_deg,
        mount_xyz_m: xyz,
        mount_rpy_deg: rpy,
        rate_hz,
        mount_link: MountLink::Body,
    }
}

fn uav_cameras() -> Vec<Camera> {
    vec![
        // On the manipulator, looking straight down: pick.
        camera(
            "down",
            (640, 480),
            80.0,
            DVec3::new(0.0, 0.0, -0.12),
            DVec3::new(0.0, -90.0, 0.0),
            30.0,
        ),
        // Shifted to the side and tilted down: place.
        camera(
            "side",
            (640, 480),
            80.0,
            DVec3::new(0.0, 0.25, -0.1),
            DVec3::new(0.0, -70.0, 90.0),
            30.0,
        ),
    ]
}

fn uav_limits() -> UavLimits {
    UavLimits {
        max_horizontal_speed_mps: 15.0 / 3.6,
        max_up_mps: 3.0,
        max_down_mps: 1.5,
        max_tilt_deg: 45.0,
        max_roll_pitch_rate_deg_s: 220.0,
        max_yaw_rate_deg_s: 200.0,
    }
}

fn uav_gains() -> UavGains {
    UavGains {
        position_p_xy: 0.95,
        position_p_z: 1.0,
        velocity_xy: Pid {
            p: 1.8,
            i: 0.4,
            d: 0.2,
        },
        velocity_z: Pid {
            p: 4.0,
            i: 2.0,
            d: 0.0,
        },
        attitude_p_roll_pitch: 6.5,
        attitude_p_yaw: 2.8,
        rate_roll_pitch: Pid {
            p: 0.15,
            i: 0.2,
            d: 0.003,
        },
        rate_yaw: Pid {
            p: 0.2,
            i: 0.1,
            d: 0.0,
        },
    }
}

fn vision_pd() -> VisionPdGains {
    VisionPdGains {
        centre: PdGains { kp: 0.004, kd: 0.001 },
        yaw: PdGains { kp: 0.02, kd: 0.005 },
        area: PdGains {
            kp: 2.0e-4,
            kd: 5.0e-5,
        },
    }
}

fn quad(arm_x_m: f64, arm_y_front_m: f64, arm_y_back_m: f64) -> Vec<Rotor> {
    // The IRIS layout (`docs/reference/vehicles.md`): front-right ccw, back-left ccw, front-left
    // cw, back-right cw.
    vec![
        Rotor {
            position_flu_m: DVec2::new(arm_x_m, -arm_y_front_m),
            spin: Spin::Ccw,
        },
        Rotor {
            position_flu_m: DVec2::new(-arm_x_m, arm_y_back_m),
            spin: Spin::Ccw,
        },
        Rotor {
            position_flu_m: DVec2::new(arm_x_m, arm_y_front_m),
            spin: Spin::Cw,
        },
        Rotor {
            position_flu_m: DVec2::new(-arm_x_m, -arm_y_back_m),
            spin: Spin::Cw,
        },
    ]
}

/// The true 3DR IRIS of PX4's Gazebo model. It cannot lift a blue or orange brick.
pub fn iris() -> UavModel {
    UavModel {
        mass_kg: 1.535,
        inertia_kg_m2: DVec3::new(0.029125, 0.029125, 0.055225),
        rotors: quad(0.13, 0.22, 0.20),
        thrust_coef: 5.84e-6,
        max_rotor_speed_rad_s: 1100.0,
        moment_coef_m: 0.06,
        motor_tau_up_secs: 0.0125,
        motor_tau_down_secs: 0.025,
        rotor_drag_coef: 1.75e-4,
        limits: uav_limits(),
        gains: uav_gains(),
        vision_pd: vision_pd(),
        gripper_offset_m: 0.15,
        cameras: uav_cameras(),
    }
}

/// An IRIS-shaped vehicle scaled to the MBZIRC class: 3.5 kg and 90 N of thrust (thrust to
/// weight 2.6 empty, 1.7 with an orange brick). Inertia and arms scaled with the frame (ours).
pub fn heavy_lift() -> UavModel {
    let w_max = 1100.0;
    UavModel {
        mass_kg: 3.5,
        inertia_kg_m2: DVec3::new(0.15, 0.15, 0.28),
        rotors: quad(0.26, 0.44, 0.40),
        thrust_coef: 90.0 / 4.0 / (w_max * w_max),
        max_rotor_speed_rad_s: w_max,
        moment_coef_m: 0.06,
        motor_tau_up_secs: 0.0125,
        motor_tau_down_secs: 0.025,
        rotor_drag_coef: 1.75e-4 * 2.0,
        limits: uav_limits(),
        // Five times the IRIS's yaw inertia for twice its yaw torque: double the yaw-rate gains
        // to keep PX4's response (ours).
        gains: UavGains {
            rate_yaw: Pid {
                p: 0.4,
                i: 0.2,
                d: 0.0,
            },
            ..uav_gains()
        },
        vision_pd: vision_pd(),
        gripper_offset_m: 0.25,
        cameras: uav_cameras(),
    }
}

/// The UR5 (CB3) standard DH table.
pub fn ur5_dh() -> Vec<DhRow> {
    use std::f64::consts::FRAC_PI_2;
    let row = |a_m, d_m, alpha_rad| DhRow { a_m, d_m, alpha_rad };
    vec![
        row(0.0, 0.089159, FRAC_PI_2),
        row(-0.42500, 0.0, 0.0),
        row(-0.39225, 0.0, 0.0),
        row(0.0, 0.10915, FRAC_PI_2),
        row(0.0, 0.09465, -FRAC_PI_2),
        row(0.0, 0.0823, 0.0),
    ]
}

/// Clearpath Husky A200 with a UR5 on its top plate, towards the front.
pub fn husky_ur5() -> UgvModel {
    UgvModel {
        size_m: DVec3::new(0.99, 0.67, 0.39),
        mass_kg: 50.0,
        payload_kg: 75.0,
        wheel_radius_m: 0.1651,
        track_m: 0.5708,
        wheelbase_m: 0.512,
        effective_track_m: 0.555,
        limits: UgvLimits {
            max_speed_mps: 1.0,
            max_accel_mps2: 3.0,
            max_yaw_rate_rad_s: 2.0,
            max_yaw_accel_rad_s2: 6.0,
        },
        arm: ArmModel {
            dh: ur5_dh(),
            joint_limit_deg: 360.0,
            joint_speed_deg_s: 180.0,
            payload_kg: 5.0,
            reach_m: 0.85,
            mount_xyz_m: DVec3::new(0.38, 0.0, 0.39),
            mount_yaw_deg: 0.0,
            tool_length_m: 0.05,
            loaded_cruise_factor: default_loaded_cruise_factor(),
        },
        deck_capacity: 4,
        front_pd: FrontPdGains {
            kp_v: 1.0e-4,
            yaw: PdGains { kp: 0.004, kd: 0.001 },
            desired_area_px: default_front_area_px(),
        },
        cameras: vec![
            camera(
                "front",
                (640, 480),
                90.0,
                DVec3::new(0.5, 0.0, 0.35),
                DVec3::ZERO,
                15.0,
            ),
            Camera {
                mount_link: MountLink::Tool,
                ..camera(
                    "arm",
                    (640, 480),
                    70.0,
                    DVec3::new(0.0, 0.0, 0.05),
                    DVec3::new(0.0, -90.0, 0.0),
                    15.0,
                )
            },
        ],
    }
}
