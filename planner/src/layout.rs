//! Layer handling: the pattern becomes placement slots with world poses, gaps spread evenly,
//! layer heights and precedence; the piles become pickup spots of individual bricks.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::colour::{Colour, WallKind};
use crate::geometry::{Pose2, Pose3, Rect};
use crate::mission::Mission;
use crate::staging::{StagingSpot, staging_spots};

/// Index of a placement slot in [`Layout::slots`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SlotId(pub u32);

/// Index of a pickup spot in [`Layout::spots`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SpotId(pub u32);

/// Index of a pile brick in [`Layout::pile_bricks`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PileBrickId(pub u32);

impl std::fmt::Display for SlotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "slot {}", self.0)
    }
}

impl std::fmt::Display for SpotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "spot {}", self.0)
    }
}

/// Where the piles and walls stand. The mission gives the nominal poses; exploration reports
/// the ones found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SitePoses {
    pub uav_pile: Pose2,
    pub ugv_pile: Pose2,
    pub uav_wall: Pose2,
    pub ugv_wall: Pose2,
}

impl SitePoses {
    pub fn nominal(mission: &Mission) -> Self {
        Self {
            uav_pile: Pose2::new(mission.uav_pile.centre_m, mission.uav_pile.yaw_deg.to_radians()),
            ugv_pile: Pose2::new(mission.ugv_pile.centre_m, mission.ugv_pile.yaw_deg.to_radians()),
            uav_wall: Pose2::new(
                mission.uav_wall.base_centre_m,
                mission.uav_wall.yaw_deg.to_radians(),
            ),
            ugv_wall: Pose2::new(mission.ugv_wall.corner_m, mission.ugv_wall.yaw_deg.to_radians()),
        }
    }
}

/// One straight run bricks are laid along: a UAV wall channel or a UGV wall segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub wall: WallKind,
    /// 1-based, as in the pattern file.
    pub number: u32,
    /// Start of the run's centreline, at the height the first layer rests on.
    pub start_m: DVec3,
    /// Unit direction along the run.
    pub dir: DVec2,
    pub length_m: f64,
    pub width_m: f64,
    /// Length at the start kept free of bricks where the run leaves a corner: the bricks of the
    /// run arriving there reach this far into it (half a brick's width at a right angle).
    pub corner_clear_m: f64,
}

impl Run {
    /// The length bricks are spread over: the run less what its corner keeps clear.
    pub fn usable_m(&self) -> f64 {
        self.length_m - self.corner_clear_m
    }

    pub fn yaw_rad(&self) -> f64 {
        self.dir.to_angle()
    }

    pub fn footprint(&self) -> Rect {
        let centre = self.start_m.truncate() + self.dir * (self.length_m / 2.0);
        Rect::new(centre, DVec2::new(self.length_m, self.width_m), self.yaw_rad())
    }

    /// A point on the run: `along_m` from its start, `up_m` above its floor.
    pub fn point(&self, along_m: f64, up_m: f64) -> DVec3 {
        let p = self.start_m.truncate() + self.dir * along_m;
        DVec3::new(p.x, p.y, self.start_m.z + up_m)
    }
}

/// One brick's place in a wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    pub id: SlotId,
    pub wall: WallKind,
    pub run: u32,
    pub layer: u32,
    /// 0-based position in its layer, from the run's start.
    pub index: u32,
    pub colour: Colour,
    /// The brick's centre and its yaw (along the run).
    pub pose: Pose3,
    /// Extent along the run.
    pub start_m: f64,
    pub end_m: f64,
    /// Slots of the layer below this brick rests on.
    pub supports: Vec<SlotId>,
    /// The slot laid just before this one in the same layer, when layers are laid in order.
    pub predecessor: Option<SlotId>,
    /// Index of the pattern line this slot comes from.
    pub pattern_line: usize,
}

impl Slot {
    /// Every slot that must be complete before this one may be laid.
    pub fn precedence(&self) -> impl Iterator<Item = SlotId> + '_ {
        self.supports.iter().copied().chain(self.predecessor)
    }
}

/// A brick waiting in a pile.
#[derive(Debug, Clone, PartialEq)]
pub struct PileBrick {
    pub id: PileBrickId,
    pub colour: Colour,
    pub pose: Pose3,
    pub spot: SpotId,
}

