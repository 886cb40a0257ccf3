//! The ranges of the mission's rules, vehicle limits and cameras, the planner's tunables and the
//! corridors' distances, and whether each UAV-pile row fits its base: values the trial divides
//! by, clamps between, loops over or lays bricks with, refused with the field and what was
//! expected rather than run as if they made sense.

use super::{Findings, Severity};
use crate::mission::{Camera, Mission, VehicleModel};

/// The longest trial the rules may ask for: a day.
const LONGEST_TRIAL_SECS: f64 = 24.0 * 3600.0;

/// The most a held brick's cruise may exceed its length bound: beyond it the tool speed limit
/// alone bounds the moves, and the magnet's hold is not modelled for them.
const MOST_LOADED_CRUISE_FACTOR: f64 = 4.0;

/// `value` must be finite and above zero.
pub(super) fn positive(f: &mut Findings, field: String, value: f64, what: &str) {
    if !(value.is_finite() && value > 0.0) {
        f.push(
            "not-positive",
            Severity::Error,
            field,
            format!("is {value}, expected {what} above 0"),
        );
    }
}

/// `value` must lie in the open range `lo` to `hi`.
fn between(f: &mut Findings, field: String, value: f64, (lo, hi): (f64, f64), what: &str) {
    if !(value.is_finite() && value > lo && value < hi) {
        f.push(
            "out-of-range",
            Severity::Error,
            field,
            format!("is {value}, expected {what} between {lo} and {hi}"),
        );
    }
}

/// `value` must be finite and zero or more.
pub(super) fn non_negative(f: &mut Findings, field: String, value: f64, what: &str) {
    if !(value.is_finite() && value >= 0.0) {
        f.push(
            "not-positive",
            Severity::Error,
            field,
            format!("is {value}, expected {what} of 0 or more"),
        );
    }
}

/// The most steps the separation supervisor may look ahead: a step far shorter than its
/// horizon would have every tick predict millions of positions and the trial stand still.
const MOST_SEPARATION_STEPS: f64 = 10_000.0;

/// The planner's gains, kernel, timeouts and counts, the separation supervisor's horizon and
/// distances, the exploration's altitude and overlap, and the corridors' distances.
pub(super) fn check_planner(m: &Mission, f: &mut Findings) {
    let p = &m.planner;
    let field = |name: &str| format!("planner.{name}");
    for (name, value) in [
        ("k_tr", p.k_tr),
        ("k_spot", p.k_spot),
        ("k_points", p.k_points),
        ("kernel_centre", p.kernel_centre),
        ("kernel_cross", p.kernel_cross),
        ("kernel_other", p.kernel_other),
        ("k_place_layer", p.k_place_layer),
        ("k_place_index", p.k_place_index),
        ("k_place_hindrance", p.k_place_hindrance),
    ] {
        non_negative(f, field(name), value, "a weight");
    }
    non_negative(f, field("hindrance_radius_m"), p.hindrance_radius_m, "a distance");
    for (name, value) in [
        ("spot_rest_secs", p.spot_rest_secs),
        ("collision_hold_secs", p.collision_hold_secs),
    ] {
        non_negative(f, field(name), value, "a time");
    }
    for (name, value) in [
        ("heartbeat_timeout_secs", p.heartbeat_timeout_secs),
        ("engage_timeout_secs", p.engage_timeout_secs),
    ] {
        positive(f, field(name), value, "a timeout");
    }
    for (name, count) in [
        ("pick_retry_limit", p.pick_retry_limit),
        ("ugv_trip_load", p.ugv_trip_load),
    ] {
        if count == 0 {
            f.push(
                "not-positive",
                Severity::Error,
                field(name),
                "is 0, expected at least 1".into(),
            );
        }
    }
    let s = &p.separation;
    positive(f, field("separation.horizon_secs"), s.horizon_secs, "a time");
    positive(f, field("separation.step_secs"), s.step_secs, "a time");
    if s.horizon_secs.is_finite() && s.step_secs > 0.0 && s.horizon_secs / s.step_secs > MOST_SEPARATION_STEPS
    {
        f.push(
            "out-of-range",
            Severity::Error,
            field("separation.step_secs"),
            format!(
                "is {}, expected at least the horizon ({} s) over {MOST_SEPARATION_STEPS}",
                s.step_secs, s.horizon_secs
            ),
        );
    }
    for (name, value) in [
        ("separation.min_horizontal_m", s.min_horizontal_m),
        ("separation.min_vertical_m", s.min_vertical_m),
        ("separation.min_distance_m", s.min_distance_m),
    ] {
        positive(f, field(name), value, "a distance");
    }
    let e = &p.exploration;
    positive(f, field("exploration.altitude_m"), e.altitude_m, "an altitude");
    // Tracks sharing all of the footprint would never move on.
    if !(e.overlap.is_finite() && (0.0..0.95).contains(&e.overlap)) {
        f.push(
            "out-of-range",
            Severity::Error,
            field("exploration.overlap"),
            format!(
                "is {}, expected a fraction of the footprint from 0 to under 0.95",
                e.overlap
            ),
        );
    }
    let c = &m.corridors;
    non_negative(
        f,
        "corridors.min_vertical_separation_m".into(),
        c.min_vertical_separation_m,
        "a distance",
    );
    non_negative(
        f,
        "corridors.crossing_clearance_m".into(),
        c.crossing_clearance_m,
        "a distance",
    );
}

