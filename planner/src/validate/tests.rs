use super::*;
use crate::pattern::Pattern;

fn codes(m: &Mission) -> Vec<(&'static str, Severity, String)> {
    validate(m)
        .into_iter()
        .map(|d| (d.code, d.severity, d.message))
        .collect()
}

fn errors_with(m: &Mission, code: &str) -> Vec<Diagnostic> {
    validate(m)
        .into_iter()
        .filter(|d| d.code == code && d.severity == Severity::Error)
        .collect()
}

fn set_line(m: &mut Mission, text: &str) {
    let line = crate::pattern::PatternLine::parse(text).unwrap();
    let i = m.pattern.line_index(line.wall, line.run, line.layer).unwrap();
    m.pattern.lines[i] = line;
}

#[test]
fn the_default_mission_is_valid() {
    let m = Mission::default();
    let d = validate(&m);
    assert!(!has_errors(&d), "{d:#?}");
}

#[test]
fn an_overlong_layer_is_refused() {
    let mut m = Mission::default();
    set_line(&mut m, "Channel 1, Layer 1: RED RED RED RED GREEN GREEN BLUE RED");
    let e = errors_with(&m, "layer-overflow");
    assert_eq!(e.len(), 1, "{:?}", codes(&m));
    assert_eq!(e[0].field, "pattern[0]");
    assert!(
        e[0].message.contains("longer than the 4.00 m channel"),
        "{}",
        e[0].message
    );
}

#[test]
fn wrong_colours_are_refused() {
    let mut m = Mission::default();
    set_line(&mut m, "Channel 2, Layer 1: RED RED RED GREEN GREEN BLUE BLUE");
    set_line(&mut m, "Channel 3, Layer 1: RED RED RED RED GREEN ORANGE");
    set_line(&mut m, "Segment 2, Layer 3: ORANGE RED");
    let e = errors_with(&m, "layer-colours");
    assert_eq!(e.len(), 3, "{e:#?}");
    assert!(e.iter().any(|d| {
        d.message
            .contains("expected an order of RED RED RED RED GREEN GREEN BLUE")
    }));
    assert!(
        e.iter()
            .any(|d| d.message.contains("orange bricks belong only in Channel 4"))
    );
    assert!(e.iter().any(|d| d.message.contains("reserved for orange")));
}

#[test]
fn an_unsupported_brick_is_refused() {
    let mut m = Mission::default();
    m.rules.layer_recipe = vec![Colour::Red];
    m.uav_wall.layers = 2;
    m.pattern = Pattern::generate(1, &m.pattern_spec());
    // Layer 1 holds one red brick in the middle of 4 m; a red at the far end above it has
    // nothing under it.
    set_line(&mut m, "Channel 1, Layer 2: RED");
    assert!(
        errors_with(&m, "unsupported-brick").is_empty(),
        "centred over the brick below"
    );
    m.rules.layer_recipe = vec![Colour::Red, Colour::Red];
    set_line(&mut m, "Channel 1, Layer 2: RED RED");
    let e = errors_with(&m, "unsupported-brick");
    assert_eq!(e.len(), 2, "{:?}", codes(&m));
    assert!(
        e[0].message.contains("Channel 1, Layer 2, brick 1"),
        "{}",
        e[0].message
    );
}

#[test]
fn a_short_pile_is_refused() {
    let mut m = Mission::default();
    m.uav_pile.rows[4].count = 10;
    m.ugv_pile.blocks[1].count = 4;
    let e = errors_with(&m, "pile-short");
    assert_eq!(e.len(), 2);
    assert!(
        e[0].message
            .contains("22 red bricks, the UAV wall pattern needs 24"),
        "{}",
        e[0].message
    );
    assert!(
        e[1].message
            .contains("4 blue bricks, the UGV wall pattern needs 5"),
        "{}",
        e[1].message
    );
}

