//! A PX4-like multicopter cascade: position P, velocity PID to acceleration, thrust vector with a
//! tilt limit, attitude P on the quaternion error, body-rate PID, and a mixer to rotor speeds.
//! Pure math on the vehicle's state: no physics here, so each loop is tested on its own.

use glam::{DMat3, DQuat, DVec3, DVec4};
use mason_planner::mission::{Pid, Spin, UavModel};

use crate::GRAVITY;

/// How fast the velocity set point may change (PX4's MPC_ACC_HOR and MPC_ACC_UP_MAX defaults).
pub const SETPOINT_ACCEL_XY_MPS2: f64 = 3.0;
pub const SETPOINT_ACCEL_Z_MPS2: f64 = 4.0;

/// PX4's MC_YAW_WEIGHT: yaw is corrected more gently than roll and pitch, since the rotors
/// have little yaw authority.
pub const YAW_WEIGHT: f64 = 0.4;

/// What the onboard autonomy asks of the low-level controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UavSetpoint {
    /// Motors stopped (on the ground, or crashed).
    Off,
    /// Hold or go to a position with a heading; speeds stay within the limits.
    Position { p_m: DVec3, yaw_rad: f64 },
    /// World-frame velocity and yaw rate: what the seed's vision PD laws produce.
    Velocity { v_mps: DVec3, yaw_rate_rad_s: f64 },
}

/// The vehicle's state as the controller sees it (world frame; angular rate in the body frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavState {
    pub p_m: DVec3,
    pub v_mps: DVec3,
    pub attitude: DQuat,
    pub rate_body_rad_s: DVec3,
}

/// Everything one control step decided, kept for plots and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlTrace {
    pub v_sp_mps: DVec3,
    pub a_sp_mps2: DVec3,
    pub rate_sp_rad_s: DVec3,
    /// Normalised torque demand per axis, in [-1, 1].
    pub torque_demand: DVec3,
    pub collective_n: f64,
    pub yaw_sp_rad: f64,
    /// The attitude the thrust vector asks for (tilt-limited).
    pub attitude_sp: DQuat,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PidState {
    integral: DVec3,
    last_error: Option<DVec3>,
}

impl PidState {
    fn update(&mut self, gains_xy: Pid, gains_z: Pid, error: DVec3, dt: f64, i_limit: f64) -> DVec3 {
        let d = self.last_error.map_or(DVec3::ZERO, |e| (error - e) / dt);
        self.last_error = Some(error);
        let i = DVec3::new(gains_xy.i, gains_xy.i, gains_z.i);
        self.integral = (self.integral + error * dt * i).clamp(DVec3::splat(-i_limit), DVec3::splat(i_limit));
        DVec3::new(gains_xy.p, gains_xy.p, gains_z.p) * error
            + self.integral
            + DVec3::new(gains_xy.d, gains_xy.d, gains_z.d) * d
    }
}

/// The cascade's memory: integrators, the yaw set point and the payload the vehicle believes it
/// carries (the z integrator absorbs any error in it).
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade {
    velocity: PidState,
    rate: PidState,
    /// The velocity set point after the acceleration limit, as PX4's trajectory generator
    /// smooths it.
    v_sp_smoothed: Option<DVec3>,
    yaw_sp_rad: Option<f64>,
    pub payload_estimate_kg: f64,
    /// The allocation of the model first stepped with (a vehicle's rotors never change).
    mixer: Option<Mixer>,
}

impl Default for Cascade {
    fn default() -> Self {
        Self::new()
    }
}

impl Cascade {
    pub fn new() -> Self {
        Self {
            velocity: PidState::default(),
            rate: PidState::default(),
            v_sp_smoothed: None,
            yaw_sp_rad: None,
            payload_estimate_kg: 0.0,
            mixer: None,
        }
    }

    /// Forgets integrators and the held heading (after landing or a reboot).
    pub fn reset(&mut self) {
        let payload = self.payload_estimate_kg;
        *self = Self::new();
        self.payload_estimate_kg = payload;
    }

