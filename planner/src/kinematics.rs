//! UR5-style 6-DOF arm kinematics from standard DH rows; pure math, no physics.
//!
//! Frames follow the standard Denavit–Hartenberg convention,
//! `T_i = Rz(theta_i) * Tz(d_i) * Tx(a_i) * Rx(alpha_i)`, so every pose here is expressed in the DH base
//! frame (frame 0), not in whatever frame a controller's UI shows.

pub use crate::mission::DhRow;

use glam::{DMat3, DMat4, DVec3, DVec4};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Slack allowed on `acos` arguments before a branch counts as unreachable; it absorbs rounding in poses
/// that sit exactly on a workspace boundary without admitting poses that are genuinely out of reach.
const ACOS_TOL: f64 = 1e-9;

/// Below this `|sin q5|` the wrist axes 4 and 6 are collinear and q6 cannot be separated from q4.
const WRIST_SINGULAR_EPS: f64 = 1e-9;

/// Solutions closer than this (max joint difference, modulo 2*pi) are the same configuration reached by
/// two branches, which happens on the boundaries between branches (e.g. q5 = 0 or a straight elbow).
const DUPLICATE_TOL: f64 = 1e-9;

/// Homogeneous transform of one DH link: frame i in frame i-1.
fn dh_transform(row: &DhRow, theta_rad: f64) -> DMat4 {
    let (st, ct) = theta_rad.sin_cos();
    let (sa, ca) = row.alpha_rad.sin_cos();
    DMat4::from_cols(
        DVec4::new(ct, st, 0.0, 0.0),
        DVec4::new(-st * ca, ct * ca, sa, 0.0),
        DVec4::new(st * sa, -ct * sa, ca, 0.0),
        DVec4::new(row.a_m * ct, row.a_m * st, row.d_m, 1.0),
    )
}

/// Inverse of a rigid transform; the transpose is exact where a general 4x4 inverse would add rounding.
fn rigid_inverse(m: &DMat4) -> DMat4 {
    let rt = DMat3::from_mat4(*m).transpose();
    DMat4::from_mat3_translation(rt, -(rt * m.w_axis.truncate()))
}

/// Wraps an angle into (-pi, pi].
fn wrap(angle_rad: f64) -> f64 {
    let w = angle_rad.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// Largest per-joint difference, each taken the short way round the circle.
fn max_wrapped_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap(x - y).abs())
        .fold(0.0, f64::max)
}

fn sum_sq_wrapped_diff(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| wrap(x - y).powi(2)).sum()
}

/// `acos` that treats arguments just outside [-1, 1] as rounding error and anything further (or NaN, from
/// a degenerate table) as an unreachable branch.
fn clamped_acos(x: f64) -> Option<f64> {
    (x.abs() <= 1.0 + ACOS_TOL).then(|| x.clamp(-1.0, 1.0).acos())
}

/// Pose of the flange (DH frame 6) in the DH base frame for joint angles `q_rad`.
pub fn forward(dh: &[DhRow; 6], q_rad: &[f64; 6]) -> DMat4 {
    dh.iter()
        .zip(q_rad)
        .fold(DMat4::IDENTITY, |acc, (row, &q)| acc * dh_transform(row, q))
}

