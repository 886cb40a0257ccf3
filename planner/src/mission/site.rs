//! The arena and what stands in it: brick types, the two piles and the two walls. Defaults are the
//! challenge's facts (`docs/reference/challenge.md`); the layout defaults are ours and all
//! editable.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::colour::{Colour, WallKind};

/// The netted arena: x along the long side, y across, z up, origin at a corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Arena {
    pub size_m: glam::DVec3,
    pub takeoff_zone: Zone,
}

impl Default for Arena {
    fn default() -> Self {
        Self {
            size_m: glam::DVec3::new(50.0, 40.0, 20.0),
            takeoff_zone: Zone {
                centre_m: DVec2::new(25.0, 3.0),
                size_m: DVec2::new(10.0, 4.0),
                yaw_deg: 0.0,
            },
        }
    }
}

/// A rectangular zone on the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    pub centre_m: DVec2,
    pub size_m: DVec2,
    #[serde(default)]
    pub yaw_deg: f64,
}

/// One brick type. Length runs along the brick; the plates lie on the top face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrickType {
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub mass_kg: f64,
    pub plates: Vec<Plate>,
    pub points_uav_wall: f64,
    pub points_ugv_wall: f64,
}

impl BrickType {
    pub fn points(&self, wall: WallKind) -> f64 {
        match wall {
            WallKind::Uav => self.points_uav_wall,
            WallKind::Ugv => self.points_ugv_wall,
        }
    }

    /// Area of the largest white plate: what a plate detector's blob area is compared with.
    pub fn largest_plate_area_m2(&self) -> f64 {
        self.plates
            .iter()
            .map(|p| p.length_m * p.width_m)
            .fold(0.0, f64::max)
    }
}

/// A white ferromagnetic plate: its centre's offset along the brick from the brick's centre, and
/// its size along and across the brick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    pub offset_m: f64,
    pub length_m: f64,
    pub width_m: f64,
}

/// The four brick types, one per colour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BrickTypes {
    pub red: BrickType,
    pub green: BrickType,
    pub blue: BrickType,
    pub orange: BrickType,
}

impl BrickTypes {
    pub fn get(&self, colour: Colour) -> &BrickType {
        match colour {
            Colour::Red => &self.red,
            Colour::Green => &self.green,
            Colour::Blue => &self.blue,
            Colour::Orange => &self.orange,
        }
    }
}

fn brick(length_m: f64, mass_kg: f64, plates: Vec<Plate>, uav: f64, ugv: f64) -> BrickType {
    BrickType {
        length_m,
        width_m: 0.2,
        height_m: 0.2,
        mass_kg,
        plates,
        points_uav_wall: uav,
        points_ugv_wall: ugv,
    }
}

fn plate(offset_m: f64, length_m: f64) -> Plate {
    Plate {
        offset_m,
        length_m,
        width_m: 0.15,
    }
}

impl Default for BrickTypes {
    fn default() -> Self {
        Self {
            red: brick(0.30, 1.0, vec![plate(0.0, 0.20)], 3.0, 1.0),
            green: brick(0.60, 1.0, vec![plate(0.0, 0.30)], 4.0, 2.0),
            blue: brick(1.20, 1.5, vec![plate(0.0, 0.30)], 6.0, 3.0),
            orange: brick(
                1.80,
                2.0,
                vec![plate(-0.805, 0.19), plate(0.0, 0.19), plate(0.805, 0.19)],
                10.0,
                4.0,
            ),
        }
    }
}

/// The UAV pile: parallel U-channels on a base, one colour per row, plates up. Local frame: x
/// along the channels, y across; row 0 is at the back (+y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UavPile {
    pub centre_m: DVec2,
    pub yaw_deg: f64,
    pub base_length_m: f64,
    pub channel_width_m: f64,
    pub channel_height_m: f64,
    /// Centre-to-centre distance of neighbouring channels.
    pub channel_spacing_m: f64,
    /// From the back.
    pub rows: Vec<PileRow>,
    /// The seed splits the pile into this many partitions along its length.
    pub partitions: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileRow {
    pub colour: Colour,
    pub count: u32,
}

impl UavPile {
    pub fn count(&self, colour: Colour) -> u32 {
        self.rows
            .iter()
            .filter(|r| r.colour == colour)
            .map(|r| r.count)
            .sum()
    }

