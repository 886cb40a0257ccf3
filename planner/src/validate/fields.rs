//! The ranges of the site's and the vehicles' remaining fields: the counts the layout loops
//! over and allocates for, the walls' and piles' sizes and gaps, the bricks' plates and points,
//! the start poses, and the vectors of the vehicle models (rotor positions, camera and arm
//! mounts, the arm's DH rows). Each is refused with its field and what was expected, NaN and
//! infinities included, before the layout is made from them.

use super::ranges::{non_negative, positive};
use super::{Findings, Severity};
use crate::colour::Colour;
use crate::mission::{Mission, VehicleModel};

/// The most bricks one pile block, pattern layer or count may hold: far beyond any arena, and
/// short of what would make the layout allocate without end.
const MOST_COUNT: u32 = 1000;
/// The most layers a wall, and partitions a pile, may have.
const MOST_LAYERS: u32 = 50;
const MOST_PARTITIONS: u32 = 100;
/// The most fixtures a UGV's deck may have.
const MOST_DECK_FIXTURES: u32 = 16;
/// The largest angle, in degrees either way, a yaw or a mount angle may be given as.
const MOST_ANGLE_DEG: f64 = 360.0;
/// The farthest a mount, rotor or DH offset may lie from its body, in metres.
const MOST_OFFSET_M: f64 = 10.0;

/// `value` must be finite and within `most` of zero either way.
fn within(f: &mut Findings, field: String, value: f64, most: f64, what: &str) {
    if !(value.is_finite() && value.abs() <= most) {
        f.push(
            "out-of-range",
            Severity::Error,
            field,
            format!("is {value}, expected {what} from -{most} to {most}"),
        );
    }
}

/// A count must lie from `least` to `most`: under it is `not-positive` (an empty wall, pile or
/// deck), over it `out-of-range`.
fn count(f: &mut Findings, field: String, value: u32, (least, most): (u32, u32), what: &str) {
    if value < least || value > most {
        f.push(
            if value < least {
                "not-positive"
            } else {
                "out-of-range"
            },
            Severity::Error,
            field,
            format!("is {value}, expected {what} from {least} to {most}"),
        );
    }
}

/// `check` on each component of a vector, named `field[i]`.
fn each<const N: usize>(
    f: &mut Findings,
    field: &str,
    components: [f64; N],
    check: impl Fn(&mut Findings, String, f64),
) {
    for (i, c) in components.into_iter().enumerate() {
        check(f, format!("{field}[{i}]"), c);
    }
}

/// The counts the layout loops over and allocates for: checked before [`crate::layout::Layout`]
/// is made, as the shapes are.
pub(super) fn check_counts(m: &Mission, f: &mut Findings) {
    count(
        f,
        "uav_pile.partitions".into(),
        m.uav_pile.partitions,
        (1, MOST_PARTITIONS),
        "partitions",
    );
    count(
        f,
        "uav_wall.layers".into(),
        m.uav_wall.layers,
        (1, MOST_LAYERS),
        "layers",
    );
    count(
        f,
        "ugv_wall.layers".into(),
        m.ugv_wall.layers,
        (1, MOST_LAYERS),
        "layers",
    );
    count(
        f,
        "rules.orange_per_layer".into(),
        m.rules.orange_per_layer,
        (0, MOST_COUNT),
        "bricks",
    );
    for (i, row) in m.uav_pile.rows.iter().enumerate() {
        count(
            f,
            format!("uav_pile.rows[{i}].count"),
            row.count,
            (0, MOST_COUNT),
            "bricks",
        );
    }
    for (i, block) in m.ugv_pile.blocks.iter().enumerate() {
        count(
            f,
            format!("ugv_pile.blocks[{i}].count"),
            block.count,
            (0, MOST_COUNT),
            "bricks",
        );
        count(
            f,
            format!("ugv_pile.blocks[{i}].per_level"),
            block.per_level,
            (1, MOST_COUNT),
            "bricks",
        );
    }
    for (name, model) in &m.presets {
        if let VehicleModel::Ugv(u) = model {
            count(
                f,
                format!("presets.{name}.deck_capacity"),
                u.deck_capacity,
                (1, MOST_DECK_FIXTURES),
                "fixtures",
            );
        }
    }
}