/// A pickup spot: one colour in one partition of a pile. The seed's UAV pile has 4 x 3 of them;
/// the UGV pile has one per block.
#[derive(Debug, Clone, PartialEq)]
pub struct Spot {
    pub id: SpotId,
    /// Whose pile this is: the UAVs' or the UGV's.
    pub pile: WallKind,
    pub colour: Colour,
    /// 0-based partition along the pile (always 0 for the UGV pile).
    pub partition: u32,
    /// Centre of the spot's bricks.
    pub pose: Pose3,
    /// In the order they are picked (top levels first).
    pub bricks: Vec<PileBrickId>,
}

/// Everything layer handling derives from a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub poses: SitePoses,
    pub runs: Vec<Run>,
    pub slots: Vec<Slot>,
    pub spots: Vec<Spot>,
    pub pile_bricks: Vec<PileBrick>,
    /// The drop zone's staging spots (none unless the strategy has one).
    pub staging: Vec<StagingSpot>,
    /// The gap each layer ended up with, for validation: (wall, run, layer, gap_m).
    pub gaps: Vec<(WallKind, u32, u32, f64)>,
}

impl Layout {
    pub fn new(mission: &Mission) -> Layout {
        Layout::with_poses(mission, SitePoses::nominal(mission))
    }

    /// The layout with the piles and walls where `poses` puts them.
    pub fn with_poses(mission: &Mission, poses: SitePoses) -> Layout {
        let mut runs = uav_runs(mission, poses.uav_wall);
        runs.extend(ugv_runs(mission, poses.ugv_wall));
        clear_corners(mission, &mut runs);
        let (slots, gaps) = slots(mission, &runs);
        let (spots, pile_bricks) = pile_spots(mission, &poses);
        Layout {
            poses,
            runs,
            slots,
            spots,
            pile_bricks,
            staging: staging_spots(mission),
            gaps,
        }
    }

    pub fn slot(&self, id: SlotId) -> &Slot {
        &self.slots[id.0 as usize]
    }

    pub fn spot(&self, id: SpotId) -> &Spot {
        &self.spots[id.0 as usize]
    }

    pub fn run(&self, wall: WallKind, number: u32) -> Option<&Run> {
        self.runs.iter().find(|r| r.wall == wall && r.number == number)
    }
}

fn uav_runs(mission: &Mission, wall_pose: Pose2) -> Vec<Run> {
    let wall = &mission.uav_wall;
    let zz = wall.zigzag_deg.to_radians();
    // Build the zig-zag in the base frame from the origin, then centre its bounding box.
    let mut points = vec![DVec2::ZERO];
    let mut dirs = Vec::new();
    for (k, channel) in wall.channels.iter().enumerate() {
        let dir = DVec2::from_angle(if k % 2 == 0 { zz } else { -zz });
        let last = points[points.len() - 1];
        points.push(last + dir * channel.length_m);
        dirs.push(dir);
    }
    let (lo, hi) = points.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let centre = (lo + hi) / 2.0;
    wall.channels
        .iter()
        .enumerate()
        .map(|(k, channel)| {
            let start = wall_pose.transform_point(points[k] - centre);
            Run {
                wall: WallKind::Uav,
                number: k as u32 + 1,
                start_m: DVec3::new(start.x, start.y, wall.facade_height_m),
                dir: DVec2::from_angle(wall_pose.yaw_rad).rotate(dirs[k]),
                length_m: channel.length_m,
                width_m: channel.top_width_m,
                corner_clear_m: 0.0,
            }
        })
        .collect()
}

fn ugv_runs(mission: &Mission, wall_pose: Pose2) -> Vec<Run> {
    let wall = &mission.ugv_wall;
    let rot = DVec2::from_angle(wall_pose.yaw_rad);
    let first_width = wall.segments.first().map_or(0.0, |s| s.width_m);
    wall.segments
        .iter()
        .enumerate()
        .map(|(k, seg)| {
            // Segment 1 along +x from the corner; segment 2 beside it along +y: an L.
            let (start, dir) = if k % 2 == 0 {
                (DVec2::new(0.0, seg.width_m / 2.0), DVec2::X)
            } else {
                (DVec2::new(seg.width_m / 2.0, first_width), DVec2::Y)
            };
            let start = wall_pose.transform_point(start);
            Run {
                wall: WallKind::Ugv,
                number: k as u32 + 1,
                start_m: DVec3::new(start.x, start.y, seg.thickness_m),
                dir: rot.rotate(dir),
                length_m: seg.length_m,
                width_m: seg.width_m,
                corner_clear_m: 0.0,
            }
        })
        .collect()
}