#[test]
fn a_brick_too_heavy_for_every_uav_is_refused() {
    let mut m = Mission::default();
    for v in m.vehicles.values_mut().filter(|v| v.preset == "heavy-lift") {
        v.preset = "iris".into();
    }
    let e = errors_with(&m, "brick-too-heavy");
    let fields: Vec<&str> = e.iter().map(|d| d.field.as_str()).collect();
    assert!(
        fields.contains(&"bricks.orange.mass_kg") && fields.contains(&"bricks.blue.mass_kg"),
        "{fields:?}"
    );
    assert!(
        e[0].message.contains("expected at least 1.30"),
        "{}",
        e[0].message
    );
    // One iris among heavy-lift UAVs is only warned about: it just gets no heavy bricks.
    let mut m = Mission::default();
    m.vehicles
        .get_mut(&crate::mission::AgentId::new("uav1"))
        .unwrap()
        .preset = "iris".into();
    assert!(errors_with(&m, "brick-too-heavy").is_empty());
    assert!(
        validate(&m)
            .iter()
            .any(|d| d.code == "brick-too-heavy" && d.field == "vehicles.uav1")
    );
}

#[test]
fn corridors_too_close_or_outside_are_refused() {
    let mut m = Mission::default();
    m.corridors.altitudes_m = vec![3.0, 4.5, 25.0];
    let spacing = errors_with(&m, "corridor-spacing");
    assert_eq!(spacing.len(), 1);
    assert!(
        spacing[0].message.contains("3 m and 4.5 m are 1.50 m apart"),
        "{}",
        spacing[0].message
    );
    assert_eq!(errors_with(&m, "corridor-outside").len(), 1);
}

#[test]
fn corridors_as_far_apart_as_the_rule_are_warned_of_the_height_error() {
    let m = Mission::default();
    assert!(validate(&m).iter().all(|d| d.code != "corridor-margin"));
    let mut m = Mission::default();
    m.corridors.altitudes_m = vec![3.0, 5.0, 7.0];
    m.corridors.min_vertical_separation_m = 2.0;
    let warned: Vec<Diagnostic> = validate(&m)
        .into_iter()
        .filter(|d| d.code == "corridor-margin")
        .collect();
    assert_eq!(warned.len(), 2, "{warned:?}");
    assert!(warned.iter().all(|d| d.severity == Severity::Warning));
    assert!(
        warned[0].message.contains("3 m and 5 m are 2.00 m apart")
            && warned[0].message.contains("within 1.52 m"),
        "{}",
        warned[0].message
    );
}

#[test]
fn things_outside_the_arena_or_overlapping_are_refused() {
    let mut m = Mission::default();
    m.uav_pile.centre_m.x = 2.0;
    let e = errors_with(&m, "outside-arena");
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].field, "uav_pile");
    let mut m = Mission::default();
    m.ugv_pile.centre_m = m.arena.takeoff_zone.centre_m;
    let e = errors_with(&m, "overlap");
    assert_eq!(e.len(), 1);
    assert!(e[0].field == "arena.takeoff_zone" && e[0].message == "overlaps ugv_pile");
    let mut m = Mission::default();
    m.uav_wall.base_centre_m = m.uav_pile.centre_m;
    assert_eq!(errors_with(&m, "overlap").len(), 1);
}

#[test]
fn ugv_slots_out_of_reach_are_refused() {
    let mut m = Mission::default();
    m.ugv_wall.layers = 8;
    m.ugv_pile.blocks.iter_mut().for_each(|b| b.count *= 2);
    m.pattern = Pattern::generate(3, &m.pattern_spec());
    let e = errors_with(&m, "ugv-reach");
    assert!(!e.is_empty());
    assert!(
        e.iter().all(|d| d.message.contains("Layer 8")
            || d.message.contains("Layer 7")
            || d.message.contains("Layer 6")),
        "{e:#?}"
    );
    // A shorter arm reaches nothing at all.
    let mut m = Mission::default();
    let Some(VehicleModel::Ugv(ugv)) = m.presets.get_mut("husky-ur5") else {
        panic!()
    };
    ugv.arm.dh[1].a_m = -0.1;
    ugv.arm.dh[2].a_m = -0.1;
    assert_eq!(errors_with(&m, "ugv-reach").len(), 45);
}