/// The site's sizes, gaps, plates, points and start poses that the shapes' checks do not cover.
pub(super) fn check_site(m: &Mission, f: &mut Findings) {
    let zone = &m.arena.takeoff_zone;
    each(
        f,
        "arena.takeoff_zone.size_m",
        zone.size_m.to_array(),
        |f, k, v| positive(f, k, v, "a size"),
    );
    // Where each footprint stands: in the arena (its extent is checked against the arena's
    // edge once the layout is made), at a yaw given as an angle.
    for (field, at, yaw) in [
        ("arena.takeoff_zone", zone.centre_m, zone.yaw_deg),
        ("uav_pile", m.uav_pile.centre_m, m.uav_pile.yaw_deg),
        ("ugv_pile", m.ugv_pile.centre_m, m.ugv_pile.yaw_deg),
        ("uav_wall", m.uav_wall.base_centre_m, m.uav_wall.yaw_deg),
        ("ugv_wall", m.ugv_wall.corner_m, m.ugv_wall.yaw_deg),
    ] {
        let point = if field.ends_with("wall") && field.starts_with("ugv") {
            "corner_m"
        } else if field == "uav_wall" {
            "base_centre_m"
        } else {
            "centre_m"
        };
        each(f, &format!("{field}.{point}"), at.to_array(), |f, k, v| {
            non_negative(f, k, v, "a position in the arena")
        });
        within(f, format!("{field}.yaw_deg"), yaw, MOST_ANGLE_DEG, "an angle");
    }
    for colour in Colour::ALL {
        let b = m.bricks.get(colour);
        let at = |name: &str| format!("bricks.{colour}.{name}");
        non_negative(f, at("points_uav_wall"), b.points_uav_wall, "points");
        non_negative(f, at("points_ugv_wall"), b.points_ugv_wall, "points");
        for (i, p) in b.plates.iter().enumerate() {
            let plate = |name: &str| format!("bricks.{colour}.plates[{i}].{name}");
            positive(f, plate("length_m"), p.length_m, "a plate length");
            positive(f, plate("width_m"), p.width_m, "a plate width");
            within(
                f,
                plate("offset_m"),
                p.offset_m,
                b.length_m.abs() / 2.0,
                "an offset along the brick",
            );
            if p.width_m > b.width_m {
                f.push(
                    "plate-too-wide",
                    Severity::Error,
                    plate("width_m"),
                    format!(
                        "is {} m, expected no wider than the brick's {} m",
                        p.width_m, b.width_m
                    ),
                );
            }
        }
    }
    let pile = &m.uav_pile;
    positive(
        f,
        "uav_pile.channel_width_m".into(),
        pile.channel_width_m,
        "a width",
    );
    positive(
        f,
        "uav_pile.channel_height_m".into(),
        pile.channel_height_m,
        "a height",
    );
    if pile.channel_width_m > pile.channel_spacing_m {
        f.push(
            "channels-overlap",
            Severity::Error,
            "uav_pile.channel_width_m",
            format!(
                "is {} m, expected no wider than the channels' spacing of {} m",
                pile.channel_width_m, pile.channel_spacing_m
            ),
        );
    }
    non_negative(f, "ugv_pile.block_gap_m".into(), m.ugv_pile.block_gap_m, "a gap");
    non_negative(f, "ugv_pile.brick_gap_m".into(), m.ugv_pile.brick_gap_m, "a gap");
    let wall = &m.uav_wall;
    positive(
        f,
        "uav_wall.facade_thickness_m".into(),
        wall.facade_thickness_m,
        "a thickness",
    );
    if !(wall.zigzag_deg.is_finite() && (0.0..90.0).contains(&wall.zigzag_deg)) {
        f.push(
            "out-of-range",
            Severity::Error,
            "uav_wall.zigzag_deg",
            format!(
                "is {}, expected an angle from 0 up to 90 degrees",
                wall.zigzag_deg
            ),
        );
    }
    for (i, c) in wall.channels.iter().enumerate() {
        let at = |name: &str| format!("uav_wall.channels[{i}].{name}");
        for (name, v) in [
            ("length_m", c.length_m),
            ("top_width_m", c.top_width_m),
            ("bottom_width_m", c.bottom_width_m),
            ("depth_m", c.depth_m),
        ] {
            positive(f, at(name), v, "a size");
        }
        if c.bottom_width_m > c.top_width_m {
            f.push(
                "channel-shape",
                Severity::Error,
                at("bottom_width_m"),
                format!(
                    "is {} m, expected no wider than the channel's top of {} m (the sides slope inwards)",
                    c.bottom_width_m, c.top_width_m
                ),
            );
        }
    }
    for (i, s) in m.ugv_wall.segments.iter().enumerate() {
        let at = |name: &str| format!("ugv_wall.segments[{i}].{name}");
        for (name, v) in [
            ("length_m", s.length_m),
            ("width_m", s.width_m),
            ("thickness_m", s.thickness_m),
        ] {
            positive(f, at(name), v, "a size");
        }
    }
    for (agent, v) in &m.vehicles {
        each(
            f,
            &format!("vehicles.{agent}.start_m"),
            v.start_m.to_array(),
            |f, k, x| {
                non_negative(f, k, x, "a position in the arena");
            },
        );
        within(
            f,
            format!("vehicles.{agent}.start_yaw_deg"),
            v.start_yaw_deg,
            MOST_ANGLE_DEG,
            "an angle",
        );
    }
}