/// Where a run starts at the end of another at an angle (the UAV wall's zig-zag), the last
/// brick of the one arriving would overlap the first of the one leaving: each brick reaches
/// half its width to the side of its run's line. The leaving run keeps clear the part of its
/// start that the arriving run's widest brick can reach.
fn clear_corners(mission: &Mission, runs: &mut [Run]) {
    let widest = Colour::ALL
        .iter()
        .map(|c| mission.bricks.get(*c).width_m)
        .fold(0.0, f64::max);
    let ends: Vec<(WallKind, DVec2, DVec2)> = runs
        .iter()
        .map(|r| (r.wall, r.start_m.truncate() + r.dir * r.length_m, r.dir))
        .collect();
    for run in runs.iter_mut() {
        let arriving = ends
            .iter()
            .find(|(wall, end, _)| *wall == run.wall && end.distance(run.start_m.truncate()) < 1e-6);
        if let Some((_, _, dir)) = arriving {
            // The turn between the runs; at a turn of 90 degrees half a width is enough.
            let turn = dir.dot(run.dir).clamp(-1.0, 1.0).acos();
            let half_interior = (std::f64::consts::PI - turn) / 2.0;
            if turn > 1e-6 && half_interior > 1e-6 {
                run.corner_clear_m = widest / 2.0 / half_interior.tan();
            }
        }
    }
}

type Gaps = Vec<(WallKind, u32, u32, f64)>;

fn slots(mission: &Mission, runs: &[Run]) -> (Vec<Slot>, Gaps) {
    let mut slots: Vec<Slot> = Vec::new();
    let mut gaps = Vec::new();
    for run in runs {
        let (_, layers) = mission.wall_shape(run.wall);
        let mut below: Vec<SlotId> = Vec::new();
        for layer in 1..=layers {
            let Some(line_index) = mission.pattern.line_index(run.wall, run.number, layer) else {
                below.clear();
                continue;
            };
            let bricks = &mission.pattern.lines[line_index].bricks;
            let total: f64 = bricks.iter().map(|c| mission.bricks.get(*c).length_m).sum();
            let gap = (run.usable_m() - total) / (bricks.len() as f64 + 1.0);
            gaps.push((run.wall, run.number, layer, gap));
            let mut along = run.corner_clear_m + gap;
            let mut this_layer = Vec::new();
            for (index, colour) in bricks.iter().enumerate() {
                let brick = mission.bricks.get(*colour);
                let (start_m, end_m) = (along, along + brick.length_m);
                along = end_m + gap;
                let centre = run.point((start_m + end_m) / 2.0, brick.height_m * (f64::from(layer) - 0.5));
                let supports = below
                    .iter()
                    .copied()
                    .filter(|s| {
                        let b = &slots[s.0 as usize];
                        b.start_m < end_m - 1e-3 && start_m < b.end_m - 1e-3
                    })
                    .collect();
                let id = SlotId(slots.len() as u32);
                let predecessor = if mission.planner.sequential_within_layer {
                    this_layer.last().copied()
                } else {
                    None
                };
                slots.push(Slot {
                    id,
                    wall: run.wall,
                    run: run.number,
                    layer,
                    index: index as u32,
                    colour: *colour,
                    pose: Pose3 {
                        p_m: centre,
                        yaw_rad: run.yaw_rad(),
                    },
                    start_m,
                    end_m,
                    supports,
                    predecessor,
                    pattern_line: line_index,
                });
                this_layer.push(id);
            }
            below = this_layer;
        }
    }
    (slots, gaps)
}