#[test]
fn missing_and_extra_pattern_lines_are_refused() {
    let mut m = Mission::default();
    m.pattern.lines.remove(0);
    m.pattern
        .lines
        .push(crate::pattern::PatternLine::parse("Channel 5, Layer 1: RED").unwrap());
    let missing = errors_with(&m, "pattern-missing-line");
    assert_eq!(missing.len(), 1);
    assert!(missing[0].message.contains("\"Channel 1, Layer 1\""));
    let extra = errors_with(&m, "pattern-no-such-run");
    assert_eq!(extra.len(), 1);
    assert_eq!(extra[0].pattern_line, Some(m.pattern.lines.len() - 1));
}

#[test]
fn unknown_presets_and_empty_fleets_are_refused() {
    let mut m = Mission::default();
    m.vehicles
        .get_mut(&crate::mission::AgentId::new("ugv1"))
        .unwrap()
        .preset = "tank".into();
    let e = errors_with(&m, "unknown-preset");
    assert_eq!(e.len(), 1);
    assert!(
        e[0].message
            .contains("expected one of heavy-lift, husky-ur5, iris")
    );
    assert_eq!(errors_with(&m, "no-vehicle").len(), 1);
}

#[test]
fn degenerate_shapes_stop_before_geometry() {
    let mut m = Mission::default();
    m.uav_pile.partitions = 0;
    m.bricks.red.length_m = 0.0;
    let d = validate(&m);
    assert!(d.iter().all(|d| d.code == "not-positive"), "{d:#?}");
    assert_eq!(d.len(), 2);
}

#[test]
fn simulation_settings_are_checked() {
    let mut m = Mission::default();
    m.simulation.step_hz = 10.0;
    m.simulation.solver_iterations = 0;
    m.simulation.magnet_attach_fail_prob = 1.5;
    m.simulation.camera_noise.centre_sigma_px = -1.0;
    m.rules.scoring.position_tolerance_m = 0.0;
    m.rules.scoring.tilt_tolerance_deg = 90.0;
    let found: Vec<(&str, String)> = validate(&m).into_iter().map(|d| (d.code, d.field)).collect();
    for expected in [
        ("step-rate", "simulation.step_hz"),
        ("solver-iterations", "simulation.solver_iterations"),
        ("not-probability", "simulation.magnet_attach_fail_prob"),
        ("not-positive", "simulation.camera_noise.centre_sigma_px"),
        ("scoring-tolerance", "rules.scoring.position_tolerance_m"),
        ("scoring-tolerance", "rules.scoring.tilt_tolerance_deg"),
    ] {
        assert!(
            found.contains(&(expected.0, expected.1.into())),
            "{expected:?} not in {found:?}"
        );
    }
    assert!(validate(&Mission::default()).is_empty());
}

/// What a new user tried with one-line edits of the default mission, each accepted before and
/// each then run as if it made sense, or panicking: now refused, naming the field.
#[test]
fn values_out_of_their_range_are_refused_naming_the_field() {
    let refused = |edit: &dyn Fn(&mut Mission), field: &str, says: &str| {
        let mut m = Mission::default();
        edit(&mut m);
        let d = validate(&m);
        assert!(
            d.iter()
                .any(|d| d.severity == Severity::Error && d.field == field && d.message.contains(says)),
            "{field}: {d:#?}"
        );
    };
    let ugv = |m: &mut Mission| match m.presets.get_mut("husky-ur5") {
        Some(VehicleModel::Ugv(u)) => u.limits.max_speed_mps = -1.0,
        _ => panic!("the default UGV preset"),
    };
    refused(
        &ugv,
        "presets.husky-ur5.limits.max_speed_mps",
        "expected a limit above 0",
    );
    for factor in [0.5, 10.0, f64::NAN] {
        let cruise = |m: &mut Mission| match m.presets.get_mut("husky-ur5") {
            Some(VehicleModel::Ugv(u)) => u.arm.loaded_cruise_factor = factor,
            _ => panic!("the default UGV preset"),
        };
        refused(
            &cruise,
            "presets.husky-ur5.arm.loaded_cruise_factor",
            "expected a factor of the arm's loaded joint speed from 1 to 4",
        );
    }
    refused(
        &|m| m.rules.time_limit_secs = -60.0,
        "rules.time_limit_secs",
        "expected a trial length",
    );
    refused(
        &|m| m.rules.time_limit_secs = f64::NAN,
        "rules.time_limit_secs",
        "expected a trial length",
    );
    let uav_preset = Mission::default()
        .presets
        .iter()
        .find_map(|(name, p)| matches!(p, VehicleModel::Uav(_)).then(|| name.clone()))
        .unwrap();
    let hfov = |m: &mut Mission| {
        if let Some(VehicleModel::Uav(u)) = m.presets.get_mut(&uav_preset) {
            u.cameras[0].hfov_deg = 200.0;
        }
    };
    refused(
        &hfov,
        &format!("presets.{uav_preset}.cameras[0].hfov_deg"),
        "between 0 and 180",
    );
    refused(
        &|m| m.uav_pile.rows[0].count = 1000,
        "uav_pile.rows[0].count",
        "the base is 8.00 m long",
    );
}