/// A vehicle's top speed over the rules' limit for its kind is warned about: nothing in the
/// trial holds it to the rule, so it may break it.
fn over_rule(f: &mut Findings, field: String, speed_mps: f64, (rule, rule_mps): (&str, f64)) {
    if speed_mps.is_finite() && rule_mps.is_finite() && speed_mps > rule_mps + 1e-9 {
        f.push(
            "over-rule-speed",
            Severity::Warning,
            field,
            format!(
                "is {speed_mps} m/s, over the rules' {rule_mps} m/s ({rule}): the vehicle may break the rule"
            ),
        );
    }
}

/// The vehicles' bodies, rotors, gains, wheels, deck and arm: sizes, masses and constants the
/// dynamics divide by or integrate with, and gains the controllers multiply by.
pub(super) fn check_models(m: &Mission, f: &mut Findings) {
    for (name, model) in &m.presets {
        let at = |field: &str| format!("presets.{name}.{field}");
        match model {
            VehicleModel::Uav(u) => {
                for (field, value) in [
                    ("mass_kg", u.mass_kg),
                    ("thrust_coef", u.thrust_coef),
                    ("max_rotor_speed_rad_s", u.max_rotor_speed_rad_s),
                    ("motor_tau_up_secs", u.motor_tau_up_secs),
                    ("motor_tau_down_secs", u.motor_tau_down_secs),
                ] {
                    positive(f, at(field), value, "a value");
                }
                for (field, value) in [
                    ("moment_coef_m", u.moment_coef_m),
                    ("rotor_drag_coef", u.rotor_drag_coef),
                    ("gripper_offset_m", u.gripper_offset_m),
                ] {
                    non_negative(f, at(field), value, "a value");
                }
                if u.rotors.is_empty() {
                    f.push(
                        "not-positive",
                        Severity::Error,
                        at("rotors"),
                        "is empty, expected the rotors of a multirotor".into(),
                    );
                }
                let g = &u.gains;
                let mut gains = vec![
                    ("gains.position_p_xy".to_string(), g.position_p_xy),
                    ("gains.position_p_z".to_string(), g.position_p_z),
                    ("gains.attitude_p_roll_pitch".to_string(), g.attitude_p_roll_pitch),
                    ("gains.attitude_p_yaw".to_string(), g.attitude_p_yaw),
                ];
                for (loop_name, pid) in [
                    ("velocity_xy", &g.velocity_xy),
                    ("velocity_z", &g.velocity_z),
                    ("rate_roll_pitch", &g.rate_roll_pitch),
                    ("rate_yaw", &g.rate_yaw),
                ] {
                    for (term, value) in [("p", pid.p), ("i", pid.i), ("d", pid.d)] {
                        gains.push((format!("gains.{loop_name}.{term}"), value));
                    }
                }
                let v = &u.vision_pd;
                for (law, pd) in [("centre", &v.centre), ("yaw", &v.yaw), ("area", &v.area)] {
                    gains.push((format!("vision_pd.{law}.kp"), pd.kp));
                    gains.push((format!("vision_pd.{law}.kd"), pd.kd));
                }
                for (field, value) in gains {
                    non_negative(f, at(&field), value, "a gain");
                }
            }
            VehicleModel::Ugv(u) => {
                for (field, value) in [
                    ("size_m", u.size_m.min_element()),
                    ("mass_kg", u.mass_kg),
                    ("payload_kg", u.payload_kg),
                    ("wheel_radius_m", u.wheel_radius_m),
                    ("track_m", u.track_m),
                    ("wheelbase_m", u.wheelbase_m),
                    ("effective_track_m", u.effective_track_m),
                    ("arm.joint_speed_deg_s", u.arm.joint_speed_deg_s),
                    ("arm.reach_m", u.arm.reach_m),
                    ("arm.payload_kg", u.arm.payload_kg),
                ] {
                    positive(f, at(field), value, "a value");
                }
                non_negative(f, at("arm.tool_length_m"), u.arm.tool_length_m, "a length");
                between(
                    f,
                    at("arm.joint_limit_deg"),
                    u.arm.joint_limit_deg,
                    (0.0, 720.0 + 1e-9),
                    "a joint limit in degrees",
                );
                for (field, value) in [
                    ("front_pd.kp_v", u.front_pd.kp_v),
                    ("front_pd.yaw.kp", u.front_pd.yaw.kp),
                    ("front_pd.yaw.kd", u.front_pd.yaw.kd),
                ] {
                    non_negative(f, at(field), value, "a gain");
                }
                positive(
                    f,
                    at("front_pd.desired_area_px"),
                    u.front_pd.desired_area_px,
                    "an area",
                );
            }
        }
    }
}