    /// Footprint size: the base's length by the span of its channels.
    pub fn size_m(&self) -> DVec2 {
        let rows = self.rows.len().max(1) as f64;
        DVec2::new(
            self.base_length_m,
            (rows - 1.0) * self.channel_spacing_m + self.channel_width_m,
        )
    }
}

impl Default for UavPile {
    fn default() -> Self {
        let row = |colour, count| PileRow { colour, count };
        Self {
            centre_m: DVec2::new(10.0, 30.0),
            yaw_deg: 0.0,
            base_length_m: 8.0,
            channel_width_m: 0.25,
            channel_height_m: 0.1,
            channel_spacing_m: 0.5,
            rows: vec![
                row(Colour::Orange, 4),
                row(Colour::Blue, 6),
                row(Colour::Green, 6),
                row(Colour::Green, 6),
                row(Colour::Red, 12),
                row(Colour::Red, 12),
            ],
            partitions: 3,
        }
    }
}

/// The UGV pile: square blocks of stacked bricks, one colour each, side by side along local x.
/// Bricks lie along local y, side by side along x, in levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UgvPile {
    pub centre_m: DVec2,
    pub yaw_deg: f64,
    pub block_gap_m: f64,
    pub brick_gap_m: f64,
    pub blocks: Vec<PileBlock>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileBlock {
    pub colour: Colour,
    pub count: u32,
    pub per_level: u32,
}

impl PileBlock {
    pub fn width_m(&self, brick_width_m: f64, brick_gap_m: f64) -> f64 {
        let n = self.per_level.max(1) as f64;
        n * brick_width_m + (n - 1.0) * brick_gap_m
    }
}

impl UgvPile {
    pub fn count(&self, colour: Colour) -> u32 {
        self.blocks
            .iter()
            .filter(|b| b.colour == colour)
            .map(|b| b.count)
            .sum()
    }
}

impl Default for UgvPile {
    fn default() -> Self {
        let block = |colour, count| PileBlock {
            colour,
            count,
            per_level: 5,
        };
        Self {
            centre_m: DVec2::new(12.0, 10.0),
            yaw_deg: 0.0,
            block_gap_m: 0.5,
            brick_gap_m: 0.1,
            blocks: vec![
                block(Colour::Orange, 10),
                block(Colour::Blue, 5),
                block(Colour::Green, 10),
                block(Colour::Red, 20),
            ],
        }
    }
}

/// The UAV wall: a hollow facade carrying U-channels that zig-zag at +/- `zigzag_deg` to the base
/// axis. The base frame's x is the base axis; the zig-zag is centred on `base_centre_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UavWall {
    pub base_centre_m: DVec2,
    pub yaw_deg: f64,
    pub facade_height_m: f64,
    pub facade_thickness_m: f64,
    pub zigzag_deg: f64,
    pub channels: Vec<WallChannel>,
    pub layers: u32,
    /// 1-based number of the channel reserved for orange bricks.
    pub orange_channel: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallChannel {
    pub length_m: f64,
    pub top_width_m: f64,
    pub bottom_width_m: f64,
    pub depth_m: f64,
}

impl Default for UavWall {
    fn default() -> Self {
        Self {
            base_centre_m: DVec2::new(36.0, 30.0),
            yaw_deg: 0.0,
            facade_height_m: 1.7,
            facade_thickness_m: 0.3,
            zigzag_deg: 45.0,
            channels: vec![
                WallChannel {
                    length_m: 4.0,
                    top_width_m: 0.4,
                    bottom_width_m: 0.25,
                    depth_m: 0.1,
                };
                4
            ],
            layers: 2,
            orange_channel: 4,
        }
    }
}

/// The UGV wall: an L of flat segments on the ground. Segment 1 runs from the corner along the
/// wall frame's +x, segment 2 starts beside it and runs along +y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UgvWall {
    pub corner_m: DVec2,
    pub yaw_deg: f64,
    pub segments: Vec<WallSegment>,
    pub layers: u32,
    /// 1-based number of the segment reserved for orange bricks.
    pub orange_segment: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSegment {
    pub length_m: f64,
    pub width_m: f64,
    pub thickness_m: f64,
}

impl Default for UgvWall {
    fn default() -> Self {
        Self {
            corner_m: DVec2::new(36.0, 8.0),
            yaw_deg: 0.0,
            segments: vec![
                WallSegment {
                    length_m: 4.0,
                    width_m: 0.4,
                    thickness_m: 0.003,
                };
                2
            ],
            layers: 5,
            orange_segment: 2,
        }
    }
}