#[test]
fn a_vehicle_faster_than_the_rules_allow_is_warned_of() {
    let mut m = Mission::default();
    if let Some(VehicleModel::Ugv(u)) = m.presets.get_mut("husky-ur5") {
        u.limits.max_speed_mps = 10.0;
    }
    let d = validate(&m);
    assert!(!has_errors(&d), "{d:#?}");
    assert!(
        d.iter().any(|d| d.code == "over-rule-speed"
            && d.severity == Severity::Warning
            && d.field == "presets.husky-ur5.limits.max_speed_mps"),
        "{d:#?}"
    );
    assert!(
        validate(&Mission::default())
            .iter()
            .all(|d| d.code != "over-rule-speed")
    );
}

#[test]
fn cascade_gains_an_outer_loop_as_fast_as_its_inner_one_or_too_fast_to_step_are_warned_of() {
    let with = |edit: &dyn Fn(&mut crate::mission::UavGains)| {
        let mut m = Mission::default();
        for model in m.presets.values_mut() {
            if let VehicleModel::Uav(u) = model {
                edit(&mut u.gains);
            }
        }
        validate(&m)
    };
    let warned = |d: &[Diagnostic], code: &str, field: &str| {
        d.iter()
            .any(|d| d.code == code && d.severity == Severity::Warning && d.field.ends_with(field))
    };
    let d = with(&|g| g.position_p_xy = g.velocity_xy.p);
    assert!(warned(&d, "cascade-order", "gains.position_p_xy"), "{d:#?}");
    assert!(!has_errors(&d));
    let d = with(&|g| g.velocity_xy.p = 2.0 * g.attitude_p_roll_pitch);
    assert!(warned(&d, "cascade-order", "gains.velocity_xy.p"), "{d:#?}");
    let d = with(&|g| g.attitude_p_yaw = 500.0);
    assert!(warned(&d, "cascade-rate", "gains.attitude_p_yaw"), "{d:#?}");
    let d = validate(&Mission::default());
    assert!(d.iter().all(|d| !d.code.starts_with("cascade")), "{d:#?}");
}

/// What values a field with a checked range takes, for drawing values outside it.
#[derive(Debug, Clone, Copy)]
enum Range {
    /// Above 0.
    Positive,
    /// 0 or more.
    NonNegative,
    /// From 0 to 1.
    Probability,
    /// From `lo` to `hi`.
    Between(f64, f64),
    /// A whole number from 1.
    Count,
}