/// How much slower than the loop inside it each outer loop of a UAV's cascade should be at
/// least: a position loop as fast as its velocity loop (or a velocity loop as fast as its
/// attitude loop) fights it, and the vehicle rings or diverges.
const CASCADE_SEPARATION: f64 = 1.0;

/// The UAV cascades' proportional gains, in 1/s: each outer loop slower than the loop inside it,
/// and each fast enough to be stepped at the simulation's rate (a gain times the step over 1
/// overshoots every step). Warnings: a mission may try such gains on purpose.
pub(super) fn check_cascade(m: &Mission, f: &mut Findings) {
    let dt = 1.0 / m.simulation.step_hz;
    for (name, model) in &m.presets {
        let VehicleModel::Uav(u) = model else { continue };
        let g = &u.gains;
        let loops = [
            (
                "gains.position_p_xy",
                g.position_p_xy,
                "gains.velocity_xy.p",
                g.velocity_xy.p,
            ),
            (
                "gains.position_p_z",
                g.position_p_z,
                "gains.velocity_z.p",
                g.velocity_z.p,
            ),
            (
                "gains.velocity_xy.p",
                g.velocity_xy.p,
                "gains.attitude_p_roll_pitch",
                g.attitude_p_roll_pitch,
            ),
        ];
        for (outer, outer_gain, inner, inner_gain) in loops {
            if outer_gain.is_finite()
                && inner_gain.is_finite()
                && outer_gain >= CASCADE_SEPARATION * inner_gain
            {
                f.push(
                    "cascade-order",
                    Severity::Warning,
                    format!("presets.{name}.{outer}"),
                    format!(
                        "is {outer_gain}, not below the loop inside it ({inner} = {inner_gain}): the cascade may ring or diverge"
                    ),
                );
            }
        }
        for (field, gain) in [
            ("gains.position_p_xy", g.position_p_xy),
            ("gains.position_p_z", g.position_p_z),
            ("gains.velocity_xy.p", g.velocity_xy.p),
            ("gains.velocity_z.p", g.velocity_z.p),
            ("gains.attitude_p_roll_pitch", g.attitude_p_roll_pitch),
            ("gains.attitude_p_yaw", g.attitude_p_yaw),
        ] {
            if gain.is_finite() && dt.is_finite() && gain * dt >= 1.0 {
                f.push(
                    "cascade-rate",
                    Severity::Warning,
                    format!("presets.{name}.{field}"),
                    format!(
                        "is {gain} 1/s, at least the simulation's step rate ({} Hz): each step would overshoot",
                        m.simulation.step_hz
                    ),
                );
            }
        }
    }
}

/// The rules' times, speeds, margins and distances.
pub(super) fn check_rules(m: &Mission, f: &mut Findings) {
    let r = &m.rules;
    if !(r.time_limit_secs.is_finite() && r.time_limit_secs > 0.0 && r.time_limit_secs <= LONGEST_TRIAL_SECS)
    {
        f.push(
            "out-of-range",
            Severity::Error,
            "rules.time_limit_secs",
            format!(
                "is {}, expected a trial length above 0 s and at most {LONGEST_TRIAL_SECS} s (the challenge: 1800)",
                r.time_limit_secs
            ),
        );
    }
    positive(
        f,
        "rules.uav_speed_limit_mps".into(),
        r.uav_speed_limit_mps,
        "a speed",
    );
    positive(
        f,
        "rules.ugv_speed_limit_mps".into(),
        r.ugv_speed_limit_mps,
        "a speed",
    );
    positive(
        f,
        "rules.min_lift_margin".into(),
        r.min_lift_margin,
        "a thrust-to-weight margin",
    );
    positive(
        f,
        "rules.min_uav_separation_m".into(),
        r.min_uav_separation_m,
        "a distance",
    );
    if !(r.min_gap_m.is_finite() && r.min_gap_m >= 0.0) {
        f.push(
            "not-positive",
            Severity::Error,
            "rules.min_gap_m",
            format!("is {}, expected a gap of 0 m or more", r.min_gap_m),
        );
    }
}

