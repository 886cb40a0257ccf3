//! The drop zone's staging spots: where UAVs lay UGV-pile bricks for the UGV to pick. They lie
//! side by side along the zone's local x, each brick along the zone's local y and centred on
//! its x axis, as in a level of the UGV pile, so that the UGV approaches them as it does its
//! pile's bricks.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::colour::Colour;
use crate::geometry::{Pose2, Pose3, Rect};
use crate::mission::{Mission, StrategyKind, Zone};

/// Index of a staging spot in [`crate::layout::Layout::staging`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct StagingId(pub u32);

impl std::fmt::Display for StagingId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "staging spot {}", self.0)
    }
}

/// One staging spot: the centre of the brick laid there, on the ground, and its yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagingSpot {
    pub id: StagingId,
    pub pose: Pose2,
}

impl StagingSpot {
    /// The pose of a brick of `colour` lying in this spot.
    pub fn brick_pose(&self, mission: &Mission, colour: Colour) -> Pose3 {
        Pose3 {
            p_m: DVec3::new(
                self.pose.p_m.x,
                self.pose.p_m.y,
                mission.bricks.get(colour).height_m / 2.0,
            ),
            yaw_rad: self.pose.yaw_rad,
        }
    }
}

/// The zone's pose on the ground.
pub fn zone_pose(zone: &Zone) -> Pose2 {
    Pose2::new(zone.centre_m, zone.yaw_deg.to_radians())
}

/// The zone's footprint.
pub fn zone_rect(zone: &Zone) -> Rect {
    Rect::new(zone.centre_m, zone.size_m, zone.yaw_deg.to_radians())
}

/// The longest and the widest brick a staging spot must hold: any colour's.
pub fn largest_brick_m(mission: &Mission) -> DVec2 {
    Colour::ALL
        .iter()
        .map(|c| mission.bricks.get(*c))
        .fold(DVec2::ZERO, |m, b| m.max(DVec2::new(b.length_m, b.width_m)))
}

/// The pitch between two spots side by side: the widest brick and the mission's gap.
pub fn spot_pitch_m(mission: &Mission) -> f64 {
    largest_brick_m(mission).y + mission.strategy.spot_gap_m
}

/// The staging spots of a mission: none unless its strategy is the drop zone. As many as fit
/// across the zone at [`spot_pitch_m`], none if the longest brick does not fit along it.
pub fn staging_spots(mission: &Mission) -> Vec<StagingSpot> {
    let strategy = &mission.strategy;
    if strategy.kind != StrategyKind::DropZone {
        return Vec::new();
    }
    let zone = &strategy.drop_zone;
    let pitch = spot_pitch_m(mission);
    let longest = largest_brick_m(mission).x;
    if !(pitch > 0.0 && zone.size_m.x.is_finite() && zone.size_m.y >= longest) {
        return Vec::new();
    }
    let count = (zone.size_m.x / pitch).floor().clamp(0.0, 1000.0) as u32;
    let pose = zone_pose(zone);
    (0..count)
        .map(|k| {
            let x = -f64::from(count) * pitch / 2.0 + (f64::from(k) + 0.5) * pitch;
            StagingSpot {
                id: StagingId(k),
                pose: Pose2::new(
                    pose.transform_point(DVec2::new(x, 0.0)),
                    pose.yaw_rad + std::f64::consts::FRAC_PI_2,
                ),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drop_zone_holds_as_many_spots_as_fit_across_it_and_none_without_the_strategy() {
        let mut mission = Mission::default();
        assert!(staging_spots(&mission).is_empty(), "no spots under `none`");
        mission.strategy.kind = StrategyKind::DropZone;
        mission.strategy.drop_zone.yaw_deg = 90.0;
        let spots = staging_spots(&mission);
        let pitch = spot_pitch_m(&mission);
        let zone = &mission.strategy.drop_zone;
        assert_eq!(spots.len(), (zone.size_m.x / pitch).floor() as usize);
        let rect = zone_rect(zone);
        let longest = largest_brick_m(&mission);
        for pair in spots.windows(2) {
            let gap = pair[0].pose.p_m.distance(pair[1].pose.p_m);
            assert!((gap - pitch).abs() < 1e-9, "spots {pitch} m apart, got {gap}");
        }
        for s in &spots {
            // The longest brick laid in any spot lies inside the zone.
            let brick = Rect::new(s.pose.p_m, longest, s.pose.yaw_rad);
            assert!(
                brick
                    .corners()
                    .iter()
                    .all(|c| rect.contains(*c) || rect_edge(&rect, *c))
            );
        }
        mission.strategy.drop_zone.size_m.y = longest.x - 0.1;
        assert!(
            staging_spots(&mission).is_empty(),
            "a zone too short for the longest brick"
        );
    }

    fn rect_edge(rect: &Rect, p: DVec2) -> bool {
        rect.corners()
            .iter()
            .zip(rect.corners().iter().cycle().skip(1))
            .any(|(a, b)| crate::geometry::point_segment_distance(p, *a, *b) < 1e-9)
    }
}