/// Every field these draw from, with its range: the rules, the vehicles' limits, bodies, gains
/// and arm, the simulation, the planner's tunables, the separation supervisor, the exploration,
/// the corridors, the piles', walls' and bricks' sizes, counts and angles, the start poses and
/// the strategy.
const CHECKED_FIELDS: &[(&str, Range)] = &[
    ("rules.time_limit_secs", Range::Between(0.0, 86_400.0)),
    ("rules.uav_speed_limit_mps", Range::Positive),
    ("rules.ugv_speed_limit_mps", Range::Positive),
    ("rules.scoring.position_tolerance_m", Range::Positive),
    ("presets.husky-ur5.limits.max_speed_mps", Range::Positive),
    ("presets.husky-ur5.limits.max_accel_mps2", Range::Positive),
    ("presets.husky-ur5.limits.max_yaw_rate_rad_s", Range::Positive),
    (
        "presets.husky-ur5.arm.loaded_cruise_factor",
        Range::Between(1.0, 4.0),
    ),
    ("presets.iris.limits.max_horizontal_speed_mps", Range::Positive),
    ("presets.iris.limits.max_up_mps", Range::Positive),
    ("presets.iris.limits.max_tilt_deg", Range::Between(0.0, 90.0)),
    ("presets.iris.mass_kg", Range::Positive),
    ("presets.iris.motor_tau_up_secs", Range::Positive),
    ("presets.iris.gains.velocity_xy.p", Range::NonNegative),
    ("presets.iris.vision_pd.area.kd", Range::NonNegative),
    ("presets.husky-ur5.wheel_radius_m", Range::Positive),
    ("presets.husky-ur5.deck_capacity", Range::Count),
    ("presets.husky-ur5.arm.reach_m", Range::Positive),
    (
        "presets.husky-ur5.arm.joint_limit_deg",
        Range::Between(0.0, 720.0),
    ),
    ("presets.husky-ur5.front_pd.yaw.kp", Range::NonNegative),
    ("simulation.step_hz", Range::Between(50.0, 2000.0)),
    ("simulation.solver_iterations", Range::Between(1.0, 16.0)),
    ("simulation.gps_sigma_z_m", Range::NonNegative),
    ("simulation.link_latency_secs", Range::NonNegative),
    ("simulation.telemetry_period_secs", Range::Positive),
    ("simulation.link_loss_prob", Range::Probability),
    ("simulation.magnet_attach_fail_prob", Range::Probability),
    ("simulation.camera_noise.dropout_prob", Range::Probability),
    ("planner.k_tr", Range::NonNegative),
    ("planner.kernel_cross", Range::NonNegative),
    ("planner.hindrance_radius_m", Range::NonNegative),
    ("planner.heartbeat_timeout_secs", Range::Positive),
    ("planner.engage_timeout_secs", Range::Positive),
    ("planner.spot_rest_secs", Range::NonNegative),
    ("planner.pick_retry_limit", Range::Count),
    ("planner.ugv_trip_load", Range::Count),
    ("planner.separation.horizon_secs", Range::Positive),
    ("planner.separation.step_secs", Range::Positive),
    ("planner.separation.min_distance_m", Range::Positive),
    ("planner.exploration.altitude_m", Range::Positive),
    ("planner.exploration.overlap", Range::Between(0.0, 0.95)),
    ("corridors.min_vertical_separation_m", Range::NonNegative),
    ("uav_pile.base_length_m", Range::Positive),
    ("uav_pile.channel_width_m", Range::Positive),
    ("uav_pile.channel_height_m", Range::Positive),
    ("uav_pile.partitions", Range::Count),
    ("uav_pile.yaw_deg", Range::Between(-360.0, 360.0)),
    ("ugv_pile.block_gap_m", Range::NonNegative),
    ("ugv_pile.brick_gap_m", Range::NonNegative),
    ("uav_wall.facade_height_m", Range::Positive),
    ("uav_wall.facade_thickness_m", Range::Positive),
    ("uav_wall.zigzag_deg", Range::Between(0.0, 90.0)),
    ("uav_wall.layers", Range::Count),
    ("ugv_wall.layers", Range::Count),
    ("bricks.blue.mass_kg", Range::Positive),
    ("bricks.red.points_ugv_wall", Range::NonNegative),
    (
        "presets.husky-ur5.arm.mount_yaw_deg",
        Range::Between(-360.0, 360.0),
    ),
    ("vehicles.uav1.start_yaw_deg", Range::Between(-360.0, 360.0)),
    ("strategy.spot_gap_m", Range::Positive),
];