/// All analytic inverse-kinematics solutions for `base_from_flange`, following the closed form of
/// Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms", and Andersen,
/// "Kinematics of a UR robot".
///
/// The closed form relies on the UR joint layout: `a1 = a4 = a5 = a6 = 0` and
/// `alpha = (pi/2, 0, 0, pi/2, -pi/2, 0)`; link lengths and offsets are read from `dh`, and `d2`/`d3` are
/// folded into the shoulder offset. Other tables give wrong answers rather than an error.
///
/// Returns up to 8 distinct solutions (shoulder left/right x wrist up/down x elbow up/down), each joint
/// wrapped to (-pi, pi]. Branches whose `acos` argument falls outside [-1, 1] are skipped, so an
/// unreachable pose yields an empty vector. At the wrist singularity (`|sin q5| ~ 0`) only `q4 + q6` is
/// determined; q6 is then fixed to 0 and q4 absorbs the whole rotation.
pub fn inverse(dh: &[DhRow; 6], base_from_flange: &DMat4) -> Vec<[f64; 6]> {
    let shoulder_offset = dh[1].d_m + dh[2].d_m + dh[3].d_m;
    let (a2, a3, d6) = (dh[1].a_m, dh[2].a_m, dh[5].d_m);
    let t06 = base_from_flange;
    let (n, o, a, p) = (t06.x_axis, t06.y_axis, t06.z_axis, t06.w_axis);

    // The wrist centre (frame 5 origin) must lie on the plane at the shoulder offset from the base axis,
    // which fixes q1 up to the left/right choice.
    let p05 = p.truncate() - d6 * a.truncate();
    let r = p05.x.hypot(p05.y);
    let Some(phi) = clamped_acos(shoulder_offset / r) else {
        return Vec::new();
    };
    let psi = p05.y.atan2(p05.x);

    let mut solutions: Vec<[f64; 6]> = Vec::with_capacity(8);
    for q1 in [psi + phi + FRAC_PI_2, psi - phi + FRAC_PI_2] {
        let (s1, c1) = q1.sin_cos();
        // Joint 2's axis z1, seen from the flange, is (s5 c6, -s5 s6, c5). Hawkins takes c5 from the
        // position instead; once q1 satisfies the wrist-centre constraint the two agree, but this form
        // keeps full precision near q5 = 0 where acos would lose half the digits.
        let z1 = DVec3::new(s1, -c1, 0.0);
        let (nz, oz, az) = (n.truncate().dot(z1), o.truncate().dot(z1), a.truncate().dot(z1));
        let q5_abs = nz.hypot(oz).atan2(az);
        for q5 in [q5_abs, -q5_abs] {
            let s5 = q5.sin();
            let q6 = if s5.abs() < WRIST_SINGULAR_EPS {
                0.0
            } else {
                (-oz / s5).atan2(nz / s5)
            };

            let t01 = dh_transform(&dh[0], q1);
            let t45 = dh_transform(&dh[4], q5);
            let t56 = dh_transform(&dh[5], q6);
            let t14 = rigid_inverse(&t01) * *t06 * rigid_inverse(&(t45 * t56));
            // Joints 2 and 3 form a planar two-link arm in the x-y plane of frame 1.
            let p14 = t14.w_axis;
            let reach_sq = p14.x * p14.x + p14.y * p14.y;
            let Some(q3_abs) = clamped_acos((reach_sq - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)) else {
                continue;
            };
            for q3 in [q3_abs, -q3_abs] {
                let (s3, c3) = q3.sin_cos();
                let q2 = p14.y.atan2(p14.x) - (a3 * s3).atan2(a2 + a3 * c3);
                let t13 = dh_transform(&dh[1], q2) * dh_transform(&dh[2], q3);
                let t34 = rigid_inverse(&t13) * t14;
                let q4 = t34.x_axis.y.atan2(t34.x_axis.x);

                let q = [q1, q2, q3, q4, q5, q6].map(wrap);
                if !solutions.iter().any(|s| max_wrapped_diff(s, &q) < DUPLICATE_TOL) {
                    solutions.push(q);
                }
            }
        }
    }
    solutions
}

/// The solution closest to `current`, or `None` if there are none.
///
/// Closeness is the largest single-joint difference (each taken modulo 2*pi, the short way round), since
/// the slowest joint bounds the move time when joints move together; ties fall back to the sum of squared
/// differences. The chosen solution is returned as given (wrapped to (-pi, pi]), not shifted toward
/// `current`.
pub fn nearest(solutions: &[[f64; 6]], current: &[f64; 6]) -> Option<[f64; 6]> {
    solutions.iter().copied().min_by(|a, b| {
        let key = |s: &[f64; 6]| (max_wrapped_diff(s, current), sum_sq_wrapped_diff(s, current));
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    })
}

/// True when every joint satisfies `|q_i| <= limit_rad`; NaN joints fail.
pub fn within_limits(q: &[f64; 6], limit_rad: f64) -> bool {
    q.iter().all(|x| x.abs() <= limit_rad)
}