/// The vectors of the vehicle models: rotor positions, inertia and size, camera and arm
/// mounts, and the arm's DH rows.
pub(super) fn check_model_vectors(m: &Mission, f: &mut Findings) {
    for (name, model) in &m.presets {
        let at = |field: &str| format!("presets.{name}.{field}");
        let offset =
            |f: &mut Findings, k: String, v: f64| within(f, k, v, MOST_OFFSET_M, "an offset in metres");
        let angle = |f: &mut Findings, k: String, v: f64| within(f, k, v, MOST_ANGLE_DEG, "an angle");
        for (i, c) in model.cameras().iter().enumerate() {
            each(
                f,
                &at(&format!("cameras[{i}].mount_xyz_m")),
                c.mount_xyz_m.to_array(),
                offset,
            );
            each(
                f,
                &at(&format!("cameras[{i}].mount_rpy_deg")),
                c.mount_rpy_deg.to_array(),
                angle,
            );
        }
        match model {
            VehicleModel::Uav(u) => {
                each(f, &at("inertia_kg_m2"), u.inertia_kg_m2.to_array(), |f, k, v| {
                    positive(f, k, v, "a moment of inertia")
                });
                for (i, r) in u.rotors.iter().enumerate() {
                    each(
                        f,
                        &at(&format!("rotors[{i}].position_flu_m")),
                        r.position_flu_m.to_array(),
                        offset,
                    );
                }
            }
            VehicleModel::Ugv(u) => {
                each(f, &at("size_m"), u.size_m.to_array(), |f, k, v| {
                    positive(f, k, v, "a size")
                });
                each(f, &at("arm.mount_xyz_m"), u.arm.mount_xyz_m.to_array(), offset);
                angle(f, at("arm.mount_yaw_deg"), u.arm.mount_yaw_deg);
                if u.arm.dh.is_empty() {
                    f.push(
                        "not-positive",
                        Severity::Error,
                        at("arm.dh"),
                        "is empty, expected the arm's Denavit-Hartenberg rows".into(),
                    );
                }
                for (i, row) in u.arm.dh.iter().enumerate() {
                    offset(f, at(&format!("arm.dh[{i}].a_m")), row.a_m);
                    offset(f, at(&format!("arm.dh[{i}].d_m")), row.d_m);
                    within(
                        f,
                        at(&format!("arm.dh[{i}].alpha_rad")),
                        row.alpha_rad,
                        std::f64::consts::TAU,
                        "an angle in radians",
                    );
                }
            }
        }
    }
}
