//! The `[strategy]` section: a collaboration the vehicles can carry out, and a drop zone that
//! holds a brick, lies clear of everything else on the ground and of the UGV's arm at its wall.
//! Its footprint's overlaps and the arena's edge are checked with the others' in
//! `check_footprints`.

use super::ranges::positive;
use super::{Findings, Severity};
use crate::colour::WallKind;
use crate::geometry::Rect;
use crate::layout::Layout;
use crate::mission::{Mission, StrategyKind, VehicleModel};
use crate::staging::{largest_brick_m, spot_pitch_m, staging_spots, zone_rect};
use crate::station::ArmSpace;

/// The ranges of the strategy's fields and whether the roster can carry the strategy out.
pub(super) fn check_strategy(m: &Mission, f: &mut Findings) {
    let s = &m.strategy;
    let zone = &s.drop_zone;
    let at = "strategy.drop_zone";
    for (name, v) in [
        ("centre_m[0]", zone.centre_m.x),
        ("centre_m[1]", zone.centre_m.y),
        ("yaw_deg", zone.yaw_deg),
    ] {
        if !v.is_finite() {
            f.push(
                "not-finite",
                Severity::Error,
                format!("{at}.{name}"),
                format!("is {v}, expected a finite number"),
            );
        }
    }
    positive(
        f,
        format!("{at}.size_m[0]"),
        zone.size_m.x,
        "a length across the zone",
    );
    positive(
        f,
        format!("{at}.size_m[1]"),
        zone.size_m.y,
        "a length along the zone",
    );
    positive(
        f,
        "strategy.spot_gap_m".into(),
        s.spot_gap_m,
        "a gap between staged bricks",
    );
    // The zone's values are checked whatever the strategy; what it must hold, only when used.
    if s.kind == StrategyKind::None {
        return;
    }
    let kinds: Vec<WallKind> = m
        .vehicles
        .values()
        .filter_map(|v| m.presets.get(&v.preset))
        .map(VehicleModel::wall)
        .collect();
    for (needed, who) in [
        (WallKind::Ugv, "a UGV to pick from it"),
        (WallKind::Uav, "a UAV to stage in it"),
    ] {
        if !kinds.contains(&needed) {
            f.push(
                "strategy-unfit",
                Severity::Error,
                "strategy.kind",
                format!("is \"{}\", but the roster has no {who}", s.kind.name()),
            );
        }
    }
    let longest = largest_brick_m(m);
    if zone.size_m.y.is_finite() && zone.size_m.y < longest.x {
        f.push(
            "too-small",
            Severity::Error,
            format!("{at}.size_m[1]"),
            format!(
                "is {} m, expected at least the longest brick's {} m: each brick lies along it",
                zone.size_m.y, longest.x
            ),
        );
    }
    let pitch = spot_pitch_m(m);
    if zone.size_m.x.is_finite() && zone.size_m.x < pitch {
        f.push(
            "too-small",
            Severity::Error,
            format!("{at}.size_m[0]"),
            format!(
                "is {} m, expected at least one staging spot's {pitch} m (the widest brick and spot_gap_m)",
                zone.size_m.x
            ),
        );
    }
}

/// The drop zone's footprint, under the drop-zone strategy.
pub(super) fn zone_footprint(m: &Mission) -> Option<(String, Vec<Rect>)> {
    (m.strategy.kind == StrategyKind::DropZone).then(|| {
        (
            "strategy.drop_zone".to_string(),
            vec![zone_rect(&m.strategy.drop_zone)],
        )
    })
}

/// A drop zone within the UGV arm's space round a slot of the UGV wall: no UAV may stage there
/// while the UGV lays that slot, so the UAVs would wait for it.
pub(super) fn check_zone_clear_of_arm(m: &Mission, layout: &Layout, f: &mut Findings) {
    if m.strategy.kind != StrategyKind::DropZone || staging_spots(m).is_empty() {
        return;
    }
    let round_target_m = ArmSpace::of(m).round_target_m;
    let zone = zone_rect(&m.strategy.drop_zone);
    let nearest = layout
        .slots
        .iter()
        .filter(|s| s.wall == WallKind::Ugv)
        .flat_map(|s| zone.corners().map(|c| c.distance(s.pose.xy())))
        .fold(f64::INFINITY, f64::min);
    if nearest < round_target_m {
        f.push(
            "drop-zone-in-arm-space",
            Severity::Warning,
            "strategy.drop_zone.centre_m",
            format!(
                "a corner of the zone is {nearest:.2} m from a UGV-wall slot, within the {round_target_m:.2} m the \
                 UGV's arm may sweep round it: UAVs will wait while the UGV lays there"
            ),
        );
    }
}