/// Each preset's motion limits (the controllers clamp between their negatives and themselves)
/// and cameras (a real pinhole: a field of view under 180 degrees, an image, a frame rate).
pub(super) fn check_presets(m: &Mission, f: &mut Findings) {
    for (name, model) in &m.presets {
        let limit = |field: &str| format!("presets.{name}.limits.{field}");
        match model {
            VehicleModel::Uav(u) => {
                let l = &u.limits;
                for (field, value) in [
                    ("max_horizontal_speed_mps", l.max_horizontal_speed_mps),
                    ("max_up_mps", l.max_up_mps),
                    ("max_down_mps", l.max_down_mps),
                    ("max_roll_pitch_rate_deg_s", l.max_roll_pitch_rate_deg_s),
                    ("max_yaw_rate_deg_s", l.max_yaw_rate_deg_s),
                ] {
                    positive(f, limit(field), value, "a limit");
                }
                between(
                    f,
                    limit("max_tilt_deg"),
                    l.max_tilt_deg,
                    (0.0, 90.0),
                    "a tilt in degrees",
                );
                over_rule(
                    f,
                    limit("max_horizontal_speed_mps"),
                    l.max_horizontal_speed_mps,
                    ("rules.uav_speed_limit_mps", m.rules.uav_speed_limit_mps),
                );
            }
            VehicleModel::Ugv(u) => {
                let l = &u.limits;
                for (field, value) in [
                    ("max_speed_mps", l.max_speed_mps),
                    ("max_accel_mps2", l.max_accel_mps2),
                    ("max_yaw_rate_rad_s", l.max_yaw_rate_rad_s),
                    ("max_yaw_accel_rad_s2", l.max_yaw_accel_rad_s2),
                ] {
                    positive(f, limit(field), value, "a limit");
                }
                over_rule(
                    f,
                    limit("max_speed_mps"),
                    l.max_speed_mps,
                    ("rules.ugv_speed_limit_mps", m.rules.ugv_speed_limit_mps),
                );
                let factor = u.arm.loaded_cruise_factor;
                if !(factor.is_finite() && (1.0..=MOST_LOADED_CRUISE_FACTOR).contains(&factor)) {
                    f.push(
                        "out-of-range",
                        Severity::Error,
                        format!("presets.{name}.arm.loaded_cruise_factor"),
                        format!(
                            "is {factor}, expected a factor of the arm's loaded joint speed from 1 to {MOST_LOADED_CRUISE_FACTOR}"
                        ),
                    );
                }
            }
        }
        for (i, camera) in model.cameras().iter().enumerate() {
            check_camera(f, &format!("presets.{name}.cameras[{i}]"), camera);
        }
    }
}

fn check_camera(f: &mut Findings, at: &str, c: &Camera) {
    between(
        f,
        format!("{at}.hfov_deg"),
        c.hfov_deg,
        (0.0, 180.0),
        "a field of view in degrees",
    );
    positive(f, format!("{at}.rate_hz"), c.rate_hz, "a frame rate");
    for (field, px) in [("width_px", c.width_px), ("height_px", c.height_px)] {
        if px == 0 {
            f.push(
                "not-positive",
                Severity::Error,
                format!("{at}.{field}"),
                "is 0, expected an image of at least 1 pixel".into(),
            );
        }
    }
}

/// Each UAV-pile row's bricks, end to end with the rules' gap between and at each end, fit the
/// pile's base.
pub(super) fn check_pile_rows(m: &Mission, f: &mut Findings) {
    let p = &m.uav_pile;
    for (i, row) in p.rows.iter().enumerate() {
        let n = f64::from(row.count);
        let need_m = n * m.bricks.get(row.colour).length_m + (n + 1.0) * m.rules.min_gap_m;
        if row.count > 0 && need_m > p.base_length_m + 1e-9 {
            f.push(
                "pile-row-too-long",
                Severity::Error,
                format!("uav_pile.rows[{i}].count"),
                format!(
                    "{} {} bricks need {need_m:.2} m with their gaps, the base is {:.2} m long",
                    row.count, row.colour, p.base_length_m
                ),
            );
        }
    }
}