    /// One control step: the rotor speed commands (rad/s, one per rotor) for `setpoint`.
    pub fn step(
        &mut self,
        model: &UavModel,
        state: &UavState,
        setpoint: &UavSetpoint,
        dt: f64,
    ) -> (Vec<f64>, ControlTrace) {
        let limits = &model.limits;
        let heading = yaw_of(state.attitude);
        let (v_sp, yaw_sp) = match *setpoint {
            UavSetpoint::Off => {
                self.reset();
                return (vec![0.0; model.rotors.len()], ControlTrace::default());
            }
            UavSetpoint::Position { p_m, yaw_rad } => {
                let e = p_m - state.p_m;
                let g = &model.gains;
                (
                    DVec3::new(e.x * g.position_p_xy, e.y * g.position_p_xy, e.z * g.position_p_z),
                    yaw_rad,
                )
            }
            UavSetpoint::Velocity {
                v_mps,
                yaw_rate_rad_s,
            } => {
                let rate = yaw_rate_rad_s.clamp(
                    -limits.max_yaw_rate_deg_s.to_radians(),
                    limits.max_yaw_rate_deg_s.to_radians(),
                );
                let yaw = self.yaw_sp_rad.unwrap_or(heading) + rate * dt;
                // Do not let the set point run away from a vehicle that cannot follow.
                let lead = mason_planner::geometry::wrap_angle(yaw - heading).clamp(-0.5, 0.5);
                (v_mps, heading + lead)
            }
        };
        self.yaw_sp_rad = Some(yaw_sp);
        let v_sp = limit_velocity(
            v_sp,
            limits.max_horizontal_speed_mps,
            limits.max_up_mps,
            limits.max_down_mps,
        );
        let last = self.v_sp_smoothed.unwrap_or(state.v_mps);
        let step = v_sp - last;
        let h = step.truncate();
        let max_h = SETPOINT_ACCEL_XY_MPS2 * dt;
        let h = if h.length() > max_h {
            h.normalize() * max_h
        } else {
            h
        };
        let max_z = SETPOINT_ACCEL_Z_MPS2 * dt;
        let v_sp = last + DVec3::new(h.x, h.y, step.z.clamp(-max_z, max_z));
        self.v_sp_smoothed = Some(v_sp);

        // Velocity PID to an acceleration, then the thrust vector m (a - g).
        let g = &model.gains;
        let a_sp = self
            .velocity
            .update(g.velocity_xy, g.velocity_z, v_sp - state.v_mps, dt, 3.0);
        let mass = model.mass_kg + self.payload_estimate_kg;
        let mut thrust = (a_sp + DVec3::Z * GRAVITY) * mass;
        thrust.z = thrust.z.max(0.1 * mass * GRAVITY);
        // Tilt limit: keep the vertical part, shorten the horizontal part.
        let tilt_max = limits.max_tilt_deg.to_radians();
        let horizontal = thrust.truncate();
        let max_h = thrust.z * tilt_max.tan();
        if horizontal.length() > max_h {
            let h = horizontal.normalize() * max_h;
            thrust = DVec3::new(h.x, h.y, thrust.z);
        }
        let max_thrust = model.max_thrust_n();
        let body_z = state.attitude * DVec3::Z;
        let collective = thrust.dot(body_z).clamp(0.0, max_thrust);

        // Attitude P on the quaternion error, body frame.
        let desired = attitude_from_thrust(thrust, yaw_sp);
        let mut q_err = state.attitude.conjugate() * desired;
        if q_err.w < 0.0 {
            q_err = -q_err;
        }
        let e = DVec3::new(q_err.x, q_err.y, q_err.z) * 2.0;
        let rp = limits.max_roll_pitch_rate_deg_s.to_radians();
        let yr = limits.max_yaw_rate_deg_s.to_radians();
        let rate_sp = DVec3::new(
            (e.x * g.attitude_p_roll_pitch).clamp(-rp, rp),
            (e.y * g.attitude_p_roll_pitch).clamp(-rp, rp),
            (e.z * g.attitude_p_yaw * YAW_WEIGHT).clamp(-yr, yr),
        );

        // Body-rate PID to a normalised torque demand.
        let rate_err = rate_sp - state.rate_body_rad_s;
        let torque_demand = self
            .rate
            .update(g.rate_roll_pitch, g.rate_yaw, rate_err, dt, 0.3)
            .clamp(DVec3::splat(-1.0), DVec3::splat(1.0));

        let mixer = self.mixer.get_or_insert_with(|| Mixer::new(model));
        let forces = mixer.mix(collective, torque_demand * mixer.max_torque_nm);
        let omegas = forces
            .iter()
            .map(|f| {
                (f / model.thrust_coef)
                    .max(0.0)
                    .sqrt()
                    .min(model.max_rotor_speed_rad_s)
            })
            .collect();
        (
            omegas,
            ControlTrace {
                v_sp_mps: v_sp,
                a_sp_mps2: a_sp,
                rate_sp_rad_s: rate_sp,
                torque_demand,
                collective_n: collective,
                yaw_sp_rad: yaw_sp,
                attitude_sp: desired,
            },
        )
    }
}

/// Heading of a body: the angle of its x axis projected on the ground.
pub fn yaw_of(attitude: DQuat) -> f64 {
    let x = attitude * DVec3::X;
    x.y.atan2(x.x)
}