fn pile_spots(mission: &Mission, poses: &SitePoses) -> (Vec<Spot>, Vec<PileBrick>) {
    let mut spots: Vec<Spot> = Vec::new();
    let mut bricks: Vec<PileBrick> = Vec::new();

    // UAV pile: one row per channel, bricks spread along it, plates up.
    let pile = &mission.uav_pile;
    let partitions = pile.partitions.max(1);
    for colour in Colour::SEED_ROWS {
        for partition in 0..partitions {
            spots.push(Spot {
                id: SpotId(spots.len() as u32),
                pile: WallKind::Uav,
                colour,
                partition,
                pose: Pose3::default(),
                bricks: Vec::new(),
            });
        }
    }
    let rows = pile.rows.len() as f64;
    for (r, row) in pile.rows.iter().enumerate() {
        let brick = mission.bricks.get(row.colour);
        let y = ((rows - 1.0) / 2.0 - r as f64) * pile.channel_spacing_m;
        let n = f64::from(row.count);
        let gap = (pile.base_length_m - n * brick.length_m) / (n + 1.0);
        for k in 0..row.count {
            let x = -pile.base_length_m / 2.0
                + gap
                + f64::from(k) * (brick.length_m + gap)
                + brick.length_m / 2.0;
            let part = (((x + pile.base_length_m / 2.0) / pile.base_length_m * f64::from(partitions)).floor()
                as i64)
                .clamp(0, i64::from(partitions) - 1) as u32;
            let spot = SpotId(row.colour.seed_row() as u32 * partitions + part);
            let p = poses.uav_pile.transform_point(DVec2::new(x, y));
            let id = PileBrickId(bricks.len() as u32);
            bricks.push(PileBrick {
                id,
                colour: row.colour,
                pose: Pose3 {
                    p_m: DVec3::new(p.x, p.y, brick.height_m / 2.0),
                    yaw_rad: poses.uav_pile.yaw_rad,
                },
                spot,
            });
            spots[spot.0 as usize].bricks.push(id);
        }
    }

    // UGV pile: blocks side by side, bricks in levels, top level picked first.
    let pile = &mission.ugv_pile;
    let widths: Vec<f64> = pile
        .blocks
        .iter()
        .map(|b| b.width_m(mission.bricks.get(b.colour).width_m, pile.brick_gap_m))
        .collect();
    let total = widths.iter().sum::<f64>() + pile.block_gap_m * (widths.len().saturating_sub(1)) as f64;
    let mut left = -total / 2.0;
    for (block, width) in pile.blocks.iter().zip(&widths) {
        let brick = mission.bricks.get(block.colour);
        let spot = SpotId(spots.len() as u32);
        let mut ids = Vec::new();
        let per_level = block.per_level.max(1);
        for j in 0..block.count {
            let (level, col) = (j / per_level, j % per_level);
            let x = left + f64::from(col) * (brick.width_m + pile.brick_gap_m) + brick.width_m / 2.0;
            let p = poses.ugv_pile.transform_point(DVec2::new(x, 0.0));
            let id = PileBrickId(bricks.len() as u32);
            bricks.push(PileBrick {
                id,
                colour: block.colour,
                pose: Pose3 {
                    p_m: DVec3::new(p.x, p.y, brick.height_m * (f64::from(level) + 0.5)),
                    // Bricks lie along the pile's local y.
                    yaw_rad: poses.ugv_pile.yaw_rad + std::f64::consts::FRAC_PI_2,
                },
                spot,
            });
            ids.push(id);
        }
        ids.reverse();
        spots.push(Spot {
            id: spot,
            pile: WallKind::Ugv,
            colour: block.colour,
            partition: 0,
            pose: Pose3::default(),
            bricks: ids,
        });
        left += width + pile.block_gap_m;
    }

    for spot in &mut spots {
        if !spot.bricks.is_empty() {
            let sum: DVec3 = spot.bricks.iter().map(|b| bricks[b.0 as usize].pose.p_m).sum();
            spot.pose = Pose3 {
                p_m: sum / spot.bricks.len() as f64,
                yaw_rad: bricks[spot.bricks[0].0 as usize].pose.yaw_rad,
            };
        }
    }
    (spots, bricks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_mission_has_91_slots_and_91_pile_bricks() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        assert_eq!(
            layout.slots.iter().filter(|s| s.wall == WallKind::Uav).count(),
            46
        );
        assert_eq!(
            layout.slots.iter().filter(|s| s.wall == WallKind::Ugv).count(),
            45
        );
        assert_eq!(layout.pile_bricks.len(), 46 + 45);
        assert_eq!(
            layout.spots.iter().filter(|s| s.pile == WallKind::Uav).count(),
            12
        );
        for spot in layout.spots.iter().filter(|s| s.pile == WallKind::Uav) {
            assert!(
                !spot.bricks.is_empty(),
                "{:?} {} is empty",
                spot.colour,
                spot.partition
            );
        }
    }

    #[test]
    fn gaps_are_even_and_bricks_stay_in_their_run() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        for (wall, run, _, gap) in &layout.gaps {
            // 3.6 m of brick in every 4 m run: 8 gaps of 5 cm, or 3 gaps for the two oranges;
            // UAV channels 2 to 4 leave a right-angled corner and keep 0.1 m of it clear.
            let free = if *wall == WallKind::Uav && *run > 1 {
                0.3
            } else {
                0.4
            };
            let expected = if *run == m.orange_run(*wall) {
                free / 3.0
            } else {
                free / 8.0
            };
            assert!((gap - expected).abs() < 1e-9, "{wall:?} {run}: {gap}");
        }
        for slot in &layout.slots {
            let run = layout.run(slot.wall, slot.run).unwrap();
            assert!(slot.start_m > 0.0 && slot.end_m < run.length_m);
            let along = (slot.pose.p_m.truncate() - run.start_m.truncate()).dot(run.dir);
            assert!((along - (slot.start_m + slot.end_m) / 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn bricks_of_joined_channels_do_not_overlap_at_their_corners() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        let footprint = |s: &Slot| {
            let b = m.bricks.get(s.colour);
            Rect::new(s.pose.xy(), DVec2::new(b.length_m, b.width_m), s.pose.yaw_rad)
        };
        let mut corners = 0;
        for a in layout.slots.iter().filter(|s| s.wall == WallKind::Uav) {
            for b in layout
                .slots
                .iter()
                .filter(|s| s.wall == WallKind::Uav && s.layer == a.layer && s.run == a.run + 1)
            {
                corners += 1;
                assert!(
                    !footprint(a).overlaps(&footprint(b)),
                    "{} (channel {}) and {} (channel {}) overlap",
                    a.id,
                    a.run,
                    b.id,
                    b.run
                );
            }
        }
        assert!(corners > 0);
        // Without the clearance the last and first bricks at each corner would share a corner.
        let run2 = layout.run(WallKind::Uav, 2).unwrap();
        assert!(
            (run2.corner_clear_m - 0.1).abs() < 1e-9,
            "{}",
            run2.corner_clear_m
        );
        assert_eq!(layout.run(WallKind::Uav, 1).unwrap().corner_clear_m, 0.0);
    }

    #[test]
    fn layer_heights_stack_brick_heights() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        for slot in &layout.slots {
            let floor = match slot.wall {
                WallKind::Uav => m.uav_wall.facade_height_m,
                WallKind::Ugv => m.ugv_wall.segments[0].thickness_m,
            };
            let expected = floor + 0.2 * (f64::from(slot.layer) - 0.5);
            assert!((slot.pose.p_m.z - expected).abs() < 1e-9);
        }
    }

    #[test]
    fn zig_zag_channels_meet_at_right_angles() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        let uav: Vec<&Run> = layout.runs.iter().filter(|r| r.wall == WallKind::Uav).collect();
        for pair in uav.windows(2) {
            let end = pair[0].start_m + (pair[0].dir * pair[0].length_m).extend(0.0);
            assert!(end.distance(pair[1].start_m) < 1e-9, "channels are joined");
            assert!(pair[0].dir.dot(pair[1].dir).abs() < 1e-9, "at 90 degrees");
        }
        let mid: DVec2 = uav.iter().map(|r| r.footprint().centre_m).sum::<DVec2>() / 4.0;
        assert!((mid.x - 36.0).abs() < 1e-9, "centred on the base along its axis");
    }

    #[test]
    fn every_upper_slot_has_supports_and_first_layer_none() {
        let layout = Layout::new(&Mission::default());
        for slot in &layout.slots {
            if slot.layer == 1 {
                assert!(slot.supports.is_empty());
            } else {
                assert!(!slot.supports.is_empty(), "{slot:?}");
                for s in &slot.supports {
                    assert_eq!(layout.slot(*s).layer, slot.layer - 1);
                    assert_eq!(layout.slot(*s).run, slot.run);
                }
            }
            assert_eq!(slot.predecessor.is_none(), slot.index == 0);
        }
    }

    #[test]
    fn ugv_pile_is_picked_from_the_top_level_down() {
        let layout = Layout::new(&Mission::default());
        for spot in layout.spots.iter().filter(|s| s.pile == WallKind::Ugv) {
            let heights: Vec<f64> = spot
                .bricks
                .iter()
                .map(|b| layout.pile_bricks[b.0 as usize].pose.p_m.z)
                .collect();
            assert!(heights.windows(2).all(|w| w[0] >= w[1]), "{heights:?}");
        }
    }

    #[test]
    fn moved_wall_moves_its_slots() {
        let m = Mission::default();
        let mut poses = SitePoses::nominal(&m);
        let base = Layout::with_poses(&m, poses);
        poses.uav_wall.p_m += DVec2::new(1.0, -2.0);
        let moved = Layout::with_poses(&m, poses);
        for (a, b) in base.slots.iter().zip(&moved.slots) {
            let d = b.pose.p_m - a.pose.p_m;
            let expected = if a.wall == WallKind::Uav {
                DVec3::new(1.0, -2.0, 0.0)
            } else {
                DVec3::ZERO
            };
            assert!(d.distance(expected) < 1e-9);
        }
    }
}