/// TOML text for a value outside `range`, from the draws `pick` and `far`.
fn outside(range: Range, pick: u8, far: f64) -> String {
    let special = ["nan", "inf", "-inf"];
    match range {
        Range::Count => "0".into(),
        Range::Positive if pick < 3 => special[pick as usize].into(),
        Range::Positive => format!("{:?}", -far),
        Range::NonNegative if pick < 2 => special[pick as usize].into(),
        Range::NonNegative => format!("{:?}", -far - 1e-6),
        Range::Probability if pick < 1 => "nan".into(),
        Range::Probability if pick.is_multiple_of(2) => format!("{:?}", 1.0 + far + 1e-6),
        Range::Probability => format!("{:?}", -far - 1e-6),
        Range::Between(..) if pick < 1 => "nan".into(),
        Range::Between(lo, _) if pick.is_multiple_of(2) => format!("{:?}", lo - far - 1e-6),
        Range::Between(_, hi) => format!("{:?}", hi + far + 1e-6),
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

    /// Any of the checked fields, set (as `--set` does) to a value outside its range, is
    /// refused with an error that names that field.
    #[test]
    fn a_field_set_outside_its_range_is_refused_naming_it(
        which in 0..CHECKED_FIELDS.len(),
        pick in 0u8..8,
        far in 0.0f64..1e6,
    ) {
        let (field, range) = CHECKED_FIELDS[which];
        let mut value = outside(range, pick, far);
        // Whole-number fields take whole numbers: a count or an iteration count outside.
        if field == "simulation.solver_iterations" {
            value = if pick.is_multiple_of(2) { "0".into() } else { format!("{}", 17 + far as u64) };
        }
        let set: crate::mission::Override = format!("{field}={value}").parse().unwrap();
        let m = Mission::default().with_overrides(&[set]).unwrap();
        let d = validate(&m);
        proptest::prop_assert!(
            d.iter().any(|d| d.severity == Severity::Error && d.field == field),
            "{field}={value}: {d:#?}"
        );
    }
}

#[test]
fn a_drop_zone_that_cannot_serve_is_refused_naming_its_field() {
    use crate::mission::StrategyKind;
    let mut base = Mission::default();
    base.strategy.kind = StrategyKind::DropZone;
    assert!(!has_errors(&validate(&base)), "{:#?}", validate(&base));
    let refused = |change: &dyn Fn(&mut Mission), code: &str, field: &str| {
        let mut m = base.clone();
        change(&mut m);
        let found = errors_with(&m, code);
        assert!(
            found.iter().any(|d| d.field == field),
            "{code} on {field}: {:#?}",
            validate(&m)
        );
    };
    refused(
        &|m| m.strategy.drop_zone.centre_m = m.ugv_wall.corner_m,
        "overlap",
        "strategy.drop_zone",
    );
    refused(
        &|m| m.strategy.drop_zone.centre_m = m.ugv_pile.centre_m,
        "overlap",
        "strategy.drop_zone",
    );
    refused(
        &|m| m.strategy.drop_zone.centre_m = glam::DVec2::new(0.5, 20.0),
        "outside-arena",
        "strategy.drop_zone",
    );
    refused(
        &|m| m.strategy.drop_zone.size_m.y = 1.0,
        "too-small",
        "strategy.drop_zone.size_m[1]",
    );
    refused(
        &|m| m.strategy.drop_zone.size_m.x = 0.1,
        "too-small",
        "strategy.drop_zone.size_m[0]",
    );
    refused(
        &|m| m.strategy.drop_zone.size_m.x = f64::NAN,
        "not-positive",
        "strategy.drop_zone.size_m[0]",
    );
    refused(
        &|m| m.strategy.spot_gap_m = -0.1,
        "not-positive",
        "strategy.spot_gap_m",
    );
    refused(
        &|m| m.strategy.drop_zone.yaw_deg = f64::INFINITY,
        "not-finite",
        "strategy.drop_zone.yaw_deg",
    );
    refused(
        &|m| m.vehicles.retain(|id, _| id.0 != "ugv1"),
        "strategy-unfit",
        "strategy.kind",
    );
    // Beside the UGV wall, the zone is warned of: the UAVs would wait whenever the UGV lays.
    let mut m = base.clone();
    m.strategy.drop_zone.centre_m = m.ugv_wall.corner_m - glam::DVec2::new(2.5, 0.0);
    assert!(
        validate(&m)
            .iter()
            .any(|d| d.code == "drop-zone-in-arm-space" && d.severity == Severity::Warning),
        "{:#?}",
        validate(&m)
    );
}

#[test]
fn counts_that_would_make_the_layout_allocate_without_end_are_refused_before_it_is_made() {
    let mut m = Mission::default();
    m.ugv_pile.blocks[0].count = u32::MAX;
    m.uav_wall.layers = u32::MAX;
    m.uav_pile.partitions = u32::MAX;
    let d = validate(&m);
    for field in [
        "ugv_pile.blocks[0].count",
        "uav_wall.layers",
        "uav_pile.partitions",
    ] {
        assert!(
            d.iter().any(|d| d.field == field && d.code == "out-of-range"),
            "{field}: {d:#?}"
        );
    }
    assert!(!layout_ready(&m), "the layout is not made from them");
}

#[test]
fn nan_and_infinity_are_refused_in_vectors_and_lists_naming_the_component() {
    let refused = |change: &dyn Fn(&mut Mission), field: &str| {
        let mut m = Mission::default();
        change(&mut m);
        let d = validate(&m);
        assert!(
            d.iter()
                .any(|d| d.severity == Severity::Error && d.field == field),
            "{field}: {d:#?}"
        );
    };
    refused(&|m| m.arena.size_m.x = f64::NAN, "arena.size_m[0]");
    refused(&|m| m.arena.size_m.y = f64::INFINITY, "arena.size_m[1]");
    refused(&|m| m.bricks.red.length_m = f64::INFINITY, "bricks.red.length_m");
    refused(
        &|m| m.corridors.altitudes_m[0] = f64::NAN,
        "corridors.altitudes_m",
    );
    refused(
        &|m| m.arena.takeoff_zone.size_m.y = -1.0,
        "arena.takeoff_zone.size_m[1]",
    );
    refused(&|m| m.ugv_pile.centre_m.x = f64::NAN, "ugv_pile.centre_m[0]");
    refused(
        &|m| {
            if let Some(v) = m.vehicles.values_mut().next() {
                v.start_m.y = f64::NAN;
            }
        },
        "vehicles.uav1.start_m[1]",
    );
    refused(
        &|m| m.bricks.orange.plates[0].offset_m = 2.0,
        "bricks.orange.plates[0].offset_m",
    );
    refused(
        &|m| m.strategy.drop_zone.size_m.x = f64::NAN,
        "strategy.drop_zone.size_m[0]",
    );
    refused(
        &|m| {
            if let Some(crate::mission::VehicleModel::Uav(u)) = m.presets.get_mut("iris") {
                u.inertia_kg_m2.y = f64::NAN;
            }
        },
        "presets.iris.inertia_kg_m2[1]",
    );
    refused(
        &|m| {
            if let Some(crate::mission::VehicleModel::Ugv(u)) = m.presets.get_mut("husky-ur5") {
                u.arm.dh[2].a_m = f64::INFINITY;
            }
        },
        "presets.husky-ur5.arm.dh[2].a_m",
    );
    refused(
        &|m| {
            if let Some(crate::mission::VehicleModel::Uav(u)) = m.presets.get_mut("heavy-lift") {
                u.cameras[0].mount_rpy_deg.x = f64::NAN;
            }
        },
        "presets.heavy-lift.cameras[0].mount_rpy_deg[0]",
    );
}

#[test]
fn a_plate_wider_than_its_brick_or_a_channel_wider_than_its_place_is_refused() {
    let mut m = Mission::default();
    m.bricks.red.plates[0].width_m = m.bricks.red.width_m + 0.01;
    m.uav_pile.channel_width_m = m.uav_pile.channel_spacing_m + 0.01;
    m.uav_wall.channels[1].bottom_width_m = m.uav_wall.channels[1].top_width_m + 0.01;
    let d = validate(&m);
    for (code, field) in [
        ("plate-too-wide", "bricks.red.plates[0].width_m"),
        ("channels-overlap", "uav_pile.channel_width_m"),
        ("channel-shape", "uav_wall.channels[1].bottom_width_m"),
    ] {
        assert!(
            d.iter().any(|d| d.code == code && d.field == field),
            "{code} {field}: {d:#?}"
        );
    }
}