/// The 15 km/h rule and the climb and descent limits, applied to a velocity set point.
pub fn limit_velocity(v: DVec3, max_h: f64, max_up: f64, max_down: f64) -> DVec3 {
    let h = v.truncate();
    let h = if h.length() > max_h {
        h.normalize() * max_h
    } else {
        h
    };
    DVec3::new(h.x, h.y, v.z.clamp(-max_down, max_up))
}

/// The attitude whose z axis points along `thrust` and whose heading is `yaw_rad`.
pub fn attitude_from_thrust(thrust: DVec3, yaw_rad: f64) -> DQuat {
    let z = thrust.try_normalize().unwrap_or(DVec3::Z);
    let x_c = DVec3::new(yaw_rad.cos(), yaw_rad.sin(), 0.0);
    let y = z.cross(x_c).try_normalize().unwrap_or(DVec3::Y);
    let x = y.cross(z);
    DQuat::from_mat3(&DMat3::from_cols(x, y, z)).normalize()
}

/// Rotor thrust allocation: collective thrust and body torques to per-rotor thrusts, with roll
/// and pitch taking priority over yaw when the rotors saturate.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixer {
    /// Rows: thrust, roll, pitch, yaw effect of each rotor's thrust.
    effect: Vec<DVec4>,
    pinv: Vec<DVec4>,
    max_rotor_n: f64,
    /// Torque at a normalised demand of 1, per axis.
    pub max_torque_nm: DVec3,
}

impl Mixer {
    pub fn new(model: &UavModel) -> Self {
        let effect: Vec<DVec4> = model
            .rotors
            .iter()
            .map(|r| {
                // Thrust along body z at (x, y): roll torque y F, pitch torque -x F. A rotor
                // spinning counter-clockwise pushes the body clockwise.
                let spin = match r.spin {
                    Spin::Ccw => -1.0,
                    Spin::Cw => 1.0,
                };
                DVec4::new(
                    1.0,
                    r.position_flu_m.y,
                    -r.position_flu_m.x,
                    spin * model.moment_coef_m,
                )
            })
            .collect();
        // Pseudo-inverse A^T (A A^T)^-1, A being 4 x n with the effects as columns.
        let mut aat = glam::DMat4::ZERO;
        for e in &effect {
            aat += glam::DMat4::from_cols(*e * e.x, *e * e.y, *e * e.z, *e * e.w);
        }
        let inv = aat.inverse();
        let pinv = effect.iter().map(|e| inv * *e).collect();
        let max_rotor_n = model.thrust_coef * model.max_rotor_speed_rad_s.powi(2);
        let half =
            |f: &dyn Fn(&DVec4) -> f64| effect.iter().map(|e| f(e).max(0.0)).sum::<f64>() * max_rotor_n;
        let max_torque_nm = DVec3::new(half(&|e| e.y), half(&|e| e.z), half(&|e| e.w));
        Self {
            effect,
            pinv,
            max_rotor_n,
            max_torque_nm,
        }
    }

    /// Per-rotor thrust (N) for a wrench `[collective, roll, pitch, yaw]`, clipped to what the
    /// rotors can give.
    pub fn mix(&self, collective_n: f64, torque_nm: DVec3) -> Vec<f64> {
        let n = self.effect.len() as f64;
        let part = |w: DVec4| self.pinv.iter().map(|p| p.dot(w)).collect::<Vec<f64>>();
        let mut rp = part(DVec4::new(0.0, torque_nm.x, torque_nm.y, 0.0));
        let yaw = part(DVec4::new(0.0, 0.0, 0.0, torque_nm.z));
        let span = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let (lo, hi) = span(&rp);
        if hi - lo > self.max_rotor_n {
            let s = self.max_rotor_n / (hi - lo);
            rp.iter_mut().for_each(|f| *f *= s);
        }
        let (lo, hi) = span(&rp);
        // The collective share that keeps every rotor in range; when roll and pitch use the
        // whole range (the bounds meet, up to rounding) it is the one level that fits.
        let (floor, ceiling) = (-lo, self.max_rotor_n - hi);
        let base = if floor < ceiling {
            (collective_n / n).clamp(floor, ceiling)
        } else {
            (floor + ceiling) / 2.0
        };
        // The largest share of the yaw demand that keeps every rotor within its range.
        let mut k: f64 = 1.0;
        for (f, y) in rp.iter().zip(&yaw) {
            let level = base + f;
            if *y > 1e-12 {
                k = k.min((self.max_rotor_n - level) / y);
            } else if *y < -1e-12 {
                k = k.min(level / -y);
            }
        }
        let k = k.clamp(0.0, 1.0);
        rp.iter()
            .zip(&yaw)
            .map(|(f, y)| (base + f + k * y).clamp(0.0, self.max_rotor_n))
            .collect()
    }