/// Flange pose at `position_m` with its z axis pointing straight down (base -Z) and its x axis at
/// `yaw_rad` from base +X, measured counter-clockwise in the base xy plane.
pub fn flange_down_pose(position_m: DVec3, yaw_rad: f64) -> DMat4 {
    let (s, c) = yaw_rad.sin_cos();
    let x = DVec3::new(c, s, 0.0);
    let z = DVec3::NEG_Z;
    DMat4::from_mat3_translation(DMat3::from_cols(x, z.cross(x), z), position_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ur5_dh() -> [DhRow; 6] {
        crate::mission::ur5_dh().try_into().unwrap()
    }

    fn position(m: &DMat4) -> DVec3 {
        m.w_axis.truncate()
    }

    /// Largest element-wise difference of the rotation blocks.
    fn rotation_error(a: &DMat4, b: &DMat4) -> f64 {
        let d = DMat3::from_mat4(*a) - DMat3::from_mat4(*b);
        d.to_cols_array().iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    fn assert_reproduces(q: &[f64; 6], target: &DMat4, tol: f64) {
        let got = forward(&ur5_dh(), q);
        let pos_err = (position(&got) - position(target)).length();
        let rot_err = rotation_error(&got, target);
        assert!(
            pos_err < tol && rot_err < tol,
            "q={q:?} pos_err={pos_err:e} rot_err={rot_err:e}"
        );
    }

    const GENERIC_Q: [f64; 6] = [0.3, -1.2, 1.0, -0.7, 1.1, 0.4];

    #[test]
    #[expect(
        clippy::approx_constant,
        reason = "UR's published joint values are kept verbatim"
    )]
    fn fk_matches_published_flange_positions() {
        let cases = [
            ([0.0; 6], DVec3::new(-0.81725, -0.19145, -0.00549)),
            (
                [
                    1.658062789,
                    5.235987756,
                    2.844886681,
                    4.01425728,
                    2.00712864,
                    0.523598776,
                ],
                DVec3::new(0.09445, -0.22632, 0.02455),
            ),
            (
                [
                    0.0,
                    1.623156204,
                    2.862339973,
                    5.585053606,
                    4.36332313,
                    2.862339973,
                ],
                DVec3::new(-0.00825, -0.08100, 0.07599),
            ),
        ];
        for (q, expected) in cases {
            let got = position(&forward(&ur5_dh(), &q));
            assert!(
                (got - expected).abs().max_element() < 1e-4,
                "q={q:?} got={got} expected={expected}"
            );
        }
    }

    #[test]
    fn fk_rotation_is_orthonormal() {
        let r = DMat3::from_mat4(forward(&ur5_dh(), &GENERIC_Q));
        assert!((r * r.transpose()).abs_diff_eq(DMat3::IDENTITY, 1e-12));
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn generic_pose_has_eight_distinct_solutions() {
        let target = forward(&ur5_dh(), &GENERIC_Q);
        let solutions = inverse(&ur5_dh(), &target);
        assert_eq!(solutions.len(), 8, "{solutions:?}");
        for q in &solutions {
            assert_reproduces(q, &target, 1e-9);
        }
    }

    #[test]
    fn pose_beyond_reach_has_no_solutions() {
        assert!(inverse(&ur5_dh(), &flange_down_pose(DVec3::new(2.0, 0.0, 0.0), 0.0)).is_empty());
        assert!(inverse(&ur5_dh(), &flange_down_pose(DVec3::new(0.0, 1.2, 1.2), 0.7)).is_empty());
    }

    #[test]
    fn wrist_singularity_fixes_q6_to_zero() {
        let q = [0.4, -1.0, 1.3, 0.2, 0.0, 0.9];
        let target = forward(&ur5_dh(), &q);
        let solutions = inverse(&ur5_dh(), &target);
        // Only the original shoulder branch is singular; the mirrored one keeps a real wrist angle.
        let singular: Vec<_> = solutions.iter().filter(|s| s[4].sin().abs() < 1e-9).collect();
        assert!(!singular.is_empty(), "{solutions:?}");
        for s in singular {
            assert_eq!(s[5], 0.0);
        }
        for s in &solutions {
            assert_reproduces(s, &target, 1e-9);
        }
    }

    #[test]
    fn flange_down_pose_is_reachable_pointing_down() {
        let target = flange_down_pose(DVec3::new(0.4, 0.2, -0.1), 0.3);
        let solutions = inverse(&ur5_dh(), &target);
        assert!(!solutions.is_empty());
        let pointing_down = solutions.iter().any(|q| {
            let z = forward(&ur5_dh(), q).z_axis.truncate();
            z.abs_diff_eq(DVec3::NEG_Z, 1e-9)
        });
        assert!(pointing_down);
        for q in &solutions {
            assert_reproduces(q, &target, 1e-6);
        }
    }

    #[test]
    fn flange_down_pose_axes() {
        let m = flange_down_pose(DVec3::new(1.0, 2.0, 3.0), FRAC_PI_2);
        assert!(m.x_axis.truncate().abs_diff_eq(DVec3::Y, 1e-12));
        assert!(m.y_axis.truncate().abs_diff_eq(DVec3::X, 1e-12));
        assert!(m.z_axis.truncate().abs_diff_eq(DVec3::NEG_Z, 1e-12));
        assert_eq!(position(&m), DVec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn nearest_picks_the_solution_next_to_current() {
        let solutions = inverse(&ur5_dh(), &forward(&ur5_dh(), &GENERIC_Q));
        let current = GENERIC_Q.map(|x| x + 0.01);
        let best = nearest(&solutions, &current).unwrap();
        assert!(max_wrapped_diff(&best, &GENERIC_Q) < 1e-9, "{best:?}");
    }

    #[test]
    fn nearest_measures_differences_modulo_two_pi() {
        let across_seam = [3.1, 0.0, 0.0, 0.0, 0.0, 0.0];
        let same_side = [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let current = [-3.1, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(nearest(&[same_side, across_seam], &current), Some(across_seam));
        assert_eq!(nearest(&[], &current), None);
    }

    #[test]
    fn nearest_uses_max_joint_difference() {
        // The metrics disagree here: sum of squares prefers `concentrated` (0.36 vs 0.75), max prefers
        // `spread` (0.5 vs 0.6).
        let spread = [0.5, 0.5, 0.5, 0.0, 0.0, 0.0];
        let concentrated = [0.6, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(nearest(&[concentrated, spread], &[0.0; 6]), Some(spread));
    }

    #[test]
    fn within_limits_checks_every_joint() {
        assert!(within_limits(&[PI, -PI, 0.0, 1.0, -1.0, 2.0], PI));
        assert!(!within_limits(&[0.0, 0.0, 0.0, 0.0, 0.0, 3.2], PI));
        assert!(!within_limits(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], PI));
    }

    #[test]
    fn wrap_stays_in_half_open_interval() {
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(3.0 * TAU + 0.5) - 0.5).abs() < 1e-12);
        assert!((wrap(-0.5 - TAU) + 0.5).abs() < 1e-12);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn ik_round_trip(
            mut q in prop::array::uniform6(-TAU..TAU),
            // Keeps |sin q5| > 0.05, away from the wrist singularity where q4/q6 are not separable and
            // the original q cannot be recovered; built directly rather than filtered so no case is lost.
            q5 in prop_oneof![0.06..PI - 0.06, -PI + 0.06..-0.06, TAU + 0.06..TAU + PI - 0.06],
        ) {
            q[4] = q5;
            let target = forward(&ur5_dh(), &q);
            let solutions = inverse(&ur5_dh(), &target);
            prop_assert!(!solutions.is_empty());
            for s in &solutions {
                prop_assert!(s.iter().all(|x| *x > -PI && *x <= PI));
                let got = forward(&ur5_dh(), s);
                prop_assert!((position(&got) - position(&target)).length() < 1e-6, "{s:?}");
                prop_assert!(rotation_error(&got, &target) < 1e-6, "{s:?}");
            }
            let closest = solutions.iter().map(|s| max_wrapped_diff(s, &q)).fold(f64::INFINITY, f64::min);
            prop_assert!(closest < 1e-6, "closest={closest:e} solutions={solutions:?}");
        }
    }
}