    /// The wrench `[collective, roll, pitch, yaw]` that per-rotor thrusts produce.
    pub fn wrench(&self, forces: &[f64]) -> DVec4 {
        self.effect.iter().zip(forces).map(|(e, f)| *e * *f).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::{heavy_lift, iris};

    #[test]
    fn mixer_reproduces_a_feasible_wrench() {
        for model in [heavy_lift(), iris()] {
            let mixer = Mixer::new(&model);
            let torque = DVec3::new(0.5, -0.3, 0.1);
            let hover = model.mass_kg * GRAVITY;
            let f = mixer.mix(hover, torque);
            let w = mixer.wrench(&f);
            assert!((w.x - hover).abs() < 1e-9, "{w}");
            assert!((w.y - torque.x).abs() < 1e-9 && (w.z - torque.y).abs() < 1e-9);
            assert!((w.w - torque.z).abs() < 1e-9);
        }
    }

    #[test]
    fn mixer_gives_up_yaw_before_roll_when_saturated() {
        let model = heavy_lift();
        let mixer = Mixer::new(&model);
        let torque = DVec3::new(mixer.max_torque_nm.x * 0.5, 0.0, mixer.max_torque_nm.z);
        let f = mixer.mix(model.max_thrust_n() * 0.5, torque);
        let w = mixer.wrench(&f);
        assert!((w.y - torque.x).abs() < 1e-9, "roll kept: {w}");
        assert!(w.w < torque.z, "yaw reduced: {w}");
        assert!(f.iter().all(|f| (0.0..=mixer.max_rotor_n + 1e-9).contains(f)));
    }

    #[test]
    fn mixer_survives_a_roll_demand_that_uses_the_whole_range() {
        let model = heavy_lift();
        let mixer = Mixer::new(&model);
        for scale in [1.0, 1.0 + 1e-12, 3.0, 1e6] {
            let f = mixer.mix(
                model.max_thrust_n() * 0.5,
                DVec3::new(mixer.max_torque_nm.x * scale, 0.0, 0.0),
            );
            assert!(
                f.iter()
                    .all(|f| f.is_finite() && (0.0..=mixer.max_rotor_n).contains(f)),
                "{f:?}"
            );
        }
    }

    #[test]
    fn velocity_limit_is_the_15_kmh_rule() {
        let v = limit_velocity(DVec3::new(10.0, 10.0, -5.0), 15.0 / 3.6, 3.0, 1.5);
        assert!((v.truncate().length() - 15.0 / 3.6).abs() < 1e-12);
        assert_eq!(v.z, -1.5);
        let v = limit_velocity(DVec3::new(1.0, 0.0, 9.0), 15.0 / 3.6, 3.0, 1.5);
        assert_eq!(v, DVec3::new(1.0, 0.0, 3.0));
    }

    #[test]
    fn thrust_direction_and_heading_make_the_attitude() {
        let q = attitude_from_thrust(DVec3::Z, 0.7);
        assert!((yaw_of(q) - 0.7).abs() < 1e-12);
        let q = attitude_from_thrust(DVec3::new(1.0, 0.0, 1.0), 0.0);
        let z = q * DVec3::Z;
        assert!((z - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-12);
    }

    #[test]
    fn tilt_is_limited() {
        let model = heavy_lift();
        let mut c = Cascade::new();
        let state = UavState {
            p_m: DVec3::ZERO,
            v_mps: DVec3::new(-4.0, 0.0, 0.0),
            attitude: DQuat::IDENTITY,
            rate_body_rad_s: DVec3::ZERO,
        };
        let sp = UavSetpoint::Velocity {
            v_mps: DVec3::new(100.0, 0.0, 0.0),
            yaw_rate_rad_s: 0.0,
        };
        let mut trace = ControlTrace::default();
        for _ in 0..400 {
            trace = c.step(&model, &state, &sp, 0.005).1;
        }
        // The demanded acceleration would tilt far beyond 45 degrees; the attitude set point
        // stops at the limit, and the rate set point at the rate limit.
        let demand = trace.a_sp_mps2 + DVec3::Z * GRAVITY;
        assert!(demand.angle_between(DVec3::Z) > 50f64.to_radians(), "{demand}");
        let tilt = (trace.attitude_sp * DVec3::Z).angle_between(DVec3::Z);
        assert!((tilt - 45f64.to_radians()).abs() < 1e-9, "{}", tilt.to_degrees());
        assert!(trace.rate_sp_rad_s.y.abs() <= 220f64.to_radians() + 1e-12);
        assert!(trace.v_sp_mps.x <= 15.0 / 3.6 + 1e-12);
    }
}
